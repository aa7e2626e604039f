#include "armsim/kinematics.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace armsim {

namespace {
constexpr double kTwoPi = 2.0 * kPi;

// Distance² tolerance on the reach limits: a point computed by FK of a fully
// stretched (or folded) arm can land a few ulp outside |cos eta| <= 1.
constexpr double kReachSlack = 1e-12;

// Two solutions closer than this (rad, per joint) are the same solution: at
// the stretched arm rounding leaves eta = +-1e-8 for what is one pose.
constexpr double kSameSolution = 1e-6;

bool in_range(double v, double lo, double hi) { return v >= lo && v <= hi; }

bool same_config(const JointVec& a, const JointVec& b) {
    return std::fabs(wrap_angle(a[0] - b[0])) < kSameSolution &&
           std::fabs(wrap_angle(a[1] - b[1])) < kSameSolution &&
           std::fabs(wrap_angle(a[2] - b[2])) < kSameSolution;
}
}  // namespace

double wrap_angle(double a) {
    double w = a - kTwoPi * std::floor((a + kPi) / kTwoPi);
    // floor() can leave w == pi (or a hair below -pi) by rounding.
    if (w >= kPi) w -= kTwoPi;
    if (w < -kPi) w += kTwoPi;
    return w;
}

ArmPoints forward_kinematics(const ArmModel& arm, const JointVec& q) {
    const double ca = std::cos(q[0]), sa = std::sin(q[0]);
    const double cs = std::cos(q[1]), ss = std::sin(q[1]);
    const double cse = std::cos(q[1] + q[2]), sse = std::sin(q[1] + q[2]);
    const Vec3 u(ca, sa, 0.0);
    const Vec3 ez(0.0, 0.0, 1.0);
    ArmPoints p;
    p.p0 = arm.base;
    p.p1 = p.p0 + arm.length[0] * u;
    p.p2 = p.p1 + arm.length[1] * (cs * u + ss * ez);
    p.pf = p.p2 + arm.length[2] * (cse * u + sse * ez);
    return p;
}

Vec3 point_on_link(const ArmModel& arm, const JointVec& q, int link, double s) {
    const ArmPoints p = forward_kinematics(arm, q);
    switch (link) {
        case 1: return p.p0 + s * (p.p1 - p.p0);
        case 2: return p.p1 + s * (p.p2 - p.p1);
        case 3: return p.p2 + s * (p.pf - p.p2);
        default:
            throw std::invalid_argument("point_on_link: link must be 1, 2 or 3, got " +
                                        std::to_string(link));
    }
}

std::vector<JointVec> inverse_kinematics(const ArmModel& arm, const Vec3& p) {
    std::vector<JointVec> out;
    const double l1 = arm.length[0], l2 = arm.length[1], l3 = arm.length[2];
    const Vec3 d = p - arm.base;
    const double rho = std::hypot(d[0], d[1]);
    // On the Z axis alpha is free; 0 and -pi stand for the two half-planes.
    const double a0 = rho > 0.0 ? std::atan2(d[1], d[0]) : 0.0;

    for (int branch = 0; branch < 2; ++branch) {
        const double alpha = wrap_angle(a0 + branch * kPi);
        // In the arm plane at alpha the shoulder is at radial distance l1;
        // the target's signed radial coordinate is +rho (branch 0) or -rho.
        const double x = (branch == 0 ? rho : -rho) - l1;
        const double z = d[2];
        const double r2 = x * x + z * z;
        double c = (r2 - l2 * l2 - l3 * l3) / (2.0 * l2 * l3);
        if (c > 1.0 + kReachSlack || c < -1.0 - kReachSlack) continue;
        c = std::fmin(1.0, std::fmax(-1.0, c));
        const double s_abs = std::sqrt(std::fmax(0.0, 1.0 - c * c));
        for (int elbow = 0; elbow < 2; ++elbow) {
            const double se = elbow == 0 ? s_abs : -s_abs;
            // atan2 (not acos) keeps eta accurate near the stretched/folded arm.
            const double eta = wrap_angle(std::atan2(se, c));
            const double sigma =
                std::atan2(z, x) - std::atan2(l3 * se, l2 + l3 * c);
            // Bring sigma into (-pi, pi]; its range [-40, 180] deg includes +pi.
            double sg = wrap_angle(sigma);
            if (sg == -kPi) sg = kPi;
            JointVec q(alpha, sg, eta);
            if (!in_range(q[1], arm.q_min[1], arm.q_max[1]) ||
                !in_range(q[2], arm.q_min[2], arm.q_max[2]))
                continue;
            bool dup = false;
            for (const JointVec& o : out) dup = dup || same_config(o, q);
            if (!dup) out.push_back(q);
        }
    }
    return out;
}

}  // namespace armsim
