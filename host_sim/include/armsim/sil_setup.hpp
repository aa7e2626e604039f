/**
 * @file sil_setup.hpp
 * @brief Everything a SIL run needs to know, independent of how it is run:
 *        the arm, the start pose, the obstacles (planner view and ground
 *        truth), timed obstacle events, the tracking settings, and the two
 *        seams to the simulation (PlantModel) and to the planner (PlanFn).
 *
 * sil_setup_from_scenario() (sil_scenario.hpp) builds one from a scenario
 * file; tests may build one by hand.
 */
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "armsim/arm_model.hpp"
#include "armsim/collision_check.hpp"
#include "armsim/eigen_types.hpp"
#include "armsim/obstacles.hpp"
#include "armsim/plant.hpp"
#include "armsim/planner.hpp"

namespace armsim::sil {

/** Reference shaping, the plan_t SHAPING_* values. */
enum class Shaping : int8_t { kLowpass = 0, kLinear = 1, kStep = 2 };

/**
 * A change of the world or of the task at a simulated time (the scenario's
 * "sil.events"): shapes appear, shapes disappear, or the goal moves.  Each
 * one makes the planner re-plan from the arm's measured pose.
 */
struct SilEvent {
    double t_s = 0.0;          ///< sim time (s) at which it happens, >= 0
    ObstacleSet add;           ///< added to both the planner's view and the truth
    ObstacleSet remove;        ///< taken out of both (shapes present in both views)
    bool set_goal = false;     ///< the goal becomes `goal` (a plan_request_t to the planner)
    Endpoint goal;
    std::string description;   ///< for people, e.g. "add_sphere r=0.1 at (0.4, 0, 0.3)"
};

/** A torque on the joints from outside (the scenario's "torque_pulse"
 *  events): the plant feels it for [t_s, t_s + duration_s). */
struct TorquePulse {
    double t_s = 0.0;                      ///< sim time it starts (s), >= 0
    double duration_s = 0.0;               ///< > 0
    JointVec torque_nm = JointVec::Zero(); ///< per joint (N m), added to the motor torque
};

/** A run's inputs. Angles in rad, lengths in m, times in s of simulated time. */
struct SilSetup {
    std::string name;                 ///< scenario name (run directory name)
    std::string file;                 ///< scenario file path ("" if built in code)
    std::string file_text;            ///< exact bytes of the scenario file (copied to the run dir)
    ArmModel arm;
    JointVec start = JointVec::Zero();  ///< initial joint angles of the plant (rad)
    Endpoint goal;                    ///< the scenario's goal (events may move it)
    ObstacleSet planner_obstacles;    ///< what the planner is told (may be LIDAR points)
    ObstacleSet truth_obstacles;      ///< the real world, for the independent checker
    std::vector<SilEvent> events;     ///< sorted by t_s

    double tolerance_rad = 2.0 * kRadPerDeg;   ///< waypoint switch tolerance
    /// Tube half-width per joint (rad) that every plan carries: the joint
    /// margin the planner certified (SafetyMargin::joint_rad(), e_ss + e_s).
    JointVec tube_rad = JointVec::Constant(2.0 * kRadPerDeg);
    std::vector<TorquePulse> disturbances;     ///< sorted by t_s
    Shaping shaping = Shaping::kLowpass;
    JointVec max_velocity = JointVec::Constant(1.0);   ///< rad/s (linear shaping)
    JointVec max_accel = JointVec::Constant(2.0);      ///< rad/s^2 (linear shaping)
    double timeout_s = 60.0;          ///< sim time after which the run fails
    int64_t tick_us = 1000;           ///< control period (us), 1 kHz default
    /// Largest RK4 substep of the plant (s).  0.1 ms (the plant's default) is
    /// 1/29 of the motors' electrical time constant; batch campaigns may
    /// choose 0.2 ms for twice the speed (docs/runs.md, "Speed").
    double plant_substep_s = 1e-4;
    /// The smallest substep accepted (1 us: 1000 RK4 substeps per 1 ms tick);
    /// below it a run takes hours for no accuracy gained.
    static constexpr double kMinPlantSubstepS = 1e-6;
    /// How the plant integrates: the fixed substep (the reference, default)
    /// or long steps on the same substep grid (plant.hpp, Integrator).
    Integrator plant_integrator = Integrator::kFixed;
    uint64_t seed = 1;                ///< seeds every RNG of the run

    /// Independent checker settings (required clearance 0: "collision" means
    /// touching or entering an obstacle, or link 3 touching link 1 / the base column).
    ArmCheckOptions check;

    double tick_s() const { return static_cast<double>(tick_us) * 1e-6; }
};

/**
 * The simulated arm as the plant node drives it: voltages in for one control
 * tick, encoder counts out.  Implementations must be deterministic.
 */
class PlantModel {
public:
    virtual ~PlantModel() = default;
    /** Advance one control tick of `dt` seconds holding motor voltages `volts` (V). */
    virtual void step(const JointVec& volts, double dt) = 0;
    /** Encoder counts now, in the sensor_t convention (alpha wrapped to
     *  [-N/2, N/2)); non-const because a noisy encoder draws random numbers. */
    virtual std::array<int32_t, 3> encoder_counts() = 0;
    /** True joint angles now (rad), for the independent checker. */
    virtual JointVec q() const = 0;
    /** An external torque (N m per joint) felt from the next step() on, until
     *  changed (the disturbance events of a run). */
    virtual void set_disturbance(const JointVec& torque_nm) = 0;
};

/** Builds the plant for a run (the default uses armsim::Plant, sil_scenario.hpp). */
using PlantFactory = std::function<std::unique_ptr<PlantModel>(const SilSetup&)>;

/** What one planning call produced. */
struct PlanOutcome {
    int8_t status = 0;                 ///< plan_reply_t STATUS_*
    std::string message;               ///< reason, for people
    std::vector<JointVec> waypoints;   ///< rad, first = start (may be dropped), last = goal
    double map_time_ms = 0.0;
    double plan_time_ms = 0.0;
    int32_t expanded_nodes = 0;
    double path_length_rad = 0.0;
};

/** Plan from `start` (rad) to `goal` through `obstacles` (planner view). */
using PlanFn = std::function<PlanOutcome(const ObstacleSet& obstacles, const JointVec& start, const Endpoint& goal)>;

}  // namespace armsim::sil
