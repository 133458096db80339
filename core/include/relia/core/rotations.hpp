// SPDX-License-Identifier: Apache-2.0
// Rotation conversions between the representations the project uses:
// rotation matrix, unit quaternion, axis-angle (rotation vector) and the
// continuous 6D representation of Zhou et al. 2019.
//
// 6D layout: the first two columns of the rotation matrix, concatenated:
// [R00 R10 R20 R01 R11 R21]. Gram-Schmidt turns any 6D vector back into a
// rotation matrix (the third column is the cross product of the first two).
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

namespace relia {

// Degrees and radians, spelled once (multiply by them).
inline constexpr double kRadiansPerDegree = std::numbers::pi / 180.0;
inline constexpr double kDegreesPerRadian = 180.0 / std::numbers::pi;

template <class S>
using Vec6 = Eigen::Matrix<S, 6, 1>;

template <class S>
Vec6<S> sixd_from_matrix(const Eigen::Matrix<S, 3, 3>& r)
{
    Vec6<S> v;
    v << r.col(0), r.col(1);
    return v;
}

template <class S>
Eigen::Matrix<S, 3, 3> matrix_from_sixd(const Vec6<S>& v)
{
    const Eigen::Matrix<S, 3, 1> a1 = v.template head<3>();
    const Eigen::Matrix<S, 3, 1> a2 = v.template tail<3>();
    const Eigen::Matrix<S, 3, 1> b1 = a1.normalized();
    const Eigen::Matrix<S, 3, 1> b2 = (a2 - b1.dot(a2) * b1).normalized();
    Eigen::Matrix<S, 3, 3> r;
    r << b1, b2, b1.cross(b2);
    return r;
}

// Rotation vector (axis * angle in radians) to quaternion; exact near zero.
template <class S>
Eigen::Quaternion<S> quaternion_from_axis_angle(const Eigen::Matrix<S, 3, 1>& rotvec)
{
    const S angle = rotvec.norm();
    const S half = angle / S(2);
    // sin(half)/angle, with its Taylor series where the division is unstable.
    const S k = angle < S(1e-4) ? S(0.5) - angle * angle / S(48) : std::sin(half) / angle;
    return Eigen::Quaternion<S>(std::cos(half), k * rotvec.x(), k * rotvec.y(), k * rotvec.z());
}

// Quaternion to rotation vector with angle in [0, pi]; stable near 0 and near pi.
template <class S>
Eigen::Matrix<S, 3, 1> axis_angle_from_quaternion(Eigen::Quaternion<S> q)
{
    q.normalize();
    if (q.w() < S(0)) q.coeffs() = -q.coeffs();  // same rotation, angle <= pi
    const S sin_half = q.vec().norm();
    const S angle = S(2) * std::atan2(sin_half, q.w());
    const S k = sin_half < S(1e-6) ? S(2) / q.w() : angle / sin_half;
    return k * q.vec();
}

template <class S>
Eigen::Matrix<S, 3, 3> matrix_from_axis_angle(const Eigen::Matrix<S, 3, 1>& rotvec)
{
    return quaternion_from_axis_angle(rotvec).toRotationMatrix();
}

template <class S>
Eigen::Matrix<S, 3, 1> axis_angle_from_matrix(const Eigen::Matrix<S, 3, 3>& r)
{
    return axis_angle_from_quaternion(Eigen::Quaternion<S>(r));
}

// Geodesic angle between two rotations, radians in [0, pi]; atan2 of the
// relative rotation keeps it exact near 0, where acos of a dot product is not.
template <class S>
S rotation_angle_between(const Eigen::Quaternion<S>& a, const Eigen::Quaternion<S>& b)
{
    const Eigen::Quaternion<S> d = a.normalized().conjugate() * b.normalized();
    return S(2) * std::atan2(d.vec().norm(), std::abs(d.w()));
}

// Angle between two non-zero vectors, radians in [0, pi]; atan2 keeps it exact near 0.
template <class S>
S angle_between(const Eigen::Matrix<S, 3, 1>& a, const Eigen::Matrix<S, 3, 1>& b)
{
    return std::atan2(a.cross(b).norm(), a.dot(b));
}

}  // namespace relia
