#include "armsim/dynamics.hpp"

#include <cmath>
#include <stdexcept>

#include "armsim/equations_of_motion.hpp"

namespace armsim {

DynamicsModel parse_dynamics_model(const std::string& name) {
    if (name == "rigid") return DynamicsModel::kRigid;
    if (name == "thesis") return DynamicsModel::kThesis;
    if (name == "thesis_signfix") return DynamicsModel::kThesisSignFix;
    throw std::invalid_argument("unknown dynamics model \"" + name +
                                "\" (expected \"rigid\", \"thesis\" or \"thesis_signfix\")");
}

const char* dynamics_model_name(DynamicsModel m) {
    switch (m) {
        case DynamicsModel::kThesis: return "thesis";
        case DynamicsModel::kThesisSignFix: return "thesis_signfix";
        default: return "rigid";
    }
}

namespace {
struct Pose {
    double ss, cs, s3, c3, se, ce;  // sigma, absolute link-3 angle sigma+eta, eta
    double r2, r3;                  // horizontal distance of m2, m3 from the base axis
};

Pose pose(const ArmModel& a, const JointVec& q) {
    Pose p;
    p.ss = std::sin(q[1]);
    p.cs = std::cos(q[1]);
    p.s3 = std::sin(q[1] + q[2]);
    p.c3 = std::cos(q[1] + q[2]);
    p.se = std::sin(q[2]);
    p.ce = std::cos(q[2]);
    p.r2 = a.length[0] + a.com[1] * p.cs;
    p.r3 = a.length[0] + a.length[1] * p.cs + a.com[2] * p.c3;
    return p;
}

double rotor_inertia(const ArmModel& a) { return a.gear_ratio * a.gear_ratio * a.motor_jm; }
}  // namespace

JointMat mass_matrix(const ArmModel& a, const JointVec& q) {
    const Pose p = pose(a, q);
    const double m1 = a.mass[0], m2 = a.mass[1], m3 = a.mass[2];
    const double c1 = a.com[0], c2 = a.com[1], c3 = a.com[2], l2 = a.length[1];
    const double j = rotor_inertia(a);
    JointMat m = JointMat::Zero();
    m(0, 0) = m1 * c1 * c1 + m2 * p.r2 * p.r2 + m3 * p.r3 * p.r3 + j;
    m(1, 1) = m2 * c2 * c2 + m3 * (l2 * l2 + c3 * c3 + 2 * l2 * c3 * p.ce) + j;
    m(1, 2) = m(2, 1) = m3 * (c3 * c3 + l2 * c3 * p.ce);
    m(2, 2) = m3 * c3 * c3 + j;
    return m;
}

JointVec coriolis_torque(const ArmModel& a, const JointVec& q, const JointVec& qd) {
    // h_i = sum_jk Gamma_ijk qd_j qd_k with Gamma_ijk = (dM_ij/dq_k + dM_ik/dq_j
    // - dM_jk/dq_i) / 2.  M depends on sigma and eta only; the nonzero
    // derivatives are dM11/ds = -2 P, dM11/de = -2 Q, dM22/de = -2 B sin e,
    // dM23/de = -B sin e, with P, Q, B below.
    const Pose p = pose(a, q);
    const double m2 = a.mass[1], m3 = a.mass[2];
    const double c2 = a.com[1], c3 = a.com[2], l2 = a.length[1];
    const double P = m2 * c2 * p.r2 * p.ss + m3 * p.r3 * (l2 * p.ss + c3 * p.s3);
    const double Q = m3 * p.r3 * c3 * p.s3;
    const double B = m3 * l2 * c3;
    const double ad = qd[0], sd = qd[1], ed = qd[2];
    JointVec h;
    h[0] = -2.0 * ad * (P * sd + Q * ed);
    h[1] = P * ad * ad - B * p.se * ed * (2.0 * sd + ed);
    h[2] = Q * ad * ad + B * p.se * sd * sd;
    return h;
}

JointVec gravity_torque(const ArmModel& a, const JointVec& q) {
    const double g = a.gravity;
    const double m2 = a.mass[1], m3 = a.mass[2];
    const double c2 = a.com[1], c3 = a.com[2], l2 = a.length[1];
    const double cs = std::cos(q[1]), c3a = std::cos(q[1] + q[2]);
    return JointVec(0.0, g * (m2 * c2 * cs + m3 * (l2 * cs + c3 * c3a)), g * m3 * c3 * c3a);
}

double kinetic_energy(const ArmModel& a, const JointVec& q, const JointVec& qd) {
    return 0.5 * qd.dot(mass_matrix(a, q) * qd);
}

double potential_energy(const ArmModel& a, const JointVec& q) {
    const double z2 = a.com[1] * std::sin(q[1]);
    const double z3 = a.length[1] * std::sin(q[1]) + a.com[2] * std::sin(q[1] + q[2]);
    return a.gravity * (a.mass[1] * z2 + a.mass[2] * z3);
}

namespace eom {

Coeffs make_coeffs(const ArmModel& arm, DynamicsModel model, bool friction) {
    const bool thesis = model != DynamicsModel::kRigid;
    const double m1 = arm.mass[0], m2 = arm.mass[1], m3 = arm.mass[2];
    const double c1 = arm.com[0], c2 = arm.com[1], c3 = arm.com[2];
    const double l1 = arm.length[0], l2 = arm.length[1];
    // The thesis neglects the rotors (ch. 4.3); the rigid model adds N^2 Jm.
    const double j = thesis ? 0.0 : arm.gear_ratio * arm.gear_ratio * arm.motor_jm;
    Coeffs k;
    k.thesis = thesis;
    k.sd2 = model == DynamicsModel::kThesisSignFix ? -1.0 : 1.0;
    k.friction = friction;
    k.l1 = l1;
    k.l2 = l2;
    k.c2 = c2;
    k.c3 = c3;
    k.m2 = m2;
    k.m2c2 = m2 * c2;
    k.m3 = m3;
    k.m3l2 = m3 * l2;
    k.m3c3 = m3 * c3;
    k.i1 = m1 * c1 * c1 + j;
    k.a22 = m2 * c2 * c2 + m3 * (l2 * l2 + c3 * c3) + j;
    k.b = m3 * l2 * c3;
    k.d23 = thesis ? 0.0 : m3 * c3 * c3;
    k.m33 = m3 * c3 * c3 + j;
    k.g2 = arm.gravity * (m2 * c2 + m3 * l2);
    k.g3 = arm.gravity * m3 * c3;
    k.fk = arm.friction_kinetic;
    k.fs = arm.friction_static;
    k.nkm = arm.gear_ratio * arm.motor_km;
    k.ra_la = arm.motor_ra / arm.motor_la;
    k.kbn_la = arm.motor_kb * arm.gear_ratio / arm.motor_la;
    k.inv_la = 1.0 / arm.motor_la;
    k.vmax = arm.supply_v;
    return k;
}

}  // namespace eom

JointVec forward_dynamics(const ArmModel& a, DynamicsModel model, const JointVec& q,
                          const JointVec& qd, const JointVec& tau) {
    // The plant's own evaluator (equations_of_motion.hpp), in the thesis's
    // coordinates (alpha, sigma, E), E the absolute elevation of link 3, for
    // the thesis models: eqs. 4.10/4.27/4.35 over 4.36-4.38.  Its atan(Y/X)
    // (eq. 4.12) is the angle of the vector (X, Y) from joint 2 to m3; read
    // with one-argument atan the weight of link 3 would always pull sigma
    // down, even with m3 behind joint 2, and the hanging arm of the thesis's
    // own scenarios 1 and 3 (Figs. 4-20, 4-28) would not be a rest point.
    // With the four-quadrant angle, cos(theta) l_theta = X and the
    // sin(sigma - theta) l_theta, sin(theta - E) l_theta products reduce
    // exactly to c3 sin(sigma - E) and l2 sin(sigma - E).
    const eom::Coeffs k = eom::make_coeffs(a, model, false);
    const eom::Trig tr{std::sin(q[1]), std::cos(q[1]), std::sin(q[1] + q[2]), std::cos(q[1] + q[2])};
    eom::Drive drive{};
    for (int i = 0; i < 3; ++i) drive.tau0[i] = tau[i];
    const double cur[3] = {0, 0, 0}, fst[3] = {0, 0, 0};
    double xdd[3], di[3];
    if (k.thesis) {
        const double v[3] = {qd[0], qd[1], qd[1] + qd[2]};
        eom::evaluate<true, false, eom::Order::kFast>(k, tr, v, cur, drive, fst, 0u, xdd, di, nullptr);
        return JointVec(xdd[0], xdd[1], xdd[2] - xdd[1]);
    }
    const double v[3] = {qd[0], qd[1], qd[2]};
    eom::evaluate<false, false, eom::Order::kFast>(k, tr, v, cur, drive, fst, 0u, xdd, di, nullptr);
    return JointVec(xdd[0], xdd[1], xdd[2]);
}

double sliding_friction(const ArmModel& a, double v, double direction) {
    const double sgn = v > 0 ? 1.0 : v < 0 ? -1.0 : (direction > 0 ? 1.0 : direction < 0 ? -1.0 : 0.0);
    return a.friction_kinetic * v + a.friction_static * std::exp(-std::fabs(v)) * sgn;
}

}  // namespace armsim
