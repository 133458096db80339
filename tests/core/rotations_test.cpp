// SPDX-License-Identifier: Apache-2.0
#include "relia/core/rotations.hpp"

#include <gtest/gtest.h>
#include <numbers>
#include <random>

using namespace relia;
using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;

namespace {
constexpr double kPi = std::numbers::pi;

Quaterniond random_rotation(std::mt19937& rng)
{
    std::normal_distribution<double> n;
    return Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
}
}  // namespace

TEST(Rotations, SixDOfQuarterTurnAboutZIsItsFirstTwoColumns)
{
    // Rz(90): x -> y, y -> -x.
    const Matrix3d r = Eigen::AngleAxisd(kPi / 2, Vector3d::UnitZ()).toRotationMatrix();
    const Vec6<double> v = sixd_from_matrix(r);
    Vec6<double> expected;
    expected << 0, 1, 0, -1, 0, 0;
    EXPECT_TRUE(v.isApprox(expected, 1e-12)) << v.transpose();
    EXPECT_TRUE(matrix_from_sixd(v).isApprox(r, 1e-12));
}

TEST(Rotations, GramSchmidtRepairsANonOrthogonalSixD)
{
    Vec6<double> v;
    v << 2, 0, 0, 1, 3, 0;  // first column scaled, second skewed towards the first
    const Matrix3d r = matrix_from_sixd(v);
    EXPECT_TRUE(r.isApprox(Matrix3d::Identity(), 1e-12)) << r;
}

TEST(Rotations, AxisAngleOfKnownRotations)
{
    const Vector3d rotvec(0, 0, kPi / 2);
    const Quaterniond q = quaternion_from_axis_angle(rotvec);
    EXPECT_NEAR(q.w(), std::sqrt(0.5), 1e-12);
    EXPECT_NEAR(q.z(), std::sqrt(0.5), 1e-12);
    EXPECT_TRUE(axis_angle_from_quaternion(q).isApprox(rotvec, 1e-12));
    EXPECT_TRUE(quaternion_from_axis_angle(Vector3d(Vector3d::Zero())).isApprox(Quaterniond::Identity()));
    EXPECT_TRUE(axis_angle_from_quaternion(Quaterniond::Identity()).isZero());
    // A tiny angle stays exact rather than dividing by ~0.
    const Vector3d tiny(1e-9, -2e-9, 3e-9);
    EXPECT_TRUE(axis_angle_from_quaternion(quaternion_from_axis_angle(tiny)).isApprox(tiny, 1e-9));
}

TEST(Rotations, HalfTurnAndNearHalfTurnRoundTrip)
{
    for (const double angle : {kPi, kPi - 1e-7, kPi - 1e-4, kPi - 0.01}) {
        const Vector3d axis = Vector3d(1, -2, 0.5).normalized();
        const Vector3d rotvec = angle * axis;
        const Matrix3d r = matrix_from_axis_angle(rotvec);
        const Vector3d back = axis_angle_from_matrix(r);
        EXPECT_NEAR(back.norm(), angle, 1e-6) << angle;
        // At exactly pi, axis and -axis are the same rotation.
        EXPECT_LT(std::min((back - rotvec).norm(), (back + rotvec).norm()), 1e-6) << angle;
        EXPECT_TRUE(matrix_from_axis_angle(back).isApprox(r, 1e-9));
        EXPECT_TRUE(matrix_from_sixd(sixd_from_matrix(r)).isApprox(r, 1e-12));
    }
}

TEST(Rotations, RandomRoundTripsThroughEveryRepresentation)
{
    std::mt19937 rng(3);
    for (int i = 0; i < 1000; ++i) {
        const Quaterniond q = random_rotation(rng);
        const Matrix3d r = q.toRotationMatrix();
        EXPECT_TRUE(matrix_from_sixd(sixd_from_matrix(r)).isApprox(r, 1e-12));
        EXPECT_NEAR(rotation_angle_between(quaternion_from_axis_angle(axis_angle_from_quaternion(q)), q), 0.0, 1e-7);
        EXPECT_TRUE(matrix_from_axis_angle(axis_angle_from_matrix(r)).isApprox(r, 1e-9));
    }
}

TEST(Rotations, AnglesBetween)
{
    const Quaterniond a(Eigen::AngleAxisd(0.3, Vector3d::UnitX()));
    const Quaterniond b(Eigen::AngleAxisd(1.0, Vector3d::UnitX()));
    EXPECT_NEAR(rotation_angle_between(a, b), 0.7, 1e-12);
    // q and -q are the same rotation.
    EXPECT_NEAR(rotation_angle_between(a, Quaterniond(-a.coeffs())), 0.0, 1e-7);
    EXPECT_NEAR(angle_between(Vector3d(1, 0, 0), Vector3d(1, 1, 0)), kPi / 4, 1e-12);
    EXPECT_NEAR(angle_between(Vector3d(1, 0, 0), Vector3d(-1, 0, 0)), kPi, 1e-12);
}
