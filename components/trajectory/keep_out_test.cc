#include "components/trajectory/keep_out.h"

#include <limits>

#include <gtest/gtest.h>

#include "components/trajectory/testing/lines.h"

namespace sage::trajectory {
namespace {

using Eigen::Vector3d;

using testing::line;

TEST(KeepOut, TheFirstSampleInsideAZoneIsReportedWithItsZone) {
  // +x at 1 m/s from x = 0 for 6 s; zones at x in [2.5, 3] (off the line) and [4, 5].
  const PolyTrajectory traj = line(Vector3d(0.0, 0.0, 1.0), Vector3d(1.0, 0, 0), 6.0);
  const std::vector<Eigen::AlignedBox3d> zones{{Vector3d(2.5, 0.5, 0.0), Vector3d(3.0, 1.0, 2.0)},
                                               {Vector3d(4.0, -1.0, 0.0), Vector3d(5.0, 1.0, 2.0)}};
  const auto e = first_keep_out_entry(traj, zones);
  ASSERT_TRUE(e.has_value());
  EXPECT_EQ(e->zone, 1u);
  EXPECT_NEAR(e->t_s, 4.0, 1e-9);  // a closed box: the sample at its face counts
  EXPECT_NEAR(e->position_m.x(), 4.0, 1e-9);
  EXPECT_EQ(e->describe(), "crosses keep-out box 2 at t = 4.00 s, (4.00, 0.00, 1.00)");
  // Stopping short of it, or no zones: nothing.
  EXPECT_FALSE(first_keep_out_entry(line(Vector3d(0, 0, 1), Vector3d(1, 0, 0), 3.9), zones));
  EXPECT_FALSE(first_keep_out_entry(traj, {}));
  // The end sample counts although the step does not land on it.
  const std::vector<Eigen::AlignedBox3d> near_end{
      {Vector3d(4.002, -1.0, 0.0), Vector3d(5.0, 1.0, 2.0)}};
  const auto end =
      first_keep_out_entry(line(Vector3d(0, 0, 1), Vector3d(1, 0, 0), 4.005), near_end, 0.5);
  ASSERT_TRUE(end.has_value());
  EXPECT_NEAR(end->t_s, 4.005, 1e-9);
  // A non-finite sample is refused as an entry too.
  PolyTrajectory bad = traj;
  bad.segments[0].cx[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_TRUE(first_keep_out_entry(bad, zones).has_value());
}

}  // namespace
}  // namespace sage::trajectory
