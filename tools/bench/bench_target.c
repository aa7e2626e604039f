/*
 * bench_target: turns the Cortex-M4 benchmark image's raw SysTick counts
 * into instructions and CPU load (tools/bench/bench_target.sh runs the image
 * under QEMU and pipes its UART output here).
 *
 *   bench_target CPU_HZ TICK_HZ < qemu-output
 *
 * Under `-icount shift=S` QEMU advances virtual time by 2^S ns per
 * instruction, and SysTick counts the 25 MHz processor clock of that
 * virtual time, so counts are proportional to instructions.  The image
 * measures a block of 1000 NOPs ("nop1000") and an empty pair of reads
 * ("overhead"); the ratio counts/instruction is taken from them, not
 * assumed.  Exit status 1 if the calibration is missing or implausible.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    char name[64];
    double n, min, mean, max;
} row_t;

int main(int argc, char **argv)
{
    const double cpu_hz = argc > 1 ? atof(argv[1]) : 168e6;
    const double tick_hz = argc > 2 ? atof(argv[2]) : 1000.0;
    row_t rows[32];
    int nrows = 0;
    double overhead = -1, nop = -1, stack = -1;
    char line[256];
    while (fgets(line, sizeof line, stdin)) {
        row_t r;
        if (sscanf(line, "%63s n=%lf min=%lf mean=%lf max=%lf", r.name, &r.n, &r.min, &r.mean, &r.max) == 5) {
            if (strcmp(r.name, "overhead") == 0)
                overhead = r.min;
            else if (strcmp(r.name, "nop1000") == 0)
                nop = r.min;
            else if (nrows < 32)
                rows[nrows++] = r;
        } else if (sscanf(line, "stack_used bytes=%lf", &stack) == 1) {
        }
    }
    if (overhead < 0 || nop <= overhead || nrows == 0) {
        fprintf(stderr, "bench_target: no calibration or no measurement in the image's output\n");
        return 1;
    }
    const double per_insn = (nop - overhead) / 1000.0; /* SysTick counts per instruction */
    printf("calibration: 1000 NOPs = %.0f SysTick counts, read overhead %.0f -> %.4f counts/instruction\n",
           nop, overhead, per_insn);
    if (per_insn <= 0.0) {
        fprintf(stderr, "bench_target: implausible calibration\n");
        return 1;
    }
    printf("%-20s %10s %10s %10s  %s\n", "per call", "min", "mean", "max",
           "CPU load at 1 kHz on a 168 MHz M4 (CPI 1.0 .. 2.0, mean)");
    for (int i = 0; i < nrows; i++) {
        const double mn = (rows[i].min - overhead) / per_insn;
        const double me = (rows[i].mean - overhead) / per_insn;
        const double mx = (rows[i].max - overhead) / per_insn;
        const double load1 = 100.0 * me * tick_hz / cpu_hz;
        printf("%-20s %10.0f %10.0f %10.0f  %.2f%% .. %.2f%% (worst call %.2f%% .. %.2f%%)\n", rows[i].name,
               mn, me, mx, load1, 2 * load1, 100.0 * mx * tick_hz / cpu_hz, 200.0 * mx * tick_hz / cpu_hz);
    }
    if (stack >= 0)
        printf("stack used by the benchmark image: %.0f bytes\n", stack);
    return 0;
}
