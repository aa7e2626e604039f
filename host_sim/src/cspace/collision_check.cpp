// The independent checker.  It shares nothing with the planner's map except
// forward kinematics and the exact distance primitives, so a bug in the map's
// cell certification cannot hide itself from the tests.
#include "armsim/collision_check.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include "armsim/geometry.hpp"
#include "armsim/kinematics.hpp"

namespace armsim {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Box bounds_of(const Vec3& p) { return {p, p}; }
Box bounds_of(const Triangle& t) {
    return {t.a.cwiseMin(t.b).cwiseMin(t.c), t.a.cwiseMax(t.b).cwiseMax(t.c)};
}
Vec3 centre_of(const Vec3& p) { return p; }
Vec3 centre_of(const Triangle& t) { return (t.a + t.b + t.c) / 3.0; }

// The search runs on a monotone "key" of the distance: squared for points
// (no square root per point), the distance itself for triangles (whose
// exact distance already needs one).  Minima of a monotone key are minima of
// the distance, so the result is bit-identical to a brute-force loop.
struct PointKey {
    static double prim(const Vec3& a, const Vec3& b, const Vec3& p) {
        return (p - closest_point_on_segment(a, b, p)).squaredNorm();
    }
    static double box(const Vec3& a, const Vec3& b, const Box& bx) { return segment_box_distance_squared(a, b, bx); }
    static double from_gap_sq(double g2) { return g2; }
    static double from_dist(double d) { return d * d; }
    static double to_dist(double k) { return std::sqrt(k); }
};
struct TriangleKey {
    static double prim(const Vec3& a, const Vec3& b, const Triangle& t) { return segment_triangle_distance(a, b, t); }
    static double box(const Vec3& a, const Vec3& b, const Box& bx) { return segment_box_distance(a, b, bx); }
    static double from_gap_sq(double g2) { return std::sqrt(g2); }
    static double from_dist(double d) { return d; }
    static double to_dist(double k) { return k; }
};

// Bounding-volume hierarchy (median split on the longest centroid axis).
// Pruning compares the exact segment-to-node-box distance with the best
// distance found so far; a node is skipped only when nothing inside it can
// be closer, so the result equals the brute-force minimum.  A cheap test of
// the gap between the segment's own bounding box and the node's (a weaker
// lower bound) comes first and settles most far nodes.
template <class Prim, class Key>
class Bvh {
public:
    void build(std::vector<Prim> prims) {
        prims_ = std::move(prims);
        nodes_.clear();
        if (prims_.empty()) return;
        nodes_.reserve(2 * prims_.size() / kLeaf + 2);
        build_node(0, prims_.size());
    }

    // min(best, distance from segment [a, b] to the nearest primitive)
    double min_distance(const Vec3& a, const Vec3& b, double best) const {
        if (nodes_.empty() || best < 0.0) return best;  // primitives are never closer than 0
        const Box seg{a.cwiseMin(b), a.cwiseMax(b)};
        double best_key = Key::from_dist(best);
        auto lower_bound = [&](const Box& bx) {
            const double g2 = (bx.lo - seg.hi).cwiseMax(seg.lo - bx.hi).cwiseMax(0.0).squaredNorm();
            const double cheap = Key::from_gap_sq(g2);
            return cheap >= best_key ? cheap : Key::box(a, b, bx);
        };
        struct Item {
            uint32_t node;
            double lb;
        };
        Item stack[64];
        int top = 0;
        stack[top++] = {0, lower_bound(nodes_[0].box)};
        while (top > 0) {
            const Item it = stack[--top];
            if (it.lb >= best_key) continue;
            const Node& n = nodes_[it.node];
            if (n.count > 0) {
                for (uint32_t i = n.begin; i < n.begin + n.count; ++i) {
                    best_key = std::min(best_key, Key::prim(a, b, prims_[i]));
                }
                continue;
            }
            const double ll = lower_bound(nodes_[n.left].box);
            const double lr = lower_bound(nodes_[n.right].box);
            // Push the farther child first so the nearer one is explored
            // first and tightens the bound before the other is tested.
            if (ll <= lr) {
                if (lr < best_key) stack[top++] = {n.right, lr};
                if (ll < best_key) stack[top++] = {n.left, ll};
            } else {
                if (ll < best_key) stack[top++] = {n.left, ll};
                if (lr < best_key) stack[top++] = {n.right, lr};
            }
        }
        return std::min(best, Key::to_dist(best_key));
    }

private:
    static constexpr size_t kLeaf = 8;
    struct Node {
        Box box;
        uint32_t begin = 0, count = 0;  // count > 0: leaf
        uint32_t left = 0, right = 0;
    };

