// Equations of motion: the rigid model against independent point-mass
// physics (Jacobians, potential, energy), the plant's fast integrator against
// the readable reference, friction/stiction, and the thesis's chapter-4
// scenarios 1-7 (docs/arm_model.md section 3) on every model.
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>

#include "armsim/dynamics.hpp"
#include "armsim/kinematics.hpp"
#include "armsim/plant.hpp"
// CMocka last: its fail() macro would break <ios> member std::ios::fail().
#include "armsil_test.h"

using namespace armsim;

namespace {

const ArmModel kArm{};

JointVec deg(double a, double s, double e) {
    return JointVec(a * kRadPerDeg, s * kRadPerDeg, e * kRadPerDeg);
}

// Centre of mass of link i (0-based) from the kinematics alone.
Vec3 com_point(const ArmModel& a, const JointVec& q, int i) {
    return point_on_link(a, q, i + 1, a.com[i] / a.length[i]);
}

// Energy computed without dynamics.cpp: point-mass velocities by central
// differences of the forward kinematics along qd, plus the rotors.
double independent_energy(const ArmModel& a, const JointVec& q, const JointVec& qd) {
    const double eps = 1e-6;
    double ke = 0.0, pe = 0.0;
    for (int i = 0; i < 3; ++i) {
        const Vec3 v = (com_point(a, q + eps * qd, i) - com_point(a, q - eps * qd, i)) / (2 * eps);
        ke += 0.5 * a.mass[i] * v.squaredNorm();
        pe += a.mass[i] * a.gravity * (com_point(a, q, i)[2] - a.base[2]);
    }
    ke += 0.5 * a.gear_ratio * a.gear_ratio * a.motor_jm * qd.squaredNorm();
    return ke + pe;
}

PlantOptions opts(DynamicsModel m, bool friction) {
    PlantOptions o;
    o.model = m;
    o.friction = friction;
    return o;
}

bool finite(const JointVec& v) { return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]); }

}  // namespace

// ---- the rigid model against point-mass physics ---------------------------

static void test_mass_matrix_equals_sum_of_point_mass_jacobians(void** state) {
    (void)state;
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    const double j = kArm.gear_ratio * kArm.gear_ratio * kArm.motor_jm;
    for (int k = 0; k < 200; ++k) {
        const JointVec q(u(rng), u(rng), u(rng));
        JointMat ref = j * JointMat::Identity();
        for (int i = 0; i < 3; ++i) {
            Eigen::Matrix<double, 3, 3> jac;
            for (int c = 0; c < 3; ++c) {
                JointVec dq = JointVec::Zero();
                dq[c] = 1e-6;
                jac.col(c) = (com_point(kArm, q + dq, i) - com_point(kArm, q - dq, i)) / 2e-6;
            }
            ref += kArm.mass[i] * jac.transpose() * jac;
        }
        assert_true((mass_matrix(kArm, q) - ref).cwiseAbs().maxCoeff() < 1e-8);
    }
}

static void test_gravity_torque_is_gradient_of_potential(void** state) {
    (void)state;
    std::mt19937_64 rng(12);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    for (int k = 0; k < 200; ++k) {
        const JointVec q(u(rng), u(rng), u(rng));
        JointVec grad;
        for (int c = 0; c < 3; ++c) {
            JointVec dq = JointVec::Zero();
            dq[c] = 1e-6;
            grad[c] = (independent_energy(kArm, q + dq, JointVec::Zero()) -
                       independent_energy(kArm, q - dq, JointVec::Zero())) / 2e-6;
        }
        assert_true((gravity_torque(kArm, q) - grad).cwiseAbs().maxCoeff() < 1e-7);
    }
}

static void test_holding_torques_match_arm_model_md(void** state) {
    (void)state;
    // docs/arm_model.md section 3 / thesis eqs. 4.44-4.46 at sigma = eta = 0: 7.06 and 2.69 N m.
    const JointVec g = gravity_torque(kArm, JointVec::Zero());
    print_message("holding torques at sigma = eta = 0: %.4f %.4f N m\n", g[1], g[2]);
    assert_true(std::fabs(g[0]) < 1e-15);
    assert_true(std::fabs(g[1] - 7.06) < 0.005);
    assert_true(std::fabs(g[2] - 2.69) < 0.005);
}

