/* The firmware's in-the-loop application layer (firmware/app/fw_node.c):
 * one step per new tick, repeats answered from the cache, deferred plans,
 * the sim-time heartbeat watchdog.  Linked from libarmfw_app.a, the library
 * the LCM HAL and the serial link run on. */
#include "armsil_test.h"

#include <string.h>

#include "armfw/app/fw_node.h"

static fw_node_t node;

static void init(int32_t hb_timeout)
{
    fw_node_cfg_t cfg;
    fw_node_default_cfg(&cfg);
    cfg.heartbeat_timeout_ticks = hb_timeout;
    assert_int_equal(fw_node_init(&node, &cfg), ARMFW_OK);
}

static fw_sensor_msg_t sensor(int64_t tick, int32_t sigma_counts)
{
    fw_sensor_msg_t s;
    s.tick = tick;
    /* The sim time of the tick (1 ms ticks); a forged tick too large for
     * that (INT64_MIN, INT64_MAX) carries the extreme time too, without
     * overflowing here (UBSan, make test-sanitize). */
    s.utime = tick > INT64_MAX / 1000 ? INT64_MAX : tick < INT64_MIN / 1000 ? INT64_MIN : tick * 1000;
    s.encoder_counts[0] = 0;
    s.encoder_counts[1] = sigma_counts;
    s.encoder_counts[2] = 0;
    return s;
}

static uint32_t servo_steps(void)
{
    servo_status_t st;
    servo_get_status(&node.servo, &st);
    return st.ticks;
}

static void plan(fw_plan_msg_t *p, int32_t id, int32_t sigma_q16)
{
    memset(p, 0, sizeof *p);
    p->plan_id = id;
    p->shaping = TRACKER_SHAPING_LOWPASS;
    p->tolerance_q16 = 2287; /* 2 deg */
    p->tube_q16[0] = p->tube_q16[1] = p->tube_q16[2] = 2287;
    p->count = 1;
    p->waypoints_q16[0][1] = sigma_q16;
}

static void test_repeated_tick_is_answered_from_the_cache_without_a_second_step(void **state)
{
    fw_sensor_msg_t s = sensor(0, 100);
    fw_actuator_msg_t a1, a2;
    fw_status_msg_t s1, s2;
    (void)state;
    init(0);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a1, &s1), FW_SENSOR_STEPPED);
    s = sensor(1, 120);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a1, &s1), FW_SENSOR_STEPPED);
    assert_int_equal(servo_steps(), 2);
    /* The plant lost the reply and sends tick 1 again (even with other counts). */
    s = sensor(1, 999);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a2, &s2), FW_SENSOR_REPEAT);
    assert_int_equal(servo_steps(), 2);
    assert_memory_equal(&a1, &a2, sizeof a1);
    assert_memory_equal(&s1, &s2, sizeof s1);
}

static void test_old_ticks_are_ignored_and_skipped_ticks_counted(void **state)
{
    fw_sensor_msg_t s = sensor(5, 0);
    fw_actuator_msg_t a;
    fw_status_msg_t st;
    (void)state;
    init(0);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_STEPPED);
    s = sensor(9, 0); /* 6, 7, 8 never came */
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_STEPPED);
    assert_int_equal(st.missed_ticks, 3);
    s = sensor(7, 0); /* late */
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_STALE);
    assert_int_equal(servo_steps(), 2);
    fw_node_status(&node, &st);
    assert_int_equal(st.missed_ticks, 4);
    assert_int_equal(st.tick, 9);
}

static void test_plan_before_the_first_sensor_is_loaded_right_after_the_first_step(void **state)
{
    static fw_plan_msg_t p;
    fw_sensor_msg_t s = sensor(0, 0);
    fw_actuator_msg_t a;
    fw_status_msg_t st, ack;
    (void)state;
    init(0);
    plan(&p, 7, 20000);
    assert_int_equal(fw_node_on_plan(&node, &p, &ack), FW_PLAN_DEFERRED);
    assert_int_equal(fw_node_take_pending_plan(&node, &ack), 0); /* no step yet */
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_STEPPED);
    assert_int_equal(st.plan_id, 0); /* tick 0 ran without it */
    assert_int_equal(fw_node_take_pending_plan(&node, &ack), 1);
    assert_int_equal(ack.plan_id, 7);
    assert_int_equal(ack.tick, 0);
    assert_int_equal(fw_node_take_pending_plan(&node, &ack), 0);
}

