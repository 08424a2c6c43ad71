/* What callers really pass through the C ABI: bytes that are no valid C bool, enum values out
 * of range, statuses that do not exist, huge outputs, absurd thread counts, unaligned points,
 * numbers at the ends of the double range. Each case must give the right answer or a specific
 * status, never a crash, and a failed call must not cost the next one anything.
 *
 * Built with -DWITHOUT_MAX_PAIRS it also compiles against a header that predates max_pairs and
 * the statuses from 15 on (to show which cases failed before they were fixed). */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "octocell.h"
#include "check.h"


/* Writes a byte into a bool field, as a Fortran caller (.TRUE. = 0xFF) or a careless memset
 * does: through a char pointer, so that the C side itself reads no invalid bool. */
static void set_byte(void *field, unsigned char value) { memcpy(field, &value, 1); }

static double seconds(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* A small periodic system: 64 points on a jittered lattice in a box of 4. */
static void lattice(double *x) {
    for (int n = 0; n < 64; n++) {
        x[3 * n] = (n % 4) + 0.1 * ((n * 7) % 5);
        x[3 * n + 1] = ((n / 4) % 4) + 0.1 * ((n * 3) % 5);
        x[3 * n + 2] = (n / 16) + 0.1 * ((n * 11) % 5);
    }
}

static void test_status_names(void) {
    CHECK(strcmp(octocell_status_name(OCTOCELL_INVALID_GHOSTS), "OCTOCELL_INVALID_GHOSTS") == 0);
#ifndef WITHOUT_MAX_PAIRS
    CHECK(strcmp(octocell_status_name(OCTOCELL_TOO_MANY_PAIRS), "OCTOCELL_TOO_MANY_PAIRS") == 0);
    CHECK(strcmp(octocell_status_name(OCTOCELL_OUT_OF_MEMORY), "OCTOCELL_OUT_OF_MEMORY") == 0);
    CHECK(strcmp(octocell_status_name(OCTOCELL_BOX_OVERFLOW), "OCTOCELL_BOX_OVERFLOW") == 0);
    CHECK(strcmp(octocell_status_name(OCTOCELL_INVALID_CUTOFFS), "OCTOCELL_INVALID_CUTOFFS") == 0);
    const uint32_t unknown[] = {19, 20, 99, 1000, (uint32_t)-1, 0x7f7f7f7f};
#else
    const uint32_t unknown[] = {18, 20, 99, 1000, (uint32_t)-1, 0x7f7f7f7f};
#endif
    for (size_t k = 0; k < sizeof unknown / sizeof *unknown; k++)
        CHECK(strcmp(octocell_status_name(unknown[k]), "unknown status") == 0);
}

/* Bool fields and periodic[] holding 2, 4, 0xFF: read as true, never as garbage. */
static void test_bool_bytes(void) {
    double x[64 * 3];
    lattice(x);
    const double box[9] = {4, 0, 0, 0, 4, 0, 0, 0, 4};
    const bool periodic[3] = {true, true, true};
    octocell_options o = octocell_options_default(1.2);
    octocell_neighbor_list want = {0}, got = {0};
    o.full = true;
    o.return_distances = true;
    CHECK(octocell_neighbors(x, 64, box, periodic, &o, &want) == OCTOCELL_OK);
    const unsigned char bytes[] = {2, 4, 0x7f, 0xff};
    for (size_t b = 0; b < sizeof bytes; b++) {
        bool odd[3];
        for (int k = 0; k < 3; k++) set_byte(&odd[k], bytes[b]);
        octocell_options p = octocell_options_default(1.2);
        set_byte(&p.full, bytes[b]);
        set_byte(&p.return_distances, bytes[b]);
        CHECK(octocell_neighbors(x, 64, box, odd, &p, &got) == OCTOCELL_OK);
        CHECK(got.length == want.length && want.length > 64);
        CHECK(got.distances != NULL);
        if (got.length == want.length)
            CHECK(memcmp(got.pairs, want.pairs, 2 * got.length * sizeof *got.pairs) == 0);
    }
    octocell_neighbor_list_free(&want);
    octocell_neighbor_list_free(&got);
}

/* Enumerations outside their values, written as integers. */
static void test_enum_values(void) {
    double x[6] = {0, 0, 0, 1, 0, 0};
    octocell_neighbor_list list = {0};
    const int32_t values[] = {4, -1, 0x7f7f7f7f, 1000};
    for (size_t k = 0; k < sizeof values / sizeof *values; k++) {
        octocell_options o = octocell_options_default(1.5);
        memcpy(&o.algorithm, &values[k], sizeof values[k]);
        CHECK(octocell_neighbors(x, 2, NULL, NULL, &o, &list) == OCTOCELL_INVALID_OPTION);
        CHECK(strstr(octocell_last_error(), "algorithm") != NULL);
        o = octocell_options_default(1.5);
        memcpy(&o.traversal, &values[k], sizeof values[k]);
        CHECK(octocell_neighbors(x, 2, NULL, NULL, &o, &list) == OCTOCELL_INVALID_OPTION);
    }
    octocell_neighbor_list_free(&list);
}

/* 10,000 threads asked for 3 points: no pool is started, the call is quick. */
static void test_thread_bound(void) {
    double x[9] = {0, 0, 0, 0.5, 0, 0, 0, 0.5, 0};
    octocell_options o = octocell_options_default(1.0);
    o.n_threads = 10000;
    octocell_neighbor_list list = {0};
    double start = seconds();
    CHECK(octocell_neighbors(x, 3, NULL, NULL, &o, &list) == OCTOCELL_OK);
    CHECK(list.length == 3);
    o.n_threads = UINT32_MAX;
    CHECK(octocell_neighbors(x, 3, NULL, NULL, &o, &list) == OCTOCELL_OK);
    CHECK(seconds() - start < 2.0); /* a bound, not a benchmark: the pool took 14.5 s */
    octocell_neighbor_list_free(&list);
}

/* Points that are not aligned to a double (a packed record buffer). */
static void test_unaligned_points(void) {
    double x[64 * 3];
    lattice(x);
    unsigned char *buffer = malloc(sizeof x + 1);
    memcpy(buffer + 1, x, sizeof x);
    const double box[9] = {4, 0, 0, 0, 4, 0, 0, 0, 4};
    const bool periodic[3] = {true, true, true};
    octocell_options o = octocell_options_default(1.2);
    octocell_neighbor_list want = {0}, got = {0};
    CHECK(octocell_neighbors(x, 64, box, periodic, &o, &want) == OCTOCELL_OK);
    CHECK(octocell_neighbors((const double *)(void *)(buffer + 1), 64, box, periodic, &o, &got) == OCTOCELL_OK);
    CHECK(got.length == want.length && memcmp(got.pairs, want.pairs, 2 * got.length * sizeof *got.pairs) == 0);
    octocell_neighbor_list_free(&want);
    octocell_neighbor_list_free(&got);
    free(buffer);
}

/* Squares out of the double range: refused, never a wrong list. */
static void test_number_range(void) {
    double same[6] = {1, 1, 1, 1, 1, 1};
    octocell_neighbor_list list = {0};
    octocell_options o = octocell_options_default(1e-300);
    CHECK(octocell_neighbors(same, 2, NULL, NULL, &o, &list) == OCTOCELL_INVALID_CUTOFF);
    CHECK(strstr(octocell_last_error(), "normal double") != NULL);
    o.cutoff = 1e-150; /* its square is normal: the identical pair is found */
    CHECK(octocell_neighbors(same, 2, NULL, NULL, &o, &list) == OCTOCELL_OK && list.length == 1);
    /* Cutoff 1e155 in a period of 1e154: refused (the brute force walked 2^33 images). */
    double x[27];
    for (int n = 0; n < 9; n++) {
        x[3 * n] = n * 1e153;
        x[3 * n + 1] = 0;
        x[3 * n + 2] = 0;
    }
    const double box[9] = {1e154, 0, 0, 0, 1e154, 0, 0, 0, 1e154};
    const bool periodic[3] = {true, true, true};
    o = octocell_options_default(1e155);
    o.algorithm = OCTOCELL_BRUTE_FORCE;
    double start = seconds();
    CHECK(octocell_neighbors(x, 9, box, periodic, &o, &list) == OCTOCELL_INVALID_CUTOFF);
    CHECK(seconds() - start < 2.0);
    /* Rows of 1e200: too many leaves for the octree, said with the cutoff that would fit. */
    const double huge[9] = {1e200, 0, 0, 0, 1e200, 0, 0, 0, 1e200};
    o = octocell_options_default(1.0);
    CHECK(octocell_neighbors(x, 9, huge, periodic, &o, &list) == OCTOCELL_EXTENT_TOO_LARGE);
    CHECK(strstr(octocell_last_error(), "singular") == NULL && strstr(octocell_last_error(), "raise the cutoff") != NULL);
#ifndef WITHOUT_MAX_PAIRS
    const double overflow[9] = {1.5e308, 1.5e308, 0, 0, 1, 0, 0, 0, 1};
    CHECK(octocell_neighbors(x, 9, overflow, periodic, &o, &list) == OCTOCELL_BOX_OVERFLOW);
    CHECK(strstr(octocell_last_error(), "overflows") != NULL);
#endif
    /* cutoff + skin overflowing: said so, not "cutoff inf". */
    o = octocell_options_default(5e153);
    o.skin = 5e153;
    CHECK(octocell_neighbors(same, 2, NULL, NULL, &o, &list) == OCTOCELL_INVALID_SKIN);
    CHECK(strstr(octocell_last_error(), "skin") != NULL);
    octocell_neighbor_list_free(&list);
}

#ifndef WITHOUT_MAX_PAIRS
/* Outputs of hundreds of millions of pairs, bounded by max_pairs: refused quickly, the list
 * left empty and valid, the next call fine. */
static void test_max_pairs(void) {
    enum { N = 30000 };
    double *same = malloc(3 * N * sizeof *same);
    for (int k = 0; k < 3 * N; k++) same[k] = 0.5;
    double x[64 * 3];
    lattice(x);
    const double box[9] = {4, 0, 0, 0, 4, 0, 0, 0, 4};
    const bool periodic[3] = {true, true, true};
    octocell_neighbor_list list = {0};
    octocell_options o = octocell_options_default(1.2);
    CHECK(octocell_neighbors(x, 64, box, periodic, &o, &list) == OCTOCELL_OK);
    size_t length = list.length;
    o.max_pairs = 1000000;
    CHECK(octocell_neighbors(same, N, box, periodic, &o, &list) == OCTOCELL_TOO_MANY_PAIRS);
    CHECK(strstr(octocell_last_error(), "max_pairs = 1000000") != NULL);
    CHECK(list.length == 0 && list.pairs != NULL);
    /* 1,000 points with cutoff 20 in a box of 1: 68,921 images each. */
    const double unit[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    o.cutoff = 20.0;
    CHECK(octocell_neighbors(same, 1000, unit, periodic, &o, &list) == OCTOCELL_TOO_MANY_PAIRS);
    o = octocell_options_default(1.2);
    CHECK(octocell_neighbors(x, 64, box, periodic, &o, &list) == OCTOCELL_OK && list.length == length);
    octocell_neighbor_list_free(&list);
    free(same);
}
#endif

/* Runs every test, or those named on the command line. */
int main(int argc, char **argv) {
    static const struct {
        const char *name;
        void (*run)(void);
    } tests[] = {
        {"status_names", test_status_names},
        {"bool_bytes", test_bool_bytes},
        {"enum_values", test_enum_values},
        {"thread_bound", test_thread_bound},
        {"unaligned_points", test_unaligned_points},
        {"number_range", test_number_range},
#ifndef WITHOUT_MAX_PAIRS
        {"max_pairs", test_max_pairs},
#endif
    };
    for (size_t t = 0; t < sizeof tests / sizeof *tests; t++) {
        int wanted = argc == 1;
        for (int a = 1; a < argc; a++) wanted |= strcmp(argv[a], tests[t].name) == 0;
        if (wanted) tests[t].run();
    }
    printf("adversarial: %d passed, %d failed\n", checks - failures, failures);
    return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
