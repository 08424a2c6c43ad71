/* Running out of memory is a status, not a death: run under a lowered `ulimit -v`, a call
 * whose list cannot be allocated (30,000 identical points: 449,985,000 pairs) returns
 * OCTOCELL_OUT_OF_MEMORY with its message, the list is left empty and valid, and the next
 * call works. Built without sanitizers (they reserve terabytes of address space). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "octocell.h"

int main(void) {
    enum { N = 30000 };
    double *same = malloc(3 * N * sizeof *same);
    if (!same) return EXIT_FAILURE;
    for (int k = 0; k < 3 * N; k++) same[k] = 0.5;
    octocell_options o = octocell_options_default(1.0);
    o.n_threads = 1;
    octocell_neighbor_list list = {0};
    octocell_status status = octocell_neighbors(same, N, NULL, NULL, &o, &list);
    fprintf(stderr, "oom: %s: %s\n", octocell_status_name(status), octocell_last_error());
    int ok[3];
    ok[0] = status == OCTOCELL_OUT_OF_MEMORY;
    ok[1] = strstr(octocell_last_error(), "out of memory") != NULL && list.length == 0;
    /* The next call, on the same list, works. */
    const double two[6] = {0, 0, 0, 0.5, 0, 0};
    status = octocell_neighbors(two, 2, NULL, NULL, &o, &list);
    ok[2] = status == OCTOCELL_OK && list.length == 1 && list.pairs[0] + list.pairs[1] == 1;
    octocell_neighbor_list_free(&list);
    free(same);
    int passed = ok[0] + ok[1] + ok[2];
    printf("oom: %d passed, %d failed\n", passed, 3 - passed);
    return passed == 3 ? EXIT_SUCCESS : EXIT_FAILURE;
}
