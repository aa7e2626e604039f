// armsim::Plant (plant.hpp): construction, commands, stepping and the
// published state.  The RK4 substeps are in plant_rk4.cpp, stick/slip in
// plant_stiction.cpp, the equations in equations_of_motion.hpp.
#include "armsim/plant.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "armsim/arm_model_json.hpp"
#include "plant_internal.hpp"

namespace armsim {

using plant_detail::sgn;

const char* integrator_name(Integrator in) { return in == Integrator::kLongStep ? "long" : "fixed"; }

bool parse_integrator(const std::string& name, Integrator* out) {
    for (Integrator in : {Integrator::kFixed, Integrator::kLongStep})
        if (name == integrator_name(in)) {
            *out = in;
            return true;
        }
    return false;
}

namespace {
inline double clampv(double v, double lim) { return v > lim ? lim : v < -lim ? -lim : v; }
}  // namespace

Plant::Plant(const ArmModel& arm, const PlantOptions& opt)
    : arm_(arm), opt_(opt), enc_(arm, opt.encoder) {
    validate_arm_model(arm_, "arm");
    if (!(opt_.substep_s > 0) || !std::isfinite(opt_.substep_s))
        throw std::invalid_argument("PlantOptions.substep_s: expected > 0 s, got " +
                                    std::to_string(opt_.substep_s));
    const LongStepTolerance& tol = opt_.long_step_tol;
    if (!(tol.angle_rad > 0) || !(tol.rate_rad_s > 0) || !(tol.current_a > 0) || !std::isfinite(tol.angle_rad) ||
        !std::isfinite(tol.rate_rad_s) || !std::isfinite(tol.current_a))
        throw std::invalid_argument("PlantOptions.long_step_tol: every bound must be finite and > 0");
    if (opt_.model != DynamicsModel::kRigid) {
        for (int i = 0; i < 3; ++i)
            if (!(arm.mass[i] * arm.com[i] * arm.com[i] > 0))
                throw std::runtime_error(
                    "arm.mass_kg[" + std::to_string(i) +
                    "]: the thesis model has no rotor inertia, so it needs m*c^2 > 0 on every link");
    }
    k_ = eom::make_coeffs(arm_, opt_.model, opt_.friction);
    reset(JointVec::Zero());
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
    long_m_ = 1;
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
    if (opt_.integrator == Integrator::kLongStep && !k_.thesis) {
        if (k_.friction)
            steps_long<true>(n, h);
        else
            steps_long<false>(n, h);
    } else if (k_.thesis) {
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
