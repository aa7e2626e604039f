/**
 * @file eigen_types.hpp
 * @brief Eigen aliases with compile-time sizes, used throughout host_sim.
 */
#pragma once

#include <Eigen/Dense>

namespace armsim {

/** A point or direction in the arm base frame, metres. */
using Vec3 = Eigen::Matrix<double, 3, 1>;
/** Joint-space vector (alpha, sigma, eta): angles rad, rates rad/s, torques N m. */
using JointVec = Eigen::Matrix<double, 3, 1>;
/** 3x3 joint-space matrix (mass matrix, Jacobians). */
using JointMat = Eigen::Matrix<double, 3, 3>;

constexpr int kNumJoints = 3;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDegPerRad = 180.0 / kPi;
constexpr double kRadPerDeg = kPi / 180.0;

}  // namespace armsim
