/**
 * @file planner.hpp
 * @brief The whole planning pipeline of thesis ch. 6-7: obstacles -> C-space
 *        map -> graph search -> certified waypoint list.
 *
 * Typical use (what arm_plan and the SIL runner do):
 * @code
 *   armsim::Scenario sc = armsim::load_scenario("host_sim/scenarios/ch8_1_one_sphere.json");
 *   armsim::Planner planner(sc.planning_arm, sc.obstacles, armsim::planner_config(sc));  // builds the map
 *   armsim::PlanResult r = planner.plan(sc.start, sc.goal);
 *   if (r.status == armsim::PlanStatus::kSolved) use(r.waypoints);  // rad, start first, goal last
 * @endcode
 * After an obstacle event, build a new Planner with the new ObstacleSet and
 * plan from the current configuration (Endpoint::joints(q)).
 *
 * Guarantee (certified map): every configuration within the joint-space
 * margin (e_ss + e_s, per joint) of any point of the polyline through
 * r.waypoints -- consecutive waypoints joined by straight joint-space
 * segments, alpha the short way -- keeps every link capsule more than the
 * metric margin (e_l + r_theta) from every obstacle, and free of the
 * self-collisions of ClearanceCertifier.
 */
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "armsim/arm_model.hpp"
#include "armsim/cspace_map.hpp"
#include "armsim/eigen_types.hpp"
#include "armsim/graph_search.hpp"
#include "armsim/obstacles.hpp"

namespace armsim {

/** A start or goal: joint angles, or an end-effector position (thesis 6.1.5). */
struct Endpoint {
    bool is_position = false;
    JointVec q{0, 0, 0};  ///< rad, when !is_position
    Vec3 p{0, 0, 0};      ///< m, world frame, when is_position

    static Endpoint joints(const JointVec& q_rad) {
        Endpoint e;
        e.q = q_rad;
        return e;
    }
    static Endpoint position(const Vec3& p_m) {
        Endpoint e;
        e.is_position = true;
        e.p = p_m;
        return e;
    }
};

/** Everything the pipeline needs besides the arm and the obstacles. */
struct PlannerConfig {
    double spacing_deg = 2.0;                    ///< grid spacing
    PlannerKind planner = PlannerKind::kDijkstra;
    MapMethod method = MapMethod::kCertified;
    /// Certified method only: certify nodes when the search first reaches
    /// them (LazyCSpaceMap) instead of building the whole map first.  The
    /// same statuses, costs and paths (tests/host_sim/test_lazy_map).
    bool lazy_map = false;
    ClearanceSpec clearance;                     ///< link radius, margin, self-collision
    JointVec weights{1, 1, 1};                   ///< per-joint step-cost weights
    bool shortcut = true;                        ///< certified straight-segment shortcuts
    SearchLimits limits;                         ///< timeout / expansion cap of the search
    int threads = 2;                             ///< map build threads
    bool progress = false;                       ///< map progress on stderr
    double lidar_spacing_m = 0.003;              ///< method 2: surface sample spacing for shapes
    uint64_t seed = 1;                           ///< method 2: LIDAR sampling seed
};

/** Result of Planner::plan. */
struct PlanResult {
    PlanStatus status = PlanStatus::kNoPath;
    std::string detail;                 ///< one line for people: why, which solution
    JointVec start_q{0, 0, 0};          ///< resolved start (rad)
    JointVec goal_q{0, 0, 0};           ///< resolved goal (rad)
    std::vector<JointVec> grid_path;    ///< start, grid nodes, goal (rad)
    std::vector<JointVec> waypoints;    ///< merged + shortcut, start first, goal last (rad, alpha in [-pi, pi))
    double grid_cost_rad = 0;           ///< search cost of the node path (weighted rad)
    double path_length_rad = 0;         ///< weighted joint-space length of the waypoint polyline
    uint64_t expanded = 0;              ///< search expansions (all tries)
    size_t search_bytes = 0;            ///< per-node search state of the successful try
    size_t certified_nodes = 0;         ///< lazy map: nodes decided so far (all plans of this Planner)
    double plan_s = 0;                  ///< wall time of plan() (endpoints, search, waypoints)
};

/** Builds the map once (constructor), then plans any number of queries. */
class Planner {
public:
    /**
     * Builds the C-space map (with cfg.lazy_map: prepares the lazy map, which
     * certifies during the searches).  @throws std::invalid_argument on a
     * bad spacing.  plan() on one Planner is not to be called from two
     * threads at once when the map is lazy.
     */
    Planner(const ArmModel& arm, const ObstacleSet& obs, const PlannerConfig& cfg);

