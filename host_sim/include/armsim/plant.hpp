/**
 * @file plant.hpp
 * @brief The simulated arm: dynamics + friction + DC servo drives + encoders,
 *        integrated with fixed-step RK4.  Used by the SIL plant node, the gain
 *        tuner and arm_plant_sim.
 *
 * Physics (docs/arm_model.md sections 3-5):
 *  - Equations of motion: DynamicsModel::kRigid (default) or kThesis, see
 *    dynamics.hpp.
 *  - Friction per joint: while a joint slides, kinetic b qd plus static
 *    s exp(-|qd|) against the motion (thesis eq. 4.4).  A joint at rest is
 *    STUCK: its friction is exactly the torque needed to keep it at rest
 *    (the net torque of every other term, inertial coupling included), and
 *    it stays stuck while that torque is at most s in magnitude (thesis
 *    eqs. 4.40-4.42: friction opposes the net torque and never exceeds it).
 *    A stuck joint breaks free when its holding torque exceeds s; a sliding
 *    joint whose rate passes through zero sticks if the holding torque is at
 *    most s.  Sticking removes the joint's velocity as a perfectly inelastic
 *    impulse (generalised momentum of the free joints conserved), so the
 *    friction never adds energy and a resting joint neither creeps nor
 *    chatters.  Stick/slip transitions are decided between substeps.
 *  - Servo drive per joint, voltage mode: La di/dt = V - Ra i - kb N qd_i with
 *    V clamped to +/-supply_v; joint torque N km i.  qd_i is the rate of the
 *    joint the motor drives (for joint 3 the elbow rate relative to link 2).
 *  - Torque mode: the joint is driven by an ideal torque source (the motor is
 *    bypassed, as in the thesis's ch. 4.2.5 scenarios): current and voltage
 *    read 0.  Drive modes can be mixed per joint.
 *  - The rigid model includes the reflected rotor inertia N^2 Jm on every
 *    joint in either mode; the thesis model neglects it (thesis ch. 4.3).
 *
 * Integration: classical RK4 on (q, qd, i) with substeps of at most
 * PlantOptions::substep_s (default 0.1 ms, well under the 2.9 ms electrical
 * time constant); a step(dt) is split into ceil(dt / substep_s) equal
 * substeps (PlantOptions::integrator = Integrator::kFixed, the default and
 * the reference).  Integrator::kLongStep covers several of those substeps
 * with one error-controlled RK4 step where no stick/slip transition is near
 * (about 3x faster; accuracy in docs/arm_model.md, "Integration").  The
 * command is held constant over a step (zero-order hold, as from a 1 kHz
 * controller).  Everything is deterministic: the same calls in
 * the same order give bit-identical states.  No heap allocation after
 * construction; a Plant is not thread-safe but separate Plants are
 * independent.
 *
 * Typical use (SIL, 1 kHz):
 * @code
 *   armsim::Plant plant(arm);                         // rigid, friction on
 *   plant.reset(q0);
 *   for (;;) {
 *       auto counts = plant.encoder_counts();         // -> firmware
 *       plant.step_voltage(volts_from_firmware, 1e-3);
 *   }
 * @endcode
 */
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "armsim/arm_model.hpp"
#include "armsim/dynamics.hpp"
#include "armsim/eigen_types.hpp"
#include "armsim/encoder.hpp"
#include "armsim/equations_of_motion.hpp"

namespace armsim {

/** How a joint is driven during a step. */
enum class Drive : std::uint8_t {
    kVoltage,  ///< command is the motor voltage (V), clamped to +/-supply_v
    kTorque,   ///< command is the joint torque (N m), motor bypassed
};
using DriveModes = std::array<Drive, 3>;

/**
 * How a Plant integrates.  Both are classical RK4 on the same equations; they
 * differ in the step length only.
 */
enum class Integrator : std::uint8_t {
    /// Every step(dt) in ceil(dt / substep_s) equal substeps: the reference.
    kFixed,
    /// Long steps: RK4 over several substeps at once, up to a whole step(dt),
    /// taken only where (a) an embedded third-order estimate puts the local
    /// error under LongStepTolerance, (b) no sliding joint's rate comes near
    /// zero and (c) no stuck joint's holding torque comes near the static
    /// friction within the step.  Elsewhere -- around every stick/slip
    /// transition -- the reference substep is taken, so transitions are
    /// decided on the same substep grid, by the same code, as kFixed.  The
    /// rigid model only: the thesis models always integrate as kFixed.
    /// docs/arm_model.md, "Integration", gives the accuracy measured against
    /// kFixed (bench_plant_accuracy).
    kLongStep,
};

/** "fixed" / "long": the name of an Integrator on command lines and in result files. */
const char* integrator_name(Integrator in);
/** The Integrator called @p name (integrator_name()); false, *out unchanged, if none is. */
bool parse_integrator(const std::string& name, Integrator* out);

/** Local error bounds of Integrator::kLongStep, per state component. */
struct LongStepTolerance {
    double angle_rad = 1e-7;   ///< 1/3800 of an encoder count
    double rate_rad_s = 1e-5;
    double current_a = 1e-4;
};

/** Construction options of a Plant. */
struct PlantOptions {
    DynamicsModel model = DynamicsModel::kRigid;
    bool friction = true;     ///< false: no friction at all (energy tests)
    double substep_s = 1e-4;  ///< largest RK4 step of kFixed (s), > 0; kLongStep's grid
    Integrator integrator = Integrator::kFixed;
    LongStepTolerance long_step_tol{};  ///< kLongStep only
    EncoderOptions encoder{}; ///< bias/noise/seed of encoder_counts()
};

/** The plant's state after the last step (SI units, radians). */
struct PlantState {
    double t = 0.0;                        ///< simulated time (s)
    JointVec q = JointVec::Zero();         ///< (alpha, sigma, eta); alpha is NOT wrapped
    JointVec qd = JointVec::Zero();        ///< joint rates (rad/s)
    JointVec current = JointVec::Zero();   ///< armature current (A); 0 in torque mode
    JointVec voltage = JointVec::Zero();   ///< applied voltage after the clamp (V); 0 in torque mode
    JointVec torque = JointVec::Zero();    ///< drive torque at the joint (N m): N km i, or the command,
                                           ///< plus any set_disturbance() torque
    std::array<bool, 3> stuck{};           ///< joint held at rest by static friction
};

/** The simulated arm.  See the file comment for the physics. */
class Plant {
public:
    /**
     * @throws std::runtime_error if the arm fails validate_arm_model() (the
     *         message names the field) or the thesis model is chosen with a
     *         link of zero m c^2; std::invalid_argument if substep_s <= 0.
     */
    explicit Plant(const ArmModel& arm, const PlantOptions& opt = PlantOptions{});

