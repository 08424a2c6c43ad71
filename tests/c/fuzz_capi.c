/* A time-bounded fuzz of the C ABI, run under AddressSanitizer and UBSan: random option bytes,
 * random box bytes, random sizes and coordinates, fed to octocell_neighbors and
 * octocell_visit_pairs. Every call must return a known status; a successful one a list whose
 * indices are in range and whose length respects max_pairs; a failing one (other than the two
 * found while filling) must leave the earlier list as it was.
 *
 * Usage: fuzz_capi [SECONDS] [SEED]. Prints "fuzz_capi: N passed, M failed". */
#define _POSIX_C_SOURCE 199309L
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "octocell.h"

static uint64_t state;

static uint64_t next(void) {
    /* splitmix64 */
    uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
}

static double uniform(void) { return (double)(next() >> 11) / 9007199254740992.0; }

static void random_bytes(void *out, size_t n) {
    unsigned char *p = out;
    for (size_t k = 0; k < n; k++) p[k] = (unsigned char)next();
}

/* A double: usually a sane value of the given scale, sometimes any 64 bits. */
static double number(double scale) {
    switch (next() % 8) {
    case 0: {
        double d;
        random_bytes(&d, sizeof d);
        return d;
    }
    case 1: {
        const double special[] = {0.0, -0.0, 1e-300, 1e300, 1e-160, 1e160, 5e-324, 1.7e308};
        return special[next() % 8];
    }
    default:
        return (uniform() * 2.0 - 1.0) * scale;
    }
}

