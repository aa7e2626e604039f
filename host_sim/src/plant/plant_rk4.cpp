// The RK4 substeps of armsim::Plant (plant.hpp): the fast path every substep
// of the rigid model takes, and the general path of the thesis model while
// a joint is stuck.
#include <cmath>

#include "armsim/plant.hpp"
#include "plant_internal.hpp"

namespace armsim {

using plant_detail::advance;
using plant_detail::advance_exp;
using plant_detail::eval_as_written;
using plant_detail::kResync;
using plant_detail::kSmall;
using plant_detail::rk4_fast_stages;
using plant_detail::Rk4Stages;
using plant_detail::sgn;
using plant_detail::small_expm;
using plant_detail::small_sincos;


template <bool kThesis, bool kFriction>
void Plant::substep_free(double h) {
    double a1[3], d1[3], hold[3];
    double fsd[3] = {0, 0, 0}, fsv[3] = {0, 0, 0};
    // Stage 1 is evaluated where release_stuck_joints() would evaluate
    // first, so its holding torques tell whether a stuck joint breaks free;
    // the release search (and a second stage 1) only runs then.
    unsigned stuck = kFriction ? stuck_ : 0u;  // no stiction without friction
    for (int pass = 0;; ++pass) {
        stuck = kFriction ? stuck_ : 0u;
        for (int i = 0; i < 3; ++i) {
            if (y_.xd[i] != 0.0) dir_[i] = sgn(y_.xd[i]);
            if (kFriction) {
                fsv[i] = stuck_ & (1u << i) ? 0.0 : k_.fs * dir_[i];
                fsd[i] = fsv[i] * ex_[i];
            }
        }
        eom::evaluate<kThesis, kFriction, eom::Order::kFast>(k_, trig_, y_.xd, y_.i, cmd_, fsd, stuck, a1, d1,
                                                             kFriction && stuck_ ? hold : nullptr);
        if (!kFriction || !stuck_ || pass > 0) break;
        bool breaks = false;
        for (int i = 0; i < 3; ++i)
            if ((stuck_ & (1u << i)) && std::fabs(hold[i]) - k_.fs > 0.0) breaks = true;
        if (!breaks) break;
        release_stuck_joints();
    }
    stuck = kFriction ? stuck_ : 0u;
    const Y y0 = y_;
    Rk4Stages st;
    rk4_fast_stages<kThesis, kFriction, false>(k_, trig_, cmd_, y0.x, y0.xd, y0.i, a1, d1, fsd, fsv, dir_, stuck, h,
                                        nullptr, nullptr, nullptr, &st);
    const double* const dx = st.dx;
    const double* const dv = st.dv;
    for (int i = 0; i < 3; ++i) {
        y_.x[i] = st.x1[i];
        y_.xd[i] = st.xd1[i];
        y_.i[i] = st.i1[i];
    }
    ++substeps_;
    t_ += h;
    if (substeps_ % kResync == 0) {
        sync_trig();
    } else {
        trig_ = advance(trig_, dx[1], kThesis ? dx[2] : dx[1] + dx[2], y_.x[1],
                        kThesis ? y_.x[2] : y_.x[1] + y_.x[2]);
        if (kFriction)
            for (int i = 0; i < 3; ++i) {
                const double v = y_.xd[i];
                const double d = v * dir_[i] > 0.0 ? dir_[i] * dv[i] : std::fabs(v) - std::fabs(y0.xd[i]);
                ex_[i] = std::fabs(d) <= kSmall ? ex_[i] * small_expm(d) : std::exp(-std::fabs(v));
            }
    }
    if (kFriction) stick_crossing_joints(y0.xd);
}

template <bool kThesis, bool kFriction>
void Plant::substep_t(double h) {
    // The thesis model with a stuck joint keeps the general path below: its
    // as-printed runaway (scenario 1) is chaotic, and the test that asserts
    // it ends non-finite within 1 s depends on how this path rounds.  Only
    // the rigid model (the SIL's and tuner's) needs the speed.
    if (!kThesis || !kFriction || !stuck_) {
        substep_free<kThesis, kFriction>(h);
        return;
    }
    // The static friction's direction is frozen over the substep (like the
    // stuck set): re-evaluating sign(qd) inside RK4 stages averages +s and -s
    // across a reversal and leaves the joint creeping instead of stopping.
    for (int i = 0; i < 3; ++i)
        if (y_.xd[i] != 0.0) dir_[i] = sgn(y_.xd[i]);
    double a1[3], a2[3], a3[3], a4[3], d1[3], d2[3], d3[3], d4[3], hold[3], e[3];
    if (kFriction && stuck_) {
        // Stage 1 is evaluated where release_stuck_joints() would evaluate
        // first, so its holding torques tell whether any stuck joint breaks
        // free; the release search (and a new stage 1) only runs then.
        eval_as_written<kThesis, kFriction>(k_, trig_, ex_, y_.xd, y_.i, cmd_, stuck_, dir_, a1, d1, hold);
        bool breaks = false;
        for (int i = 0; i < 3; ++i)
            if ((stuck_ & (1u << i)) && std::fabs(hold[i]) - k_.fs > 0.0) breaks = true;
        if (breaks) {
            release_stuck_joints();
            if (stuck_)
                eval_as_written<kThesis, kFriction>(k_, trig_, ex_, y_.xd, y_.i, cmd_, stuck_, dir_, a1, d1, hold);
        }
    }
    if (!kFriction || !stuck_) {
        substep_free<kThesis, kFriction>(h);
        return;
    }
    // Some joint is stuck: the general path with the stuck masks.
    const Y y0 = y_;
    constexpr bool thesis = kThesis, fric = kFriction;
    const double hh = 0.5 * h;
    double v2[3], v3[3], v4[3];
    Y s;

    // Classical RK4 on (x, xd, i).  Stage k+1 is y0 + c h * (stage k slope);
    // stage 1 (a1, d1) was evaluated above.
    for (int i = 0; i < 3; ++i) {
        s.x[i] = y0.x[i] + hh * y0.xd[i];
        s.xd[i] = v2[i] = y0.xd[i] + hh * a1[i];
        s.i[i] = y0.i[i] + hh * d1[i];
        if (fric) e[i] = advance_exp(ex_[i], y0.xd[i], s.xd[i]);
    }
    eom::Trig t = advance(trig_, hh * y0.xd[1], hh * (thesis ? y0.xd[2] : y0.xd[1] + y0.xd[2]), s.x[1],
                     thesis ? s.x[2] : s.x[1] + s.x[2]);
    eval_as_written<kThesis, kFriction>(k_, t, e, s.xd, s.i, cmd_, stuck_, dir_, a2, d2, hold);
    for (int i = 0; i < 3; ++i) {
        s.x[i] = y0.x[i] + hh * v2[i];
        s.xd[i] = v3[i] = y0.xd[i] + hh * a2[i];
        s.i[i] = y0.i[i] + hh * d2[i];
        if (fric) e[i] = advance_exp(ex_[i], y0.xd[i], s.xd[i]);
    }
    t = advance(trig_, hh * v2[1], hh * (thesis ? v2[2] : v2[1] + v2[2]), s.x[1],
                thesis ? s.x[2] : s.x[1] + s.x[2]);
    eval_as_written<kThesis, kFriction>(k_, t, e, s.xd, s.i, cmd_, stuck_, dir_, a3, d3, hold);
    for (int i = 0; i < 3; ++i) {
        s.x[i] = y0.x[i] + h * v3[i];
        s.xd[i] = v4[i] = y0.xd[i] + h * a3[i];
        s.i[i] = y0.i[i] + h * d3[i];
        if (fric) e[i] = advance_exp(ex_[i], y0.xd[i], s.xd[i]);
    }
    t = advance(trig_, h * v3[1], h * (thesis ? v3[2] : v3[1] + v3[2]), s.x[1],
                thesis ? s.x[2] : s.x[1] + s.x[2]);
    eval_as_written<kThesis, kFriction>(k_, t, e, s.xd, s.i, cmd_, stuck_, dir_, a4, d4, hold);
    const double h6 = h / 6.0;
    double dx[3];
    for (int i = 0; i < 3; ++i) {
        dx[i] = h6 * (y0.xd[i] + 2.0 * (v2[i] + v3[i]) + v4[i]);
        y_.x[i] = y0.x[i] + dx[i];
        y_.xd[i] = y0.xd[i] + h6 * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i]);
        y_.i[i] = y0.i[i] + h6 * (d1[i] + 2.0 * (d2[i] + d3[i]) + d4[i]);
    }
    ++substeps_;
    t_ += h;
    if (substeps_ % kResync == 0) {
        sync_trig();
    } else {
        trig_ = advance(trig_, dx[1], thesis ? dx[2] : dx[1] + dx[2], y_.x[1],
                        thesis ? y_.x[2] : y_.x[1] + y_.x[2]);
        if (fric)
            for (int i = 0; i < 3; ++i) ex_[i] = advance_exp(ex_[i], y0.xd[i], y_.xd[i]);
    }
    if (fric) stick_crossing_joints(y0.xd);
}

// step() (plant.cpp) picks one of these once per step.
template void Plant::substep_t<true, true>(double);
template void Plant::substep_t<true, false>(double);
template void Plant::substep_t<false, true>(double);
template void Plant::substep_t<false, false>(double);

}  // namespace armsim
