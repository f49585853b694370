// Rotation helpers for the calibration solvers: the exponential map of so(3) (a rotation vector,
// radians) and the chordal L2 mean of rotations (Hartley et al. 2013, "Rotation averaging", sec. 5).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace facecap::calib {

Eigen::Matrix3d ExpSo3(const Eigen::Vector3d& rotation_vector_rad);
Eigen::Vector3d LogSo3(const Eigen::Matrix3d& R);  // inverse of ExpSo3, |result| <= pi
// The rotation nearest (Frobenius) to the mean of the matrices; identity for an empty list.
Eigen::Matrix3d MeanRotation(const std::vector<Eigen::Matrix3d>& rotations);

}  // namespace facecap::calib
