#include "armsim/plant.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "armsim/arm_model_json.hpp"

namespace armsim {

namespace {
inline double sgn(double v) { return v > 0 ? 1.0 : v < 0 ? -1.0 : 0.0; }
inline double clampv(double v, double lim) { return v > lim ? lim : v < -lim ? -lim : v; }

// Within a 0.1 ms substep the angles and rates move by tiny amounts, so the
// stage values of sin/cos and of exp(-|qd|) are obtained from the values at
// the start of the substep and a short series in the increment d, instead of
// 16 libm sin/cos and 12 exp calls per substep (which cost several times the
// rest of the plant).  Up to |d| = kSmall the series below are exact to
// 2.5e-16 (sin: d^7/7!, cos: d^8/8!, exp: d^7/7!), i.e. at the rounding level
// of the torques they feed; beyond that (a joint faster than 200 rad/s, or
// accelerating faster than 1e5 rad/s^2) libm is called.  The start-of-
// substep values are themselves carried forward this way and recomputed
// exactly every kResync substeps, so rounding cannot accumulate.
// Coefficients are multiplications by reciprocals: without -ffast-math
// d / 3.0 is a real division.
constexpr double kSmall = 0.02;
constexpr unsigned kResync = 64;

// Estrin's scheme rather than Horner's: these sit on the RK4 critical path
// (rate -> increment -> series -> acceleration -> next stage), so a short
// dependency chain matters more than the operation count.
inline void small_sincos(double d, double* sn, double* cn) {
    const double d2 = d * d, d4 = d2 * d2;
    *sn = d - (d * d2) * ((1.0 / 6.0) - d2 * (1.0 / 120.0));
    *cn = (1.0 - 0.5 * d2) + d4 * ((1.0 / 24.0) - d2 * (1.0 / 720.0));
}

inline double small_expm(double d) {  // exp(-d)
    const double d2 = d * d, d4 = d2 * d2;
    return ((1.0 - d) + d2 * (0.5 - d * (1.0 / 6.0))) +
           d4 * (((1.0 / 24.0) - d * (1.0 / 120.0)) + d2 * (1.0 / 720.0));
}
}  // namespace

Plant::Plant(const ArmModel& arm, const PlantOptions& opt)
    : arm_(arm), opt_(opt), enc_(arm, opt.encoder) {
    validate_arm_model(arm_, "arm");
    if (!(opt_.substep_s > 0) || !std::isfinite(opt_.substep_s))
        throw std::invalid_argument("PlantOptions.substep_s: expected > 0 s, got " +
                                    std::to_string(opt_.substep_s));
    const bool thesis = opt_.model != DynamicsModel::kRigid;
    const double m1 = arm.mass[0], m2 = arm.mass[1], m3 = arm.mass[2];
    const double c1 = arm.com[0], c2 = arm.com[1], c3 = arm.com[2];
    const double l1 = arm.length[0], l2 = arm.length[1];
    if (thesis) {
        for (int i = 0; i < 3; ++i)
            if (!(arm.mass[i] * arm.com[i] * arm.com[i] > 0))
                throw std::runtime_error(
                    "arm.mass_kg[" + std::to_string(i) +
                    "]: the thesis model has no rotor inertia, so it needs m*c^2 > 0 on every link");
    }
    // The thesis neglects the rotors (ch. 4.3); the rigid model adds N^2 Jm.
    const double j = thesis ? 0.0 : arm.gear_ratio * arm.gear_ratio * arm.motor_jm;
    Coeffs& k = k_;
    k.thesis = thesis;
    k.sd2 = opt_.model == DynamicsModel::kThesisSignFix ? -1.0 : 1.0;
    k.friction = opt_.friction;
    k.l1 = l1;
    k.l2 = l2;
    k.c2 = c2;
    k.c3 = c3;
    k.m2 = m2;
    k.m2c2 = m2 * c2;
    k.m3 = m3;
    k.m3l2 = m3 * l2;
    k.m3c3 = m3 * c3;
    k.i1 = m1 * c1 * c1 + j;
    k.a22 = m2 * c2 * c2 + m3 * (l2 * l2 + c3 * c3) + j;
    k.b = m3 * l2 * c3;
    k.d23 = thesis ? 0.0 : m3 * c3 * c3;
    k.m33 = m3 * c3 * c3 + j;
    k.g2 = arm.gravity * (m2 * c2 + m3 * l2);
    k.g3 = arm.gravity * m3 * c3;
    k.fk = arm.friction_kinetic;
    k.fs = arm.friction_static;
    k.nkm = arm.gear_ratio * arm.motor_km;
    k.ra_la = arm.motor_ra / arm.motor_la;
    k.kbn_la = arm.motor_kb * arm.gear_ratio / arm.motor_la;
    k.inv_la = 1.0 / arm.motor_la;
    k.vmax = arm.supply_v;
    reset(JointVec::Zero());
}

// One evaluation of the equations of motion in model coordinates.  The
// 2x2 (sigma, eta) block is solved by Cramer's rule: M12 = M13 = 0 in both
// models, so alpha decouples, and the thesis model is the same code with
// M23 = 0.  Stuck coordinates get zero acceleration and `hold` = the
// friction torque that keeps them there.
template <bool kThesis, bool kFriction>
[[gnu::always_inline]] inline void Plant::eval_t(const Coeffs& k, const Trig& tr, const double ex[3],
                                                 const Y& y, const Cmd& c, unsigned stuck,
                                                 const double dir[3], double xdd[3], double di[3],
                                                 double hold[3]) {
    const double ss = tr.ss, cs = tr.cs, s3 = tr.s3, c3 = tr.c3;
    const double ad = y.xd[0], sd = y.xd[1], ed = y.xd[2];
    const double r2 = k.l1 + k.c2 * cs;
    const double r3 = k.l1 + k.l2 * cs + k.c3 * c3;
    double tau[3], qrel[3];
    qrel[0] = ad;
    qrel[1] = sd;
    qrel[2] = kThesis ? ed - sd : ed;  // the elbow motor sees the relative rate
    for (int i = 0; i < 3; ++i) {
        tau[i] = c.tau0[i] + c.tk[i] * y.i[i];
        di[i] = c.vl[i] - c.ra[i] * y.i[i] - c.kb[i] * qrel[i];
    }
    double M11, M22, M23, M33, b1, b2, b3;
    if (!kThesis) {
        // e = eta: sin/cos from sigma and sigma + eta.
        const double se = s3 * cs - c3 * ss, ce = c3 * cs + s3 * ss;
        const double P = k.m2c2 * r2 * ss + k.m3 * r3 * (k.l2 * ss + k.c3 * s3);
        const double Q = k.m3c3 * r3 * s3;
        M11 = k.i1 + k.m2 * r2 * r2 + k.m3 * r3 * r3;
        M22 = k.a22 + 2.0 * k.b * ce;
        M23 = k.d23 + k.b * ce;
        M33 = k.m33;
        b1 = tau[0] + 2.0 * ad * (P * sd + Q * ed);
        b2 = tau[1] - P * ad * ad + k.b * se * ed * (2.0 * sd + ed) - (k.g2 * cs + k.g3 * c3);
        b3 = tau[2] - Q * ad * ad - k.b * se * sd * sd - k.g3 * c3;
    } else {
        // Thesis 4.10/4.27/4.35 over 4.36-4.38, coordinates (alpha, sigma, E).
        const double sin_se = ss * c3 - cs * s3, cos_se = cs * c3 + ss * s3;
        M11 = k.i1 + k.m2 * r2 * r2 + k.m3 * r3 * r3;
        M22 = k.a22 + 2.0 * k.b * cos_se;
        M23 = 0.0;
        M33 = k.m33;
        b1 = tau[0];
        // k.sd2 = -1 flips the two sigma-rate-squared terms (thesis_signfix).
        b2 = tau[1] - (k.g2 * cs + k.g3 * c3) - (k.m3l2 * r3 + k.m2c2 * r2) * ad * ad * ss -
             k.b * sin_se * (k.sd2 * sd * sd + ed * ed);
        b3 = tau[2] - k.g3 * c3 - k.m3 * r3 * ad * ad * s3 - k.sd2 * k.m3l2 * sin_se * sd * sd;
    }
    double f[3] = {0, 0, 0};
    if (kFriction) {
        for (int i = 0; i < 3; ++i) {
            if (stuck & (1u << i)) continue;
            f[i] = k.fk * y.xd[i] + k.fs * ex[i] * dir[i];
        }
    }
    const double r1 = b1 - f[0], rr2 = b2 - f[1], rr3 = b3 - f[2];
    if (stuck & 1u) {
        xdd[0] = 0.0;
        hold[0] = b1;
    } else {
        xdd[0] = r1 / M11;
        hold[0] = 0.0;
    }
    switch (stuck & 6u) {
        case 0: {
            const double inv = 1.0 / (M22 * M33 - M23 * M23);
            xdd[1] = (M33 * rr2 - M23 * rr3) * inv;
            xdd[2] = (M22 * rr3 - M23 * rr2) * inv;
            hold[1] = hold[2] = 0.0;
            break;
        }
        case 2:  // sigma stuck
            xdd[1] = 0.0;
            xdd[2] = rr3 / M33;
            hold[1] = b2 - M23 * xdd[2];
            hold[2] = 0.0;
            break;
        case 4:  // elbow stuck
            xdd[2] = 0.0;
            xdd[1] = rr2 / M22;
            hold[2] = b3 - M23 * xdd[1];
            hold[1] = 0.0;
            break;
        default:
            xdd[1] = xdd[2] = 0.0;
            hold[1] = b2;
            hold[2] = b3;
    }
}

void Plant::eval(const Coeffs& k, const Trig& tr, const double ex[3], const Y& y, const Cmd& c,
                 unsigned stuck, const double dir[3], double xdd[3], double di[3],
                 double hold[3]) {
    if (k.thesis && k.friction)
        eval_t<true, true>(k, tr, ex, y, c, stuck, dir, xdd, di, hold);
    else if (k.thesis)
        eval_t<true, false>(k, tr, ex, y, c, stuck, dir, xdd, di, hold);
    else if (k.friction)
        eval_t<false, true>(k, tr, ex, y, c, stuck, dir, xdd, di, hold);
    else
        eval_t<false, false>(k, tr, ex, y, c, stuck, dir, xdd, di, hold);
}

void Plant::sync_trig() {
    const double s = y_.x[1];
    const double a3 = k_.thesis ? y_.x[2] : y_.x[1] + y_.x[2];
    trig_.ss = std::sin(s);
    trig_.cs = std::cos(s);
    trig_.s3 = std::sin(a3);
    trig_.c3 = std::cos(a3);
    for (int i = 0; i < 3; ++i) ex_[i] = std::exp(-std::fabs(y_.xd[i]));
}

void Plant::reset(const JointVec& q0, const JointVec& qd0, double t0) {
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(q0[i]) || !std::isfinite(qd0[i]))
            throw std::invalid_argument("Plant::reset: q0 and qd0 must be finite");
        y_.x[i] = q0[i];
        y_.xd[i] = qd0[i];
        y_.i[i] = 0.0;
        dir_[i] = 0.0;
    }
    if (k_.thesis) {
        y_.x[2] = q0[1] + q0[2];
        y_.xd[2] = qd0[1] + qd0[2];
    }
    stuck_ = 0;
    if (k_.friction)
        for (int i = 0; i < 3; ++i)
            if (y_.xd[i] == 0.0) stuck_ |= 1u << i;
    t_ = t0;
    substeps_ = 0;
    for (int i = 0; i < 3; ++i) {
        ext_[i] = 0.0;
        cmd_.tau0[i] = cmd_.vgain[i] = cmd_.volt[i] = 0.0;
        cmd_.tk[i] = cmd_.vl[i] = cmd_.ra[i] = cmd_.kb[i] = 0.0;
    }
    enc_.reset();
    sync_trig();
    publish();
}

