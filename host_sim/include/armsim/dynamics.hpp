/**
 * @file dynamics.hpp
 * @brief Equations of motion of the arm: the rigid-body model and the
 *        thesis's chapter-4 model (docs/arm_model.md section 3).
 *
 * Both are written in our joint coordinates q = (alpha, sigma, eta), eta
 * RELATIVE to link 2, and both take the joint torques tau (N m) that the
 * drives apply.  mass_matrix(), coriolis_torque() and gravity_torque() are
 * the readable reference (tests check them against point-mass physics).
 * forward_dynamics() and armsim::Plant, which adds friction, stiction and the
 * motors, share ONE evaluator of the equations (equations_of_motion.hpp);
 * the tests check it against this reference and against the thesis's
 * equations as printed.
 *
 * Rigid model (the default plant).  Lumped masses m_i at c_i along each link
 * plus the reflected rotor inertia J = N^2 Jm on every joint:
 *
 *     M(q) qdd + C(q, qd) qd + g(q) = tau - friction
 *
 *     M11 = m1 c1^2 + m2 r2^2 + m3 r3^2 + J,  r2 = l1 + c2 cos s,
 *                                             r3 = l1 + l2 cos s + c3 cos(s+e)
 *     M22 = m2 c2^2 + m3 (l2^2 + c3^2 + 2 l2 c3 cos e) + J
 *     M23 = m3 (c3^2 + l2 c3 cos e),  M33 = m3 c3^2 + J,  M12 = M13 = 0
 *     g2  = g (m2 c2 cos s + m3 (l2 cos s + c3 cos(s+e))),  g3 = g m3 c3 cos(s+e)
 *
 * and C from the Christoffel symbols of M, so that with no friction and no
 * input the energy kinetic_energy() + potential_energy() is conserved.
 *
 * Thesis model (eqs. 4.10, 4.27, 4.35 divided by 4.36, 4.37, 4.38).  The
 * thesis writes link 3 with its ABSOLUTE elevation E = sigma + eta; the
 * model is integrated in (alpha, sigma, E) and converted (eta = E - sigma).
 * It drops the inertial coupling M23 and parts of the Coriolis terms, two
 * of its centripetal terms on joint 3 lack the lever arm c3, and its
 * friction on joint 3 acts on dE/dt.  Kept, as written, only to reproduce
 * the thesis's chapter 4; it does not conserve energy.  atan in eqs. 4.12-
 * 4.35 is read as the four-quadrant angle of the vector from joint 2 to m3
 * (see dynamics.cpp for why).
 *
 * As printed, the thesis model does NOT reproduce the thesis's own scenario
 * 1 (the arm released horizontally runs away within 0.4 s instead of
 * settling hanging down) nor scenario 5 at 7 N m.  The cause is the sign of
 * the two terms in sigma-rate squared (4.24 in eq. 4.27 and 4.34 in eq.
 * 4.35): they use the centripetal force towards joint 2 where the inertial
 * reaction (centrifugal, away from it) belongs, which the rigid model's
 * Christoffel terms confirm.  DynamicsModel::kThesisSignFix is the printed
 * model with only those two signs flipped; it reproduces scenarios 1-7,
 * including scenario 5's runaway above about 7 N m (6.6 N m here).
 */
#pragma once

#include <string>

#include "armsim/arm_model.hpp"
#include "armsim/eigen_types.hpp"

namespace armsim {

/** Which equations of motion the plant integrates. */
enum class DynamicsModel {
    kRigid,   ///< physically consistent rigid-body model (default)
    kThesis,  ///< the thesis's chapter-4 equations, as printed
    kThesisSignFix,  ///< as printed but the two sigma-rate^2 terms sign-corrected
};

/** "rigid", "thesis" or "thesis_signfix" -> the model.
 *  @throws std::invalid_argument otherwise. */
DynamicsModel parse_dynamics_model(const std::string& name);

/** The model's name as parse_dynamics_model() accepts it. */
const char* dynamics_model_name(DynamicsModel m);

/** Rigid model mass matrix M(q) (kg m^2), reflected rotor inertia included. */
JointMat mass_matrix(const ArmModel& arm, const JointVec& q);

/** Rigid model Coriolis and centrifugal torques C(q, qd) qd (N m). */
JointVec coriolis_torque(const ArmModel& arm, const JointVec& q, const JointVec& qd);

/**
 * Gravity torques g(q) (N m): the torques that hold the arm still at q.
 * Both models agree on these (thesis eqs. 4.16, 4.28; holding torques
 * 4.44-4.46: 7.06 and 2.69 N m at sigma = eta = 0).
 */
JointVec gravity_torque(const ArmModel& arm, const JointVec& q);

/** Kinetic energy 1/2 qd' M(q) qd of the rigid model (J), rotors included. */
double kinetic_energy(const ArmModel& arm, const JointVec& q, const JointVec& qd);

/** Potential energy of the lumped masses (J), zero with the links horizontal. */
double potential_energy(const ArmModel& arm, const JointVec& q);

/**
 * Joint accelerations qdd (rad/s^2) of the chosen model WITHOUT friction,
 * in our coordinates (for the thesis model, d2eta/dt2 = d2E/dt2 - d2sigma/dt2).
 * The plant's own evaluator (eom::evaluate, the plant's fast order).
 */
JointVec forward_dynamics(const ArmModel& arm, DynamicsModel model, const JointVec& q,
                          const JointVec& qd, const JointVec& tau);

/**
 * Friction torque (N m) of a joint that is SLIDING at rate v (rad/s), thesis
 * eq. 4.4: kinetic b v plus static s exp(-|v|) against the motion.  At v = 0
 * the static part acts against `direction` (the sign of the net torque that
 * is breaking the joint free).  A joint at rest is not sliding: see Plant
 * for stiction (the friction then equals the net torque, up to s).
 */
double sliding_friction(const ArmModel& arm, double v, double direction);

}  // namespace armsim