static double seconds(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int stop_after(void *user, size_t i, size_t j, const int32_t *shift, const double *vector, double d2) {
    (void)i, (void)j, (void)shift, (void)vector, (void)d2;
    size_t *left = user;
    return --*left == 0;
}

int main(int argc, char **argv) {
    double limit = argc > 1 ? atof(argv[1]) : 60.0;
    state = argc > 2 ? strtoull(argv[2], NULL, 10) : 2013;
    enum { MAX_POINTS = 300 };
    static double points[3 * MAX_POINTS];
    octocell_neighbor_list list = {0};
    long calls = 0, ok = 0, failures = 0;
    double start = seconds();
    while (seconds() - start < limit) {
        calls++;
        size_t n = (size_t)(next() % (MAX_POINTS + 1));
        double scale = (double[]){1e-3, 1.0, 10.0, 1e6}[next() % 4];
        /* Half the calls a system that should work (a tilted box, points inside, a sane
         * cutoff), the others hostile everywhere: raw bytes, special values. */
        int sane = next() % 2;
        double box[9] = {0};
        bool periodic[3];
        octocell_options o = octocell_options_default(scale * (0.05 + 0.5 * uniform()));
        if (sane) {
            for (int k = 0; k < 9; k++) box[k] = k % 4 == 0 ? scale * (0.5 + uniform()) : (k % 3 < k / 3 ? 0.2 * scale * uniform() : 0.0);
            for (size_t k = 0; k < 3 * n; k++) points[k] = scale * (1.5 * uniform() - 0.25);
            for (int k = 0; k < 3; k++) periodic[k] = (bool)(next() % 2);
            o.full = next() % 2;
            o.return_distances = next() % 2;
            o.return_vectors = next() % 2;
            o.inclusive = next() % 2;
            o.algorithm = (octocell_algorithm)(next() % 4);
            o.traversal = (octocell_traversal)(next() % 2);
            o.skin = next() % 3 ? 0.0 : 0.1 * scale * uniform();
            o.leaf_divisions = 1 + (uint32_t)(next() % 4);
            o.n_threads = (uint32_t)(next() % 3);
            o.layout = (octocell_layout)(next() % 3);
            o.wide_indices = next() % 2;
            if (next() % 3 == 0) {
                for (int k = 0; k < 3; k++) periodic[k] = false;
                o.ghosts = (size_t)(next() % (n + 1));
                o.newton = next() % 2;
            }
        } else {
            for (size_t k = 0; k < 3 * n; k++) points[k] = number(scale);
            for (int k = 0; k < 9; k++) box[k] = number(scale);
            random_bytes(periodic, sizeof periodic);
            if (next() % 2) {
                random_bytes(&o, sizeof o); /* every field, bools and enums included */
                if (next() % 8) o.struct_size = sizeof o; /* else refused for its size alone */
            } else {
                o.algorithm = (octocell_algorithm)(next() % 5);
                o.traversal = (octocell_traversal)(next() % 3);
                o.layout = (octocell_layout)(next() % 4);
                o.skin = number(scale);
                o.leaf_divisions = (uint32_t)(next() % 6);
                o.ghosts = (size_t)(next() % (n + 2));
                o.n_threads = (uint32_t)next();
                o.cutoff = number(scale);
            }
        }
        o.max_pairs = 1 + (size_t)(next() % 200000); /* every search ends quickly */
        bool *pbc = sane || next() % 8 ? periodic : NULL;
        const double *b = sane || next() % 8 ? box : NULL;
        const double *x = n == 0 && next() % 2 ? NULL : points;
        if (next() % 5 == 0) {
            size_t left = 1 + (size_t)(next() % 1000);
            octocell_status s = octocell_visit_pairs(x, n, b, pbc, &o, stop_after, &left);
            if ((unsigned)s > OCTOCELL_BOX_OVERFLOW) failures++;
            continue;
        }
        size_t length = list.length;
        const uint32_t *pairs = list.pairs;
        const uint64_t *wide_before = octocell_wide_indices(&list);
        octocell_status s = octocell_neighbors(x, n, b, pbc, &o, &list);
        if (s == OCTOCELL_OK) {
            ok++;
            unsigned char wide_byte; /* read as the byte it is: random options hold any */
            memcpy(&wide_byte, &o.wide_indices, 1);
            const uint64_t *wide = octocell_wide_indices(&list);
            int bad = list.length > o.max_pairs || (wide_byte != 0) != (wide != NULL);
            if (list.offsets != NULL) { /* the per-atom layout: offsets rising to length */
                bad = bad || list.pairs != NULL || list.offsets[0] != 0 || list.offsets[n] != list.length;
                bad = bad || (wide != NULL && list.neighbors != NULL);
                for (size_t i = 0; i < n && !bad; i++) bad = list.offsets[i] > list.offsets[i + 1];
                for (size_t p = 0; p < list.length && !bad; p++) bad = (wide ? wide[p] : list.neighbors[p]) >= n;
            } else {
                bad = bad || (list.length > 0 && list.pairs == NULL && wide == NULL) || (wide && list.pairs);
                for (size_t p = 0; p < 2 * list.length && !bad; p++) bad = (wide ? wide[p] : list.pairs[p]) >= n;
            }
            if (bad) {
                failures++;
                fprintf(stderr, "call %ld: a wrong list (length %zu, n %zu)\n", calls, list.length, n);
            }
        } else if ((unsigned)s > OCTOCELL_BOX_OVERFLOW || octocell_last_error()[0] == '\0') {
            failures++;
            fprintf(stderr, "call %ld: status %u without a name or message\n", calls, (unsigned)s);
        } else if (s != OCTOCELL_TOO_MANY_PAIRS && s != OCTOCELL_OUT_OF_MEMORY &&
                   (list.length != length || list.pairs != pairs || octocell_wide_indices(&list) != wide_before)) {
            failures++;
            fprintf(stderr, "call %ld: %s changed the list\n", calls, octocell_status_name(s));
        }
        if (next() % 50 == 0) octocell_neighbor_list_free(&list);
    }
    octocell_neighbor_list_free(&list);
    fprintf(stderr, "fuzz_capi: %ld calls in %.0f s, %ld found lists\n", calls, seconds() - start, ok);
    printf("fuzz_capi: %ld passed, %ld failed\n", calls - failures, failures);
    return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
