/* The thread-safety guarantee of the header: calls on different lists may run at the same time.
 * Eight threads search at once, each on its own list, over and over, half of them on rayon's
 * shared pool (n_threads 0) and half on their own thread, with a failing call now and then
 * (its message is per thread). Each result is compared with the same search run alone first.
 * Run under ThreadSanitizer against a library built with -Zsanitizer=thread (tests/c/run.sh). */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "octocell.h"
#include "check.h"

enum { THREADS = 8, N = 20000, ROUNDS = 4 };

static double points[3 * N];
static const double box[9] = {30.0, 0, 0, 2.0, 30.0, 0, 0, 0, 30.0};
static size_t alone[THREADS];
static int thread_failures[THREADS];

static octocell_options options_of(int t) {
    octocell_options o = octocell_options_default(1.0 + 0.1 * t);
    o.n_threads = t % 2 ? 1 : 0;
    o.layout = (octocell_layout)(t % 3);
    o.full = t % 4 == 0;
    o.return_distances = true;
    return o;
}

static void *work(void *arg) {
    int t = (int)(size_t)arg;
    const bool periodic[3] = {true, true, t % 2 == 0};
    octocell_options o = options_of(t);
    octocell_neighbor_list list = {0};
    for (int r = 0; r < ROUNDS; r++) {
        if (octocell_neighbors(points, N, box, periodic, &o, &list) != OCTOCELL_OK || list.length != alone[t])
            thread_failures[t]++;
        octocell_options bad = o;
        bad.cutoff = -1.0 - t;
        char expect[64];
        snprintf(expect, sizeof expect, "%g", bad.cutoff);
        if (octocell_neighbors(points, N, box, periodic, &bad, &list) != OCTOCELL_INVALID_CUTOFF ||
            strstr(octocell_last_error(), expect) == NULL || list.length != alone[t])
            thread_failures[t]++;
    }
    octocell_neighbor_list_free(&list);
    return NULL;
}

int main(void) {
    unsigned state = 3u;
    for (size_t k = 0; k < 3 * N; k++) {
        state = state * 1103515245u + 12345u;
        points[k] = 30.0 * (double)(state >> 8 & 0xffffff) / 16777216.0;
    }
    for (int t = 0; t < THREADS; t++) {
        const bool periodic[3] = {true, true, t % 2 == 0};
        octocell_options o = options_of(t);
        octocell_neighbor_list list = {0};
        CHECK(octocell_neighbors(points, N, box, periodic, &o, &list) == OCTOCELL_OK && list.length > 0);
        alone[t] = list.length;
        octocell_neighbor_list_free(&list);
    }
    pthread_t threads[THREADS];
    for (int t = 0; t < THREADS; t++) CHECK(pthread_create(&threads[t], NULL, work, (void *)(size_t)t) == 0);
    for (int t = 0; t < THREADS; t++) {
        CHECK(pthread_join(threads[t], NULL) == 0);
        CHECK(thread_failures[t] == 0);
    }
    printf("threads: %d threads x %d rounds at once, every list as alone: %d passed, %d failed\n", THREADS, ROUNDS,
           checks - failures, failures);
    return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