static void test_exact_holding_torques_keep_frictionless_arm_still(void** state) {
    (void)state;
    for (DynamicsModel m : {DynamicsModel::kRigid, DynamicsModel::kThesis}) {
        Plant p(kArm, opts(m, false));
        p.reset(JointVec::Zero());
        const JointVec tau = gravity_torque(kArm, JointVec::Zero());
        for (int k = 0; k < 2000; ++k) p.step_torque(tau, 1e-3);
        assert_true(p.state().q.cwiseAbs().maxCoeff() < 1e-9);
    }
}

static void test_energy_is_conserved_without_friction(void** state) {
    (void)state;
    // Step 0.1 ms (PlantOptions default), 10 s, no input, from a pose with
    // every joint moving.  Energy from independent_energy() above, not from
    // the model under test.
    Plant p(kArm, opts(DynamicsModel::kRigid, false));
    const JointVec q0 = deg(20, 30, -60), qd0(1.0, 0.5, -1.0);
    p.reset(q0, qd0);
    const double e0 = independent_energy(kArm, q0, qd0);
    double worst = 0.0;
    double travel = 0.0;
    for (int k = 0; k < 1000; ++k) {
        const JointVec before = p.state().q;
        p.step_torque(JointVec::Zero(), 0.01);
        travel += (p.state().q - before).cwiseAbs().sum();
        const double e = independent_energy(kArm, p.state().q, p.state().qd);
        worst = std::fmax(worst, std::fabs(e - e0) / std::fabs(e0));
    }
    print_message("energy drift over 10 s at 0.1 ms: %.3g relative (E0 = %.4f J)\n", worst, e0);
    assert_true(worst < 1e-6);
    assert_true(travel > 10.0);  // the arm really moved (swung through radians)
}

static void test_thesis_model_does_not_conserve_energy(void** state) {
    (void)state;
    // The reason the thesis models are exempt from the energy test: their
    // equations are not derived from a Lagrangian (M23 dropped, Coriolis
    // terms missing or mis-signed), so energy drifts by far more than any
    // integration error.  This is what the energy test is there to catch.
    for (DynamicsModel m : {DynamicsModel::kThesis, DynamicsModel::kThesisSignFix}) {
        Plant p(kArm, opts(m, false));
        const JointVec q0 = deg(20, 30, -60), qd0(1.0, 0.5, -1.0);
        p.reset(q0, qd0);
        const double e0 = independent_energy(kArm, q0, qd0);
        double worst = 0.0;
        for (int k = 0; k < 200 && finite(p.state().q); ++k) {
            p.step_torque(JointVec::Zero(), 0.005);
            const double e = independent_energy(kArm, p.state().q, p.state().qd);
            worst = std::isfinite(e) ? std::fmax(worst, std::fabs(e - e0) / std::fabs(e0)) : 1e9;
        }
        assert_true(worst > 1e-2);
    }
}

// ---- the plant's fast path against the readable reference ----------------

static void test_plant_acceleration_equals_reference_dynamics(void** state) {
    (void)state;
    std::mt19937_64 rng(13);
    std::uniform_real_distribution<double> u(-2.5, 2.5);
    for (DynamicsModel m :
         {DynamicsModel::kRigid, DynamicsModel::kThesis, DynamicsModel::kThesisSignFix}) {
        Plant p(kArm, opts(m, false));
        for (int k = 0; k < 300; ++k) {
            const JointVec q(u(rng), u(rng), u(rng)), qd(u(rng), u(rng), u(rng));
            const JointVec tau(u(rng), u(rng), u(rng));
            p.reset(q, qd);
            p.step_torque(tau, 1e-6);  // sets the command; the state barely moves
            const PlantState& s = p.state();
            const JointVec ref = forward_dynamics(kArm, m, s.q, s.qd, tau);
            assert_true((p.acceleration() - ref).cwiseAbs().maxCoeff() <
                        1e-9 * (1.0 + ref.cwiseAbs().maxCoeff()));
        }
    }
}

