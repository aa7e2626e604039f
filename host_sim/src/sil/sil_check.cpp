#include "armsim/sil_check.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "armsim/collision_check.hpp"
#include "armsim/sil_protocol.hpp"

namespace armsim::sil {

namespace {

// Stretch s of the run (from the tick of event s-1 to the tick of event s)
// sees the base set changed by events 0..s-1 (shapes added and removed).
struct Stretch {
    size_t first, last;  // tick indices, inclusive
    ObstacleSet obs;
};

void apply_event(ObstacleSet& obs, const SilEvent& ev) {
    append_obstacles(obs, ev.add);
    remove_obstacles(obs, ev.remove);  // present: sil_setup_from_scenario checked it
}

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
            apply_event(obs, setup.events[k]);
            first = std::min(rec.ticks.size() - 1, last);
        }
    }
    return out;
}

}  // namespace

namespace {

double wrap_pi(double a) { return std::remainder(a, 2.0 * kPi); }

// max_j |w_j - s v_j| / t_j and the deviations at s.
double tube_norm(const JointVec& w, const JointVec& v, const JointVec& t, double s, JointVec* dev) {
    double r = 0.0;
    for (int j = 0; j < 3; ++j) {
        const double d = w[j] - s * v[j];
        if (dev) (*dev)[j] = d;
        r = std::max(r, std::fabs(d) / t[j]);
    }
    return r;
}

}  // namespace

TubePoint nearest_in_tube_norm(const JointVec& p, const std::vector<JointVec>& poly, const JointVec& tube) {
    TubePoint best;
    best.ratio = std::numeric_limits<double>::infinity();
    const size_t segments = poly.size() > 1 ? poly.size() - 1 : 1;
    for (size_t k = 0; k < segments; ++k) {
        const JointVec& a = poly[k];
        const JointVec& b = poly[std::min(k + 1, poly.size() - 1)];
        JointVec v = b - a, w = p - a;
        v[0] = wrap_pi(v[0]);
        w[0] = wrap_pi(w[0]);
        // Candidates: the ends, each joint's zero crossing, and every crossing
        // of +-(w_j - s v_j)/t_j with +-(w_i - s v_i)/t_i.
        double cand[2 + 3 + 6];
        int n = 0;
        cand[n++] = 0.0;
        cand[n++] = 1.0;
        for (int j = 0; j < 3; ++j) {
            if (v[j] != 0.0) cand[n++] = w[j] / v[j];
        }
        for (int i = 0; i < 3; ++i) {
            for (int j = i + 1; j < 3; ++j) {
                for (const double sg : {1.0, -1.0}) {
                    const double den = v[i] / tube[i] - sg * v[j] / tube[j];
                    if (den != 0.0) cand[n++] = (w[i] / tube[i] - sg * w[j] / tube[j]) / den;
                }
            }
        }
        for (int c = 0; c < n; ++c) {
            const double s = std::clamp(cand[c], 0.0, 1.0);
            const double r = tube_norm(w, v, tube, s, nullptr);
            if (r < best.ratio) {
                best.ratio = r;
                tube_norm(w, v, tube, s, &best.dev);
            }
        }
    }
    return best;
}

TubeCheck check_tube(const SilSetup& setup, const RunRecord& rec) {
    TubeCheck tc;
    tc.per_tick.resize(rec.ticks.size());
    std::vector<JointVec> poly;
    int in_force = -1;
    size_t next = 0;
    for (size_t i = 0; i < rec.ticks.size(); ++i) {
        while (next < rec.plans.size() && rec.plans[next].first_tick <= static_cast<int64_t>(i)) ++next;
        const int k = static_cast<int>(next) - 1;
        if (k < 0) continue;
        if (k != in_force) {
            in_force = k;
            const PlanLog& pl = rec.plans[static_cast<size_t>(k)];
            poly.assign(1, pl.start);
            poly.insert(poly.end(), pl.waypoints.begin(), pl.waypoints.end());
        }
        const TubePoint tp = nearest_in_tube_norm(rec.ticks[i].q_true, poly, setup.tube_rad);
        tc.per_tick[i] = tp;
        tc.max_ratio = std::max(tc.max_ratio, tp.ratio);
        if (tp.ratio > 1.0) ++tc.breach_ticks;
        tc.max_dev_rad = tc.max_dev_rad.cwiseMax(tp.dev.cwiseAbs());
    }
    return tc;
}

ObstacleSet truth_at_tick(const SilSetup& setup, const RunRecord& rec, int64_t tick) {
    ObstacleSet obs = setup.truth_obstacles;
    for (size_t k = 0; k < rec.events.size() && k < setup.events.size(); ++k) {
        if (rec.events[k].tick <= tick) apply_event(obs, setup.events[k]);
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
