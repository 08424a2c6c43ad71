/* Tests of the C ABI against a brute force written here in C (it shares no code with the
 * library), plus every error path: a failed call must leave an earlier list untouched. */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "octocell.h"
#include "check.h"


typedef struct {
    uint32_t i, j;
    int32_t s[3];
} pair_key;

static int key_cmp(const void *pa, const void *pb) {
    const pair_key *a = pa, *b = pb;
    if (a->i != b->i) return a->i < b->i ? -1 : 1;
    if (a->j != b->j) return a->j < b->j ? -1 : 1;
    for (int k = 0; k < 3; k++)
        if (a->s[k] != b->s[k]) return a->s[k] < b->s[k] ? -1 : 1;
    return 0;
}

/* (i, j, S) or (j, i, -S), whichever is smaller. */
static pair_key canonical(uint32_t i, uint32_t j, const int32_t *s) {
    pair_key a = {i, j, {s[0], s[1], s[2]}};
    pair_key b = {j, i, {-s[0], -s[1], -s[2]}};
    return key_cmp(&a, &b) <= 0 ? a : b;
}

static double lcg(unsigned *state) {
    *state = *state * 1103515245u + 12345u;
    return (double)(*state >> 8 & 0xffffff) / 16777216.0;
}

/* All pairs and images of an orthorhombic box periodic along `periodic`, inputs not wrapped. */
static size_t brute_force(const double *x, size_t n, const double *lengths, const bool *periodic, double cutoff,
                          bool inclusive, pair_key *out, size_t capacity) {
    size_t count = 0;
    int range[3];
    for (int k = 0; k < 3; k++) range[k] = periodic[k] ? (int)ceil(cutoff / lengths[k]) + 3 : 0;
    for (int sx = -range[0]; sx <= range[0]; sx++)
        for (int sy = -range[1]; sy <= range[1]; sy++)
            for (int sz = -range[2]; sz <= range[2]; sz++) {
                int32_t s[3] = {sx, sy, sz};
                for (size_t i = 0; i < n; i++)
                    for (size_t j = i; j < n; j++) {
                        if (i == j && !(sx > 0 || (sx == 0 && (sy > 0 || (sy == 0 && sz > 0))))) continue;
                        double d2 = 0;
                        for (int c = 0; c < 3; c++) {
                            double r = x[3 * j + c] - x[3 * i + c] + s[c] * lengths[c];
                            d2 += r * r;
                        }
                        if (d2 < cutoff * cutoff || (inclusive && d2 <= cutoff * cutoff)) {
                            if (count < capacity) out[count] = canonical((uint32_t)i, (uint32_t)j, s);
                            count++;
                        }
                    }
            }
    return count;
}

static void test_against_brute_force(void) {
    enum { N = 300, CAP = 200000 };
    double x[3 * N];
    const double lengths[3] = {7.0, 5.5, 9.0};
    const double box[9] = {7.0, 0, 0, 0, 5.5, 0, 0, 0, 9.0};
    pair_key *want = malloc(CAP * sizeof *want);
    pair_key *got = malloc(2 * CAP * sizeof *got);
    unsigned seed = 7u;
    for (size_t n = 0; n < N; n++)
        for (int c = 0; c < 3; c++) x[3 * n + c] = (lcg(&seed) * 1.6 - 0.3) * lengths[c]; /* some outside */
    const octocell_algorithm algorithms[4] = {OCTOCELL_AUTO, OCTOCELL_OCTREE, OCTOCELL_GRID, OCTOCELL_BRUTE_FORCE};
    for (int mask = 0; mask < 8; mask++) {
        bool periodic[3] = {mask & 1, (mask >> 1) & 1, (mask >> 2) & 1};
        const double cutoffs[2] = {1.3, 3.1}; /* 3.1 is above half of 5.5 */
        for (int c = 0; c < 2; c++) {
            size_t n_want = brute_force(x, N, lengths, periodic, cutoffs[c], false, want, CAP);
            CHECK(n_want < CAP);
            qsort(want, n_want, sizeof *want, key_cmp);
            for (int a = 0; a < 4; a++)
                for (int traversal = 0; traversal < 2; traversal++)
                    for (int full = 0; full < 2; full++) {
                        octocell_options o = octocell_options_default(cutoffs[c]);
                        o.algorithm = algorithms[a];
                        o.traversal = (octocell_traversal)traversal;
                        o.full = full;
                        o.return_vectors = true;
                        o.return_distances = true;
                        octocell_neighbor_list list = {0};
                        octocell_status status = octocell_neighbors(x, N, box, periodic, &o, &list);
                        CHECK(status == OCTOCELL_OK);
                        if (status != OCTOCELL_OK) {
                            fprintf(stderr, "%s\n", octocell_last_error());
                            continue;
                        }
                        CHECK(list.length == (full ? 2 : 1) * n_want);
                        size_t m = 0;
                        for (size_t p = 0; p < list.length && p < 2 * CAP; p++) {
                            uint32_t i = list.pairs[2 * p], j = list.pairs[2 * p + 1];
                            const int32_t *s = &list.shifts[3 * p];
                            double d2 = 0;
                            for (int k = 0; k < 3; k++) {
                                double r = x[3 * j + k] - x[3 * i + k] + s[k] * lengths[k];
                                CHECK(fabs(list.vectors[3 * p + k] - r) <= 1e-12 * 20);
                                d2 += r * r;
                            }
                            CHECK(fabs(list.distances[p] - sqrt(d2)) <= 1e-12 * 20);
                            /* keep one orientation of a full list */
                            pair_key k = canonical(i, j, s);
                            if (!full || (k.i == i && k.j == j && k.s[0] == s[0] && k.s[1] == s[1] && k.s[2] == s[2]))
                                got[m++] = k;
                        }
                        CHECK(m == n_want);
                        qsort(got, m, sizeof *got, key_cmp);
                        CHECK(m == n_want && memcmp(got, want, m * sizeof *got) == 0);
                        octocell_neighbor_list_free(&list);
                    }
        }
    }
    free(want);
    free(got);
}