static void test_plant_trajectory_matches_reference_rk4(void** state) {
    (void)state;
    // The plant carries sin/cos and exp(-|qd|) by series between substeps;
    // integrate the reference dynamics (libm everywhere) with a plain RK4 and
    // compare after 1 s of fast, large motion.
    const JointVec tau(3.0, 2.0, -1.0);
    for (DynamicsModel m : {DynamicsModel::kRigid, DynamicsModel::kThesisSignFix}) {
        Plant p(kArm, opts(m, false));
        JointVec q = deg(10, 20, -30), qd(2.0, 3.0, -4.0);
        p.reset(q, qd);
        const double h = 1e-4;
        auto f = [&](const JointVec& a, const JointVec& b) { return forward_dynamics(kArm, m, a, b, tau); };
        for (int k = 0; k < 10000; ++k) {
            const JointVec k1q = qd, k1v = f(q, qd);
            const JointVec k2q = qd + 0.5 * h * k1v, k2v = f(q + 0.5 * h * k1q, k2q);
            const JointVec k3q = qd + 0.5 * h * k2v, k3v = f(q + 0.5 * h * k2q, k3q);
            const JointVec k4q = qd + h * k3v, k4v = f(q + h * k3q, k4q);
            q += h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q);
            qd += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v);
            p.step_torque(tau, h);
        }
        const double dq = (p.state().q - q).cwiseAbs().maxCoeff();
        print_message("%s: plant vs reference RK4 after 1 s: %.3g rad (moved %.2f rad)\n",
                      dynamics_model_name(m), dq, (q - deg(10, 20, -30)).norm());
        assert_true(dq < 1e-9);
    }
}

// The thesis's eqs. 4.10/4.27/4.35 over 4.36-4.38 as printed, written out
// here independently of equations_of_motion.hpp (the evaluator the plant and
// forward_dynamics share), atan read four-quadrant (see dynamics.cpp).
// k = -1 flips the two sigma-rate^2 terms (thesis_signfix).
JointVec thesis_as_printed(const ArmModel& a, double k, const JointVec& q, const JointVec& qd,
                           const JointVec& tau) {
    const double m1 = a.mass[0], m2 = a.mass[1], m3 = a.mass[2];
    const double c1 = a.com[0], c2 = a.com[1], c3 = a.com[2];
    const double l1 = a.length[0], l2 = a.length[1], g = a.gravity;
    const double s = q[1], E = q[1] + q[2];
    const double ad = qd[0], sd = qd[1], Ed = qd[1] + qd[2];
    const double cs = std::cos(s), ss = std::sin(s), cE = std::cos(E), sE = std::sin(E);
    const double r2 = l1 + c2 * cs, r3 = l1 + l2 * cs + c3 * cE;
    const double sin_sE = std::sin(s - E), cos_sE = std::cos(s - E);
    const double I1 = m1 * c1 * c1 + m2 * r2 * r2 + m3 * r3 * r3;                      // 4.36
    const double I2 = m2 * c2 * c2 + m3 * (l2 * l2 + c3 * c3 + 2 * l2 * c3 * cos_sE);  // 4.37
    const double I3 = m3 * c3 * c3;                                                   // 4.38
    const double T1 = tau[0];                                                         // 4.10
    const double T2 = tau[1] - c2 * m2 * g * cs - m3 * g * (l2 * cs + c3 * cE)        // 4.27
                      - (l2 * m3 * r3 + m2 * c2 * r2) * ad * ad * ss
                      - k * l2 * m3 * c3 * sin_sE * sd * sd - l2 * m3 * c3 * Ed * Ed * sin_sE;
    const double T3 = tau[2] - m3 * c3 * g * cE - m3 * r3 * ad * ad * sE               // 4.35
                      - k * m3 * l2 * sin_sE * sd * sd;
    const double add = T1 / I1, sdd = T2 / I2, Edd = T3 / I3;
    return JointVec(add, sdd, Edd - sdd);
}