static void test_resent_plan_is_acknowledged_without_counting_a_rejection(void **state)
{
    static fw_plan_msg_t p;
    fw_sensor_msg_t s = sensor(0, 0);
    fw_actuator_msg_t a;
    fw_status_msg_t st, ack;
    (void)state;
    init(0);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_STEPPED);
    plan(&p, 3, 20000);
    assert_int_equal(fw_node_on_plan(&node, &p, &ack), FW_PLAN_LOADED);
    assert_int_equal(fw_node_on_plan(&node, &p, &ack), FW_PLAN_DUPLICATE);
    assert_int_equal(ack.plan_id, 3);
    assert_int_equal(ack.rejected_plans, 0);
    assert_int_equal(ack.rejected_messages, 0);
}

static void test_watchdog_faults_when_heartbeats_stop_for_longer_than_the_timeout(void **state)
{
    fw_actuator_msg_t a;
    fw_status_msg_t st;
    int64_t t;
    (void)state;
    init(100);
    for (t = 0; t <= 300; ++t) {
        fw_sensor_msg_t s = sensor(t, 0);
        if (t % 50 == 0) {
            fw_node_on_heartbeat(&node, t * 1000); /* alive: every 50 ticks */
        }
        (void)fw_node_on_sensor(&node, &s, &a, &st);
        assert_int_not_equal(st.mode, TRACKER_MODE_FAULT);
    }
    /* The last heartbeat was stamped at tick 300; tick 400 is still fine, 401 is not. */
    for (t = 301; t <= 400; ++t) {
        fw_sensor_msg_t s = sensor(t, 0);
        (void)fw_node_on_sensor(&node, &s, &a, &st);
        assert_int_not_equal(st.mode, TRACKER_MODE_FAULT);
    }
    {
        fw_sensor_msg_t s = sensor(401, 0);
        (void)fw_node_on_sensor(&node, &s, &a, &st);
        assert_int_equal(st.mode, TRACKER_MODE_FAULT);
        assert_true(((uint32_t)st.fault_flags & ARMFW_FAULT_HEARTBEAT) != 0u);
        assert_int_equal(a.mode, TRACKER_MODE_FAULT);
    }
}

