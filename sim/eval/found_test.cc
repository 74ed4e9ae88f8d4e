#include "sim/eval/found.h"

#include <gtest/gtest.h>

namespace sage::sim::eval {
namespace {

using Eigen::Vector3d;

Scene two_objects() {
  Scene scene;
  SceneObject chair;
  chair.instance_id = 3;
  chair.category = "Chair";
  // Rotated by 45 deg: its axis-aligned hull is 0.707 m wide around (2, 2).
  chair.bounds = OrientedBox::FromCenterSizeYaw({2.0, 2.0, 0.45}, {0.5, 0.5, 0.9}, M_PI / 4);
  SceneObject table;
  table.instance_id = 4;
  table.category = "DiningTable";
  table.bounds = OrientedBox::FromMinMax({4.0, 1.0, 0.0}, {5.0, 3.0, 0.8});
  scene.objects = {chair, table};
  return scene;
}

FoundObject box(Vector3d lo, Vector3d hi, double norm, uint32_t id) {
  FoundObject f;
  f.box_min_m = lo;
  f.box_max_m = hi;
  f.normalized_similarity = norm;
  f.id = id;
  return f;
}

TEST(FoundObjects, MatchesByShareOfTheFoundBox) {
  const Scene scene = two_objects();
  const std::vector<TargetObject> targets = relevant_targets(scene, {"Chair"});
  ASSERT_EQ(targets.size(), 1u);
  const std::vector<FoundObject> found = {
      box({1.8, 1.8, 0.1}, {2.2, 2.2, 0.8}, 1.0, 1),   // inside the chair's hull
      box({4.5, 2.5, 0.0}, {5.5, 3.5, 0.8}, 0.9, 2),   // a quarter on the table
      box({7.0, 7.0, 0.0}, {7.5, 7.5, 0.5}, 0.8, 3),   // on nothing
      box({1.9, 1.9, 0.0}, {2.1, 2.1, 0.5}, 0.3, 4)};  // on the chair, but weak
  const FoundReport r = match_found(scene, targets, found);
  ASSERT_EQ(r.matches.size(), 4u);
  EXPECT_EQ(r.matches[0].instance_id, 3);
  EXPECT_TRUE(r.matches[0].target);
  EXPECT_NEAR(r.matches[0].overlap_fraction, 1.0, 1e-12);
  EXPECT_EQ(r.matches[1].instance_id, 4);
  EXPECT_EQ(r.matches[1].category, "DiningTable");
  EXPECT_FALSE(r.matches[1].target);
  EXPECT_NEAR(r.matches[1].overlap_fraction, 0.25, 1e-12);
  EXPECT_EQ(r.matches[2].instance_id, 0);
  EXPECT_EQ(r.matches[3].instance_id, 3);
  EXPECT_EQ(r.strong, 3);
  EXPECT_EQ(r.strong_on_targets, 1);
  EXPECT_EQ(r.targets_found, 1);
  EXPECT_EQ(r.targets, 1);
  // Below the overlap threshold: no match.
  const FoundReport strict = match_found(scene, targets, found, 0.5, 0.3);
  EXPECT_EQ(strict.matches[1].instance_id, 0);
  // The weak instance alone does not find the chair.
  const std::vector<FoundObject> weak = {found[3]};
  EXPECT_EQ(match_found(scene, targets, weak).targets_found, 0);
}

TEST(FoundObjects, TableListsStrongInstancesMostSimilarFirst) {
  const Scene scene = two_objects();
  const std::vector<TargetObject> targets = relevant_targets(scene, {"Chair"});
  std::vector<FoundObject> found = {box({4.5, 2.5, 0.0}, {5.5, 3.5, 0.8}, 0.6, 7),
                                    box({1.8, 1.8, 0.1}, {2.2, 2.2, 0.8}, 1.0, 9),
                                    box({7.0, 7.0, 0.0}, {7.5, 7.5, 0.5}, 0.2, 11)};
  found[1].reached_1m = true;
  const std::string t = found_table(found, match_found(scene, targets, found));
  const auto p9 = t.find("| 9 |"), p7 = t.find("| 7 |");
  ASSERT_NE(p9, std::string::npos);
  ASSERT_NE(p7, std::string::npos);
  EXPECT_LT(p9, p7);
  EXPECT_EQ(t.find("| 11 |"), std::string::npos);
  EXPECT_NE(t.find("Chair #3 (target), 100 %"), std::string::npos) << t;
  EXPECT_NE(t.find("DiningTable #4, 25 %"), std::string::npos) << t;
  EXPECT_NE(t.find("3 instances, 2 at >= 0.50 of the running max, 1 of them on a target; 1 of 1 "
                   "targets found."),
            std::string::npos)
      << t;
}

}  // namespace
}  // namespace sage::sim::eval