static void test_errors_leave_the_list_untouched(void) {
    double x[6] = {0, 0, 0, 1, 0, 0};
    const double box[9] = {10, 0, 0, 0, 10, 0, 0, 0, 10};
    const bool periodic[3] = {true, true, true};
    octocell_options o = octocell_options_default(1.5);
    octocell_neighbor_list list = {0};
    CHECK(octocell_neighbors(x, 2, box, periodic, &o, &list) == OCTOCELL_OK);
    CHECK(list.length == 1);
    const uint32_t *pairs = list.pairs;
    void *opaque = list.opaque;

#define EXPECT_FAILURE(call, status_wanted, word)                              \
    do {                                                                       \
        CHECK((call) == (status_wanted));                                      \
        CHECK(strstr(octocell_last_error(), (word)) != NULL);                  \
        CHECK(list.length == 1 && list.pairs == pairs && list.opaque == opaque); \
        CHECK(list.pairs[0] + list.pairs[1] == 1);                             \
    } while (0)

    double bad[6] = {0, 0, 0, NAN, 0, 0};
    EXPECT_FAILURE(octocell_neighbors(bad, 2, box, periodic, &o, &list), OCTOCELL_NON_FINITE_POSITION, "point 1");
    bad[3] = INFINITY;
    EXPECT_FAILURE(octocell_neighbors(bad, 2, box, periodic, &o, &list), OCTOCELL_NON_FINITE_POSITION, "non-finite");
    octocell_options c = o;
    c.cutoff = 0.0;
    EXPECT_FAILURE(octocell_neighbors(x, 2, box, periodic, &c, &list), OCTOCELL_INVALID_CUTOFF, "cutoff");
    c.cutoff = -1.0;
    EXPECT_FAILURE(octocell_neighbors(x, 2, box, periodic, &c, &list), OCTOCELL_INVALID_CUTOFF, "cutoff");
    c.cutoff = NAN;
    EXPECT_FAILURE(octocell_neighbors(x, 2, box, periodic, &c, &list), OCTOCELL_INVALID_CUTOFF, "NaN");
    const double flat[9] = {10, 0, 0, 0, 10, 0, 5, 5, 0};
    EXPECT_FAILURE(octocell_neighbors(x, 2, flat, periodic, &o, &list), OCTOCELL_SINGULAR_BOX, "singular");
    const double nanbox[9] = {10, 0, 0, 0, NAN, 0, 0, 0, 10};
    EXPECT_FAILURE(octocell_neighbors(x, 2, nanbox, periodic, &o, &list), OCTOCELL_NON_FINITE_BOX, "row 1");
    EXPECT_FAILURE(octocell_neighbors(NULL, 2, box, periodic, &o, &list), OCTOCELL_NULL_POINTER, "points");
    EXPECT_FAILURE(octocell_neighbors(x, 2, NULL, periodic, &o, &list), OCTOCELL_NULL_POINTER, "box");
    EXPECT_FAILURE(octocell_neighbors(x, 2, box, periodic, NULL, &list), OCTOCELL_NULL_POINTER, "options");
    EXPECT_FAILURE(octocell_neighbors(x, SIZE_MAX, box, periodic, &o, &list), OCTOCELL_TOO_MANY_POINTS, "n_points");
    c = o;
    memset(&c.algorithm, 0x7f, sizeof c.algorithm);
    EXPECT_FAILURE(octocell_neighbors(x, 2, box, periodic, &c, &list), OCTOCELL_INVALID_OPTION, "algorithm");
    c = o;
    c.algorithm = OCTOCELL_GRID;
    double far[6] = {0, 0, 0, 1e6, 1e6, 1e6};
    EXPECT_FAILURE(octocell_neighbors(far, 2, NULL, NULL, &c, &list), OCTOCELL_GRID_TOO_LARGE, "OCTREE");
    CHECK(octocell_neighbors(x, 2, box, periodic, &o, NULL) == OCTOCELL_NULL_POINTER);
    CHECK(strstr(octocell_last_error(), "list") != NULL);
    CHECK(strcmp(octocell_status_name(OCTOCELL_SINGULAR_BOX), "OCTOCELL_SINGULAR_BOX") == 0);

    /* The same list keeps working after failures. */
    CHECK(octocell_neighbors(far, 2, NULL, NULL, &o, &list) == OCTOCELL_OK);
    CHECK(list.length == 0);
    octocell_neighbor_list_free(&list);
    CHECK(list.opaque == NULL && list.length == 0 && list.pairs == NULL);
    octocell_neighbor_list_free(&list); /* idempotent */
    octocell_neighbor_list_free(NULL);  /* NULL-safe */
}

