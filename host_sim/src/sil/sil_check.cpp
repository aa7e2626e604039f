#include "armsim/sil_check.hpp"

#include <limits>

#include "armsim/collision_check.hpp"
#include "armsim/sil_protocol.hpp"

namespace armsim::sil {

namespace {

// Obstacle events only ever add shapes, so stretch s of the run (from the
// tick of event s-1 to the tick of event s) sees the base set plus the shapes
// of events 0..s-1.
struct Stretch {
    size_t first, last;  // tick indices, inclusive
    ObstacleSet obs;
};

std::vector<Stretch> stretches(const SilSetup& setup, const RunRecord& rec) {
    std::vector<Stretch> out;
    if (rec.ticks.empty()) return out;
    ObstacleSet obs = setup.truth_obstacles;
    size_t first = 0;
    for (size_t k = 0; k <= rec.events.size(); ++k) {
        size_t last = rec.ticks.size() - 1;
        if (k < rec.events.size()) {
            const auto t = static_cast<size_t>(std::max<int64_t>(0, rec.events[k].tick));
            // The step into the event tick still happens among the old
            // shapes; the event tick itself is checked against both sets.
            last = std::min(last, t);
        }
        if (last >= first) out.push_back(Stretch{first, last, obs});
        if (k < rec.events.size() && k < setup.events.size()) {
            append_obstacles(obs, setup.events[k].add);
            first = std::min(rec.ticks.size() - 1, last);
        }
    }
    return out;
}

}  // namespace

ObstacleSet truth_at_tick(const SilSetup& setup, const RunRecord& rec, int64_t tick) {
    ObstacleSet obs = setup.truth_obstacles;
    for (size_t k = 0; k < rec.events.size() && k < setup.events.size(); ++k) {
        if (rec.events[k].tick <= tick) append_obstacles(obs, setup.events[k].add);
    }
    return obs;
}

MotionCheck check_executed_motion(const SilSetup& setup, const RunRecord& rec) {
    MotionCheck mc;
    mc.min_clearance_m = std::numeric_limits<double>::infinity();
    for (const auto& st : stretches(setup, rec)) {
        std::vector<JointVec> q;
        q.reserve(st.last - st.first + 1);
        for (size_t i = st.first; i <= st.last; ++i) q.push_back(rec.ticks[i].q_true);
        const ArmChecker checker(setup.arm, st.obs, setup.check);
        const PathCheck pc = checker.check_trajectory(q);
        mc.collision = mc.collision || pc.collision;
        if (pc.min_clearance_m < mc.min_clearance_m) {
            mc.min_clearance_m = pc.min_clearance_m;
            mc.tick_at_min = static_cast<int64_t>(st.first + pc.index_at_min);
        }
    }
    return mc;
}

std::vector<double> clearance_per_tick(const SilSetup& setup, const RunRecord& rec) {
    std::vector<double> c(rec.ticks.size(), std::numeric_limits<double>::infinity());
    for (const auto& st : stretches(setup, rec)) {
        const ArmChecker checker(setup.arm, st.obs, setup.check);
        for (size_t i = st.first; i <= st.last; ++i) {
            c[i] = checker.clearance(rec.ticks[i].q_true).obstacle_m;
        }
    }
    return c;
}

}  // namespace armsim::sil