static void test_own_clock_sample_older_than_the_bound_faults_at_the_bound_not_before(void **state)
{
    static fw_plan_msg_t p;
    fw_actuator_msg_t a;
    fw_status_msg_t st, ack;
    int64_t t;
    (void)state;
    init(0);
    /* Idle (no plan yet), even a long-stale sample is the host starting up. */
    for (t = 0; t < 50; ++t) {
        fw_sensor_msg_t s = sensor(t, 0);
        (void)fw_node_on_own_tick(&node, &s, t == 0, &a, &st);
        assert_int_equal(st.fault_flags, 0);
    }
    plan(&p, 3, 20000);
    assert_int_equal(fw_node_on_plan(&node, &p, &ack), FW_PLAN_LOADED);
    /* A fresh sample every tick, then every 3rd tick (ages 0, 1, 2): healthy. */
    for (; t < 100; ++t) {
        fw_sensor_msg_t s = sensor(t, 0);
        assert_int_equal(fw_node_on_own_tick(&node, &s, 1, &a, &st), FW_SENSOR_STEPPED);
    }
    for (; t < 200; ++t) {
        fw_sensor_msg_t s = sensor(t, 0);
        (void)fw_node_on_own_tick(&node, &s, t % (FW_NODE_SAMPLE_AGE_MAX_TICKS + 1) == 0, &a, &st);
        assert_int_not_equal(st.mode, TRACKER_MODE_FAULT);
        assert_int_equal(st.fault_flags, 0);
    }
    /* The last sample came with tick 198: ticks 199 and 200 may use it, 201 may not. */
    for (; t <= 198 + FW_NODE_SAMPLE_AGE_MAX_TICKS; ++t) {
        fw_sensor_msg_t s = sensor(t, 0);
        (void)fw_node_on_own_tick(&node, &s, 0, &a, &st);
        assert_int_not_equal(st.mode, TRACKER_MODE_FAULT);
    }
    assert_int_equal(fw_node_late_sample_ticks(&node), 0);
    {
        fw_sensor_msg_t s = sensor(t++, 0);
        (void)fw_node_on_own_tick(&node, &s, 0, &a, &st);
        assert_int_equal(st.mode, TRACKER_MODE_FAULT);
        assert_int_equal(a.mode, TRACKER_MODE_FAULT);
        assert_int_equal((uint32_t)st.fault_flags, ARMFW_FAULT_SAMPLE_LATE);
        assert_int_equal(fw_node_late_sample_ticks(&node), 1);
    }
    /* Latching: fresh samples again do not clear it; old ones keep being counted. */
    for (; t < 300; ++t) {
        fw_sensor_msg_t s = sensor(t, 0);
        (void)fw_node_on_own_tick(&node, &s, 1, &a, &st);
        assert_int_equal(st.mode, TRACKER_MODE_FAULT);
    }
    {
        fw_sensor_msg_t s = sensor(t + FW_NODE_SAMPLE_AGE_MAX_TICKS + 1, 0); /* a skipped period */
        (void)fw_node_on_own_tick(&node, &s, 0, &a, &st);
        assert_int_equal(fw_node_late_sample_ticks(&node), 2);
    }
}

static void test_lockstep_sensor_ticks_never_trip_the_sample_guard(void **state)
{
    fw_actuator_msg_t a;
    fw_status_msg_t st;
    int64_t t;
    (void)state;
    init(0);
    /* Lockstep has no own clock: even a gap of many ticks only counts missed ticks. */
    for (t = 0; t < 1000; t += 1 + 10 * (t % 7 == 0)) {
        fw_sensor_msg_t s = sensor(t, 0);
        (void)fw_node_on_sensor(&node, &s, &a, &st);
        assert_int_equal(st.fault_flags, 0);
    }
    assert_int_equal(fw_node_late_sample_ticks(&node), 0);
    assert_true(st.missed_ticks > 0);
}

static void test_sensor_tick_far_ahead_is_refused_and_real_ticks_still_step(void **state)
{
    fw_sensor_msg_t s = sensor(0, 0);
    fw_actuator_msg_t a;
    fw_status_msg_t st;
    (void)state;
    init(0);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_STEPPED);
    s = sensor(INT64_MAX, 0); /* forged: taken, every real tick after it is stale */
    s.utime = 0;
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_REJECTED);
    s = sensor(FW_NODE_TICK_WINDOW_TICKS + 1, 0); /* just beyond the window */
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_REJECTED);
    s = sensor(1, 0);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_STEPPED);
    assert_int_equal(st.tick, 1);
    assert_int_equal(st.rejected_messages, 2);
    assert_int_equal(st.last_error, ARMFW_E_MESSAGE);
    assert_int_equal(st.missed_ticks, 0);
    assert_int_equal(servo_steps(), 2);
}

static void test_negative_or_far_first_tick_is_refused_without_overflow(void **state)
{
    fw_sensor_msg_t s = sensor(INT64_MIN, 0);
    fw_actuator_msg_t a;
    fw_status_msg_t st;
    (void)state;
    init(100); /* watchdog on: `tick - heartbeat_tick` overflowed on INT64_MIN */
    s.utime = 0;
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_REJECTED);
    s = sensor(-1, 0);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_REJECTED);
    s = sensor(FW_NODE_TICK_WINDOW_TICKS + 1, 0);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_REJECTED);
    assert_int_equal(servo_steps(), 0);
    s = sensor(0, 0);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_STEPPED);
    assert_int_not_equal(st.mode, TRACKER_MODE_FAULT);
    assert_int_equal(st.rejected_messages, 3);
}