static void test_small_sizes(void) {
    octocell_options o = octocell_options_default(1.0);
    octocell_neighbor_list list = {0};
    CHECK(octocell_neighbors(NULL, 0, NULL, NULL, &o, &list) == OCTOCELL_OK);
    CHECK(list.length == 0);
    double one[3] = {0.2, 0.2, 0.2};
    const double box[9] = {0.5, 0, 0, 0, 10, 0, 0, 0, 10};
    const bool px[3] = {true, false, false};
    /* One point in a box narrower than the cutoff: its own images at 0.5 (S = +-1, half: one). */
    CHECK(octocell_neighbors(one, 1, box, px, &o, &list) == OCTOCELL_OK);
    CHECK(list.length == 1);
    if (list.length == 1) {
        CHECK(list.pairs[0] == 0 && list.pairs[1] == 0);
        CHECK(abs(list.shifts[0]) == 1 && list.shifts[1] == 0 && list.shifts[2] == 0);
    }
    o.full = true;
    CHECK(octocell_neighbors(one, 1, box, px, &o, &list) == OCTOCELL_OK);
    CHECK(list.length == 2);
    octocell_neighbor_list_free(&list);
}

typedef struct {
    size_t count;
    size_t stop_after;
} visit_state;

static int count_pairs(void *user, size_t i, size_t j, const int32_t *shift, const double *vector, double d2) {
    visit_state *state = user;
    (void)i;
    (void)j;
    (void)shift;
    (void)vector;
    (void)d2;
    state->count++;
    return state->count >= state->stop_after;
}

static void test_visitor(void) {
    enum { N = 200 };
    double x[3 * N];
    unsigned seed = 99u;
    for (int n = 0; n < 3 * N; n++) x[n] = lcg(&seed) * 6.0;
    const double box[9] = {6, 0, 0, 0, 6, 0, 0, 0, 6};
    const bool periodic[3] = {true, true, true};
    octocell_options o = octocell_options_default(1.2);
    octocell_neighbor_list list = {0};
    CHECK(octocell_neighbors(x, N, box, periodic, &o, &list) == OCTOCELL_OK);
    visit_state state = {0, SIZE_MAX};
    CHECK(octocell_visit_pairs(x, N, box, periodic, &o, count_pairs, &state) == OCTOCELL_OK);
    CHECK(state.count == list.length && list.length > 100);
    visit_state early = {0, 10};
    CHECK(octocell_visit_pairs(x, N, box, periodic, &o, count_pairs, &early) == OCTOCELL_OK);
    CHECK(early.count == 10);
    CHECK(octocell_visit_pairs(x, N, box, periodic, &o, NULL, &early) == OCTOCELL_NULL_POINTER);
    octocell_neighbor_list_free(&list);
}

