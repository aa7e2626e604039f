// Integrator::kLongStep (plant.hpp): long RK4 steps where the error estimate
// and the stick/slip checks allow, the reference substep elsewhere.  Checked
// against Integrator::kFixed, the 0.1 ms reference.
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "armsim/dynamics.hpp"
#include "armsim/encoder.hpp"
#include "armsim/plant.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {

constexpr double kTick = 1e-3;

PlantOptions with(Integrator in) {
    PlantOptions o;
    o.integrator = in;
    return o;
}

// bench_plant's SIL-like load: a PD loop on the encoder counts moving between
// poses (parking at each, so joints stick and break free again), recorded
// once on the reference plant so that every plant gets the same voltages.
std::vector<JointVec> pd_voltages(double seconds) {
    ArmModel arm;
    Plant plant(arm);
    plant.reset(JointVec(0.0, 0.3, -0.5));
    const JointVec goals[2] = {JointVec(1.0, 0.8, -0.9), JointVec(-0.5, 0.2, 0.6)};
    const double to_v = arm.motor_ra / (arm.gear_ratio * arm.motor_km);
    std::vector<JointVec> u;
    JointVec prev = plant.state().q;
    for (long k = 0; k < static_cast<long>(seconds / kTick); ++k) {
        const auto c = plant.encoder_counts();
        JointVec q;
        for (int i = 0; i < 3; ++i) q[i] = encoder_angle(c[i], arm.encoder_counts_per_rev);
        const JointVec v = 60.0 * (goals[(k / 1500) % 2] - q) - 3.0 * (q - prev) / kTick + to_v * gravity_torque(arm, q);
        prev = q;
        u.push_back(v);
        plant.step_voltage(v, kTick);
    }
    return u;
}

struct Trace {
    std::vector<PlantState> states;
    std::uint64_t steps = 0;
};

Trace replay(const std::vector<JointVec>& u, const PlantOptions& o) {
    Plant p(ArmModel{}, o);
    p.reset(JointVec(0.0, 0.3, -0.5));
    Trace t;
    for (const JointVec& v : u) {
        p.step_voltage(v, kTick);
        t.states.push_back(p.state());
    }
    t.steps = p.substeps();
    return t;
}

}  // namespace

static void test_long_steps_follow_the_reference_through_stick_and_slip(void** state) {
    (void)state;
    const std::vector<JointVec> u = pd_voltages(6.0);
    const Trace ref = replay(u, with(Integrator::kFixed));
    const Trace lng = replay(u, with(Integrator::kLongStep));
    double dq = 0.0;
    int transitions = 0;
    for (size_t k = 0; k < u.size(); ++k) {
        dq = std::fmax(dq, (ref.states[k].q - lng.states[k].q).cwiseAbs().maxCoeff());
        // Every stick and every break-away happens at the same tick.
        for (int i = 0; i < 3; ++i) assert_int_equal(ref.states[k].stuck[i], lng.states[k].stuck[i]);
        if (k > 0)
            for (int i = 0; i < 3; ++i) transitions += ref.states[k].stuck[i] != ref.states[k - 1].stuck[i];
    }
    assert_true(transitions >= 6);  // the load does exercise stick/slip
    // 1e-5 rad is 1/38 of an encoder count (2 pi / 16384); measured 1.2e-7.
    assert_true(dq < 1e-5);
}

static void test_long_steps_take_fewer_rk4_steps_than_the_reference(void** state) {
    (void)state;
    const std::vector<JointVec> u = pd_voltages(3.0);
    const Trace ref = replay(u, with(Integrator::kFixed));
    const Trace lng = replay(u, with(Integrator::kLongStep));
    assert_int_equal(ref.steps, 10 * u.size());
    // Measured 1.8 per tick; the reference takes 10.
    assert_true(lng.steps < 4 * u.size());
}

static void test_a_tighter_tolerance_stays_closer_to_the_reference(void** state) {
    (void)state;
    const std::vector<JointVec> u = pd_voltages(3.0);
    const Trace ref = replay(u, with(Integrator::kFixed));
    PlantOptions tight = with(Integrator::kLongStep), loose = tight;
    tight.long_step_tol = {1e-9, 1e-7, 1e-6};
    loose.long_step_tol = {1e-6, 1e-4, 1e-3};
    const Trace a = replay(u, tight), b = replay(u, loose);
    double da = 0.0, db = 0.0;
    for (size_t k = 0; k < u.size(); ++k) {
        da = std::fmax(da, (ref.states[k].q - a.states[k].q).cwiseAbs().maxCoeff());
        db = std::fmax(db, (ref.states[k].q - b.states[k].q).cwiseAbs().maxCoeff());
    }
    assert_true(da < db);
    assert_true(a.steps > b.steps);
}

