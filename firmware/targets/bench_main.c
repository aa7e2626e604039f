/*
 * Benchmark image: how many instructions the Cortex-M4 spends per control
 * tick.  Run under QEMU with -icount (one virtual time step per
 * instruction) and -semihosting (tools/bench/bench_target.sh): SysTick then
 * counts virtual processor clocks, and the difference of two reads around a
 * call is proportional to the instructions executed between them.  A block
 * of 1000 NOPs calibrates the ratio, an empty pair of reads the overhead.
 *
 * Output, one line per measurement on the UART:
 *   NAME n=N min=A mean=B max=C        (SysTick counts per call)
 * then "done" and a semihosting exit.
 */
#include "board.h"

#include "armfw/hal/lcm_wire.h" /* LCM_WIRE_STATUS_BYTES only (macros; nothing linked) */
#include "armfw/msg_auth.h"
#include "armfw/proto/pil_link.h"
#include "armfw/servo.h"

#define BENCH_TICKS 3000u

static servo_t s_servo;
static pil_link_t s_link;

typedef struct {
    uint32_t n, min, max;
    uint64_t sum;
} stat_t;

static void stat_add(stat_t *s, uint32_t v)
{
    if (s->n == 0u || v < s->min)
        s->min = v;
    if (v > s->max)
        s->max = v;
    s->sum += v;
    s->n++;
}

static uint32_t elapsed(uint32_t t0, uint32_t t1) { return (t0 - t1) & 0x00FFFFFFu; }

static void put_str(const char *s)
{
    size_t n = 0;
    while (s[n] != '\0')
        n++;
    board_uart_write((const uint8_t *)s, n);
}

static void put_u32(uint32_t v)
{
    char t[11];
    int i = 10;
    t[i] = '\0';
    do {
        t[--i] = (char)('0' + v % 10u);
        v /= 10u;
    } while (v != 0u);
    put_str(&t[i]);
}

static void report(const char *name, const stat_t *s)
{
    put_str(name);
    put_str(" n=");
    put_u32(s->n);
    put_str(" min=");
    put_u32(s->min);
    put_str(" mean=");
    put_u32(s->n ? (uint32_t)(s->sum / s->n) : 0u);
    put_str(" max=");
    put_u32(s->max);
    put_str("\n");
}

static void null_write(void *ctx, const uint8_t *b, size_t n)
{
    (void)ctx;
    (void)b;
    (void)n;
}

/* A tour of eight waypoints inside the joint ranges, degrees. */
static const int16_t tour_deg[8][3] = {
    {30, 20, -30}, {60, 45, -60}, {90, 30, -20}, {120, 60, -90},
    {150, 10, 10}, {-170, 40, -45}, {-120, 80, -120}, {-60, 20, -10},
};

static q16_t deg_q16(int32_t deg) { return (q16_t)(((int64_t)deg * FX_PI_Q16 + 90) / 180); }

static void make_plan(q16_t wp[8][3], tracker_plan_t *p, int32_t id, int32_t shaping)
{
    for (int i = 0; i < 8; i++)
        for (int j = 0; j < 3; j++)
            wp[i][j] = deg_q16(tour_deg[i][j]);
    p->plan_id = id;
    p->shaping = shaping;
    p->tolerance = deg_q16(2);
    for (int j = 0; j < 3; j++) {
        p->tube[j] = deg_q16(2);
        p->max_velocity[j] = deg_q16(60);
        p->max_accel[j] = deg_q16(120);
    }
    p->count = 8;
    p->waypoints = &wp[0][0];
}

/* The "plant": the encoders read the reference of the previous tick, so the
 * tracker switches waypoints and every code path of a tour runs. */
static void run_servo(const char *name, const tracker_plan_t *plan)
{
    fx_encoder_t enc;
    servo_cfg_t cfg;
    servo_status_t st;
    int32_t counts[3] = {0, 0, 0};
    q16_t volts[3];
    stat_t s = {0, 0, 0, 0};
    servo_default_cfg(&cfg);
    (void)servo_init(&s_servo, &cfg);
    (void)fx_encoder_init(&enc, cfg.counts_per_rev);
    servo_step(&s_servo, counts, volts);
    (void)servo_load_plan(&s_servo, plan);
    for (uint32_t k = 0; k < BENCH_TICKS; k++) {
        const uint32_t t0 = board_cycle_counter();
        servo_step(&s_servo, counts, volts);
        const uint32_t t1 = board_cycle_counter();
        stat_add(&s, elapsed(t0, t1));
        servo_get_status(&s_servo, &st);
        for (int j = 0; j < 3; j++)
            counts[j] = fx_rad_to_counts(&enc, st.reference_q16[j]);
        counts[0] = fx_rad_to_counts(&enc, fx_wrap_pi(st.reference_q16[0]));
    }
    report(name, &s);
}

/* One whole lockstep tick as the target runs it: decode the SENSOR frame,
 * fw_node_on_sensor() (servo_step inside), encode the answer: STATUS,
 * ACTUATOR, DONE in the full link format, one TICK frame in the compact one
 * (the one the bridges ask for). */