static void test_threads_and_reuse(void) {
    enum { N = 20000 };
    double *x = malloc(3 * N * sizeof *x);
    unsigned seed = 5u;
    for (int n = 0; n < 3 * N; n++) x[n] = lcg(&seed) * 30.0;
    const double box[9] = {30, 0, 0, 0, 30, 0, 0, 0, 30};
    const bool periodic[3] = {true, true, true};
    octocell_neighbor_list one = {0}, two = {0};
    octocell_options o = octocell_options_default(2.0);
    o.n_threads = 1;
    CHECK(octocell_neighbors(x, N, box, periodic, &o, &one) == OCTOCELL_OK);
    o.n_threads = 2;
    for (int repeat = 0; repeat < 3; repeat++) CHECK(octocell_neighbors(x, N, box, periodic, &o, &two) == OCTOCELL_OK);
    CHECK(one.length == two.length && one.length > 0);
    CHECK(memcmp(one.pairs, two.pairs, 2 * one.length * sizeof *one.pairs) == 0);
    CHECK(memcmp(one.shifts, two.shifts, 3 * one.length * sizeof *one.shifts) == 0);
    CHECK(one.cell_bytes > 0 && one.search_bytes > one.cell_bytes);
    octocell_neighbor_list_free(&one);
    octocell_neighbor_list_free(&two);
    free(x);
}

/* Hard cases through the C API: ties at the cutoff under both conventions, points on box
 * faces (0, L, -0.0, one ulp below L), coincident points. */
static void test_hard_cases(void) {
    enum { SIDE = 5, N = SIDE * SIDE * SIDE, CAP = 4096 };
    double x[3 * (N + 4)];
    for (int n = 0; n < N; n++) {
        x[3 * n] = n % SIDE;
        x[3 * n + 1] = (n / SIDE) % SIDE;
        x[3 * n + 2] = n / (SIDE * SIDE);
    }
    const double L = SIDE;
    const double lengths[3] = {L, L, L};
    const double box[9] = {L, 0, 0, 0, L, 0, 0, 0, L};
    const bool periodic[3] = {true, true, true};
    octocell_options o = octocell_options_default(1.0);
    octocell_neighbor_list list = {0};
    CHECK(octocell_neighbors(x, N, box, periodic, &o, &list) == OCTOCELL_OK);
    CHECK(list.length == 0); /* every neighbour sits at exactly r = 1 */
    o.inclusive = true;
    CHECK(octocell_neighbors(x, N, box, periodic, &o, &list) == OCTOCELL_OK);
    CHECK(list.length == 3 * N);

    /* Faces and coincident points appended to the lattice. */
    const double below = nextafter(L, 0.0);
    const double extra[12] = {L, L, L, -0.0, -0.0, -0.0, below, 0.0, below, 2.0, 2.0, 2.0};
    memcpy(x + 3 * N, extra, sizeof extra);
    pair_key *want = malloc(CAP * sizeof *want);
    pair_key *got = malloc(CAP * sizeof *got);
    for (int inclusive = 0; inclusive < 2; inclusive++) {
        for (int a = 1; a <= 3; a++) {
            o = octocell_options_default(1.0);
            o.inclusive = inclusive;
            o.algorithm = (octocell_algorithm)a;
            size_t n_want = brute_force(x, N + 4, lengths, periodic, 1.0, inclusive, want, CAP);
            qsort(want, n_want, sizeof *want, key_cmp);
            CHECK(octocell_neighbors(x, N + 4, box, periodic, &o, &list) == OCTOCELL_OK);
            CHECK(list.length == n_want);
            for (size_t p = 0; p < list.length && p < CAP; p++)
                got[p] = canonical(list.pairs[2 * p], list.pairs[2 * p + 1], &list.shifts[3 * p]);
            qsort(got, list.length, sizeof *got, key_cmp);
            CHECK(list.length == n_want && memcmp(got, want, n_want * sizeof *got) == 0);
        }
    }
    free(want);
    free(got);
    octocell_neighbor_list_free(&list);
}

/* A Verlet list reused along a trajectory: exact at every step, fewer searches than steps,
 * and a bad skin refused without touching the list. */