static void test_long_steps_are_deterministic(void** state) {
    (void)state;
    const std::vector<JointVec> u = pd_voltages(2.0);
    const Trace a = replay(u, with(Integrator::kLongStep));
    const Trace b = replay(u, with(Integrator::kLongStep));
    assert_int_equal(a.steps, b.steps);
    for (size_t k = 0; k < u.size(); ++k) {
        assert_memory_equal(a.states[k].q.data(), b.states[k].q.data(), sizeof(double) * 3);
        assert_memory_equal(a.states[k].qd.data(), b.states[k].qd.data(), sizeof(double) * 3);
        assert_memory_equal(a.states[k].current.data(), b.states[k].current.data(), sizeof(double) * 3);
    }
}

static void test_a_resting_arm_stays_stuck_under_long_steps(void** state) {
    (void)state;
    // Near upright, where gravity (at most 0.25 N m here) is less than the
    // static friction (0.6 N m) even before the drives' currents rise:
    // nothing moves, so the steps are long and the joints stay exactly where
    // they are.
    ArmModel arm;
    Plant p(arm, with(Integrator::kLongStep));
    const JointVec q0(0.2, kPi / 2 - 0.05, 0.05);
    for (int i = 0; i < 3; ++i) assert_true(std::fabs(gravity_torque(arm, q0)[i]) < 0.25);
    p.reset(q0);
    const double to_v = arm.motor_ra / (arm.gear_ratio * arm.motor_km);
    const JointVec v = to_v * gravity_torque(arm, q0);
    for (int k = 0; k < 500; ++k) p.step_voltage(v, kTick);
    for (int i = 0; i < 3; ++i) {
        assert_true(p.state().stuck[i]);
        assert_true(p.state().q[i] == q0[i]);
    }
    assert_true(p.substeps() < 2 * 500u);
}

static void test_thesis_model_ignores_the_long_step(void** state) {
    (void)state;
    PlantOptions a, b;
    a.model = b.model = DynamicsModel::kThesisSignFix;
    b.integrator = Integrator::kLongStep;
    Plant pa(ArmModel{}, a), pb(ArmModel{}, b);
    pa.reset(JointVec(0.0, 0.3, -0.5));
    pb.reset(JointVec(0.0, 0.3, -0.5));
    for (int k = 0; k < 300; ++k) {
        const JointVec v(10.0 * std::sin(k * 0.01), 5.0, -5.0);
        pa.step_voltage(v, kTick);
        pb.step_voltage(v, kTick);
    }
    assert_memory_equal(pa.state().q.data(), pb.state().q.data(), sizeof(double) * 3);
    assert_int_equal(pa.substeps(), pb.substeps());
}

static void test_integrator_names_round_trip_and_bad_tolerances_are_refused(void** state) {
    (void)state;
    for (Integrator in : {Integrator::kFixed, Integrator::kLongStep}) {
        Integrator back = in == Integrator::kFixed ? Integrator::kLongStep : Integrator::kFixed;
        assert_true(parse_integrator(integrator_name(in), &back));
        assert_true(back == in);
    }
    Integrator x = Integrator::kFixed;
    assert_false(parse_integrator("rk45", &x));
    assert_true(x == Integrator::kFixed);
    for (double bad : {0.0, -1.0, double(NAN), double(INFINITY)}) {
        PlantOptions o = with(Integrator::kLongStep);
        o.long_step_tol.rate_rad_s = bad;
        bool threw = false;
        try {
            Plant p(ArmModel{}, o);
        } catch (const std::invalid_argument& e) {
            threw = std::strstr(e.what(), "long_step_tol") != nullptr;
        }
        assert_true(threw);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_long_steps_follow_the_reference_through_stick_and_slip),
        cmocka_unit_test(test_long_steps_take_fewer_rk4_steps_than_the_reference),
        cmocka_unit_test(test_a_tighter_tolerance_stays_closer_to_the_reference),
        cmocka_unit_test(test_long_steps_are_deterministic),
        cmocka_unit_test(test_a_resting_arm_stays_stuck_under_long_steps),
        cmocka_unit_test(test_thesis_model_ignores_the_long_step),
        cmocka_unit_test(test_integrator_names_round_trip_and_bad_tolerances_are_refused),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
