#include "sim/render/triangle_scene.h"

#include <stdexcept>

#include <gtest/gtest.h>

namespace sage::sim::render {
namespace {

void expect_outward(const TriangleScene& s, const Eigen::Vector3d& center) {
  for (std::size_t i = 0; i < s.triangles.size(); ++i) {
    const auto& t = s.triangles[i];
    const Eigen::Vector3f a = s.vertices[static_cast<std::size_t>(t[0])];
    const Eigen::Vector3f b = s.vertices[static_cast<std::size_t>(t[1])];
    const Eigen::Vector3f c = s.vertices[static_cast<std::size_t>(t[2])];
    const Eigen::Vector3f n = (b - a).cross(c - a);
    EXPECT_GT(n.norm(), 0.0F);
    EXPECT_GT(n.dot((a + b + c) / 3.0F - center.cast<float>()), 0.0F) << "triangle " << i;
  }
}

TEST(TriangleScene, AddBoxMakesTwelveOutwardTriangles) {
  TriangleScene s;
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Vector3d c(1.0, -2.0, 0.5);
  s.add_box(c, R, {0.5, 1.0, 0.25}, 4, 9);
  ASSERT_EQ(s.num_triangles(), 12U);
  EXPECT_EQ(s.vertices.size(), 8U);
  EXPECT_TRUE(s.validation_error().empty());
  for (auto id : s.triangle_instance) EXPECT_EQ(id, 4);
  for (auto cat : s.triangle_category) EXPECT_EQ(cat, 9);
  expect_outward(s, c);
  // Every corner is at the box's half extents in the box frame.
  for (const auto& v : s.vertices) {
    const Eigen::Vector3d local = R.transpose() * (v.cast<double>() - c);
    EXPECT_NEAR(std::abs(local.x()), 0.5, 1e-6);
    EXPECT_NEAR(std::abs(local.y()), 1.0, 1e-6);
    EXPECT_NEAR(std::abs(local.z()), 0.25, 1e-6);
  }
}

TEST(TriangleScene, AddBoxWithReflectionStaysOutward) {
  TriangleScene s;
  const Eigen::Matrix3d mirror = Eigen::Vector3d(1, -1, 1).asDiagonal();
  s.add_box({0, 0, 0}, mirror, {1, 1, 1}, 1, 1);
  expect_outward(s, {0, 0, 0});
}

TEST(TriangleScene, AddBoxRejectsBadExtents) {
  TriangleScene s;
  EXPECT_THROW(s.add_box({0, 0, 0}, Eigen::Matrix3d::Identity(), {1, 0, 1}, 1, 1),
               std::invalid_argument);
}

TEST(TriangleScene, AppendOffsetsIndicesAndBounds) {
  TriangleScene a;
  a.add_box({0, 0, 0}, Eigen::Matrix3d::Identity(), {1, 1, 1}, 1, 1);
  TriangleScene b;
  b.add_box({5, 0, 0}, Eigen::Matrix3d::Identity(), {1, 1, 1}, 2, 3);
  a.append(b);
  EXPECT_EQ(a.num_triangles(), 24U);
  EXPECT_TRUE(a.validation_error().empty());
  EXPECT_EQ(a.triangle_instance.back(), 2);
  for (std::size_t i = 12; i < 24; ++i) {
    EXPECT_GE(a.triangles[i].minCoeff(), 8);
    EXPECT_LE(a.triangles[i].maxCoeff(), 15);
  }
  const auto box = a.bounds();
  EXPECT_FLOAT_EQ(box.min().x(), -1.0F);
  EXPECT_FLOAT_EQ(box.max().x(), 6.0F);
}

TEST(TriangleScene, ValidationFindsProblems) {
  TriangleScene s;
  s.add_triangle({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0, 0);
  EXPECT_TRUE(s.validation_error().empty());
  s.triangles[0][2] = 7;
  EXPECT_NE(s.validation_error().find("out of range"), std::string::npos);
  s.triangles[0][2] = 2;
  s.triangle_category.clear();
  EXPECT_NE(s.validation_error().find("triangle_category"), std::string::npos);
}

}  // namespace
}  // namespace sage::sim::render