static void test_verlet_skin(void) {
    enum { N = 200, STEPS = 30, CAP = 20000 };
    double x[3 * N], v[3 * N];
    const double lengths[3] = {6.0, 6.0, 6.0};
    const double box[9] = {6.0, 0, 0, 0, 6.0, 0, 0, 0, 6.0};
    const bool periodic[3] = {true, false, true};
    unsigned seed = 13u;
    for (int n = 0; n < 3 * N; n++) {
        x[n] = lcg(&seed) * 6.0;
        v[n] = (lcg(&seed) - 0.5) * 0.04;
    }
    pair_key *want = malloc(CAP * sizeof *want);
    pair_key *got = malloc(CAP * sizeof *got);
    octocell_options o = octocell_options_default(1.2);
    o.skin = 0.4;
    octocell_neighbor_list list = {0};
    CHECK(octocell_rebuild_count(&list) == 0 && octocell_rebuild_count(NULL) == 0);
    for (int step = 0; step < STEPS; step++) {
        CHECK(octocell_neighbors(x, N, box, periodic, &o, &list) == OCTOCELL_OK);
        size_t n_want = brute_force(x, N, lengths, periodic, 1.2, false, want, CAP);
        qsort(want, n_want, sizeof *want, key_cmp);
        CHECK(list.length == n_want);
        for (size_t p = 0; p < list.length && p < CAP; p++)
            got[p] = canonical(list.pairs[2 * p], list.pairs[2 * p + 1], &list.shifts[3 * p]);
        qsort(got, list.length, sizeof *got, key_cmp);
        CHECK(list.length == n_want && memcmp(got, want, n_want * sizeof *got) == 0);
        for (int n = 0; n < 3 * N; n++) x[n] += v[n];
    }
    uint64_t builds = octocell_rebuild_count(&list);
    CHECK(builds >= 2 && builds < STEPS);
    size_t length = list.length;
    const uint32_t *pairs = list.pairs;
    o.skin = -1.0;
    CHECK(octocell_neighbors(x, N, box, periodic, &o, &list) == OCTOCELL_INVALID_SKIN);
    CHECK(strstr(octocell_last_error(), "skin") != NULL);
    CHECK(list.length == length && list.pairs == pairs && octocell_rebuild_count(&list) == builds);
    o.skin = 0.4;
    o.leaf_divisions = 9;
    CHECK(octocell_neighbors(x, N, box, periodic, &o, &list) == OCTOCELL_INVALID_OPTION);
    CHECK(strstr(octocell_last_error(), "leaf_divisions") != NULL);
    CHECK(list.length == length && list.pairs == pairs);
    octocell_neighbor_list_free(&list);
    free(want);
    free(got);
}

/* Ghost mode against a C oracle of the documented rule: no ghost-ghost pair, owned-ghost
 * pairs as (owned, ghost), with newton only those whose vector owned -> ghost is positive in
 * (z, y, x) order. Every algorithm, with and without a skin, along a trajectory. */
static size_t ghost_oracle(const double *x, size_t n, size_t ghosts, bool newton, double cutoff, uint32_t *out) {
    size_t n_local = n - ghosts, count = 0;
    for (size_t i = 0; i < n; i++) {
        for (size_t j = i + 1; j < n; j++) {
            if (i >= n_local && j >= n_local) continue;
            size_t a = i < n_local ? i : j, b = i < n_local ? j : i;
            double r[3], d2 = 0;
            for (int c = 0; c < 3; c++) {
                r[c] = x[3 * b + c] - x[3 * a + c];
                d2 += r[c] * r[c];
            }
            if (d2 >= cutoff * cutoff) continue;
            if (newton && b >= n_local && !(r[2] > 0 || (r[2] == 0 && (r[1] > 0 || (r[1] == 0 && r[0] > 0))))) continue;
            out[2 * count] = (uint32_t)a;
            out[2 * count + 1] = (uint32_t)b;
            count++;
        }
    }
    return count;
}

static int pair_cmp(const void *pa, const void *pb) {
    const uint32_t *a = pa, *b = pb;
    if (a[0] != b[0]) return a[0] < b[0] ? -1 : 1;
    return a[1] < b[1] ? -1 : a[1] > b[1];
}