void Plant::set_command(const JointVec& u, const DriveModes& modes) {
    for (int i = 0; i < 3; ++i) {
        if (!std::isfinite(u[i]))
            throw std::invalid_argument("Plant::step: command for joint " + std::to_string(i + 1) +
                                        " is not finite");
        if (modes[i] == Drive::kTorque) {
            cmd_.tau0[i] = u[i] + ext_[i];
            cmd_.vgain[i] = 0.0;
            cmd_.volt[i] = 0.0;
            y_.i[i] = 0.0;
        } else {
            cmd_.tau0[i] = ext_[i];  // a disturbance adds to N km i
            cmd_.vgain[i] = 1.0;
            cmd_.volt[i] = clampv(u[i], k_.vmax);
        }
        // Per-step products, so a stage evaluates tau = tau0 + tk i and
        // di/dt = vl - ra i - kb qd (zero for torque-driven joints).
        cmd_.tk[i] = cmd_.vgain[i] * k_.nkm;
        cmd_.vl[i] = cmd_.volt[i] * k_.inv_la;
        cmd_.ra[i] = cmd_.vgain[i] * k_.ra_la;
        cmd_.kb[i] = cmd_.vgain[i] * k_.kbn_la;
    }
}

void Plant::set_disturbance(const JointVec& tau_nm) {
    for (int i = 0; i < 3; ++i)
        if (!std::isfinite(tau_nm[i]))
            throw std::invalid_argument("Plant::set_disturbance: torque for joint " + std::to_string(i + 1) +
                                        " is not finite");
    for (int i = 0; i < 3; ++i) ext_[i] = tau_nm[i];
}

