/* Host demo: the firmware's servo_step() in closed loop with a toy arm.
 *
 * Not firmware (floating point is fine here): it only shows that the
 * integer-only servo tracks a waypoint plan, before the real plant and the
 * software-in-the-loop runner exist.  `make run` runs it. */
#include <math.h>
#include <stdio.h>

#include "armfw/servo.h"
#include "toy_arm.h"

#define N_WP 6
#define TICK_S (1.0 / ARM_TICK_HZ)
#define DEG_PER_RAD (180.0 / 3.14159265358979323846)

static double q16_to_d(q16_t x) { return (double)x / 65536.0; }

int main(void)
{
    static servo_t servo; /* ~3.9 KB, as a microcontroller would hold it */
    servo_cfg_t cfg;
    servo_default_cfg(&cfg);
    if (servo_init(&servo, &cfg) != ARMFW_OK) {
        fprintf(stderr, "fw_demo: servo_init failed\n");
        return 1;
    }

    /* Start in the shoulder-up pose; the plan crosses alpha = +/-180 deg. */
    const double start_deg[3] = {150.0, 20.0, -30.0};
    const double wp_deg[N_WP][3] = {{170, 40, -60}, {-170, 60, -90}, {-140, 90, -120},
                                    {-160, 45, 30},  {170, 10, 60},   {150, 20, -30}};
    double q0[3];
    q16_t wp[N_WP][3];
    for (int j = 0; j < 3; ++j) {
        q0[j] = start_deg[j] / DEG_PER_RAD;
        for (int i = 0; i < N_WP; ++i) {
            wp[i][j] = (q16_t)lround(wp_deg[i][j] / DEG_PER_RAD * 65536.0);
        }
    }
    toy_arm_t arm;
    toy_arm_init(&arm, q0, 1);

    tracker_plan_t plan = {.plan_id = 1, .shaping = TRACKER_SHAPING_LINEAR,
                           .tolerance = Q16_DEG(0.5), .count = N_WP, .waypoints = &wp[0][0]};
    for (int j = 0; j < 3; ++j) {
        plan.tube[j] = Q16_DEG(2.0);
        plan.max_velocity[j] = Q16_CONST(0.6);
        plan.max_accel[j] = Q16_CONST(1.5);
    }

    printf("armsil firmware demo: integer-only servo_step() driving a toy 3-joint arm\n");
    printf("  %d Hz tick, default gain table, gravity + velocity feed-forward, +/-%.0f V supply\n",
           ARM_TICK_HZ, ARM_SUPPLY_V);
    printf("  plan: %d waypoints, straight-line shaping (0.6 rad/s, 1.5 rad/s^2), tolerance 0.5 deg\n",
           N_WP);
    printf("  arm holds its first pose (%.0f, %.0f, %.0f) deg for 0.5 s, then the plan arrives\n",
           start_deg[0], start_deg[1], start_deg[2]);
    printf("\n    t [s]  waypoint   alpha    sigma      eta   (measured, deg)\n");

    servo_status_t st;
    double vmax = 0.0;
    int reached = 0;
    long k = 0;
    const long max_ticks = 120L * ARM_TICK_HZ;
    for (; k < max_ticks; ++k) {
        if (k == ARM_TICK_HZ / 2 && servo_load_plan(&servo, &plan) != ARMFW_OK) {
            fprintf(stderr, "fw_demo: plan refused\n");
            return 1;
        }
        int32_t counts[3];
        q16_t volts[3];
        toy_arm_counts(&arm, counts);
        servo_step(&servo, counts, volts);
        double v[3];
        for (int j = 0; j < 3; ++j) {
            v[j] = q16_to_d(volts[j]);
            vmax = fmax(vmax, fabs(v[j]));
        }
        toy_arm_step(&arm, v, TICK_S, 10);

        servo_get_status(&servo, &st);
        const int done = st.plan_id == 1 ? st.waypoint_index + (st.mode == TRACKER_MODE_HOLDING) : 0;
        for (; reached < done; ++reached) {
            printf("  %7.2f    %d/%d    %7.2f  %7.2f  %7.2f\n", (k + 1) * TICK_S, reached + 1, N_WP,
                   q16_to_d(st.measured_q16[0]) * DEG_PER_RAD, q16_to_d(st.measured_q16[1]) * DEG_PER_RAD,
                   q16_to_d(st.measured_q16[2]) * DEG_PER_RAD);
        }
        if (st.mode == TRACKER_MODE_HOLDING) {
            break;
        }
    }

    printf("\n%s after %.2f s: %d of %d waypoints reached\n",
           st.mode == TRACKER_MODE_HOLDING ? "holding the last waypoint" : "NOT finished", (k + 1) * TICK_S,
           reached, N_WP);
    printf("final error (waypoint - measured): %.3f, %.3f, %.3f deg; peak |voltage| %.1f V\n",
           q16_to_d(st.error_q16[0]) * DEG_PER_RAD, q16_to_d(st.error_q16[1]) * DEG_PER_RAD,
           q16_to_d(st.error_q16[2]) * DEG_PER_RAD, vmax);
    printf("sizeof(servo_t) = %zu bytes (incl. the %u-waypoint queue)\n", sizeof servo, TRACKER_CAPACITY);
    return st.mode == TRACKER_MODE_HOLDING ? 0 : 1;
}
