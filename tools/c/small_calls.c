/* Time of one octocell_neighbors call through the C ABI, the list reused: 0 points (the fixed
 * cost of a call), then 64, 1,000 and 32,768 points of the dense liquid of scripts/benchmarks.py
 * (jittered simple cubic at density 0.8442, periodic cube, half list with shifts, one thread),
 * with each algorithm. Prints the fastest and the median of many calls. With the argument
 * `threads`: one against two threads (AUTO) at 32,768 points (direct, Verlet filter, ghosts) and
 * 1,000,000 points, in alternating rounds, and what the machine allows two threads: the write
 * bandwidth and independent arithmetic of one and two threads, and two one-thread searches at
 * once against two in a row (the most any split of one search over two threads could give).
 *
 *   cc -O2 -Iinclude tools/c/small_calls.c -Ltarget/release -loctocell -Wl,-rpath,target/release -lm -lpthread
 */
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "octocell.h"

static double now_us(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return 1e6 * (double)t.tv_sec + 1e-3 * (double)t.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* The dense liquid: side^3 points, jittered simple cubic at density 0.8442; its box in `box`. */
static double *dense_liquid(int side, double box[9]) {
    int n = side * side * side;
    double spacing = cbrt(1.0 / 0.8442), length = side * spacing;
    double *points = malloc(sizeof(double) * 3 * (size_t)(n > 0 ? n : 1));
    unsigned seed = 1u;
    for (int k = 0; k < n; k++) {
        int c[3] = {k % side, (k / side) % side, k / (side * side)};
        for (int a = 0; a < 3; a++) {
            seed = seed * 1103515245u + 12345u;
            points[3 * k + a] = (c[a] + 0.3 * ((double)(seed >> 16 & 0x7fff) / 32768.0 - 0.5)) * spacing;
        }
    }
    for (int a = 0; a < 9; a++) {
        box[a] = a % 4 == 0 ? (n > 0 ? length : 10.0) : 0.0;
    }
    return points;
}

static void time_calls(int side, int calls, double cutoff, octocell_algorithm algorithm) {
    int n = side * side * side;
    double box[9];
    double *points = dense_liquid(side, box);
    const bool periodic[3] = {true, true, true};
    octocell_options options = octocell_options_default(cutoff);
    options.n_threads = 1;
    options.algorithm = algorithm;
    octocell_neighbor_list list = {0};
    double *us = malloc(sizeof(double) * (size_t)calls);
    for (int k = 0; k < calls; k++) {
        double t = now_us();
        if (octocell_neighbors(points, (size_t)n, box, periodic, &options, &list) != OCTOCELL_OK) {
            fprintf(stderr, "octocell_neighbors: %s\n", octocell_last_error());
            exit(1);
        }
        us[k] = now_us() - t;
    }
    qsort(us, (size_t)calls, sizeof(double), by_value);
    static const char *names[] = {"auto", "octree", "grid", "brute force"};
    printf("%5d points, cutoff %.1f, %-11s: %6zu pairs, fastest %8.2f us, median %8.2f us per call\n", n, cutoff,
           names[algorithm], list.length, us[0], us[calls / 2]);
    octocell_neighbor_list_free(&list);
    free(us);
    free(points);
}

/* One and two threads in alternating rounds, each with its own list reused from call to call:
 * the fastest call of each, their ratio and their search_bytes. `mode` 0 is a direct search,
 * 1 the Verlet filter alone (skin 0.3, the points do not move after the first call), 2 ghost
 * mode (open box, the last eighth of the points ghosts, the newton rule). */
static void thread_rounds(int side, int rounds, int calls, int mode) {
    static const char *modes[] = {"direct", "Verlet filter", "ghosts"};
    int n = side * side * side;
    double box[9];
    double *points = dense_liquid(side, box);
    const bool periodic[3] = {mode != 2, mode != 2, mode != 2};
    octocell_neighbor_list lists[2] = {{0}, {0}};
    double fastest[2] = {INFINITY, INFINITY};
    for (int r = 0; r < rounds; r++) {
        for (int t = 0; t < 2; t++) {
            octocell_options options = octocell_options_default(2.5);
            options.n_threads = (uint32_t)t + 1;
            options.skin = mode == 1 ? 0.3 : 0.0;
            options.ghosts = mode == 2 ? (size_t)n / 8 : 0;
            options.newton = mode == 2;
            for (int k = 0; k < calls; k++) {
                double start = now_us();
                if (octocell_neighbors(points, (size_t)n, box, periodic, &options, &lists[t]) != OCTOCELL_OK) {
                    fprintf(stderr, "octocell_neighbors: %s\n", octocell_last_error());
                    exit(1);
                }
                double us = now_us() - start;
                fastest[t] = us < fastest[t] ? us : fastest[t];
            }
        }
    }
    printf("%7d points, %-13s, %8zu pairs: 1 thread %7.2f ms, search_bytes %9zu; 2 threads %7.2f ms, "
           "search_bytes %9zu; speedup %.2f, bytes %.2fx\n",
           n, modes[mode], lists[0].length, 1e-3 * fastest[0], lists[0].search_bytes, 1e-3 * fastest[1],
           lists[1].search_bytes, fastest[0] / fastest[1], (double)lists[1].search_bytes / (double)lists[0].search_bytes);
    octocell_neighbor_list_free(&lists[0]);
    octocell_neighbor_list_free(&lists[1]);
    free(points);
}

/* The fastest of 3 rounds of `work` on `whole` by this thread, into best[0], and of `work` on
 * halves[0] here and halves[1] on a second thread at once, into best[1] (microseconds). */
static void one_against_two(void *(*work)(void *), void *whole, void *halves[2], double best[2]) {
    best[0] = best[1] = INFINITY;
    for (int r = 0; r < 3; r++) {
        double start = now_us();
        work(whole);
        double one = now_us() - start;
        pthread_t other;
        start = now_us();
        pthread_create(&other, NULL, work, halves[1]);
        work(halves[0]);
        pthread_join(other, NULL);
        double two = now_us() - start;
        best[0] = one < best[0] ? one : best[0];
        best[1] = two < best[1] ? two : best[1];
    }
}

/* What the memory allows two threads: streaming writes of 512 MB by one thread, then by two
 * (each half). A list is written once, so this bounds its share of the speedup. */
struct stripe {
    uint64_t *data;
    size_t n;
};

static void *write_stripe(void *arg) {
    struct stripe *s = arg;
    for (size_t k = 0; k < s->n; k++) {
        s->data[k] = 3 * k;
    }
    return NULL;
}

static void write_bandwidth(void) {
    size_t n = (size_t)64 << 20;
    uint64_t *data = malloc(n * sizeof(uint64_t));
    struct stripe whole = {data, n}, halves[2] = {{data, n / 2}, {data + n / 2, n - n / 2}};
    write_stripe(&whole); /* map the pages first */
    double best[2];
    one_against_two(write_stripe, &whole, (void *[]){&halves[0], &halves[1]}, best);
    double bytes = (double)(n * sizeof(uint64_t));
    printf("streaming writes of %.0f MB: 1 thread %.2f GB/s, 2 threads %.2f GB/s (%.2fx)\n", bytes / 1e6,
           1e-3 * bytes / best[0], 1e-3 * bytes / best[1], best[0] / best[1]);
    volatile uint64_t sink = data[n / 3];
    (void)sink;
    free(data);
}

/* What the cores allow two threads: independent multiply-adds on 16 doubles (no memory
 * traffic), by one thread and then by two (each half the rounds). A search is bounded by this
 * and by the write bandwidth above. */
struct chains {
    long rounds;
    double result;
};

static void *run_chains(void *arg) {
    struct chains *c = arg;
    double x[16];
    for (int k = 0; k < 16; k++) {
        x[k] = 1.0 + k;
    }
    for (long r = 0; r < c->rounds; r++) {
        for (int k = 0; k < 16; k++) {
            x[k] = x[k] * 0.9999999 + 1e-7;
        }
    }
    c->result = 0.0;
    for (int k = 0; k < 16; k++) {
        c->result += x[k];
    }
    return NULL;
}

static void compute_ceiling(void) {
    long rounds = 100000000;
    struct chains whole = {rounds, 0.0}, halves[2] = {{rounds / 2, 0.0}, {rounds / 2, 0.0}};
    double best[2];
    one_against_two(run_chains, &whole, (void *[]){&halves[0], &halves[1]}, best);
    volatile double sink = whole.result + halves[0].result + halves[1].result;
    (void)sink;
    printf("independent multiply-adds: 1 thread %.1f ms, 2 threads %.1f ms (%.2fx)\n", 1e-3 * best[0],
           1e-3 * best[1], best[0] / best[1]);
}

/* What the machine allows this very search on two threads: two one-thread calls at once, each
 * on its own list, against the same two calls in a row on one thread. No split of one call over
 * two threads can beat it: it has no serial part, no shared output and no waiting. */
struct calls {
    const double *points;
    int n;
    const double *box;
    int count;
    octocell_neighbor_list list;
};

static void *run_calls(void *arg) {
    struct calls *c = arg;
    const bool periodic[3] = {true, true, true};
    octocell_options options = octocell_options_default(2.5);
    options.n_threads = 1;
    for (int k = 0; k < c->count; k++) {
        if (octocell_neighbors(c->points, (size_t)c->n, c->box, periodic, &options, &c->list) != OCTOCELL_OK) {
            fprintf(stderr, "octocell_neighbors: %s\n", octocell_last_error());
            exit(1);
        }
    }
    return NULL;
}

static void search_ceiling(int side) {
    int n = side * side * side;
    double box[9];
    double *points = dense_liquid(side, box);
    struct calls in_a_row = {points, n, box, 2, {0}};
    struct calls at_once[2] = {{points, n, box, 1, {0}}, {points, n, box, 1, {0}}};
    run_calls(&in_a_row); /* each list at its size first */
    run_calls(&at_once[0]);
    run_calls(&at_once[1]);
    double best[2];
    one_against_two(run_calls, &in_a_row, (void *[]){&at_once[0], &at_once[1]}, best);
    printf("%7d points, two one-thread calls: in a row %7.2f ms, at once %7.2f ms (%.2fx)\n", n, 1e-3 * best[0],
           1e-3 * best[1], best[0] / best[1]);
    octocell_neighbor_list_free(&in_a_row.list);
    octocell_neighbor_list_free(&at_once[0].list);
    octocell_neighbor_list_free(&at_once[1].list);
    free(points);
}

int main(int argc, char **argv) {
    if (argc > 1 && argv[1][0] == 't') { /* threads: 32,768 and 1,000,000 points */
        for (int mode = 0; mode < 3; mode++) {
            thread_rounds(32, 8, 5, mode);
        }
        thread_rounds(100, 4, 2, 0);
        write_bandwidth();
        compute_ceiling();
        search_ceiling(32);
        search_ceiling(100);
        return 0;
    }
    if (argc > 1) { /* one case, for a profiler */
        time_calls(4, 200000, 1.5, OCTOCELL_OCTREE);
        return 0;
    }
    time_calls(0, 20000, 2.5, OCTOCELL_AUTO);
    for (int a = OCTOCELL_AUTO; a <= OCTOCELL_BRUTE_FORCE; a++) {
        time_calls(4, 20000, 1.5, (octocell_algorithm)a);
        time_calls(4, 2000, 2.5, (octocell_algorithm)a);
        time_calls(10, a == OCTOCELL_BRUTE_FORCE ? 20 : 2000, 2.5, (octocell_algorithm)a);
    }
    time_calls(32, 30, 2.5, OCTOCELL_AUTO);
    time_calls(32, 30, 2.5, OCTOCELL_OCTREE);
    return 0;
}
