/**
 * @file encoder.hpp
 * @brief Absolute joint encoders: quantised counts, optional noise and bias.
 *
 * Wire convention (docs/messages.md, sensor_t.encoder_counts): with N counts per
 * revolution, count = floor(q / (2 pi) * N + 0.5), i.e. the nearest count,
 * ties rounding up.  alpha's count is wrapped to [-N/2, N/2) (alpha turns
 * without limit); sigma's and eta's are not (their ranges are under a turn).
 * The firmware converts back with q = count * 2 pi / N.
 */
#pragma once

#include <array>
#include <cstdint>
#include <random>

#include "armsim/arm_model.hpp"
#include "armsim/eigen_types.hpp"

namespace armsim {

/** Count of angle q (rad) on an encoder with n counts/rev; wrapped to
 *  [-n/2, n/2) when `wrap` is true.  n must be even and > 0. */
std::int32_t encoder_count(double q, int n, bool wrap);

/** The angle (rad) a count stands for: count * 2 pi / n. */
double encoder_angle(std::int32_t count, int n);

/** Measurement errors, added to the true angle before quantisation. */
struct EncoderOptions {
    JointVec bias_rad = JointVec::Zero();       ///< constant offset per joint (rad)
    JointVec noise_std_rad = JointVec::Zero();  ///< white Gaussian noise std dev (rad)
    std::uint64_t seed = 1;                     ///< seed of the noise generator
};

/**
 * The three joint encoders.  Noise comes from std::mt19937_64 seeded with
 * EncoderOptions::seed through a fixed Box-Muller transform (not
 * std::normal_distribution, whose algorithm differs between C++ libraries),
 * so a given seed gives the same counts on every platform.  A joint with
 * zero noise draws no random numbers.
 */
class Encoders {
public:
    Encoders(const ArmModel& arm, const EncoderOptions& opt);

    /** Counts for true joint angles q (rad); draws noise if configured. */
    std::array<std::int32_t, 3> read(const JointVec& q);

    /** Restart the noise sequence from the configured seed. */
    void reset();

    int counts_per_rev() const { return n_; }

private:
    int n_;
    EncoderOptions opt_;
    std::mt19937_64 rng_;
};

}  // namespace armsim