static void test_forward_dynamics_equals_christoffel_form_and_printed_thesis_equations(void** state) {
    (void)state;
    // forward_dynamics() runs the plant's evaluator; these are its
    // independent references: M(q) qdd = tau - C(q, qd) qd - g(q) from
    // dynamics.hpp's M (checked above against point-mass Jacobians), and the
    // thesis's equations transcribed as printed.
    std::mt19937_64 rng(14);
    std::uniform_real_distribution<double> u(-3.0, 3.0);
    double worst = 0.0;
    for (int n = 0; n < 2000; ++n) {
        const JointVec q(u(rng), u(rng), u(rng)), qd(u(rng), u(rng), u(rng)), tau(u(rng), u(rng), u(rng));
        const JointVec rigid =
            mass_matrix(kArm, q).ldlt().solve(tau - coriolis_torque(kArm, q, qd) - gravity_torque(kArm, q));
        const struct {
            DynamicsModel m;
            JointVec ref;
        } cases[] = {{DynamicsModel::kRigid, rigid},
                     {DynamicsModel::kThesis, thesis_as_printed(kArm, 1.0, q, qd, tau)},
                     {DynamicsModel::kThesisSignFix, thesis_as_printed(kArm, -1.0, q, qd, tau)}};
        for (const auto& c : cases) {
            const double e = (forward_dynamics(kArm, c.m, q, qd, tau) - c.ref).cwiseAbs().maxCoeff() /
                             (1.0 + c.ref.cwiseAbs().maxCoeff());
            worst = std::fmax(worst, e);
            assert_true(e < 1e-12);
        }
    }
    print_message("forward_dynamics vs independent forms: %.3g relative\n", worst);
}

// ---- friction ---------------------------------------------------------------

static void test_resting_joint_without_load_feels_no_friction(void** state) {
    (void)state;
    Plant p(kArm);
    p.reset(deg(30, -90, 0));  // hanging: no gravity torque on any joint
    p.step_torque(JointVec::Zero(), 1e-3);
    assert_true(p.friction_torque().cwiseAbs().maxCoeff() < 1e-12);
    for (int i = 0; i < 3; ++i) assert_true(p.state().stuck[i]);
}

static void test_static_friction_holds_up_to_its_limit_then_breaks_away(void** state) {
    (void)state;
    const double s = kArm.friction_static;
    Plant p(kArm);
    p.reset(deg(0, -90, 0));
    for (int k = 0; k < 1000; ++k) p.step_torque(JointVec(0.99 * s, 0, 0), 1e-3);
    assert_true(p.state().q[0] == 0.0);  // not a femtoradian of creep
    // The friction equals (opposes) the applied torque, not the full limit.
    assert_true(std::fabs(p.friction_torque()[0] - 0.99 * s) < 1e-12);
    p.reset(deg(0, -90, 0));
    for (int k = 0; k < 1000; ++k) p.step_torque(JointVec(1.01 * s, 0, 0), 1e-3);
    assert_true(p.state().q[0] > 1e-3);
    assert_true(p.state().qd[0] > 0.0);
    p.reset(deg(0, -90, 0));
    for (int k = 0; k < 1000; ++k) p.step_torque(JointVec(-1.01 * s, 0, 0), 1e-3);
    assert_true(p.state().q[0] < -1e-3);
}

static void test_coasting_joint_stops_and_then_never_creeps(void** state) {
    (void)state;
    Plant p(kArm);
    p.reset(deg(0, -90, 0), JointVec(3.0, 0, 0));
    int stopped_at = -1;
    for (int k = 0; k < 5000; ++k) {
        p.step_torque(JointVec::Zero(), 1e-3);
        if (stopped_at < 0 && p.state().stuck[0]) stopped_at = k;
    }
    assert_true(stopped_at > 0);
    const double q_stop = p.state().q[0];
    for (int k = 0; k < 5000; ++k) p.step_torque(JointVec::Zero(), 1e-3);
    assert_true(p.state().q[0] == q_stop);
    assert_true(p.state().qd[0] == 0.0);
    // It stopped past where viscous friction alone would have let it coast
    // (3 rad/s * J / b), i.e. the static part acted against the motion.
    const double j1 = mass_matrix(kArm, deg(0, -90, 0))(0, 0);
    assert_true(q_stop > 0.0 && q_stop < 3.0 * j1 / kArm.friction_kinetic);
}

