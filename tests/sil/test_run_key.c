/* The run key's path into a process (armfw/hal/run_key.h, docs/security.md):
 * read once from the inherited descriptor, which is then closed, and the
 * variable naming it removed; anything but exactly one key is refused. */
#define _POSIX_C_SOURCE 200809L
#include "armsil_test.h"

#include <errno.h>
#include <fcntl.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "armfw/hal/run_key.h"

/* A pipe holding @p n bytes, its read end named in the environment. */
static int offer(const uint8_t *bytes, size_t n)
{
    int p[2];
    char num[16];
    assert_int_equal(pipe(p), 0);
    assert_int_equal(write(p[1], bytes, n), (ssize_t)n);
    close(p[1]);
    snprintf(num, sizeof num, "%d", p[0]);
    setenv(MSG_AUTH_KEY_FD_ENV, num, 1);
    return p[0];
}

static void test_key_is_read_once_then_descriptor_closed_and_variable_gone(void **st)
{
    uint8_t key[MSG_AUTH_KEY_BYTES], got[MSG_AUTH_KEY_BYTES];
    char why[128];
    (void)st;
    for (size_t i = 0; i < sizeof key; ++i) key[i] = (uint8_t)(0xa0 + i);
    const int fd = offer(key, sizeof key);
    assert_int_equal(run_key_take(got, why), 0);
    assert_memory_equal(got, key, sizeof key);
    assert_int_equal(fcntl(fd, F_GETFD), -1); /* closed */
    assert_int_equal(errno, EBADF);
    assert_null(getenv(MSG_AUTH_KEY_FD_ENV));
    /* a second take finds nothing */
    assert_int_equal(run_key_take(got, why), -1);
    assert_non_null(strstr(why, "is not set"));
}

static void test_short_long_and_bad_descriptors_are_refused(void **st)
{
    uint8_t key[2 * MSG_AUTH_KEY_BYTES] = {0}, got[MSG_AUTH_KEY_BYTES];
    char why[128];
    (void)st;
    int fd = offer(key, MSG_AUTH_KEY_BYTES - 1);
    assert_int_equal(run_key_take(got, why), -1);
    assert_non_null(strstr(why, "ended before"));
    assert_int_equal(fcntl(fd, F_GETFD), -1);
    fd = offer(key, MSG_AUTH_KEY_BYTES + 1);
    assert_int_equal(run_key_take(got, why), -1);
    assert_non_null(strstr(why, "more than one key"));
    assert_int_equal(fcntl(fd, F_GETFD), -1);
    setenv(MSG_AUTH_KEY_FD_ENV, "3x", 1);
    assert_int_equal(run_key_take(got, why), -1);
    assert_non_null(strstr(why, "not a file descriptor"));
    assert_null(getenv(MSG_AUTH_KEY_FD_ENV));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_key_is_read_once_then_descriptor_closed_and_variable_gone),
        cmocka_unit_test(test_short_long_and_bad_descriptors_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