static void test_ghosts(void) {
    enum { N = 250, GHOSTS = 100, STEPS = 12, CAP = 20000 };
    double x[3 * N], v[3 * N];
    uint32_t *want = malloc(2 * CAP * sizeof *want), *got = malloc(2 * CAP * sizeof *got);
    for (int algorithm = 0; algorithm <= 3; algorithm++) {
        for (int mode = 0; mode < 4; mode++) {
            bool newton = mode & 1;
            unsigned seed = 21u;
            for (int k = 0; k < 3 * N; k++) {
                x[k] = lcg(&seed) * 6.0;
                v[k] = (lcg(&seed) - 0.5) * 0.04;
            }
            octocell_options o = octocell_options_default(1.2);
            o.algorithm = (octocell_algorithm)algorithm;
            o.ghosts = GHOSTS;
            o.newton = newton;
            o.skin = mode & 2 ? 0.3 : 0.0;
            octocell_neighbor_list list = {0};
            for (int step = 0; step < STEPS; step++) {
                CHECK(octocell_neighbors(x, N, NULL, NULL, &o, &list) == OCTOCELL_OK);
                size_t n_want = ghost_oracle(x, N, GHOSTS, newton, 1.2, want);
                CHECK(list.length == n_want);
                for (size_t p = 0; p < list.length && p < CAP; p++) {
                    uint32_t i = list.pairs[2 * p], j = list.pairs[2 * p + 1];
                    bool both_owned = i < N - GHOSTS && j < N - GHOSTS;
                    got[2 * p] = both_owned && j < i ? j : i; /* owned-owned: either orientation */
                    got[2 * p + 1] = both_owned && j < i ? i : j;
                }
                qsort(got, list.length, 2 * sizeof *got, pair_cmp);
                CHECK(list.length == n_want && memcmp(got, want, 2 * n_want * sizeof *got) == 0);
                for (int k = 0; k < 3 * N; k++) x[k] += v[k];
            }
            CHECK(o.skin == 0.0 ? octocell_rebuild_count(&list) == STEPS : octocell_rebuild_count(&list) < STEPS);
            /* Bad ghost input: a clear status, the list untouched. */
            size_t length = list.length;
            const uint32_t *pairs = list.pairs;
            o.ghosts = N + 1;
            CHECK(octocell_neighbors(x, N, NULL, NULL, &o, &list) == OCTOCELL_INVALID_GHOSTS);
            CHECK(strstr(octocell_last_error(), "ghosts") != NULL);
            o.ghosts = GHOSTS;
            const double box[9] = {6, 0, 0, 0, 6, 0, 0, 0, 6};
            const bool periodic[3] = {false, true, false};
            CHECK(octocell_neighbors(x, N, box, periodic, &o, &list) == OCTOCELL_INVALID_GHOSTS);
            CHECK(strstr(octocell_last_error(), "open box") != NULL);
            CHECK(list.length == length && list.pairs == pairs);
            octocell_neighbor_list_free(&list);
        }
    }
    free(want);
    free(got);
}

/* Sorted and per-atom layouts: the rows of the pair layout, sorted here by (i, j, S) with
 * their columns, for half and full lists of a periodic system with self-images. */
typedef struct {
    pair_key key;
    double d, v[3];
} row;

static int row_cmp(const void *pa, const void *pb) {
    return key_cmp(&((const row *)pa)->key, &((const row *)pb)->key);
}

static void test_layouts(void) {
    enum { N = 200 };
    double x[3 * N];
    const double box[9] = {4.0, 0, 0, 0.8, 3.5, 0, 0.3, -0.4, 5.0}; /* triclinic */
    const bool periodic[3] = {true, true, false};
    unsigned seed = 11u;
    for (size_t k = 0; k < 3 * N; k++) x[k] = lcg(&seed) * 4.0 - 0.5;
    for (int full = 0; full < 2; full++) {
        octocell_options o = octocell_options_default(2.2); /* above half of 3.5: self-images */
        o.full = full;
        o.return_distances = o.return_vectors = true;
        octocell_neighbor_list pairs = {0}, sorted = {0}, per_atom = {0};
        CHECK(octocell_neighbors(x, N, box, periodic, &o, &pairs) == OCTOCELL_OK);
        CHECK(pairs.offsets == NULL && pairs.neighbors == NULL);
        size_t n = pairs.length;
        row *want = malloc(n * sizeof *want);
        for (size_t p = 0; p < n; p++) {
            want[p].key.i = pairs.pairs[2 * p];
            want[p].key.j = pairs.pairs[2 * p + 1];
            for (int k = 0; k < 3; k++) want[p].key.s[k] = pairs.shifts[3 * p + k];
            want[p].d = pairs.distances[p];
            for (int k = 0; k < 3; k++) want[p].v[k] = pairs.vectors[3 * p + k];
        }
        qsort(want, n, sizeof *want, row_cmp);
        o.layout = OCTOCELL_SORTED_PAIRS;
        CHECK(octocell_neighbors(x, N, box, periodic, &o, &sorted) == OCTOCELL_OK);
        o.layout = OCTOCELL_PER_ATOM;
        CHECK(octocell_neighbors(x, N, box, periodic, &o, &per_atom) == OCTOCELL_OK);
        CHECK(sorted.length == n && per_atom.length == n && per_atom.pairs == NULL);
        CHECK(per_atom.offsets != NULL && per_atom.offsets[0] == 0 && per_atom.offsets[N] == n);
        size_t bad_sorted = 0, bad_atom = 0;
        for (size_t i = 0; i < N; i++)
            for (size_t p = per_atom.offsets[i]; p < per_atom.offsets[i + 1] && p < n; p++) {
                const row *w = &want[p];
                bad_sorted += sorted.pairs[2 * p] != w->key.i || sorted.pairs[2 * p + 1] != w->key.j ||
                              sorted.distances[p] != w->d;
                bad_atom += i != w->key.i || per_atom.neighbors[p] != w->key.j || per_atom.distances[p] != w->d;
                for (int k = 0; k < 3; k++) {
                    bad_sorted += sorted.shifts[3 * p + k] != w->key.s[k] || sorted.vectors[3 * p + k] != w->v[k];
                    bad_atom += per_atom.shifts[3 * p + k] != w->key.s[k] || per_atom.vectors[3 * p + k] != w->v[k];
                }
            }
        CHECK(bad_sorted == 0 && bad_atom == 0);
        /* The bytes of the compact form: 4 per row and 8 per point, against 8 per row. */
        if (full)
            printf("per-atom layout, %zu rows of %d points: %.2f bytes per row for (i, j), pairs take 8\n", n, N,
                   (4.0 * n + 8.0 * (N + 1)) / n);
        free(want);
        octocell_neighbor_list_free(&pairs);
        octocell_neighbor_list_free(&sorted);
        octocell_neighbor_list_free(&per_atom);
    }
}

