#include "armsim/encoder.hpp"

#include <cmath>

namespace armsim {

std::int32_t encoder_count(double q, int n, bool wrap) {
    // int64 so that a long-spinning alpha (many turns) cannot overflow before
    // the wrap; floor(x + 0.5) is the wire convention's rounding (ties up,
    // docs/messages.md), not rint().
    const std::int64_t raw = static_cast<std::int64_t>(std::floor(q / (2.0 * kPi) * n + 0.5));
    if (!wrap) return static_cast<std::int32_t>(raw);
    const std::int64_t half = n / 2;
    std::int64_t w = (raw + half) % n;
    if (w < 0) w += n;
    return static_cast<std::int32_t>(w - half);
}

double encoder_angle(std::int32_t count, int n) { return count * (2.0 * kPi / n); }

Encoders::Encoders(const ArmModel& arm, const EncoderOptions& opt)
    : n_(arm.encoder_counts_per_rev), opt_(opt), rng_(opt.seed) {}

void Encoders::reset() { rng_.seed(opt_.seed); }

std::array<std::int32_t, 3> Encoders::read(const JointVec& q) {
    std::array<std::int32_t, 3> c{};
    for (int i = 0; i < 3; ++i) {
        double m = q[i] + opt_.bias_rad[i];
        if (opt_.noise_std_rad[i] > 0) {
            // 53-bit uniforms in (0, 1): never 0, so log() is finite.
            const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
            const double u2 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
            m += opt_.noise_std_rad[i] * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
        }
        c[i] = encoder_count(m, n_, i == 0);
    }
    return c;
}

}  // namespace armsim
