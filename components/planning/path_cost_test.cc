#include "components/planning/path_cost.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/geometry.h"

namespace sage::planning {
namespace {

using Eigen::Vector3d;

// Defaults: v_max 2 m/s, a_max 3 m/s^2, yaw 90 deg/s, 180 deg/s^2, climb 1 m/s.
PathCostModel model() { return std::move(PathCostModel::create(PathCostConfig{})).value(); }

PathCost eval(const std::vector<Vector3d>& p, const PathCostOptions& o = {}) {
  auto r = model().evaluate(p, o);
  EXPECT_TRUE(r.ok());
  return r.value();
}

constexpr double kTol = 1e-12;

TEST(PathCostModel, StraightLine) {
  const PathCost c = eval({Vector3d(0, 0, 0), Vector3d(4, 0, 0)});
  EXPECT_NEAR(c.length_m, 4.0, kTol);
  EXPECT_NEAR(c.total_s, 2.0, kTol);  // 4 m / 2 m/s
  EXPECT_EQ(c.corners, 0);
  // Collinear interior points and zero-length segments change nothing.
  const PathCost d = eval({Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(1, 0, 0),
                           Vector3d(2.5, 0, 0), Vector3d(4, 0, 0)});
  EXPECT_NEAR(d.total_s, 2.0, kTol);
  EXPECT_EQ(d.corners, 0);
}

TEST(PathCostModel, NinetyDegreeCorner) {
  // v_c = v_max cos 90 = 0: (2 - 0)^2 / (2 * 2 * 3) = 1/3 s.
  const PathCost c = eval({Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(2, 2, 0)});
  EXPECT_NEAR(c.cruise_s, 2.0, kTol);
  EXPECT_NEAR(c.corner_s, 1.0 / 3.0, kTol);
  EXPECT_NEAR(c.reversal_s, 0.0, kTol);
  EXPECT_NEAR(c.total_s, 2.0 + 1.0 / 3.0, kTol);
  EXPECT_EQ(c.corners, 1);
  EXPECT_EQ(c.reversals, 0);
}

TEST(PathCostModel, FortyFiveDegreeCorner) {
  // v_c = 2 cos 45 = sqrt 2: (2 - sqrt2)^2 / 12.
  const PathCost c = eval({Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(3, 1, 0)});
  EXPECT_NEAR(c.corner_s, (2.0 - std::sqrt(2.0)) * (2.0 - std::sqrt(2.0)) / 12.0, kTol);
  EXPECT_NEAR(c.cruise_s, (2.0 + std::sqrt(2.0)) / 2.0, kTol);
}

TEST(PathCostModel, Reversal) {
  // Full reversal: v_c = -2: (2 - 2)^2 / 12 + 2 * 2 / 3 = 4/3 s.
  const PathCost c = eval({Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(0, 0, 0)});
  EXPECT_NEAR(c.corner_s, 0.0, kTol);
  EXPECT_NEAR(c.reversal_s, 4.0 / 3.0, kTol);
  EXPECT_NEAR(c.total_s, 2.0 + 4.0 / 3.0, kTol);
  EXPECT_EQ(c.reversals, 1);
  // 135 deg turn: v_c = -sqrt2: (2 - sqrt2)^2 / 12 + 2 sqrt2 / 3.
  const PathCost d = eval({Vector3d(0, 0, 0), Vector3d(2, 0, 0), Vector3d(1, 1, 0)});
  const double s2 = std::sqrt(2.0);
  EXPECT_NEAR(d.corner_s + d.reversal_s, (2.0 - s2) * (2.0 - s2) / 12.0 + 2.0 * s2 / 3.0, kTol);
  EXPECT_EQ(d.reversals, 1);
}

TEST(PathCostModel, Climb) {
  // Vertical 2 m: 2 / 2 (cruise) + 2 / 1 (climb) = 3 s.
  const PathCost c = eval({Vector3d(0, 0, 0), Vector3d(0, 0, 2)});
  EXPECT_NEAR(c.climb_s, 2.0, kTol);
  EXPECT_NEAR(c.total_s, 3.0, kTol);
  // 3 m flat, 90 deg up 1 m: 4/2 + 1/3 + 1 = 3 1/3 s.
  const PathCost d = eval({Vector3d(0, 0, 0), Vector3d(3, 0, 0), Vector3d(3, 0, 1)});
  EXPECT_NEAR(d.total_s, 2.0 + 1.0 / 3.0 + 1.0, kTol);
  // Up and down count |dz| each: 1 + 1 climb.
  const PathCost e = eval({Vector3d(0, 0, 0), Vector3d(1, 0, 1), Vector3d(2, 0, 0)});
  EXPECT_NEAR(e.climb_s, 2.0, kTol);
  EXPECT_NEAR(e.cruise_s, std::sqrt(2.0), kTol);
  EXPECT_NEAR(e.corner_s, 1.0 / 3.0, kTol);  // 90 deg between (1,0,1) and (1,0,-1)
}

TEST(PathCostModel, YawDominated) {
  PathCostOptions o;
  o.start_yaw_rad = 0.0;
  o.end_yaw_rad = common::kPi;
  // 1 m (0.5 s); 180 deg with 90 deg/s, 180 deg/s^2: 180/90 + 90/180 = 2.5 s.
  const PathCost c = eval({Vector3d(0, 0, 0), Vector3d(1, 0, 0)}, o);
  EXPECT_NEAR(c.position_s, 0.5, kTol);
  EXPECT_NEAR(c.yaw_s, 2.5, kTol);
  EXPECT_NEAR(c.total_s, 2.5, kTol);
  // Triangular profile: 20 deg < 45 deg: 2 sqrt(20/180) s; wraps the short way round.
  const double deg = common::kPi / 180.0;
  EXPECT_NEAR(model().yaw_time_s(170 * deg, -170 * deg), 2.0 * std::sqrt(20.0 / 180.0), 1e-9);
  // Exactly at the switch (45 deg): both formulas give 1.0 s.
  EXPECT_NEAR(model().yaw_time_s(0.0, 45 * deg), 1.0, 1e-9);
  // Position-dominated when the yaw change is small.
  o.end_yaw_rad = 10 * deg;
  const PathCost d = eval({Vector3d(0, 0, 0), Vector3d(4, 0, 0)}, o);
  EXPECT_NEAR(d.total_s, 2.0, kTol);
  // Only one yaw: no yaw time.
  o.start_yaw_rad.reset();
  EXPECT_EQ(eval({Vector3d(0, 0, 0), Vector3d(1, 0, 0)}, o).yaw_s, 0.0);
}

TEST(PathCostModel, StartVelocity) {
  const std::vector<Vector3d> p{Vector3d(0, 0, 0), Vector3d(2, 0, 0)};
  PathCostOptions o;
  o.start_velocity_m_s = Vector3d(2, 0, 0);  // already at cruise along the path
  EXPECT_NEAR(eval(p, o).total_s, 1.0, kTol);
  o.start_velocity_m_s = Vector3d::Zero();  // from hover: v_max / (2 a_max)
  EXPECT_NEAR(eval(p, o).total_s, 1.0 + 1.0 / 3.0, kTol);
  o.start_velocity_m_s = Vector3d(-1, 0, 0);  // flying away: (2-1)^2/12 + 2*1/3
  EXPECT_NEAR(eval(p, o).total_s, 1.0 + 1.0 / 12.0 + 2.0 / 3.0, kTol);
  o.start_velocity_m_s = Vector3d(4, 0, 0);  // capped to v_max
  EXPECT_NEAR(eval(p, o).total_s, 1.0, kTol);
  o.start_velocity_m_s = Vector3d(0, 3, 0);  // perpendicular: v_c = 0
  EXPECT_NEAR(eval(p, o).total_s, 1.0 + 1.0 / 3.0, kTol);
}

TEST(PathCostModel, DegenerateAndBadInput) {
  EXPECT_EQ(eval({}).total_s, 0.0);
  EXPECT_EQ(eval({Vector3d(1, 2, 3)}).total_s, 0.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(model().evaluate({Vector3d(0, 0, 0), Vector3d(nan, 0, 0)}).ok());
  PathCostOptions o;
  o.start_velocity_m_s = Vector3d(nan, 0, 0);
  EXPECT_FALSE(model().evaluate({Vector3d(0, 0, 0), Vector3d(1, 0, 0)}, o).ok());
  o = PathCostOptions{};
  o.start_yaw_rad = 0.0;
  o.end_yaw_rad = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(model().evaluate({Vector3d(0, 0, 0), Vector3d(1, 0, 0)}, o).ok());
  PathCostConfig bad;
  bad.v_max_m_s = 0.0;
  EXPECT_FALSE(PathCostModel::create(bad).ok());
  bad = PathCostConfig{};
  bad.yaw_acc_max_deg_s2 = -1.0;
  EXPECT_FALSE(PathCostModel::create(bad).ok());
}

TEST(PathCostModel, CornerTimeHelper) {
  const PathCostModel m = model();
  EXPECT_NEAR(m.corner_time_s(2.0), 0.0, kTol);
  EXPECT_NEAR(m.corner_time_s(0.0), 1.0 / 3.0, kTol);
  EXPECT_NEAR(m.corner_time_s(-2.0), 4.0 / 3.0, kTol);
}

}  // namespace
}  // namespace sage::planning
