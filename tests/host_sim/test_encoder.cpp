// Encoders: count = floor(q / 2pi * N + 0.5), alpha wrapped to [-N/2, N/2),
// sigma/eta not wrapped; seeded noise and bias.
#include <cmath>
#include <random>

#include "armsim/encoder.hpp"
#include "armsim/plant.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {
constexpr int kN = ARM_ENCODER_COUNTS_PER_REV;  // 16384
const double kCount = 2.0 * kPi / kN;           // one count in radians
}  // namespace

static void test_count_is_nearest_with_ties_rounding_up(void** state) {
    (void)state;
    assert_int_equal(encoder_count(0.0, kN, false), 0);
    assert_int_equal(encoder_count(100.49 * kCount, kN, false), 100);
    assert_int_equal(encoder_count(100.51 * kCount, kN, false), 101);
    assert_int_equal(encoder_count(-0.49 * kCount, kN, false), 0);
    assert_int_equal(encoder_count(-0.51 * kCount, kN, false), -1);
    // Exact half counts (2^-k multiples are exact in binary with N = 2^14).
    assert_int_equal(encoder_count(0.5 * 2.0 * kPi / kN, kN, false), 1);
    assert_int_equal(encoder_count(-0.5 * 2.0 * kPi / kN, kN, false), 0);
    // 14 bits per revolution: a quarter turn is 4096 counts.
    assert_int_equal(encoder_count(kPi / 2, kN, false), 4096);
}

static void test_alpha_wraps_to_half_open_range_others_do_not(void** state) {
    (void)state;
    assert_int_equal(encoder_count(kPi, kN, true), -kN / 2);  // +180 deg -> -N/2
    assert_int_equal(encoder_count(-kPi, kN, true), -kN / 2);
    assert_int_equal(encoder_count(kPi - kCount, kN, true), kN / 2 - 1);
    assert_int_equal(encoder_count(3 * kPi, kN, true), -kN / 2);
    assert_int_equal(encoder_count(2 * kPi + 10 * kCount, kN, true), 10);
    assert_int_equal(encoder_count(-2 * kPi - 10 * kCount, kN, true), -10);
    // Thousands of turns (a spinning scenario 4) neither overflow nor drift.
    const double many = 5000 * 2 * kPi + 123 * kCount;
    assert_int_equal(encoder_count(many, kN, true), 123);
    // sigma 180 deg is +N/2, not wrapped; -40 deg is negative.
    assert_int_equal(encoder_count(kPi, kN, false), kN / 2);
    assert_int_equal(encoder_count(-40 * kRadPerDeg, kN, false),
                     static_cast<int>(std::floor(-40.0 / 360.0 * kN + 0.5)));
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-50.0, 50.0);
    for (int k = 0; k < 100000; ++k) {
        const int c = encoder_count(u(rng), kN, true);
        assert_true(c >= -kN / 2 && c < kN / 2);
    }
}

static void test_angle_from_count_is_within_half_a_count(void** state) {
    (void)state;
    std::mt19937_64 rng(6);
    std::uniform_real_distribution<double> u(-kPi, kPi);
    for (int k = 0; k < 100000; ++k) {
        const double q = u(rng);
        const double back = encoder_angle(encoder_count(q, kN, false), kN);
        assert_true(std::fabs(back - q) <= 0.5 * kCount * (1 + 1e-9));
    }
}

static void test_plant_reports_counts_of_its_angles(void** state) {
    (void)state;
    Plant p{ArmModel{}};
    p.reset(JointVec(kPi + 0.25 * kCount, 90 * kRadPerDeg, -45 * kRadPerDeg));
    const auto c = p.encoder_counts();
    assert_int_equal(c[0], -kN / 2);
    assert_int_equal(c[1], kN / 4);
    assert_int_equal(c[2], -kN / 8);
    // A coarser encoder from the ArmModel: 12 bits.
    ArmModel a;
    a.encoder_counts_per_rev = 4096;
    Plant q(a);
    q.reset(JointVec(0.0, kPi / 2, 0.0));
    assert_int_equal(q.encoder_counts()[1], 1024);
}

static void test_noise_is_seeded_gaussian_with_configured_spread_and_bias(void** state) {
    (void)state;
    EncoderOptions o;
    o.noise_std_rad = JointVec(20 * kCount, 0.0, 5 * kCount);
    o.bias_rad = JointVec(0.0, 3 * kCount, -7 * kCount);
    o.seed = 42;
    Encoders a(ArmModel{}, o), b(ArmModel{}, o);
    const JointVec q(0.1, 0.2, 0.3);
    const int truth[3] = {encoder_count(q[0], kN, true), encoder_count(q[1], kN, false),
                          encoder_count(q[2], kN, false)};
    double sum0 = 0, sq0 = 0, sum2 = 0;
    const int n = 20000;
    for (int k = 0; k < n; ++k) {
        const auto ca = a.read(q), cb = b.read(q);
        for (int i = 0; i < 3; ++i) assert_int_equal(ca[i], cb[i]);  // same seed, same counts
        assert_int_equal(ca[1], truth[1] + 3);                        // bias only, no noise
        sum0 += ca[0] - truth[0];
        sq0 += (ca[0] - truth[0]) * (ca[0] - truth[0]);
        sum2 += ca[2] - truth[2];
    }
    const double mean0 = sum0 / n, sd0 = std::sqrt(sq0 / n - mean0 * mean0);
    print_message("noise: mean %.3f counts, std %.3f counts (configured 20); bias %.3f (-7)\n",
                  mean0, sd0, sum2 / n);
    // Means against the unrounded position q/count (+ bias), not the
    // rounded true count: zero-mean noise dithers the quantiser.
    assert_true(std::fabs(mean0 - (q[0] / kCount - truth[0])) < 0.5);
    assert_true(std::fabs(sd0 - 20.0) < 0.6);  // quantisation adds 1/12 count^2
    assert_true(std::fabs(sum2 / n - (q[2] / kCount - 7.0 - truth[2])) < 0.1);
    // A different seed gives a different sequence; reset() replays it.
    EncoderOptions o2 = o;
    o2.seed = 43;
    Encoders c(ArmModel{}, o2);
    a.reset();
    int same = 0;
    for (int k = 0; k < 100; ++k) same += a.read(q)[0] == c.read(q)[0];
    assert_true(same < 20);
    a.reset();
    Encoders d(ArmModel{}, o);
    for (int k = 0; k < 100; ++k) assert_int_equal(a.read(q)[0], d.read(q)[0]);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_count_is_nearest_with_ties_rounding_up),
        cmocka_unit_test(test_alpha_wraps_to_half_open_range_others_do_not),
        cmocka_unit_test(test_angle_from_count_is_within_half_a_count),
        cmocka_unit_test(test_plant_reports_counts_of_its_angles),
        cmocka_unit_test(test_noise_is_seeded_gaussian_with_configured_spread_and_bias),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