    /**
     * Restart at joint angles q0 (rad) and rates qd0 (rad/s), currents 0,
     * time t0, encoder noise from its seed.  With friction on, joints with
     * qd0 = 0 start stuck (they break free on the first step if the load
     * exceeds the static friction).
     */
    void reset(const JointVec& q0, const JointVec& qd0 = JointVec::Zero(), double t0 = 0.0);

    /** Advance dt seconds (> 0) with every joint voltage-driven (V). */
    void step_voltage(const JointVec& volts, double dt);

    /** Advance dt seconds (> 0) with every joint torque-driven (N m). */
    void step_torque(const JointVec& tau, double dt);

    /**
     * Advance dt seconds (> 0), joint i driven by command u[i] in mode
     * modes[i].  A joint switched to torque mode has its current set to 0.
     * @throws std::invalid_argument if dt <= 0 or u is not finite.
     */
    void step(const JointVec& u, const DriveModes& modes, double dt);

    /**
     * An external torque at each joint (N m, e.g. a push on the arm), added
     * to the drive torque from the next step on, in both drive modes, until
     * changed; reset() clears it.
     * @throws std::invalid_argument if a value is not finite.
     */
    void set_disturbance(const JointVec& tau_nm);

    /** State after the last step (or reset). */
    const PlantState& state() const { return state_; }

    /** Encoder counts of the current angles (the wire convention of
     *  docs/messages.md, see encoder.hpp); draws encoder noise if configured, hence non-const. */
    std::array<std::int32_t, 3> encoder_counts();

    /** Joint accelerations (rad/s^2) at the current state under the last
     *  command (friction and stiction included). */
    JointVec acceleration() const;

    /** Friction torque (N m) each joint feels now, acting against motion
     *  (for a stuck joint: the holding torque).  For the thesis model the
     *  third entry acts on the absolute link-3 angle, as in eq. 4.35. */
    JointVec friction_torque() const;

    /** Kinetic (rotors included) + potential energy of the rigid-body model
     *  at the current state (J).  Only the rigid model conserves it. */
    double mechanical_energy() const;

    /** RK4 steps integrated since reset() (with kLongStep a long step counts one). */
    std::uint64_t substeps() const { return substeps_; }

    const ArmModel& arm() const { return arm_; }
    const PlantOptions& options() const { return opt_; }

private:
    // Integrated state in the model's own coordinates: (alpha, sigma, eta)
    // for the rigid model, (alpha, sigma, sigma + eta) for the thesis model.
    struct Y {
        double x[3], xd[3], i[3];
    };
    struct Cmd : eom::Drive {
        double vgain[3]; // 1 for voltage joints, else 0
        double volt[3];  // clamped voltage, 0 for torque joints
    };
    // The general evaluation (eom::Order::kAsWritten) at y with the static
    // friction fs ex dir of the sliding joints (plant_stiction.cpp).
    static void eval(const eom::Coeffs& k, const eom::Trig& tr, const double ex[3], const Y& y,
                     const Cmd& c, unsigned stuck, const double dir[3], double xdd[3],
                     double di[3], double hold[3]);
    template <bool kThesis, bool kFriction>
    void substep_t(double h);
    template <bool kThesis, bool kFriction>
    void substep_free(double h);
    // One RK4 step of length h (several substeps) of the rigid model, taken
    // only if it passes the checks of Integrator::kLongStep; false (state
    // unchanged) otherwise.  *err_ratio: local error / tolerance, or -1 when
    // a stick/slip check refused the step.
    template <bool kFriction>
    bool long_step(double h, double* err_ratio);
    template <bool kFriction>
    void steps_long(long n, double h);
    void release_stuck_joints();
    void stick_crossing_joints(const double xd_before[3]);
    void sync_trig();
    void publish();
    void set_command(const JointVec& u, const DriveModes& modes);

    ArmModel arm_;
    PlantOptions opt_;
    eom::Coeffs k_{};
    Encoders enc_;
    Y y_{};
    eom::Trig trig_{};       // sin/cos at y_
    double ex_[3] = {1, 1, 1};  // exp(-|xd_i|) at y_
    Cmd cmd_{};
    double ext_[3] = {0.0, 0.0, 0.0};  // set_disturbance(), N m
    unsigned stuck_ = 0;     // bit i: coordinate i stuck
    double dir_[3] = {0, 0, 0};  // break-away direction of a joint at zero rate
    std::uint64_t substeps_ = 0;
    long long_m_ = 1;        // kLongStep: substeps the next long step tries to cover
    double t_ = 0.0;
    PlantState state_;
};

}  // namespace armsim
