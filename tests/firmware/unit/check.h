/*
 * check.h - the smallest test harness for the firmware's pure modules on the
 * host.  Each test program prints one TAP-like line per check and exits
 * non-zero if any failed; tests/firmware/unit/test_c_units.py runs them under pytest.
 * Built with -fsanitize=address,undefined -fno-sanitize-recover=all, so a
 * sanitizer report also fails the program.
 */
#ifndef GYROCART_CHECK_H
#define GYROCART_CHECK_H

#include <stdio.h>

static int check_failures;
static int check_count;

#define CHECK(cond, ...)                                                   \
    do {                                                                   \
        check_count++;                                                     \
        if (cond) {                                                        \
            printf("ok %d - ", check_count);                               \
        } else {                                                           \
            check_failures++;                                              \
            printf("not ok %d - %s:%d: (%s) ", check_count, __FILE__,      \
                   __LINE__, #cond);                                       \
        }                                                                  \
        printf(__VA_ARGS__);                                               \
        printf("\n");                                                      \
    } while (0)

#define CHECK_EQ_INT(a, b, ...)                                            \
    do {                                                                   \
        long long check_a_ = (long long)(a), check_b_ = (long long)(b);    \
        CHECK(check_a_ == check_b_, __VA_ARGS__);                          \
        if (check_a_ != check_b_)                                          \
            printf("#   got %lld, expected %lld\n", check_a_, check_b_);  \
    } while (0)

static int check_done(void)
{
    printf("%d passed, %d failed\n", check_count - check_failures, check_failures);
    return check_failures ? 1 : 0;
}

#endif