/* options.wide_indices: in each layout, half and full, on one and two threads, the 64-bit indices
 * of octocell_wide_indices are the 32-bit list's, row for row, with `pairs` and `neighbors`
 * NULL; the accessor is NULL for NULL, a zeroed list and a 32-bit list. A caller built with the
 * header before the field (options ending at struct_size) gets 32-bit indices. */
static void test_wide_indices(void) {
    enum { N = 17000 }; /* above the point count that splits a search into parallel chunks */
    static double x[3 * N];
    const double box[9] = {20.0, 0, 0, 1.5, 19.0, 0, 0.5, -0.7, 21.0};
    const bool periodic[3] = {true, true, true};
    unsigned seed = 29u;
    for (size_t k = 0; k < 3 * N; k++) x[k] = lcg(&seed) * 20.0;
    octocell_neighbor_list zeroed = {0};
    CHECK(octocell_wide_indices(NULL) == NULL && octocell_wide_indices(&zeroed) == NULL);
    const octocell_layout layouts[3] = {OCTOCELL_PAIRS, OCTOCELL_SORTED_PAIRS, OCTOCELL_PER_ATOM};
    for (int form = 0; form < 12; form++) {
        octocell_options o = octocell_options_default(1.6);
        o.layout = layouts[form % 3];
        o.full = form / 3 % 2;
        o.n_threads = form / 6 + 1;
        octocell_neighbor_list narrow = {0}, wide = {0};
        CHECK(octocell_neighbors(x, N, box, periodic, &o, &narrow) == OCTOCELL_OK);
        CHECK(octocell_wide_indices(&narrow) == NULL);
        o.wide_indices = true;
        CHECK(octocell_neighbors(x, N, box, periodic, &o, &wide) == OCTOCELL_OK);
        const uint64_t *w = octocell_wide_indices(&wide);
        CHECK(w != NULL && wide.length == narrow.length && narrow.length > 100000);
        CHECK(wide.pairs == NULL && wide.neighbors == NULL);
        bool per_atom = o.layout == OCTOCELL_PER_ATOM;
        size_t bad = 0, n = narrow.length;
        for (size_t p = 0; w != NULL && p < n && p < wide.length; p++) {
            if (per_atom)
                bad += w[p] != narrow.neighbors[p];
            else
                bad += w[2 * p] != narrow.pairs[2 * p] || w[2 * p + 1] != narrow.pairs[2 * p + 1];
            for (int k = 0; k < 3; k++) bad += wide.shifts[3 * p + k] != narrow.shifts[3 * p + k];
        }
        for (size_t i = 0; per_atom && i <= N; i++) bad += wide.offsets[i] != narrow.offsets[i];
        CHECK(bad == 0);
        /* The same list searched again at 32 bits has no wide indices. */
        o.wide_indices = false;
        CHECK(octocell_neighbors(x, N, box, periodic, &o, &wide) == OCTOCELL_OK);
        CHECK(octocell_wide_indices(&wide) == NULL && (per_atom ? wide.neighbors : wide.pairs) != NULL);
        octocell_neighbor_list_free(&narrow);
        octocell_neighbor_list_free(&wide);
    }
    /* Options of the header before wide_indices: accepted, and 32-bit indices whatever the
     * bytes after them hold; sizes between the two are refused. */
    size_t old_size = offsetof(octocell_options, struct_size) + sizeof(size_t);
    CHECK(old_size < sizeof(octocell_options));
    octocell_options old;
    memset(&old, 0xff, sizeof old);
    CHECK(octocell_options_init(&old, old_size, 1.5) == OCTOCELL_OK && old.struct_size == old_size);
    unsigned char after;
    memcpy(&after, &old.wide_indices, 1);
    CHECK(after == 0xff); /* not written: the caller's struct ends before it */
    double two[6] = {0, 0, 0, 1, 0, 0};
    octocell_neighbor_list list = {0};
    CHECK(octocell_neighbors(two, 2, NULL, NULL, &old, &list) == OCTOCELL_OK && list.length == 1);
    CHECK(list.pairs != NULL && octocell_wide_indices(&list) == NULL);
    CHECK(octocell_options_init(&old, old_size + 1, 1.5) == OCTOCELL_INVALID_OPTION);
    octocell_neighbor_list_free(&list);
}

