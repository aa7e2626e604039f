/* Benchmark: the cost of one servo_step() (three joints) while tracking.
 *
 *   bench_servo_step          time 1e6 steps, print ns/step
 *   bench_servo_step N        run exactly N steps (for callgrind; see
 *                             bench_servo_step.sh, which counts the
 *                             instructions inside servo_step only)
 *   bench_servo_step N worst  the same with a new straight-line segment on
 *                             every tick: the waypoints are 0.01 deg apart,
 *                             so short that each segment's profile ends in
 *                             one tick, and the encoders read the current
 *                             waypoint: the worst case, each tick pays the
 *                             tube check, the switch, the segment planning
 *                             (divisions) and the step
 *
 * The "plant" is an ideal follower: each tick the encoders read the
 * reference of the previous tick, so the tracker keeps switching waypoints
 * and the shaping keeps running, as in real tracking.  Plans of 256
 * waypoints alternate straight-line and low-pass shaping and are reloaded
 * whenever the last waypoint is reached. */
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "armfw/servo.h"

#define N_WP TRACKER_CAPACITY

static servo_t g_servo;
static q16_t g_wp[N_WP][3];
static int32_t g_plan_id;
static int g_worst; /* every tick starts a new straight-line segment */

/* Deterministic waypoints inside the joint ranges (xorshift32, fixed seed);
 * for the worst case a walk of 0.01 deg steps (one-tick segments). */
static void make_waypoints(void)
{
    if (g_worst) {
        for (unsigned i = 0; i < N_WP; ++i) {
            for (int j = 0; j < 3; ++j) {
                /* there and back, so a plan ends where the next one starts */
                const unsigned walk = i < N_WP / 2 ? i : N_WP - 1u - i;
                g_wp[i][j] = (q16_t)((i % 2u) + (j == 1 ? walk : 0u)) * Q16_DEG(0.01);
            }
        }
        return;
    }
    uint32_t x = 2463534242u;
    for (unsigned i = 0; i < N_WP; ++i) {
        for (int j = 0; j < 3; ++j) {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            const int32_t deg = j == 0 ? (int32_t)(x % 360u) - 180 : j == 1 ? (int32_t)(x % 200u) - 30
                                                                            : (int32_t)(x % 300u) - 170;
            g_wp[i][j] = (q16_t)(((int64_t)deg * 205887) / 180); /* deg -> Q16.16 rad */
        }
    }
}


static void load_next_plan(void)
{
    ++g_plan_id;
    tracker_plan_t p = {.plan_id = g_plan_id,
                        .shaping = (g_worst || (g_plan_id & 1)) ? TRACKER_SHAPING_LINEAR
                                                                : TRACKER_SHAPING_LOWPASS,
                        .tolerance = Q16_DEG(0.5),
                        .count = N_WP,
                        .waypoints = &g_wp[0][0]};
    for (int j = 0; j < 3; ++j) {
        p.tube[j] = Q16_DEG(2.0); /* the default margin: the tube slows the 20 rad/s profile */
        p.max_velocity[j] = Q16_CONST(20.0); /* fast, so plans turn over often */
        p.max_accel[j] = Q16_CONST(400.0);
    }
    if (servo_load_plan(&g_servo, &p) != ARMFW_OK) {
        fprintf(stderr, "bench_servo_step: plan refused\n");
        exit(1);
    }
}

static void run(long steps, long *switches)
{
    fx_encoder_t enc;
    (void)fx_encoder_init(&enc, ARM_ENCODER_COUNTS_PER_REV);
    int32_t counts[3] = {0, 0, 0};
    q16_t volts[3];
    uint32_t last_index = 0;
    for (long k = 0; k < steps; ++k) {
        servo_step(&g_servo, counts, volts);
        /* ideal follower: next reading = this tick's reference (worst case:
         * the current waypoint itself, so that every tick switches) */
        for (int j = 0; j < 3; ++j) {
            counts[j] = fx_rad_to_counts(&enc, g_worst ? g_servo.tracker.goal[j] : g_servo.ref[j]);
        }
        const uint32_t idx = tracker_waypoint_index(&g_servo.tracker);
        if (idx != last_index) {
            ++*switches;
            last_index = idx;
        }
        if (tracker_mode(&g_servo.tracker) == TRACKER_MODE_HOLDING) {
            load_next_plan();
            last_index = 0;
        }
    }
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    servo_cfg_t cfg;
    servo_default_cfg(&cfg);
    if (servo_init(&g_servo, &cfg) != ARMFW_OK) {
        fprintf(stderr, "bench_servo_step: servo_init failed\n");
        return 1;
    }
    g_worst = argc > 2;
    make_waypoints();
    load_next_plan();
    long switches = 0;
    if (argc > 1) { /* fixed step count, no timing (callgrind) */
        const long n = strtol(argv[1], NULL, 10);
        run(n, &switches);
        printf("bench_servo_step: %ld steps, %ld waypoint switches, %d plans\n", n, switches, g_plan_id);
        return 0;
    }
    const long n = 1000000;
    run(10000, &switches); /* warm up */
    double best = 1e30;
    for (int rep = 0; rep < 3; ++rep) {
        const double t0 = now_s();
        run(n, &switches);
        const double dt = now_s() - t0;
        best = dt < best ? dt : best;
    }
    /* the follower's own cost, to subtract */
    fx_encoder_t enc;
    (void)fx_encoder_init(&enc, ARM_ENCODER_COUNTS_PER_REV);
    volatile int32_t sink = 0;
    const double t0 = now_s();
    for (long k = 0; k < n; ++k) {
        for (int j = 0; j < 3; ++j) {
            sink += fx_rad_to_counts(&enc, (q16_t)(k * 37 + j));
        }
    }
    const double plant = now_s() - t0;
    printf("servo_step (3 joints, tracking): %.1f ns/step (best of 3 x %ld steps; "
           "loop %.1f ns minus follower %.1f ns), %ld waypoint switches, %d plans\n",
           (best - plant) * 1e9 / n, n, best * 1e9 / n, plant * 1e9 / n, switches, g_plan_id);
    printf("sizeof(servo_t) = %zu bytes\n", sizeof g_servo);
    return 0;
}