    uint32_t build_node(size_t begin, size_t end) {
        const uint32_t id = static_cast<uint32_t>(nodes_.size());
        nodes_.emplace_back();
        Box box = bounds_of(prims_[begin]);
        Box cbox{centre_of(prims_[begin]), centre_of(prims_[begin])};
        for (size_t i = begin + 1; i < end; ++i) {
            const Box b = bounds_of(prims_[i]);
            box.lo = box.lo.cwiseMin(b.lo);
            box.hi = box.hi.cwiseMax(b.hi);
            const Vec3 c = centre_of(prims_[i]);
            cbox.lo = cbox.lo.cwiseMin(c);
            cbox.hi = cbox.hi.cwiseMax(c);
        }
        nodes_[id].box = box;
        int axis;
        const double extent = (cbox.hi - cbox.lo).maxCoeff(&axis);
        // Depth stays below 64 (the query stack) because every split halves
        // the range; identical centres cannot be split and become one leaf.
        if (end - begin <= kLeaf || !(extent > 0.0)) {
            nodes_[id].begin = static_cast<uint32_t>(begin);
            nodes_[id].count = static_cast<uint32_t>(end - begin);
            return id;
        }
        const size_t mid = begin + (end - begin) / 2;
        std::nth_element(prims_.begin() + static_cast<std::ptrdiff_t>(begin),
                         prims_.begin() + static_cast<std::ptrdiff_t>(mid),
                         prims_.begin() + static_cast<std::ptrdiff_t>(end),
                         [axis](const Prim& x, const Prim& y) { return centre_of(x)[axis] < centre_of(y)[axis]; });
        const uint32_t l = build_node(begin, mid);
        const uint32_t r = build_node(mid, end);
        nodes_[id].left = l;
        nodes_[id].right = r;
        return id;
    }

    std::vector<Node> nodes_;
    std::vector<Prim> prims_;
};

void require(bool ok, const std::string& what, double v) {
    if (!ok) throw std::invalid_argument("ArmCheckOptions: " + what + ", got " + std::to_string(v));
}

// Lower bound of a B-Lipschitz margin on an interval of motion bound h whose
// ends have margins m0 and m1: the two cones m0 - B s and m1 - B (h - s)
// meet at (m0 + m1 - h) / 2 unless one end is already lower than that.
double interval_bound(double m0, double m1, double h) {
    if (std::fabs(m0 - m1) >= h) return std::min(m0, m1);
    return 0.5 * (m0 + m1 - h);
}

}  // namespace

struct ArmChecker::Impl {
    ArmModel arm;
    ArmCheckOptions opt;
    std::vector<Sphere> spheres;
    std::vector<Box> boxes;
    Bvh<Triangle, TriangleKey> triangles;
    Bvh<Vec3, PointKey> points;
    Vec3 lever;  // metres of arm-point motion per radian of each joint

    double segment_obstacle_distance(const Vec3& a, const Vec3& b, double best) const {
        for (const Sphere& s : spheres) best = std::min(best, segment_sphere_distance(a, b, s));
        for (const Box& bx : boxes) best = std::min(best, segment_box_signed_distance(a, b, bx));
        best = triangles.min_distance(a, b, best);
        best = points.min_distance(a, b, best);
        return best;
    }

    Clearance clearance(const JointVec& q) const {
        if (!q.allFinite()) throw std::invalid_argument("ArmChecker: joint vector is not finite");
        const ArmPoints p = forward_kinematics(arm, q);
        const Vec3* ends[4] = {&p.p0, &p.p1, &p.p2, &p.pf};
        const double r = arm.link_radius;
        Clearance c{kInf, kInf, 0};
        double best_axis = kInf;
        for (int k = 0; k < 3; ++k) {
            const double d = segment_obstacle_distance(*ends[k], *ends[k + 1], best_axis);
            if (d < best_axis) {
                best_axis = d;
                c.link = k + 1;
            }
        }
        if (c.link != 0) c.obstacle_m = best_axis - r;
        if (opt.self_collision) {
            // Link 3 vs link 1 (non-adjacent); link 2 is excluded, see the header.
            c.self_m = segment_segment_distance(p.p2, p.pf, p.p0, p.p1) - 2.0 * r;
            if (opt.base_column_radius_m > 0.0) {
                const Vec3 foot = p.p0 - Vec3(0.0, 0.0, opt.base_column_height_m);
                c.self_m = std::min(c.self_m, segment_segment_distance(p.p2, p.pf, foot, p.p0) -
                                                  opt.base_column_radius_m - r);
            }
        }
        return c;
    }

