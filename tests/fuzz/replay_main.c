/* Replays fuzz inputs without libFuzzer: the same harness
 * (LLVMFuzzerTestOneInput of one tests/fuzz/fuzz_NAME.c[pp]) run once on
 * every file named on the command line, or in a directory named there, in
 * name order.  Built by every build as $(B)/tests/fuzz/replay_NAME, so the
 * committed corpora and reproducers run under `make test` and, with
 * AddressSanitizer and UBSan, under `make test-sanitize`. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
int LLVMFuzzerInitialize(int *argc, char ***argv) __attribute__((weak));

static int replay_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    uint8_t *buf;
    long n;
    if (f == NULL || fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        fprintf(stderr, "replay: %s: cannot read\n", path);
        if (f != NULL) {
            fclose(f);
        }
        return -1;
    }
    /* Exactly the input's size, so that a read past it is a heap overflow. */
    buf = malloc(n > 0 ? (size_t)n : 1u);
    if (buf == NULL || fread(buf, 1, (size_t)n, f) != (size_t)n) {
        fprintf(stderr, "replay: %s: cannot read\n", path);
        free(buf);
        fclose(f);
        return -1;
    }
    fclose(f);
    printf("replay: %s (%ld bytes)\n", path, n);
    fflush(stdout);
    LLVMFuzzerTestOneInput(buf, (size_t)n);
    free(buf);
    return 0;
}

static int by_name(const struct dirent **a, const struct dirent **b)
{
    return strcmp((*a)->d_name, (*b)->d_name);
}

int main(int argc, char **argv)
{
    int files = 0;
    int i;
    if (LLVMFuzzerInitialize) {
        LLVMFuzzerInitialize(&argc, &argv);
    }
    for (i = 1; i < argc; ++i) {
        struct stat st;
        if (stat(argv[i], &st) != 0) {
            fprintf(stderr, "replay: %s: no such file or directory\n", argv[i]);
            return 2;
        }
        if (S_ISDIR(st.st_mode)) {
            struct dirent **names;
            int n = scandir(argv[i], &names, NULL, by_name);
            int k;
            if (n < 0) {
                fprintf(stderr, "replay: %s: cannot list\n", argv[i]);
                return 2;
            }
            for (k = 0; k < n; ++k) {
                char path[4096];
                if (names[k]->d_name[0] != '.') {
                    snprintf(path, sizeof path, "%s/%s", argv[i], names[k]->d_name);
                    if (replay_file(path) != 0) {
                        return 2;
                    }
                    ++files;
                }
                free(names[k]);
            }
            free(names);
        } else {
            if (replay_file(argv[i]) != 0) {
                return 2;
            }
            ++files;
        }
    }
    printf("replay: %d inputs, no crash\n", files);
    return 0;
}
