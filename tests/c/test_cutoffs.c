/* Cutoffs per pair through the C ABI, against a brute force written here: a radius per point
 * and a matrix per pair of types, in a box periodic along x and y; the visitor, the Verlet
 * skin, unaligned arrays, and every bad input with its status (the list left as it was). */
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "octocell.h"
#include "check.h"

#define N 300
#define L 6.0

static double x[3 * N];
static double radii[N];
static uint32_t types[N];
static const double matrix[9] = {1.2, 0.8, 0.4, 0.8, 0.6, 0.0, 0.4, 0.0, 0.3};
static const double box[9] = {L, 0, 0, 0, L, 0, 0, 0, L};
static const bool periodic[3] = {true, true, false};

/* pairs[i * N + j] counts (i, j) and (j, i): every pair cutoff is below L / 2, so a pair has at
 * most one image within it. */
static int oracle[N * N], found[N * N];

static double cutoff_of(int by_type, int i, int j) {
    return by_type ? matrix[3 * types[i] + types[j]] : radii[i] + radii[j];
}

static void brute_force(int by_type) {
    memset(oracle, 0, sizeof oracle);
    for (int i = 0; i < N; i++) {
        for (int j = i + 1; j < N; j++) {
            double c = cutoff_of(by_type, i, j);
            for (int sx = -1; sx <= 1; sx++) {
                for (int sy = -1; sy <= 1; sy++) {
                    double r[3] = {x[3 * j] - x[3 * i] + sx * L, x[3 * j + 1] - x[3 * i + 1] + sy * L,
                                   x[3 * j + 2] - x[3 * i + 2]};
                    double d2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
                    if (c > 0 && d2 < c * c) {
                        oracle[i * N + j]++;
                        oracle[j * N + i]++;
                    }
                }
            }
        }
    }
}

static int matches_oracle(const octocell_neighbor_list *list) {
    memset(found, 0, sizeof found);
    for (size_t k = 0; k < list->length; k++) {
        uint32_t i = list->pairs[2 * k], j = list->pairs[2 * k + 1];
        found[i * N + j]++;
        found[j * N + i]++;
    }
    return memcmp(found, oracle, sizeof found) == 0;
}

static int count_pair(void *user, size_t i, size_t j, const int32_t *s, const double *r, double d2) {
    (void)i, (void)j, (void)s, (void)r, (void)d2;
    (*(size_t *)user)++;
    return 0;
}

int main(void) {
    srand(5);
    for (int k = 0; k < 3 * N; k++) x[k] = L * rand() / (double)RAND_MAX - (k % 3 == 2 ? 0.0 : 0.5);
    for (int k = 0; k < N; k++) {
        radii[k] = k % 25 == 0 ? 1.0 : 0.1 + 0.3 * rand() / (double)RAND_MAX;
        types[k] = (uint32_t)(rand() % 3);
    }
    octocell_options o = octocell_options_default(0.0); /* not read with cutoffs per pair */
    octocell_neighbor_list list = {0};
    octocell_pair_cutoffs by_radius = {radii, NULL, NULL, 0};
    octocell_pair_cutoffs by_type = {NULL, types, matrix, 3};

    for (int t = 0; t < 2; t++) {
        const octocell_pair_cutoffs *c = t ? &by_type : &by_radius;
        brute_force(t);
        for (int algorithm = 0; algorithm <= 3; algorithm++) {
            o.algorithm = (octocell_algorithm)algorithm;
            CHECK(octocell_neighbors_with_cutoffs(x, N, box, periodic, &o, c, &list) == OCTOCELL_OK);
            CHECK(matches_oracle(&list));
            size_t visited = 0;
            CHECK(octocell_visit_pairs_with_cutoffs(x, N, box, periodic, &o, c, count_pair, &visited) == OCTOCELL_OK);
            CHECK(visited == list.length);
        }
        o.algorithm = OCTOCELL_AUTO;
    }

    /* Radii in a buffer one byte off alignment: copied, same pairs. */
    brute_force(0);
    unsigned char *raw = malloc(sizeof radii + 1);
    memcpy(raw + 1, radii, sizeof radii);
    octocell_pair_cutoffs unaligned = {(const double *)(const void *)(raw + 1), NULL, NULL, 0};
    CHECK(octocell_neighbors_with_cutoffs(x, N, box, periodic, &o, &unaligned, &list) == OCTOCELL_OK);
    CHECK(matches_oracle(&list));
    free(raw);

    /* A Verlet skin: the second call on the same points filters the candidates. */
    o.skin = 0.3;
    octocell_neighbor_list verlet = {0};
    CHECK(octocell_neighbors_with_cutoffs(x, N, box, periodic, &o, &by_radius, &verlet) == OCTOCELL_OK);
    CHECK(octocell_neighbors_with_cutoffs(x, N, box, periodic, &o, &by_radius, &verlet) == OCTOCELL_OK);
    CHECK(octocell_rebuild_count(&verlet) == 1);
    CHECK(matches_oracle(&verlet));
    octocell_neighbor_list_free(&verlet);
    o.skin = 0.0;

    /* Bad input: a specific status, a message, and the last list untouched. */
    size_t length = list.length;
    const uint32_t *pairs = list.pairs;
    double bad_radii[N];
    memcpy(bad_radii, radii, sizeof radii);
    bad_radii[7] = -0.5;
    uint32_t bad_types[N];
    memcpy(bad_types, types, sizeof types);
    bad_types[9] = 3;
    const double asymmetric[4] = {1.0, 0.5, 0.6, 1.0};
    octocell_pair_cutoffs cases[] = {
        {bad_radii, NULL, NULL, 0},    {NULL, bad_types, matrix, 3}, {NULL, types, asymmetric, 2},
        {NULL, types, matrix, 0},      {radii, types, matrix, 3},    {NULL, NULL, NULL, 0},
        {radii, NULL, matrix, 3},      {NULL, types, matrix, SIZE_MAX},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        CHECK(octocell_neighbors_with_cutoffs(x, N, box, periodic, &o, &cases[k], &list) == OCTOCELL_INVALID_CUTOFFS);
        CHECK(octocell_last_error()[0] != '\0');
        CHECK(list.length == length && list.pairs == pairs);
        size_t visited = 0;
        CHECK(octocell_visit_pairs_with_cutoffs(x, N, box, periodic, &o, &cases[k], count_pair, &visited) ==
              OCTOCELL_INVALID_CUTOFFS);
        CHECK(visited == 0);
    }
    octocell_pair_cutoffs no_matrix = {NULL, types, NULL, 3};
    CHECK(octocell_neighbors_with_cutoffs(x, N, box, periodic, &o, &no_matrix, &list) == OCTOCELL_NULL_POINTER);
    CHECK(octocell_neighbors_with_cutoffs(x, N, box, periodic, &o, NULL, &list) == OCTOCELL_NULL_POINTER);
    CHECK(octocell_visit_pairs_with_cutoffs(x, N, box, periodic, &o, NULL, count_pair, NULL) == OCTOCELL_NULL_POINTER);
    CHECK(list.length == length && list.pairs == pairs);
    CHECK(strcmp(octocell_status_name(OCTOCELL_INVALID_CUTOFFS), "OCTOCELL_INVALID_CUTOFFS") == 0);

    octocell_neighbor_list_free(&list);
    printf("cutoffs: %d passed, %d failed\n", checks - failures, failures);
    return failures != 0;
}