/* octocell_options_init and struct_size: a zeroed struct, a wrong size and an unknown layout
 * are refused with the list untouched. */
static void test_options_size(void) {
    double x[6] = {0, 0, 0, 1, 0, 0};
    octocell_options o;
    CHECK(octocell_options_init(&o, sizeof o, 1.5) == OCTOCELL_OK);
    octocell_options d = octocell_options_default(1.5);
    CHECK(o.struct_size == sizeof o && d.struct_size == sizeof d && o.cutoff == d.cutoff && o.full == d.full &&
          o.algorithm == d.algorithm && o.return_shifts == d.return_shifts && o.layout == d.layout && o.skin == d.skin);
    CHECK(octocell_options_init(NULL, sizeof o, 1.5) == OCTOCELL_NULL_POINTER);
    CHECK(octocell_options_init(&o, sizeof o + 8, 1.5) == OCTOCELL_INVALID_OPTION);
    CHECK(octocell_options_init(&o, 16, 1.5) == OCTOCELL_INVALID_OPTION && o.struct_size == sizeof o);
    octocell_neighbor_list list = {0};
    CHECK(octocell_neighbors(x, 2, NULL, NULL, &o, &list) == OCTOCELL_OK && list.length == 1);
    octocell_options zeroed;
    memset(&zeroed, 0, sizeof zeroed);
    zeroed.cutoff = 1.5;
    CHECK(octocell_neighbors(x, 2, NULL, NULL, &zeroed, &list) == OCTOCELL_INVALID_OPTION);
    CHECK(strstr(octocell_last_error(), "struct_size is 0") != NULL && list.length == 1);
    o.struct_size = sizeof o + 8;
    CHECK(octocell_neighbors(x, 2, NULL, NULL, &o, &list) == OCTOCELL_INVALID_OPTION);
    CHECK(strstr(octocell_last_error(), "another version's header") != NULL && list.length == 1);
    o.struct_size = sizeof o;
    o.layout = (octocell_layout)3;
    CHECK(octocell_neighbors(x, 2, NULL, NULL, &o, &list) == OCTOCELL_INVALID_OPTION && list.length == 1);
    octocell_neighbor_list_free(&list);
    /* The header's version is the library's. */
    CHECK(strcmp(OCTOCELL_VERSION_STRING, octocell_version()) == 0);
    char expect[32];
    snprintf(expect, sizeof expect, "%d.%d.%d", OCTOCELL_VERSION_MAJOR, OCTOCELL_VERSION_MINOR, OCTOCELL_VERSION_PATCH);
    CHECK(strcmp(expect, octocell_version()) == 0);
}

int main(void) {
    octocell_options d = octocell_options_default(2.5);
    CHECK(d.cutoff == 2.5 && !d.full && !d.inclusive && d.algorithm == OCTOCELL_AUTO);
    CHECK(d.return_shifts && !d.return_distances && !d.return_vectors && d.n_threads == 0 && d.skin == 0.0 && d.leaf_divisions == 1);
    CHECK(d.ghosts == 0 && !d.newton && d.layout == OCTOCELL_PAIRS && d.struct_size == sizeof d);
    CHECK(strlen(octocell_version()) > 0);
    test_against_brute_force();
    test_errors_leave_the_list_untouched();
    test_small_sizes();
    test_hard_cases();
    test_visitor();
    test_threads_and_reuse();
    test_verlet_skin();
    test_ghosts();
    test_layouts();
    test_options_size();
    test_wide_indices();
    printf("capi: %d passed, %d failed\n", checks - failures, failures);
    return failures == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}