static void test_friction_never_adds_energy(void** state) {
    (void)state;
    // Friction on, no input, from a fast swinging start: the energy may only
    // fall (allowing for the integrator's own 1e-9-level error), and it ends
    // with the arm at rest.
    for (const JointVec& q0 : {deg(0, 60, -100), deg(45, 0, 0), deg(-30, 150, 90)}) {
        Plant p(kArm);
        p.reset(q0, JointVec(2.0, -3.0, 4.0));
        double e_prev = independent_energy(kArm, p.state().q, p.state().qd);
        const double e0 = e_prev;
        for (int k = 0; k < 20000; ++k) {
            p.step_torque(JointVec::Zero(), 1e-3);
            const double e = independent_energy(kArm, p.state().q, p.state().qd);
            assert_true(e <= e_prev + 1e-9 * std::fabs(e0) + 1e-12);
            e_prev = e;
        }
        assert_true(p.state().stuck[0] && p.state().stuck[1] && p.state().stuck[2]);
    }
}

static void test_friction_off_means_no_stiction(void** state) {
    (void)state;
    // 0.1 N m is far below the static friction, yet with friction off the
    // joint accelerates freely at tau / M11 from the very first instant.
    Plant p(kArm, opts(DynamicsModel::kRigid, false));
    p.reset(deg(0, -90, 0));
    p.step_torque(JointVec(0.1, 0, 0), 1e-6);
    const double j1 = mass_matrix(kArm, p.state().q)(0, 0);
    assert_true(std::fabs(p.acceleration()[0] - 0.1 / j1) < 1e-9 * (0.1 / j1));
    assert_false(p.state().stuck[0]);
    Plant q(kArm);  // friction on: the same torque does nothing
    q.reset(deg(0, -90, 0));
    q.step_torque(JointVec(0.1, 0, 0), 0.1);
    assert_true(q.state().q[0] == 0.0 && q.acceleration()[0] == 0.0);
}

// ---- chapter 4 scenarios 1-7 ----------------------------------------------

namespace {

struct Run {
    std::vector<JointVec> q, qd;  // every 10 ms, q[0] = start
    bool ran_away = false;        // non-finite, or sigma beyond a full turn
    bool at_rest = false;         // all three joints stuck at the end
    double first_nonfinite_t = -1;
};

Run run(DynamicsModel m, const JointVec& q0, const JointVec& tau, double seconds) {
    Plant p(kArm, opts(m, true));
    p.reset(q0);
    Run r;
    r.q.push_back(q0);
    r.qd.push_back(JointVec::Zero());
    const int n = static_cast<int>(std::lround(seconds / 0.01));
    for (int k = 0; k < n; ++k) {
        p.step_torque(tau, 0.01);
        const PlantState& s = p.state();
        if (!finite(s.q) || !finite(s.qd)) {
            r.ran_away = true;
            r.first_nonfinite_t = s.t;
            break;
        }
        if (std::fabs(s.q[1]) > 2 * kPi) r.ran_away = true;
        r.q.push_back(s.q);
        r.qd.push_back(s.qd);
    }
    const PlantState& s = p.state();
    r.at_rest = s.stuck[0] && s.stuck[1] && s.stuck[2];
    return r;
}

double sig_deg(const JointVec& q) { return q[1] * kDegPerRad; }
double abs3_deg(const JointVec& q) { return (q[1] + q[2]) * kDegPerRad; }

const DynamicsModel kModels[] = {DynamicsModel::kRigid, DynamicsModel::kThesis,
                                 DynamicsModel::kThesisSignFix};

}  // namespace

