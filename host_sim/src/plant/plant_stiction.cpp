// Stick/slip of armsim::Plant (plant.hpp file comment): which stuck joints
// break free, and which sliding joints stop and stick.  Decided between
// substeps from the holding torques of the as-written evaluation.
#include <cmath>

#include "armsim/plant.hpp"
#include "plant_internal.hpp"

namespace armsim {

using plant_detail::eval_as_written;
using plant_detail::sgn;

void Plant::eval(const eom::Coeffs& k, const eom::Trig& tr, const double ex[3], const Y& y, const Cmd& c,
                 unsigned stuck, const double dir[3], double xdd[3], double di[3], double hold[3]) {
    if (k.thesis && k.friction)
        eval_as_written<true, true>(k, tr, ex, y.xd, y.i, c, stuck, dir, xdd, di, hold);
    else if (k.thesis)
        eval_as_written<true, false>(k, tr, ex, y.xd, y.i, c, stuck, dir, xdd, di, hold);
    else if (k.friction)
        eval_as_written<false, true>(k, tr, ex, y.xd, y.i, c, stuck, dir, xdd, di, hold);
    else
        eval_as_written<false, false>(k, tr, ex, y.xd, y.i, c, stuck, dir, xdd, di, hold);
}

void Plant::release_stuck_joints() {
    // Free the joint whose holding torque most exceeds the static friction,
    // then re-evaluate: releasing one changes the load on the other.
    for (int it = 0; it < 3 && stuck_; ++it) {
        double xdd[3], di[3], hold[3];
        eval(k_, trig_, ex_, y_, cmd_, stuck_, dir_, xdd, di, hold);
        int worst = -1;
        double excess = 0.0;
        for (int i = 0; i < 3; ++i) {
            if (!(stuck_ & (1u << i))) continue;
            const double e = std::fabs(hold[i]) - k_.fs;
            if (e > excess) {
                excess = e;
                worst = i;
            }
        }
        if (worst < 0) return;
        stuck_ &= ~(1u << worst);
        dir_[worst] = sgn(hold[worst]);
    }
}

void Plant::stick_crossing_joints(const double xd_before[3]) {
    for (int i = 0; i < 3; ++i) {
        if (stuck_ & (1u << i)) continue;
        const double v0 = xd_before[i], v1 = y_.xd[i];
        if (v0 == 0.0 || (v1 != 0.0 && (v0 > 0) == (v1 > 0))) continue;
        // The rate passed through zero during the substep, with the friction
        // direction frozen at the start's (see substep_t(), plant_rk4.cpp).  Remove the
        // overshoot as a perfectly inelastic impulse on joint i: the coupled
        // free joint keeps its generalised momentum (sigma/eta couple in
        // the rigid model only), so kinetic energy can only drop.
        y_.xd[i] = 0.0;
        if (!k_.thesis && i > 0) {
            const int o = i == 1 ? 2 : 1;
            if (!(stuck_ & (1u << o))) {
                const double ce = trig_.c3 * trig_.cs + trig_.s3 * trig_.ss;
                const double m23 = k_.d23 + k_.b * ce;
                const double moo = o == 1 ? k_.a22 + 2.0 * k_.b * ce : k_.m33;
                y_.xd[o] += m23 * v1 / moo;
            }
        }
        // At rest now: stuck if static friction can hold it, else it starts
        // again from rest in the direction of its net torque.
        for (int j = 0; j < 3; ++j) ex_[j] = std::exp(-std::fabs(y_.xd[j]));
        const unsigned mask = stuck_ | (1u << i);
        double xdd[3], di[3], hold[3];
        eval(k_, trig_, ex_, y_, cmd_, mask, dir_, xdd, di, hold);
        if (std::fabs(hold[i]) <= k_.fs) {
            stuck_ = mask;
        } else {
            dir_[i] = sgn(hold[i]);
        }
    }
}

}  // namespace armsim