    double margin(const Clearance& c) const {
        return std::min(c.obstacle_m - opt.required_clearance_m, c.self_m - opt.required_self_clearance_m);
    }

    double motion_bound(const JointVec& dq) const { return lever.dot(dq.cwiseAbs()); }

    // Accumulates one path check: every evaluated sample passes through eval().
    class Run {
    public:
        explicit Run(const Impl& im) : im_(im) {
            res_.collision = false;
            res_.min_clearance_m = kInf;
            res_.index_at_min = 0;
            res_.q_at_min = JointVec::Zero();
            res_.samples = 0;
            res_.margin_lower_bound_m = kInf;
            res_.violated_at_sample = false;
        }

        double eval(const JointVec& q, size_t index) {
            const Clearance c = im_.clearance(q);
            ++res_.samples;
            if (c.min_m() < res_.min_clearance_m || res_.samples == 1) {
                res_.min_clearance_m = c.min_m();
                res_.index_at_min = index;
                res_.q_at_min = JointVec(wrap_angle(q[0]), q[1], q[2]);
            }
            const double m = im_.margin(c);
            if (m < 0.0) res_.violated_at_sample = true;
            res_.margin_lower_bound_m = std::min(res_.margin_lower_bound_m, m);
            return m;
        }

        // Certify the straight motion qa -> qb (motion bound h), bisecting while
        // the bound is inconclusive.  Once a sample has violated, the answer is
        // known and further bisection would only tighten a reported bound.
        void interval(const JointVec& qa, const JointVec& qb, double ma, double mb, double h, size_t index) {
            const double lb = interval_bound(ma, mb, h);
            if (lb >= 0.0 || ma < 0.0 || mb < 0.0 || res_.violated_at_sample || h <= im_.opt.refine_motion_m) {
                res_.margin_lower_bound_m = std::min(res_.margin_lower_bound_m, lb);
                return;
            }
            const JointVec qm = 0.5 * (qa + qb);
            const double mm = eval(qm, index);
            interval(qa, qm, ma, mm, 0.5 * h, index);
            interval(qm, qb, mm, mb, 0.5 * h, index);
        }

        PathCheck finish() {
            res_.collision = res_.margin_lower_bound_m < 0.0;
            return res_;
        }

    private:
        const Impl& im_;
        PathCheck res_;
    };
};

namespace {

// Joint change from a to b with alpha taken the short way round.
JointVec short_way(const JointVec& a, const JointVec& b) {
    JointVec d = b - a;
    d[0] = wrap_angle(d[0]);
    return d;
}

void check_input(const std::vector<JointVec>& qs, const char* who) {
    if (qs.empty()) throw std::invalid_argument(std::string(who) + ": empty input");
    for (size_t i = 0; i < qs.size(); ++i) {
        if (!qs[i].allFinite()) {
            throw std::invalid_argument(std::string(who) + ": element " + std::to_string(i) + " is not finite");
        }
    }
}

}  // namespace

ArmChecker::ArmChecker(const ArmModel& arm, const ObstacleSet& obs, const ArmCheckOptions& opt)
    : impl_(std::make_unique<Impl>()) {
    require(std::isfinite(opt.required_clearance_m), "required_clearance_m must be finite", opt.required_clearance_m);
    require(std::isfinite(opt.required_self_clearance_m), "required_self_clearance_m must be finite",
            opt.required_self_clearance_m);
    require(std::isfinite(opt.base_column_radius_m) && opt.base_column_radius_m >= 0.0,
            "base_column_radius_m must be >= 0", opt.base_column_radius_m);
    require(std::isfinite(opt.base_column_height_m) && opt.base_column_height_m >= 0.0,
            "base_column_height_m must be >= 0", opt.base_column_height_m);
    require(std::isfinite(opt.max_sample_motion_m) && opt.max_sample_motion_m > 0.0,
            "max_sample_motion_m must be > 0", opt.max_sample_motion_m);
    require(std::isfinite(opt.refine_motion_m) && opt.refine_motion_m > 0.0, "refine_motion_m must be > 0",
            opt.refine_motion_m);
    Impl& im = *impl_;
    im.arm = arm;
    im.opt = opt;
    im.spheres = obs.spheres;
    im.boxes = obs.boxes;
    std::vector<Triangle> tris;
    for (const Mesh& m : obs.meshes) tris.insert(tris.end(), m.triangles.begin(), m.triangles.end());
    im.triangles.build(std::move(tris));
    im.points.build(obs.points);
    // Lever arm of each joint over any arm point (docs/arm_model.md section 7):
    // alpha turns everything about the base axis, at most l1 + l2 + l3 away;
    // sigma turns links 2 and 3 about joint 2; eta turns link 3 about joint 3.
    const JointVec l = arm.length.cwiseAbs();
    im.lever = Vec3(l[0] + l[1] + l[2], l[1] + l[2], l[2]);
}