static void test_scenario1_unpowered_arm_falls_and_settles_hanging(void** state) {
    (void)state;
    for (DynamicsModel m : kModels) {
        const Run r = run(m, deg(0, 0, 0), JointVec::Zero(), 20.0);
        // Both links start downwards (q[5] = 50 ms).
        assert_true(sig_deg(r.q[5]) < -0.5 && abs3_deg(r.q[5]) < -0.5);
        if (m == DynamicsModel::kThesis) {
            // As printed (see dynamics.hpp): the mis-signed sigma-rate^2
            // terms throw link 3 round; the state is gone within a second.
            assert_true(r.ran_away);
            assert_true(r.first_nonfinite_t > 0 && r.first_nonfinite_t < 1.0);
            continue;
        }
        assert_false(r.ran_away);
        for (const JointVec& q : r.q) assert_true(q[0] == 0.0);  // alpha never moves
        const JointVec& e = r.q.back();
        print_message("%s: scenario 1 settles at sigma %.2f, link 3 at %.2f deg\n",
                      dynamics_model_name(m), sig_deg(e), abs3_deg(e));
        // Near hanging: the 0.6 N m static friction holds link 3 anywhere
        // its weight moment 2.69 cos(E) is below 0.6, i.e. within 12.9 deg.
        assert_true(std::fabs(sig_deg(e) + 90) < 15 && std::fabs(abs3_deg(e) + 90) < 15);
        assert_true(r.at_rest);
        // It overshot on the way (inertia), reaching below -90 at some point.
        double lowest = 0;
        for (const JointVec& q : r.q) lowest = std::fmin(lowest, sig_deg(q));
        assert_true(lowest < -95);
    }
}

static void test_scenario2_and_3_vertical_arm_does_not_move(void** state) {
    (void)state;
    for (DynamicsModel m : kModels)
        for (double s : {90.0, -90.0}) {
            const Run r = run(m, deg(0, s, 0), JointVec::Zero(), 10.0);
            assert_false(r.ran_away);
            for (const JointVec& q : r.q) assert_true((q - deg(0, s, 0)).cwiseAbs().maxCoeff() < 1e-12);
            assert_true(r.at_rest);
        }
}

static void test_scenario4_spin_reaches_steady_rate_and_flings_links_out(void** state) {
    (void)state;
    for (DynamicsModel m : kModels) {
        const Run r = run(m, deg(0, 0, 0), JointVec(10, 0, 0), 15.0);
        assert_false(r.ran_away);
        // Which way first (at 0.2 s): alpha forward, both links down.
        assert_true(r.q[20][0] > 0 && sig_deg(r.q[20]) < -5 && abs3_deg(r.q[20]) < -5);
        // Joint 1 reaches the rate where kinetic friction balances the
        // torque, 10 / 0.4 = 25 rad/s (static part exp(-25) negligible) ...
        const double w = r.qd.back()[0];
        const double w_1s_before = r.qd[r.qd.size() - 101][0];
        print_message("%s: scenario 4 alpha rate %.4f rad/s, sigma %.2f, link 3 %.2f deg\n",
                      dynamics_model_name(m), w, sig_deg(r.q.back()), abs3_deg(r.q.back()));
        assert_true(std::fabs(w - 10.0 / kArm.friction_kinetic) < 0.01);
        assert_true(std::fabs(w - w_1s_before) < 0.01);  // ... and stays there
        // The links were thrown back up and settle near horizontal.
        assert_true(std::fabs(sig_deg(r.q.back())) < 10 && std::fabs(abs3_deg(r.q.back())) < 10);
        assert_true(std::fabs(r.qd.back()[1]) < 1e-6 && std::fabs(r.qd.back()[2]) < 1e-6);
    }
}

static void test_scenario5_spin_lifts_hanging_links_unless_thesis_as_printed(void** state) {
    (void)state;
    for (DynamicsModel m : kModels) {
        const Run r = run(m, deg(0, -90, 0), JointVec(7, 0, 0), 15.0);
        if (m == DynamicsModel::kThesis) {
            assert_true(r.ran_away);  // as printed: runs away even at 7 N m
            continue;
        }
        assert_false(r.ran_away);
        assert_true(r.q[10][0] > 0 && sig_deg(r.q[10]) > -90);  // alpha forward, links rise
        assert_true(std::fabs(r.qd.back()[0] - 7.0 / kArm.friction_kinetic) < 0.01);
        print_message("%s: scenario 5 settles at sigma %.2f, link 3 %.2f deg\n",
                      dynamics_model_name(m), sig_deg(r.q.back()), abs3_deg(r.q.back()));
        assert_true(std::fabs(sig_deg(r.q.back())) < 15 && std::fabs(abs3_deg(r.q.back())) < 15);
    }
    // The thesis: "for a larger torque than about 7 N m ... unstable".  The
    // sign-fixed thesis model flings the links over the top from 6.75 N m;
    // the rigid model does not at 10 N m.
    const Run fix10 = run(DynamicsModel::kThesisSignFix, deg(0, -90, 0), JointVec(10, 0, 0), 15.0);
    double top = -1e9;
    for (const JointVec& q : fix10.q) top = std::fmax(top, sig_deg(q));
    assert_true(top > 90 || fix10.ran_away || std::fabs(sig_deg(fix10.q.back())) > 90);
    const Run rigid10 = run(DynamicsModel::kRigid, deg(0, -90, 0), JointVec(10, 0, 0), 15.0);
    assert_true(std::fabs(sig_deg(rigid10.q.back())) < 15);
}

