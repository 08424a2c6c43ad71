/* Time of one octocell_neighbors call through the C ABI, the list reused: 0 points (the fixed
 * cost of a call), then 64, 1,000 and 32,768 points of the dense liquid of scripts/benchmarks.py
 * (jittered simple cubic at density 0.8442, periodic cube, half list with shifts, one thread),
 * with each algorithm. Prints the fastest and the median of many calls. With the argument
 * `threads`: one against two threads (AUTO) at 32,768 and 1,000,000 points, in alternating rounds.
 *
 *   cc -O2 -Iinclude tools/c/small_calls.c -Ltarget/release -loctocell -Wl,-rpath,target/release -lm
 */
#include <math.h>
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
 * the fastest call of each, their ratio and their search_bytes. */
static void thread_rounds(int side, int rounds, int calls) {
    int n = side * side * side;
    double box[9];
    double *points = dense_liquid(side, box);
    const bool periodic[3] = {true, true, true};
    octocell_neighbor_list lists[2] = {{0}, {0}};
    double fastest[2] = {INFINITY, INFINITY};
    for (int r = 0; r < rounds; r++) {
        for (int t = 0; t < 2; t++) {
            octocell_options options = octocell_options_default(2.5);
            options.n_threads = (uint32_t)t + 1;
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
    printf("%7d points, %zu pairs: 1 thread %.2f ms, search_bytes %zu; 2 threads %.2f ms, search_bytes %zu; "
           "speedup %.2f, bytes %.2fx\n",
           n, lists[0].length, 1e-3 * fastest[0], lists[0].search_bytes, 1e-3 * fastest[1], lists[1].search_bytes,
           fastest[0] / fastest[1], (double)lists[1].search_bytes / (double)lists[0].search_bytes);
    octocell_neighbor_list_free(&lists[0]);
    octocell_neighbor_list_free(&lists[1]);
    free(points);
}

int main(int argc, char **argv) {
    if (argc > 1 && argv[1][0] == 't') { /* threads: 32,768 and 1,000,000 points */
        thread_rounds(32, 8, 5);
        thread_rounds(100, 4, 2);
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
