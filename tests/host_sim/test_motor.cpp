// Servo drives (docs/arm_model.md section 5): La di/dt = V - Ra i - kb N qd,
// joint torque N km i, supply clamp +/-55 V, and the torque-mode bypass.
#include <cmath>

#include "armsim/dynamics.hpp"
#include "armsim/plant.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {

// Joints that cannot move in the time of the test: a 1e3 kg m^2 rotor is
// 3.6e4 kg m^2 at the joint, so back-EMF stays below 1e-6 of V.
ArmModel stalled_arm() {
    ArmModel a;
    a.motor_jm = 1e3;
    return a;
}

// No links at all: only the rotors, no gravity torque, no coupling.
ArmModel unloaded_arm() {
    ArmModel a;
    a.mass = JointVec::Zero();
    return a;
}

PlantOptions no_friction() {
    PlantOptions o;
    o.friction = false;
    return o;
}

const JointVec kHanging(0.0, -kPi / 2, 0.0);

}  // namespace

static void test_stall_current_is_voltage_over_resistance(void** state) {
    (void)state;
    const ArmModel a = stalled_arm();
    Plant p(a);
    p.reset(kHanging);
    const JointVec v(10.0, -20.0, 5.0);
    for (int k = 0; k < 60; ++k) p.step_voltage(v, 1e-3);  // 60 ms = 21 L/R
    for (int i = 0; i < 3; ++i) {
        const double stall = v[i] / a.motor_ra;
        assert_true(std::fabs(p.state().current[i] - stall) < 1e-5 * std::fabs(stall));
        assert_true(std::fabs(p.state().torque[i] - a.gear_ratio * a.motor_km * stall) <
                    1e-5 * a.gear_ratio * a.motor_km * std::fabs(stall));
        assert_true(p.state().voltage[i] == v[i]);
    }
}

static void test_current_rises_with_the_electrical_time_constant(void** state) {
    (void)state;
    const ArmModel a = stalled_arm();
    Plant p(a);
    p.reset(kHanging);
    const double tau_e = a.motor_la / a.motor_ra;  // 2.86 ms
    p.step_voltage(JointVec(12.0, 12.0, 12.0), tau_e);
    const double expect = 12.0 / a.motor_ra * (1.0 - std::exp(-1.0));
    for (int i = 0; i < 3; ++i) assert_true(std::fabs(p.state().current[i] - expect) < 1e-6 * expect);
}

static void test_no_load_speed_is_voltage_over_back_emf_constant(void** state) {
    (void)state;
    const ArmModel a = unloaded_arm();
    Plant p(a, no_friction());
    p.reset(JointVec::Zero());
    const JointVec v(12.0, -30.0, 48.0);
    for (int k = 0; k < 500; ++k) p.step_voltage(v, 1e-3);  // 72 mechanical time constants
    for (int i = 0; i < 3; ++i) {
        const double w = v[i] / (a.motor_kb * a.gear_ratio);
        assert_true(std::fabs(p.state().qd[i] - w) < 1e-6 * std::fabs(w));
        assert_true(std::fabs(p.state().current[i]) < 1e-6);  // no load, no current
    }
}

static void test_supply_clamps_at_55_volts(void** state) {
    (void)state;
    const ArmModel a = stalled_arm();
    Plant p(a);
    p.reset(kHanging);
    for (int k = 0; k < 60; ++k) p.step_voltage(JointVec(100.0, -80.0, 55.0), 1e-3);
    const double limit = a.supply_v / a.motor_ra;  // 31.4 A
    assert_true(p.state().voltage[0] == 55.0 && p.state().voltage[1] == -55.0 &&
                p.state().voltage[2] == 55.0);
    assert_true(std::fabs(p.state().current[0] - limit) < 1e-5 * limit);
    assert_true(std::fabs(p.state().current[1] + limit) < 1e-5 * limit);
    // And the no-load speed saturates at 55 / (kb N) however hard it is asked.
    Plant q(unloaded_arm(), no_friction());
    q.reset(JointVec::Zero());
    for (int k = 0; k < 500; ++k) q.step_voltage(JointVec(500.0, 0.0, 0.0), 1e-3);
    assert_true(std::fabs(q.state().qd[0] - 55.0 / (a.motor_kb * a.gear_ratio)) < 1e-6 * 87.3);
}

static void test_back_emf_brakes_a_spinning_joint_at_zero_volts(void** state) {
    (void)state;
    // Shorted armature (V = 0), rotor only: J w' = N km i, La i' = -Ra i - kb N w
    // is s^2 + (Ra/La) s + N^2 km kb / (J La) = 0, underdamped for these
    // numbers.  From w(0) = w0, i(0) = 0:  w(t) = w0 e^(-a t) (cos bt + a/b sin bt).
    const ArmModel a = unloaded_arm();
    Plant p(a, no_friction());
    const double w0 = 10.0;
    p.reset(JointVec::Zero(), JointVec(w0, 0.0, 0.0));
    const double j = mass_matrix(a, JointVec::Zero())(0, 0);
    const double n = a.gear_ratio;
    const double al = a.motor_ra / (2 * a.motor_la);
    const double be = std::sqrt(n * n * a.motor_km * a.motor_kb / (j * a.motor_la) - al * al);
    for (int k = 1; k <= 20; ++k) {
        p.step_voltage(JointVec::Zero(), 1e-3);
        const double t = k * 1e-3;
        const double w = w0 * std::exp(-al * t) * (std::cos(be * t) + al / be * std::sin(be * t));
        assert_true(std::fabs(p.state().qd[0] - w) < 1e-7 * w0);
        if (k == 1) assert_true(p.state().current[0] < 0.0);  // current opposes the motion
    }
}

static void test_torque_mode_bypasses_the_motor(void** state) {
    (void)state;
    Plant p{ArmModel{}};
    p.reset(kHanging);
    p.step_voltage(JointVec(20.0, 0.0, 0.0), 0.01);
    assert_true(p.state().current[0] > 1.0);
    // Joint 1 switched to torque mode: its current drops to 0 and the torque
    // output is the command; joints 2-3 stay voltage-driven.
    p.step(JointVec(1.5, 3.0, 0.0), DriveModes{Drive::kTorque, Drive::kVoltage, Drive::kVoltage},
           0.01);
    assert_true(p.state().current[0] == 0.0 && p.state().voltage[0] == 0.0);
    assert_true(p.state().torque[0] == 1.5);
    assert_true(p.state().voltage[1] == 3.0 && p.state().current[1] > 0.0);
    assert_true(std::fabs(p.state().torque[1] - 0.63 * p.state().current[1]) < 1e-12);
}

static void test_bad_step_arguments_are_rejected(void** state) {
    (void)state;
    Plant p{ArmModel{}};
    p.reset(kHanging);
    bool threw = false;
    try {
        p.step_voltage(JointVec(NAN, 0, 0), 1e-3);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
    threw = false;
    try {
        p.step_voltage(JointVec::Zero(), 0.0);
    } catch (const std::invalid_argument&) {
        threw = true;
    }
    assert_true(threw);
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_stall_current_is_voltage_over_resistance),
        cmocka_unit_test(test_current_rises_with_the_electrical_time_constant),
        cmocka_unit_test(test_no_load_speed_is_voltage_over_back_emf_constant),
        cmocka_unit_test(test_supply_clamps_at_55_volts),
        cmocka_unit_test(test_back_emf_brakes_a_spinning_joint_at_zero_volts),
        cmocka_unit_test(test_torque_mode_bypasses_the_motor),
        cmocka_unit_test(test_bad_step_arguments_are_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