static void test_scenario6_joint2_holding_torque_alone_lifts_the_arm(void** state) {
    (void)state;
    for (DynamicsModel m : kModels) {
        const Run r = run(m, deg(0, 0, 0), JointVec(0, 7.06, 0), 2.0);
        // Link 3 falls first (0.1 s), while sigma has barely moved ...
        assert_true(abs3_deg(r.q[10]) < -2);
        assert_true(std::fabs(sig_deg(r.q[10])) < std::fabs(abs3_deg(r.q[10])));
        // ... then the unloaded joint 2 accelerates the arm upwards.
        double top = -1e9;
        for (const JointVec& q : r.q) top = std::fmax(top, sig_deg(q));
        print_message("%s: scenario 6 sigma reaches %.1f deg%s\n", dynamics_model_name(m), top,
                      r.ran_away ? " (runs away)" : "");
        assert_true(top > 45);
        assert_true(r.q.back()[0] == 0.0);
    }
}

static void test_scenario7_holding_torques_hold_the_arm_still(void** state) {
    (void)state;
    for (DynamicsModel m : kModels) {
        const Run r = run(m, deg(0, 0, 0), JointVec(0, 7.06, 2.69), 10.0);
        assert_false(r.ran_away);
        // The 7.06/2.69 N m are rounded (exact 7.0573/2.6942); the residual
        // 3 mN m is far inside the static friction, so not even rounding
        // error moves it.
        for (const JointVec& q : r.q) assert_true(q.cwiseAbs().maxCoeff() == 0.0);
        assert_true(r.at_rest);
    }
}

int main(void) {
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mass_matrix_equals_sum_of_point_mass_jacobians),
        cmocka_unit_test(test_gravity_torque_is_gradient_of_potential),
        cmocka_unit_test(test_holding_torques_match_arm_model_md),
        cmocka_unit_test(test_exact_holding_torques_keep_frictionless_arm_still),
        cmocka_unit_test(test_energy_is_conserved_without_friction),
        cmocka_unit_test(test_thesis_model_does_not_conserve_energy),
        cmocka_unit_test(test_plant_acceleration_equals_reference_dynamics),
        cmocka_unit_test(test_plant_trajectory_matches_reference_rk4),
        cmocka_unit_test(test_forward_dynamics_equals_christoffel_form_and_printed_thesis_equations),
        cmocka_unit_test(test_resting_joint_without_load_feels_no_friction),
        cmocka_unit_test(test_static_friction_holds_up_to_its_limit_then_breaks_away),
        cmocka_unit_test(test_coasting_joint_stops_and_then_never_creeps),
        cmocka_unit_test(test_friction_never_adds_energy),
        cmocka_unit_test(test_friction_off_means_no_stiction),
        cmocka_unit_test(test_scenario1_unpowered_arm_falls_and_settles_hanging),
        cmocka_unit_test(test_scenario2_and_3_vertical_arm_does_not_move),
        cmocka_unit_test(test_scenario4_spin_reaches_steady_rate_and_flings_links_out),
        cmocka_unit_test(test_scenario5_spin_lifts_hanging_links_unless_thesis_as_printed),
        cmocka_unit_test(test_scenario6_joint2_holding_torque_alone_lifts_the_arm),
        cmocka_unit_test(test_scenario7_holding_torques_hold_the_arm_still),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