    /**
     * Re-planning after the obstacles changed: the planner for `now` with the
     * arm and configuration of `before`.  With a lazy certified map the new
     * map takes over every answer of before's that the shapes added or
     * removed cannot affect (LazyCSpaceMap's incremental constructor: exact,
     * so every plan equals a fresh Planner's); otherwise it is a fresh
     * Planner.  `before` is left unusable.
     */
    Planner(Planner&& before, const ObstacleSet& now);

    /**
     * Plan from start to goal.  A position endpoint becomes all its IK
     * solutions; the ones that are certified free are paired, nearest pair
     * first (weighted joint distance), and the first pair that connects is
     * used.  Each endpoint joins the grid through a certified straight segment
     * to a nearby free node.
     */
    PlanResult plan(const Endpoint& start, const Endpoint& goal) const { return plan(start, goal, cfg_.planner); }

    /** As plan(start, goal), with another search algorithm on the same map. */
    PlanResult plan(const Endpoint& start, const Endpoint& goal, PlannerKind kind) const;

    /** The full map (with a lazy map: built now, on the first call, for pictures). */
    const CSpaceMap& map() const;
    /** The full map's build, or the lazy map's counts so far (build_s = 0, free_nodes = free among the decided). */
    MapStats map_stats() const;
    const ClearanceCertifier& certifier() const { return *cert_; }
    const PlannerConfig& config() const { return cfg_; }

private:
    bool endpoint_free(const JointVec& q) const;
    bool connect(const JointVec& q, size_t* node) const;
    bool node_free(int ia, int is, int ie) const;
    /**
     * Why q is refused, for people: whether the pose itself is blocked (by
     * the independent checker: which link, which obstacle by type and
     * index, or self-collision) or only its margin tube, and then which
     * certificate fails (link 1, link 2, link 3, link 3 against link 1 or
     * the base column).
     */
    std::string why_blocked(const JointVec& q) const;
    const JointGrid& grid() const;
    std::vector<JointVec> make_waypoints(const std::vector<JointVec>& poly) const;

    ArmModel arm_;
    PlannerConfig cfg_;
    std::unique_ptr<ClearanceCertifier> cert_;
    ObstacleSet obs_;
    mutable CSpaceMap map_;
    mutable MapStats stats_;
    mutable bool map_built_ = false;
    mutable std::unique_ptr<LazyCSpaceMap> lazy_;
};

/**
 * The shapes in which two obstacle sets differ (those of `a` not in `b` and
 * those of `b` not in `a`, exact equality, counted with multiplicity).
 */
ObstacleSet obstacle_difference(const ObstacleSet& a, const ObstacleSet& b);

/** Weighted joint-space distance, alpha the short way. */
double joint_distance(const JointVec& a, const JointVec& b, const JointVec& w);

/**
 * Write waypoints (rad in, degrees out) as CSV "index,alpha_deg,sigma_deg,eta_deg"
 * to `path`, atomically (temporary file + rename).  @throws std::runtime_error.
 */
void write_waypoints_csv(const std::string& path, const std::vector<JointVec>& waypoints);

/**
 * Write the plan as JSON {"scenario", "status", "planner", "map_method",
 * "spacing_deg", "path_length_rad", "waypoints_deg": [[a, s, e], ...]},
 * atomically.  @throws std::runtime_error.
 */
void write_waypoints_json(const std::string& path, const std::string& scenario_name,
                          const PlannerConfig& cfg, const PlanResult& r);

}  // namespace armsim
