#define _POSIX_C_SOURCE 200809L

#include "armfw/hal/run_key.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int fail(char *why, const char *msg)
{
    if (why != NULL) {
        snprintf(why, 128, "%s", msg);
    }
    return -1;
}

int run_key_take(uint8_t key[MSG_AUTH_KEY_BYTES], char why[128])
{
    const char *v = getenv(MSG_AUTH_KEY_FD_ENV);
    char *end = NULL;
    long fd;
    size_t got = 0;
    uint8_t extra;
    ssize_t r;
    if (v == NULL) {
        return fail(why, MSG_AUTH_KEY_FD_ENV " is not set (start this program from arm_sil, "
                         "which hands it the run key)");
    }
    errno = 0;
    fd = strtol(v, &end, 10);
    unsetenv(MSG_AUTH_KEY_FD_ENV);
    if (errno != 0 || end == v || *end != '\0' || fd < 0 || fd > 65535) {
        return fail(why, MSG_AUTH_KEY_FD_ENV " is not a file descriptor number");
    }
    while (got < MSG_AUTH_KEY_BYTES) {
        r = read((int)fd, key + got, MSG_AUTH_KEY_BYTES - got);
        if (r < 0 && errno == EINTR) {
            continue;
        }
        if (r <= 0) {
            close((int)fd);
            memset(key, 0, MSG_AUTH_KEY_BYTES);
            return fail(why, "the run key descriptor ended before the whole key");
        }
        got += (size_t)r;
    }
    r = read((int)fd, &extra, 1);
    close((int)fd);
    if (r != 0) {
        memset(key, 0, MSG_AUTH_KEY_BYTES);
        return fail(why, "the run key descriptor holds more than one key");
    }
    return 0;
}
