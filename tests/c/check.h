/* The check counter shared by the C tests: CHECK(cond) counts a check and reports a failed one
 * with its file and line; the program ends with `name: N passed, M failed`. */
#ifndef OCTOCELL_TESTS_CHECK_H
#define OCTOCELL_TESTS_CHECK_H

#include <stdio.h>

static int failures = 0;
static int checks = 0;

#define CHECK(cond)                                                                  \
    do {                                                                             \
        checks++;                                                                    \
        if (!(cond)) {                                                               \
            failures++;                                                              \
            fprintf(stderr, "%s:%d: check failed: %s\n", __FILE__, __LINE__, #cond); \
        }                                                                            \
    } while (0)

#endif