void Plant::step_voltage(const JointVec& volts, double dt) {
    step(volts, DriveModes{Drive::kVoltage, Drive::kVoltage, Drive::kVoltage}, dt);
}

void Plant::step_torque(const JointVec& tau, double dt) {
    step(tau, DriveModes{Drive::kTorque, Drive::kTorque, Drive::kTorque}, dt);
}

void Plant::step(const JointVec& u, const DriveModes& modes, double dt) {
    if (!(dt > 0) || !std::isfinite(dt))
        throw std::invalid_argument("Plant::step: dt must be > 0 s, got " + std::to_string(dt));
    set_command(u, modes);
    // 1e-9 slack so that dt = 10 * substep does not become 11 substeps.
    const double ratio = dt / opt_.substep_s;
    long n = static_cast<long>(std::ceil(ratio - 1e-9));
    if (n < 1) n = 1;
    const double h = dt / static_cast<double>(n);
    // Model and friction are fixed at construction: pick the specialised
    // substep once per step, not once per stage.
    if (k_.thesis) {
        if (k_.friction)
            for (long s = 0; s < n; ++s) substep_t<true, true>(h);
        else
            for (long s = 0; s < n; ++s) substep_t<true, false>(h);
    } else {
        if (k_.friction)
            for (long s = 0; s < n; ++s) substep_t<false, true>(h);
        else
            for (long s = 0; s < n; ++s) substep_t<false, false>(h);
    }
    publish();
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
        // direction frozen at the start's (see substep()).  Remove the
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

// sin/cos of the stage angles: the start-of-substep values rotated by the
// increments (ds of sigma, d3 of link 3's absolute angle), or libm for
// large increments.
[[gnu::always_inline]] inline Plant::Trig Plant::advance(const Trig& t, double ds, double d3, double s_abs,
                                  double a3_abs) {
    Trig r;
    if (std::fabs(ds) <= kSmall && std::fabs(d3) <= kSmall) {
        double sn, cn;
        small_sincos(ds, &sn, &cn);
        r.ss = t.ss * cn + t.cs * sn;
        r.cs = t.cs * cn - t.ss * sn;
        small_sincos(d3, &sn, &cn);
        r.s3 = t.s3 * cn + t.c3 * sn;
        r.c3 = t.c3 * cn - t.s3 * sn;
    } else {
        r.ss = std::sin(s_abs);
        r.cs = std::cos(s_abs);
        r.s3 = std::sin(a3_abs);
        r.c3 = std::cos(a3_abs);
    }
    return r;
}

// exp(-|v|) at a stage from e0 = exp(-|v0|) at the substep start.
[[gnu::always_inline]] inline double Plant::advance_exp(double e0, double v0, double v) {
    const double d = std::fabs(v) - std::fabs(v0);
    return std::fabs(d) <= kSmall ? e0 * small_expm(d) : std::exp(-std::fabs(v));
}

// The fast evaluator of substep_free() (every substep of the rigid model, and
// of the thesis models while no joint is stuck): eval_t()'s equations,
// arranged for a short dependency chain.  RK4 is serial (stage k+1's rates
// need stage k's accelerations), so a substep costs about four times the
// latency from one stage's accelerations to the next's, not its operation
// count: terms that depend on the angles only (mass matrix, its inverse,
// gravity, drive torque) are formed first, off that chain, and the rate-
// dependent ones (Coriolis, friction) are added last.  fst[i] is the static
// friction torque of joint i at this stage.  Same equations as eval_t().
template <bool kThesis, bool kFriction>
[[gnu::always_inline]] inline void Plant::eval_free(const Coeffs& k, const Trig& tr,
                                                    const double v[3], const double cur[3],
                                                    const Cmd& c, const double fst[3],
                                                    unsigned stuck, double xdd[3], double di[3],
                                                    double hold[3]) {
    const double ss = tr.ss, cs = tr.cs, s3 = tr.s3, c3 = tr.c3;
    const double ad = v[0], sd = v[1], ed = v[2];
    const double r2 = k.l1 + k.c2 * cs;
    const double r3 = k.l1 + k.l2 * cs + k.c3 * c3;
    const double M11 = k.i1 + k.m2 * r2 * r2 + k.m3 * r3 * r3;
    const double grav2 = k.g2 * cs + k.g3 * c3, grav3 = k.g3 * c3;
    double tau[3];
    for (int i = 0; i < 3; ++i) tau[i] = c.tau0[i] + c.tk[i] * cur[i];
    di[0] = c.vl[0] - c.ra[0] * cur[0] - c.kb[0] * ad;
    di[1] = c.vl[1] - c.ra[1] * cur[1] - c.kb[1] * sd;
    di[2] = c.vl[2] - c.ra[2] * cur[2] - c.kb[2] * (kThesis ? ed - sd : ed);
    double b1, b2, b3;
    if (!kThesis) {
        const double se = s3 * cs - c3 * ss;
        const double P = k.m2c2 * r2 * ss + k.m3 * r3 * (k.l2 * ss + k.c3 * s3);
        const double Q = k.m3c3 * r3 * s3;
        const double bse = k.b * se;
        b1 = tau[0] + ad * (2.0 * P * sd + 2.0 * Q * ed);
        b2 = (tau[1] - grav2) - P * (ad * ad) + bse * (ed * (2.0 * sd + ed));
        b3 = (tau[2] - grav3) - Q * (ad * ad) - bse * (sd * sd);
    } else {
        const double sin_se = ss * c3 - cs * s3;
        b1 = tau[0];
        b2 = (tau[1] - grav2) - ((k.m3l2 * r3 + k.m2c2 * r2) * ss) * (ad * ad) -
             (k.b * sin_se) * (k.sd2 * (sd * sd) + ed * ed);
        b3 = (tau[2] - grav3) - (k.m3 * r3 * s3) * (ad * ad) - (k.sd2 * k.m3l2 * sin_se) * (sd * sd);
    }
    if (kFriction) {
        // Kinetic part first; the static part (the end of the chain) last.
        b1 = (b1 - k.fk * ad) - fst[0];
        b2 = (b2 - k.fk * sd) - fst[1];
        b3 = (b3 - k.fk * ed) - fst[2];
    }
    // Multiplications by reciprocals that depend on the angles only: the
    // divisions run off the chain.
    // A stuck joint (its rate and friction are 0 here) has zero acceleration
    // and drops out of the solve; the stuck set is constant over a substep,
    // so these branches predict well.
    xdd[0] = stuck & 1u ? 0.0 : b1 * (1.0 / M11);
    double M23 = 0.0;
    if (!kThesis) {
        const double ce = c3 * cs + s3 * ss;
        const double M22 = k.a22 + 2.0 * k.b * ce, M33 = k.m33;
        M23 = k.d23 + k.b * ce;
        switch (stuck & 6u) {
            case 0: {
                const double inv = 1.0 / (M22 * M33 - M23 * M23);
                const double A = M33 * inv, B = M23 * inv, C = M22 * inv;
                xdd[1] = A * b2 - B * b3;
                xdd[2] = C * b3 - B * b2;
                break;
            }
            case 2: xdd[1] = 0.0; xdd[2] = b3 * (1.0 / M33); break;
            case 4: xdd[2] = 0.0; xdd[1] = b2 * (1.0 / M22); break;
            default: xdd[1] = xdd[2] = 0.0;
        }
    } else {
        const double cos_se = cs * c3 + ss * s3;
        xdd[1] = stuck & 2u ? 0.0 : b2 * (1.0 / (k.a22 + 2.0 * k.b * cos_se));
        xdd[2] = stuck & 4u ? 0.0 : b3 * (1.0 / k.m33);
    }
    if (hold) {  // holding torques of the stuck joints, as eval_t() gives them
        hold[0] = b1;
        hold[1] = b2 - M23 * xdd[2];
        hold[2] = b3 - M23 * xdd[1];
    }
}

template <bool kThesis, bool kFriction>
void Plant::substep_free(double h) {
    double a1[3], a2[3], a3[3], a4[3], d1[3], d2[3], d3[3], d4[3], hold[3];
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
        eval_free<kThesis, kFriction>(k_, trig_, y_.xd, y_.i, cmd_, fsd, stuck, a1, d1,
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
    const double hh = 0.5 * h;
    // Static friction at a stage of rate v = v0 + c a: fs dir exp(-|v|) =
    // fsd exp(-(|v| - |v0|)), and while v keeps the sign dir the exponent's
    // argument is dir c a exactly: no rounding of v, and a shorter chain.
    auto static_friction = [&](int i, double v, double dca) {
        const double d = v * dir_[i] > 0.0 ? dca : std::fabs(v) - std::fabs(y0.xd[i]);
        return std::fabs(d) <= kSmall ? fsd[i] * small_expm(d) : fsv[i] * std::exp(-std::fabs(v));
    };
    double v2[3], v3[3], v4[3], cur[3], fst[3];
    for (int i = 0; i < 3; ++i) {
        v2[i] = y0.xd[i] + hh * a1[i];
        cur[i] = y0.i[i] + hh * d1[i];
        if (kFriction) fst[i] = static_friction(i, v2[i], (hh * dir_[i]) * a1[i]);
    }
    const double x2s = y0.x[1] + hh * y0.xd[1], x2e = y0.x[2] + hh * y0.xd[2];
    Trig t = advance(trig_, hh * y0.xd[1], hh * (kThesis ? y0.xd[2] : y0.xd[1] + y0.xd[2]), x2s,
                     kThesis ? x2e : x2s + x2e);
    eval_free<kThesis, kFriction>(k_, t, v2, cur, cmd_, fst, stuck, a2, d2, nullptr);
    for (int i = 0; i < 3; ++i) {
        v3[i] = y0.xd[i] + hh * a2[i];
        cur[i] = y0.i[i] + hh * d2[i];
        if (kFriction) fst[i] = static_friction(i, v3[i], (hh * dir_[i]) * a2[i]);
    }
    const double x3s = y0.x[1] + hh * v2[1], x3e = y0.x[2] + hh * v2[2];
    t = advance(trig_, hh * v2[1], hh * (kThesis ? v2[2] : v2[1] + v2[2]), x3s,
                kThesis ? x3e : x3s + x3e);
    eval_free<kThesis, kFriction>(k_, t, v3, cur, cmd_, fst, stuck, a3, d3, nullptr);
    for (int i = 0; i < 3; ++i) {
        v4[i] = y0.xd[i] + h * a3[i];
        cur[i] = y0.i[i] + h * d3[i];
        if (kFriction) fst[i] = static_friction(i, v4[i], (h * dir_[i]) * a3[i]);
    }
    const double x4s = y0.x[1] + h * v3[1], x4e = y0.x[2] + h * v3[2];
    t = advance(trig_, h * v3[1], h * (kThesis ? v3[2] : v3[1] + v3[2]), x4s,
                kThesis ? x4e : x4s + x4e);
    eval_free<kThesis, kFriction>(k_, t, v4, cur, cmd_, fst, stuck, a4, d4, nullptr);
    const double h6 = h / 6.0;
    double dx[3], dv[3];
    for (int i = 0; i < 3; ++i) {
        dx[i] = h6 * (y0.xd[i] + 2.0 * (v2[i] + v3[i]) + v4[i]);
        dv[i] = h6 * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i]);
        y_.x[i] = y0.x[i] + dx[i];
        y_.xd[i] = y0.xd[i] + dv[i];
        y_.i[i] = y0.i[i] + h6 * (d1[i] + 2.0 * (d2[i] + d3[i]) + d4[i]);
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
        eval_t<kThesis, kFriction>(k_, trig_, ex_, y_, cmd_, stuck_, dir_, a1, d1, hold);
        bool breaks = false;
        for (int i = 0; i < 3; ++i)
            if ((stuck_ & (1u << i)) && std::fabs(hold[i]) - k_.fs > 0.0) breaks = true;
        if (breaks) {
            release_stuck_joints();
            if (stuck_)
                eval_t<kThesis, kFriction>(k_, trig_, ex_, y_, cmd_, stuck_, dir_, a1, d1, hold);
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
    Trig t = advance(trig_, hh * y0.xd[1], hh * (thesis ? y0.xd[2] : y0.xd[1] + y0.xd[2]), s.x[1],
                     thesis ? s.x[2] : s.x[1] + s.x[2]);
    eval_t<kThesis, kFriction>(k_, t, e, s, cmd_, stuck_, dir_, a2, d2, hold);
    for (int i = 0; i < 3; ++i) {
        s.x[i] = y0.x[i] + hh * v2[i];
        s.xd[i] = v3[i] = y0.xd[i] + hh * a2[i];
        s.i[i] = y0.i[i] + hh * d2[i];
        if (fric) e[i] = advance_exp(ex_[i], y0.xd[i], s.xd[i]);
    }
    t = advance(trig_, hh * v2[1], hh * (thesis ? v2[2] : v2[1] + v2[2]), s.x[1],
                thesis ? s.x[2] : s.x[1] + s.x[2]);
    eval_t<kThesis, kFriction>(k_, t, e, s, cmd_, stuck_, dir_, a3, d3, hold);
    for (int i = 0; i < 3; ++i) {
        s.x[i] = y0.x[i] + h * v3[i];
        s.xd[i] = v4[i] = y0.xd[i] + h * a3[i];
        s.i[i] = y0.i[i] + h * d3[i];
        if (fric) e[i] = advance_exp(ex_[i], y0.xd[i], s.xd[i]);
    }
    t = advance(trig_, h * v3[1], h * (thesis ? v3[2] : v3[1] + v3[2]), s.x[1],
                thesis ? s.x[2] : s.x[1] + s.x[2]);
    eval_t<kThesis, kFriction>(k_, t, e, s, cmd_, stuck_, dir_, a4, d4, hold);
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

void Plant::publish() {
    PlantState& st = state_;
    st.t = t_;
    for (int i = 0; i < 3; ++i) {
        st.q[i] = y_.x[i];
        st.qd[i] = y_.xd[i];
        st.current[i] = y_.i[i];
        st.voltage[i] = cmd_.volt[i];
        st.torque[i] = cmd_.tau0[i] + cmd_.vgain[i] * k_.nkm * y_.i[i];
        st.stuck[i] = (stuck_ >> i) & 1u;
    }
    if (k_.thesis) {
        st.q[2] = y_.x[2] - y_.x[1];
        st.qd[2] = y_.xd[2] - y_.xd[1];
    }
}

std::array<std::int32_t, 3> Plant::encoder_counts() { return enc_.read(state_.q); }

JointVec Plant::acceleration() const {
    double xdd[3], di[3], hold[3], dir[3];
    for (int i = 0; i < 3; ++i) dir[i] = y_.xd[i] != 0.0 ? sgn(y_.xd[i]) : dir_[i];
    eval(k_, trig_, ex_, y_, cmd_, stuck_, dir, xdd, di, hold);
    JointVec a(xdd[0], xdd[1], xdd[2]);
    if (k_.thesis) a[2] = xdd[2] - xdd[1];
    return a;
}

JointVec Plant::friction_torque() const {
    if (!k_.friction) return JointVec::Zero();
    double xdd[3], di[3], hold[3];
    eval(k_, trig_, ex_, y_, cmd_, stuck_, dir_, xdd, di, hold);  // holds only: dir unused
    JointVec f;
    for (int i = 0; i < 3; ++i) {
        if (stuck_ & (1u << i)) {
            f[i] = hold[i];
        } else {
            const double v = y_.xd[i];
            f[i] = k_.fk * v + k_.fs * ex_[i] * (v != 0 ? sgn(v) : dir_[i]);
        }
    }
    return f;
}

double Plant::mechanical_energy() const {
    return kinetic_energy(arm_, state_.q, state_.qd) + potential_energy(arm_, state_.q);
}

}  // namespace armsim