static void test_heartbeat_from_the_future_is_refused_so_the_watchdog_still_fires(void **state)
{
    fw_actuator_msg_t a;
    fw_status_msg_t st;
    int64_t t;
    (void)state;
    init(100);
    for (t = 0; t <= 50; ++t) {
        fw_sensor_msg_t s = sensor(t, 0);
        (void)fw_node_on_sensor(&node, &s, &a, &st);
    }
    /* A forged plan_reply_t stamped INT64_MAX (or just far ahead, or negative). */
    assert_int_equal(fw_node_on_heartbeat(&node, INT64_MAX), ARMFW_E_MESSAGE);
    assert_int_equal(fw_node_on_heartbeat(&node, 5000 * 1000), ARMFW_E_MESSAGE);
    assert_int_equal(fw_node_on_heartbeat(&node, INT64_MIN), ARMFW_E_MESSAGE);
    assert_int_equal(fw_node_on_heartbeat(&node, 50 * 1000), ARMFW_OK); /* the real one */
    /* The planner dies here: the watchdog must fire 100 ticks after tick 50. */
    for (t = 51; t <= 150; ++t) {
        fw_sensor_msg_t s = sensor(t, 0);
        (void)fw_node_on_sensor(&node, &s, &a, &st);
        assert_int_not_equal(st.mode, TRACKER_MODE_FAULT);
    }
    {
        fw_sensor_msg_t s = sensor(151, 0);
        (void)fw_node_on_sensor(&node, &s, &a, &st);
        assert_int_equal(st.mode, TRACKER_MODE_FAULT);
        assert_int_equal(st.rejected_messages, 3);
    }
}

static void test_rejection_after_a_step_shows_in_the_repeated_reply(void **state)
{
    static fw_plan_msg_t p;
    fw_sensor_msg_t s = sensor(0, 0);
    fw_actuator_msg_t a;
    fw_status_msg_t st, ack;
    (void)state;
    init(0);
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_STEPPED);
    plan(&p, 4, 20000);
    p.tolerance_q16 = 0; /* refused by the tracker */
    assert_true(fw_node_on_plan(&node, &p, &ack) < 0);
    /* The plant waits for the plan and repeats tick 0: the cached reply must
     * carry the rejection (it used to carry the counters of the step). */
    assert_int_equal(fw_node_on_sensor(&node, &s, &a, &st), FW_SENSOR_REPEAT);
    assert_int_equal(st.rejected_plans, 1);
    assert_int_equal(st.last_error, ARMFW_E_TOLERANCE);
    assert_int_equal(st.tick, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_repeated_tick_is_answered_from_the_cache_without_a_second_step),
        cmocka_unit_test(test_old_ticks_are_ignored_and_skipped_ticks_counted),
        cmocka_unit_test(test_plan_before_the_first_sensor_is_loaded_right_after_the_first_step),
        cmocka_unit_test(test_resent_plan_is_acknowledged_without_counting_a_rejection),
        cmocka_unit_test(test_watchdog_faults_when_heartbeats_stop_for_longer_than_the_timeout),
        cmocka_unit_test(test_sensor_tick_far_ahead_is_refused_and_real_ticks_still_step),
        cmocka_unit_test(test_negative_or_far_first_tick_is_refused_without_overflow),
        cmocka_unit_test(test_heartbeat_from_the_future_is_refused_so_the_watchdog_still_fires),
        cmocka_unit_test(test_rejection_after_a_step_shows_in_the_repeated_reply),
        cmocka_unit_test(test_own_clock_sample_older_than_the_bound_faults_at_the_bound_not_before),
        cmocka_unit_test(test_lockstep_sensor_ticks_never_trip_the_sample_guard),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