static void run_link(const char *name, uint8_t format)
{
    fw_node_cfg_t cfg;
    stat_t s = {0, 0, 0, 0};
    uint8_t payload[PIL_LEN_SENSOR > PIL_LEN_CONFIG ? PIL_LEN_SENSOR : PIL_LEN_CONFIG];
    uint8_t frame[FRAME_MAX_SIZE];
    pil_sensor_t m = {0, 0, {0, 0, 0}};
    fw_node_default_cfg(&cfg);
    cfg.heartbeat_timeout_ticks = 0;
    (void)pil_link_init(&s_link, &cfg, null_write, 0);
    const pil_config_t c = {cfg.servo.tick_us, 0, PIL_TICK_LOCKSTEP, format};
    const int cn = frame_encode(frame, sizeof frame, 0xFFu, PIL_MSG_CONFIG, payload,
                                pil_pack_config(payload, &c));
    pil_link_rx(&s_link, frame, (size_t)cn);
    for (uint32_t k = 0; k < BENCH_TICKS; k++) {
        m.tick = (int64_t)k;
        m.utime = (int64_t)k * 1000;
        m.encoder_counts[1] = (int32_t)(k % 500u);
        const size_t len = pil_pack_sensor(payload, &m);
        const int n = frame_encode(frame, sizeof frame, (uint8_t)k, PIL_MSG_SENSOR, payload, len);
        const uint32_t t0 = board_cycle_counter();
        pil_link_rx(&s_link, frame, (size_t)n);
        const uint32_t t1 = board_cycle_counter();
        stat_add(&s, elapsed(t0, t1));
    }
    report(name, &s);
}

/* The authentication a tick would cost if the target checked the LCM
 * messages itself (docs/security.md; in PIL arm_pil does it on the host):
 * verify one sensor_t (76 encoded bytes), sign one actuator_t (77) and one
 * status_t (LCM_WIRE_STATUS_BYTES, 185), HMAC-SHA256 with the pads prepared
 * once, 2 + 2 + 4 compressions. */
static void run_auth(void)
{
    static const uint8_t key[MSG_AUTH_KEY_BYTES] = {1, 2, 3, 4, 5, 6, 7, 8};
    hmac_sha256_key_t k;
    msg_auth_channel_t ch = {0, 0, 0};
    uint8_t sensor[76];
    uint8_t actuator[77];
    uint8_t status[LCM_WIRE_STATUS_BYTES];
    stat_t sv = {0, 0, 0, 0};
    stat_t sg = {0, 0, 0, 0};
    stat_t ss = {0, 0, 0, 0};
    int bad = 0;
    hmac_sha256_init(&k, key, sizeof key);
    for (uint32_t i = 0; i < sizeof sensor; i++)
        sensor[i] = (uint8_t)(i * 7u);
    for (uint32_t i = 0; i < sizeof actuator; i++)
        actuator[i] = (uint8_t)(i * 5u);
    for (uint32_t i = 0; i < sizeof status; i++)
        status[i] = (uint8_t)(i * 3u);
    for (uint32_t n = 0; n < BENCH_TICKS; n++) {
        sensor[20] = (uint8_t)n;
        (void)msg_auth_sign(&k, sensor, sizeof sensor, (int64_t)n + 1);
        uint32_t t0 = board_cycle_counter();
        bad |= msg_auth_accept(&k, &ch, sensor, sizeof sensor);
        uint32_t t1 = board_cycle_counter();
        stat_add(&sv, elapsed(t0, t1));
        actuator[20] = (uint8_t)n;
        t0 = board_cycle_counter();
        (void)msg_auth_sign(&k, actuator, sizeof actuator, (int64_t)n + 1);
        t1 = board_cycle_counter();
        stat_add(&sg, elapsed(t0, t1));
        status[20] = (uint8_t)n;
        t0 = board_cycle_counter();
        (void)msg_auth_sign(&k, status, sizeof status, (int64_t)n + 1);
        t1 = board_cycle_counter();
        stat_add(&ss, elapsed(t0, t1));
    }
    report("auth_verify_sensor", &sv);
    report("auth_sign_actuator", &sg);
    report("auth_sign_status", &ss);
    if (bad != 0)
        put_str("auth: a signed message was refused\n");
}

int main(void)
{
    static q16_t wp[8][3];
    tracker_plan_t plan;
    stat_t s = {0, 0, 0, 0};

    board_init();
    board_cycle_counter_free_run();
    put_str("armsil target bench\n");

    for (int k = 0; k < 100; k++) {
        const uint32_t t0 = board_cycle_counter();
        const uint32_t t1 = board_cycle_counter();
        stat_add(&s, elapsed(t0, t1));
    }
    report("overhead", &s);

    s = (stat_t){0, 0, 0, 0};
    for (int k = 0; k < 20; k++) {
        const uint32_t t0 = board_cycle_counter();
        __asm volatile(".rept 1000\n\tnop\n\t.endr" ::: "memory");
        const uint32_t t1 = board_cycle_counter();
        stat_add(&s, elapsed(t0, t1));
    }
    report("nop1000", &s);

    make_plan(wp, &plan, 1, TRACKER_SHAPING_LOWPASS);
    run_servo("servo_step_lowpass", &plan);
    make_plan(wp, &plan, 2, TRACKER_SHAPING_LINEAR);
    run_servo("servo_step_linear", &plan);
    run_link("pil_tick", PIL_FORMAT_FULL);
    run_link("pil_tick_compact", PIL_FORMAT_COMPACT);
    run_auth();

    put_str("stack_used bytes=");
    put_u32(board_stack_used());
    put_str("\n");
    put_str("done\n");
    board_exit(0);
    return 0;
}