ArmChecker::~ArmChecker() = default;
ArmChecker::ArmChecker(ArmChecker&&) noexcept = default;
ArmChecker& ArmChecker::operator=(ArmChecker&&) noexcept = default;

Clearance ArmChecker::clearance(const JointVec& q) const { return impl_->clearance(q); }

double ArmChecker::motion_bound(const JointVec& dq) const { return impl_->motion_bound(dq); }

const ArmCheckOptions& ArmChecker::options() const { return impl_->opt; }

PathCheck ArmChecker::check_joint_path(const std::vector<JointVec>& path, double max_step_rad) const {
    check_input(path, "check_joint_path");
    if (!(std::isfinite(max_step_rad) && max_step_rad > 0.0)) {
        throw std::invalid_argument("check_joint_path: max_step_rad must be finite and > 0, got " +
                                    std::to_string(max_step_rad));
    }
    const Impl& im = *impl_;
    Impl::Run run(im);
    double m_prev = run.eval(path[0], 0);
    for (size_t i = 0; i + 1 < path.size(); ++i) {
        const JointVec q0 = path[i];
        const JointVec dq = short_way(q0, path[i + 1]);
        const double total = im.motion_bound(dq);
        const double n_step = std::ceil(dq.cwiseAbs().maxCoeff() / max_step_rad);
        const double n_move = std::ceil(total / im.opt.max_sample_motion_m);
        const long n = std::max(1L, static_cast<long>(std::max(n_step, n_move)));
        const double h = total / static_cast<double>(n);
        JointVec q_prev = q0;
        for (long k = 1; k <= n; ++k) {
            // The last sample is q0 + dq, not path[i + 1]: they differ by 2 pi
            // in alpha when the short way crosses +-180 deg, which is the same pose.
            const JointVec qk = q0 + (static_cast<double>(k) / static_cast<double>(n)) * dq;
            const double mk = run.eval(qk, k == n ? i + 1 : i);
            run.interval(q_prev, qk, m_prev, mk, h, i);
            q_prev = qk;
            m_prev = mk;
        }
    }
    return run.finish();
}

PathCheck ArmChecker::check_trajectory(const std::vector<JointVec>& samples) const {
    check_input(samples, "check_trajectory");
    const Impl& im = *impl_;
    Impl::Run run(im);
    double m_prev = run.eval(samples[0], 0);
    for (size_t i = 0; i + 1 < samples.size(); ++i) {
        const JointVec dq = short_way(samples[i], samples[i + 1]);
        const JointVec q1 = samples[i] + dq;
        const double m1 = run.eval(q1, i + 1);
        run.interval(samples[i], q1, m_prev, m1, im.motion_bound(dq), i);
        m_prev = m1;
    }
    return run.finish();
}

Clearance arm_clearance(const ArmModel& arm, const ObstacleSet& obs, const JointVec& q, const ArmCheckOptions& opt) {
    return ArmChecker(arm, obs, opt).clearance(q);
}

PathCheck check_joint_path(const ArmModel& arm, const ObstacleSet& obs, const std::vector<JointVec>& path,
                           double max_step_rad, const ArmCheckOptions& opt) {
    return ArmChecker(arm, obs, opt).check_joint_path(path, max_step_rad);
}

PathCheck check_trajectory(const ArmModel& arm, const ObstacleSet& obs, const std::vector<JointVec>& samples,
                           const ArmCheckOptions& opt) {
    return ArmChecker(arm, obs, opt).check_trajectory(samples);
}

}  // namespace armsim
