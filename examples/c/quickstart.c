/* Quick start: a small jittered lattice in a periodic triclinic box, its half list printed.
 * Build: cc -std=c99 -Iinclude examples/c/quickstart.c -Ltarget/release -loctocell -o quickstart */
#include <stdio.h>
#include <stdlib.h>

#include "octocell.h"

int main(void) {
    enum { SIDE = 3, N = SIDE * SIDE * SIDE };
    double points[3 * N];
    const double box[9] = {6.0, 0.0, 0.0, 1.0, 6.0, 0.0, 0.5, 0.5, 6.0};
    const bool periodic[3] = {true, true, true};
    unsigned seed = 12345u;
    for (int n = 0; n < N; n++) {
        int a = n % SIDE, b = (n / SIDE) % SIDE, c = n / (SIDE * SIDE);
        double f[3] = {(a + 0.5) / SIDE, (b + 0.5) / SIDE, (c + 0.5) / SIDE};
        for (int k = 0; k < 3; k++) {
            seed = seed * 1103515245u + 12345u;
            f[k] += 0.05 * ((double)(seed >> 16 & 0x7fff) / 32768.0 - 0.5);
        }
        for (int x = 0; x < 3; x++) {
            points[3 * n + x] = f[0] * box[x] + f[1] * box[3 + x] + f[2] * box[6 + x];
        }
    }

    octocell_options options = octocell_options_default(2.5);
    options.return_distances = true;
    octocell_neighbor_list list = {0};
    octocell_status status = octocell_neighbors(points, N, box, periodic, &options, &list);
    if (status != OCTOCELL_OK) {
        fprintf(stderr, "octocell_neighbors: %s: %s\n", octocell_status_name(status), octocell_last_error());
        return EXIT_FAILURE;
    }
    printf("octocell %s: %zu pairs within %.2f among %d points\n", octocell_version(), list.length,
           options.cutoff, N);
    printf("    i    j   S0  S1  S2   distance\n");
    for (size_t p = 0; p < list.length; p++) {
        printf("%5u %4u %4d %3d %3d   %.6f\n", list.pairs[2 * p], list.pairs[2 * p + 1], list.shifts[3 * p],
               list.shifts[3 * p + 1], list.shifts[3 * p + 2], list.distances[p]);
    }
    printf("cell_bytes %zu, search_bytes %zu\n", list.cell_bytes, list.search_bytes);
    octocell_neighbor_list_free(&list);
    return EXIT_SUCCESS;
}
