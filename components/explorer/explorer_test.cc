// Explorer state machine: input validation, mission life cycle, and closed-loop missions in
// analytic scenes with a perfectly tracking vehicle (odometry = commanded trajectory).
#include "components/explorer/explorer.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include <gtest/gtest.h>

#include "components/common/bytes.h"
#include "components/common/geometry.h"
#include "components/mapping/testing/reference_voxel_map.h"

namespace sage::explorer {
namespace {

using common::Time;
using Eigen::Vector3d;

ExplorerConfig test_config() {
  ExplorerConfig c;
  c.exploration.frontier.cluster_min_voxels = 30;
  c.map.pixel_stride = 2;
  return without_wall_clock_caps(c);  // results must not depend on the machine's load
}

common::PinholeIntrinsics small_camera() {
  common::PinholeIntrinsics K;
  K.width = 160;
  K.height = 120;
  K.fx = K.fy = 80;
  K.cx = 79.5;
  K.cy = 59.5;
  return K;
}

common::Odometry odom_at(Time t, const Vector3d& p, double yaw) {
  common::Odometry o;
  o.stamp = t;
  o.T_world_body.position = p;
  o.T_world_body.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Vector3d::UnitZ()));
  return o;
}

TEST(Explorer, MissionLifeCycleAndBadInput) {
  common::ManualClock clock(Time::from_seconds(1));
  auto e = Explorer::create(test_config(), clock);
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_EQ(e->state(), State::kIdle);
  mission::MissionRequest m;
  m.planner = mission::Planner::kFalcon;
  m.box = mission::TaskBox{Vector3d(0, 0, 0), Vector3d(0, 5, 3)};  // empty in x
  EXPECT_FALSE(e->start(m).ok());
  m.box->max_m = Vector3d(5, 5, 3);
  m.planner = mission::Planner::kSage;  // a semantic planner without a query
  auto s = e->start(m);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("needs a query"), std::string::npos) << s.error().message;
  m.command = mission::Command::kStop;
  m.planner = mission::Planner::kFalcon;
  EXPECT_FALSE(e->start(m).ok());  // not a START
  m.command = mission::Command::kStart;
  ASSERT_TRUE(e->start(m).ok());
  EXPECT_EQ(e->state(), State::kInit);
  EXPECT_FALSE(e->start(m).ok());  // already running
  // A depth frame before camera info is an error and changes nothing.
  common::Image depth = common::Image::create(160, 120, common::Encoding::kDepth32FC1);
  EXPECT_FALSE(e->on_depth(depth, Time::from_seconds(1)).ok());
  EXPECT_FALSE(e->on_odometry(odom_at(Time::from_seconds(1), Vector3d(NAN, 0, 0), 0)).ok());
  common::PinholeIntrinsics bad = small_camera();
  bad.fx = -1;
  EXPECT_FALSE(e->on_camera_info(bad, Time()).ok());
  // Without inputs the mission stays in INIT.
  auto st = e->step(Time::from_seconds(2));
  EXPECT_FALSE(st.trajectory);
  EXPECT_EQ(e->state(), State::kInit);
  e->stop(Time::from_seconds(3), "operator");
  EXPECT_EQ(e->state(), State::kStopped);
  EXPECT_EQ(e->status().message, "operator");
}

struct MissionOutcome {
  State state = State::kIdle;
  double sim_s = 0.0;
  double explored_m3 = 0.0;
  double free_m3 = 0.0;  // ground-truth free space (inside the room, outside solids and zones)
  double known_free_m3 = 0.0;  // ... of it known to the map
  uint32_t replans = 0;
  double min_clearance_m = 1e9;  // of the flown positions to the scene's walls and solids
  Vector3d final_position = Vector3d::Zero();
  std::string message;
  uint64_t patches_fused = 0;
  double best_instance_similarity = 0.0;  // normalised, sage / semantics
  double saved_elapsed_s = -1.0;          // restart_at_s: mission time at the save
  std::string resumed_message;
  Vector3d best_instance_m = Vector3d::Zero();
  uint64_t replans_from_odometry = 0;
  double max_start_jump_m = 0.0;         // |trajectory position at receipt - vehicle position|
  double min_keep_out_distance_m = 1e9;  // of the flown positions to the keep-out zones
  int64_t keep_out_voxels = 0;
  std::vector<mission::GoalDecision> decisions;  // the goal trace
};

// Simulated patches for the semantic planners: a 7x7 grid over the centre crop whose patch
// is the query direction (e0) where the patch's centre ray hits `target`, else e1.
// The test encoder's text embeddings: "table" is the target's direction e0, "wall" that of
// every other surface (e1), "lamp" matches nothing (e2), anything else e3.
std::vector<float> test_embedding(const std::string& text) {
  if (text == "table") return {1, 0, 0, 0};
  if (text == "wall") return {0, 1, 0, 0};
  if (text == "lamp") return {0, 0, 1, 0};
  return {0, 0, 0, 1};
}

std::shared_ptr<const clip::PatchEmbeddings> test_patches(const common::Image& depth,
                                                          const common::PinholeIntrinsics& K,
                                                          const Eigen::Isometry3d& T_wc,
                                                          const mapping::testing::Box& target) {
  auto p = std::make_shared<clip::PatchEmbeddings>();
  p->model_id = "test-model";
  p->feature_type = "test";
  p->rows = p->cols = 7;
  p->dim = 4;
  p->image_width = depth.width;
  p->image_height = depth.height;
  p->crop = clip::grid_crop(depth.width, depth.height, clip::CropMode::kCenter);
  p->global = {1, 0, 0, 0};
  for (uint32_t r = 0; r < 7; ++r) {
    for (uint32_t c = 0; c < 7; ++c) {
      const double x = static_cast<double>(p->crop.x) +
                       (c + 0.5) * static_cast<double>(p->crop.width) / 7.0 - 0.5;
      const double y = static_cast<double>(p->crop.y) +
                       (r + 0.5) * static_cast<double>(p->crop.height) / 7.0 - 0.5;
      const auto u = static_cast<uint32_t>(x), v = static_cast<uint32_t>(y);
      const float d = depth.at<float>(u, v);  // 32FC1, NaN = no return
      bool hit = false;
      if (std::isfinite(d) && d > 0.0f) {
        const Vector3d w = T_wc * K.unproject(x, y, static_cast<double>(d));
        hit = (w.array() >= target.min.array() - 0.1).all() &&
              (w.array() <= target.max.array() + 0.1).all();
      }
      const std::vector<float> e =
          hit ? std::vector<float>{1, 0, 0, 0} : std::vector<float>{0, 1, 0, 0};
      p->patches.insert(p->patches.end(), e.begin(), e.end());
    }
  }
  return p;
}

double clearance(const mapping::testing::Scene& scene, const Vector3d& p) {
  double d = 1e9;
  const auto& r = *scene.room;
  for (int a = 0; a < 3; ++a) d = std::min({d, p[a] - r.min[a], r.max[a] - p[a]});
  for (const auto& s : scene.solids) {
    const Vector3d q = p.cwiseMax(s.min).cwiseMin(s.max);
    d = std::min(d, (p - q).norm());
  }
  return d;
}

MissionOutcome fly(const mapping::testing::Scene& scene, const Vector3d& box_min,
                   const Vector3d& box_max, const Vector3d& start, double max_s,
                   const std::string& planner = "falcon",
                   const mapping::testing::Box& target = {Vector3d::Zero(), Vector3d::Zero()},
                   double hover_from_s = -1.0, double hover_s = 0.0,
                   std::optional<ExplorerConfig> config = std::nullopt,
                   const std::vector<mission::TaskBox>& keep_out = {}, double budget_s = 0.0,
                   mission::Mode mode = mission::Mode::kMap,
                   std::vector<mission::Query> queries = {{"table", 1.0}},
                   double restart_at_s = -1.0, const std::string& snapshot_dir = "") {
  common::ManualClock clock(Time::from_seconds(100));
  auto cfg = config.value_or(test_config());
  auto e = std::move(Explorer::create(cfg, clock)).value();
  const auto K = small_camera();
  const Eigen::Isometry3d T_body_camera =
      std::move(mapping::DepthIntegrator::create(cfg.integrator)).value().T_body_camera();
  mission::MissionRequest m;
  m.box = mission::TaskBox{box_min, box_max};
  m.planner = mission::parse_planner(planner).value();
  if (mission::is_semantic(m.planner)) m.queries = queries;
  m.keep_out = keep_out;
  m.time_budget_s = budget_s;
  m.mode = mode;
  const Time t_start = Time::from_seconds(100);
  EXPECT_TRUE(e.start(m).ok());
  EXPECT_TRUE(e.on_camera_info(K, Time()).ok());
  std::optional<trajectory::PolyTrajectory> traj;
  MissionOutcome out;
  Vector3d p = start;
  double yaw = 0.3;
  const double dt = 1.0 / 30.0;
  for (int tick = 0; tick * dt < max_s; ++tick) {
    const Time t = t_start + common::Duration::from_seconds(tick * dt);
    clock.set(t);
    const double mission_s = (t - t_start).seconds();
    const bool hovering = hover_from_s >= 0 && mission_s >= hover_from_s &&
                          mission_s < hover_from_s + hover_s;  // the vehicle holds (PAUSE)
    if (traj && t >= traj->t0 && !hovering) {
      const auto sp = traj->sample(t);
      p = sp.position;
      yaw = sp.yaw_rad;
    }
    out.min_clearance_m = std::min(out.min_clearance_m, clearance(scene, p));
    for (const auto& z : keep_out) {  // distance of the flown position to each zone
      const Vector3d q = p.cwiseMax(z.min_m).cwiseMin(z.max_m);
      out.min_keep_out_distance_m = std::min(out.min_keep_out_distance_m, (p - q).norm());
    }
    EXPECT_TRUE(e.on_odometry(odom_at(t, p, yaw)).ok());
    if (tick % 2 == 0) {
      Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
      T_wb.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix();
      T_wb.translation() = p;
      const auto img = mapping::testing::render_depth(scene, K, T_wb * T_body_camera);
      auto s = e.on_depth(img, t);
      EXPECT_TRUE(s.ok()) << s.error().message;
      if (planner != "falcon" && tick % 8 == 0) {
        // The query embedding arrives a little after START; until then the mission waits.
        if (tick == 8) {
          EXPECT_EQ(e.state(), State::kInit);
          for (const auto& q : m.queries) {  // the test patches: the target e0, the rest e1
            EXPECT_TRUE(e.on_query_embedding({"test-model", q.text, test_embedding(q.text)}).ok());
          }
        }
        auto ps = e.on_patches(test_patches(img, K, T_wb * T_body_camera, target), t);
        EXPECT_TRUE(ps.ok() || tick < 8) << ps.error().message;
      }
    }
    if (restart_at_s >= 0.0 && mission_s >= restart_at_s) {
      // The explorer process is restarted: save, a new explorer resumes from the snapshot
      // (the vehicle holds meanwhile: its trajectory is dropped).
      restart_at_s = -1.0;
      const auto s = e.save(snapshot_dir);
      EXPECT_TRUE(s.ok()) << s.error().message;
      out.saved_elapsed_s = e.status().elapsed_s;
      e = std::move(Explorer::create(cfg, clock)).value();
      const auto r = e.resume(snapshot_dir);
      EXPECT_TRUE(r.ok()) << r.error().message;
      out.resumed_message = e.status().message;
      EXPECT_TRUE(e.on_camera_info(K, Time()).ok());
      traj.reset();
    }
    auto st = e.step(t);
    if (st.decision) out.decisions.push_back(*st.decision);
    if (st.trajectory) {
      traj = st.trajectory;
      out.max_start_jump_m = std::max(out.max_start_jump_m, (traj->sample(t).position - p).norm());
    }
    if (!e.running()) {
      out.sim_s = (t - t_start).seconds();
      break;
    }
  }
  out.state = e.state();
  out.message = e.status().message;
  out.explored_m3 = e.status().explored_m3;
  out.replans = e.status().replan_count;
  out.final_position = p;
  out.patches_fused = e.status().patches_fused;
  out.replans_from_odometry = e.status().replans_from_odometry;
  out.keep_out_voxels = e.status().keep_out_voxels;
  if (e.semantics() != nullptr) {
    // The most similar instance nearest the target (patches also cover some floor).
    const Vector3d tc = (target.min + target.max) / 2;
    for (const auto& i : e.semantics()->memory().instances()) {
      const double s = static_cast<double>(i.normalized_similarity);
      if (s > out.best_instance_similarity + 1e-6 ||
          (s > out.best_instance_similarity - 1e-6 &&
           (i.centroid_m - tc).norm() < (out.best_instance_m - tc).norm())) {
        out.best_instance_similarity = static_cast<double>(i.normalized_similarity);
        out.best_instance_m = i.centroid_m;
      }
    }
  }
  const auto& map = *e.map();
  int64_t free_voxels = 0, known_free = 0;
  for (int k = 0; k < map.dims().z(); ++k) {
    for (int j = 0; j < map.dims().y(); ++j) {
      for (int i = 0; i < map.dims().x(); ++i) {
        const Vector3d c = map.center_of({i, j, k});
        if (clearance(scene, c) <= 0.0) continue;
        bool in_zone = false;  // keep-out voxels are known (occupied) by construction
        for (const auto& z : keep_out) {
          in_zone |= (c.array() >= z.min_m.array()).all() && (c.array() <= z.max_m.array()).all();
        }
        if (in_zone) continue;
        ++free_voxels;
        known_free += map.state({i, j, k}) != mapping::VoxelState::kUnknown ? 1 : 0;
      }
    }
  }
  out.free_m3 = static_cast<double>(free_voxels) * std::pow(map.resolution_m(), 3);
  out.known_free_m3 = static_cast<double>(known_free) * std::pow(map.resolution_m(), 3);
  return out;
}

mapping::testing::Scene two_rooms() {
  mapping::testing::Scene scene;
  scene.room = {Vector3d(0, 0, 0), Vector3d(10, 5, 2.6)};
  scene.solids.push_back({Vector3d(4.9, 0, 0), Vector3d(5.1, 3.6, 2.6)});  // wall, 1.2 m door
  scene.solids.push_back({Vector3d(4.9, 4.8, 0), Vector3d(5.1, 5, 2.6)});
  scene.solids.push_back({Vector3d(7.5, 1.0, 0), Vector3d(8.3, 1.8, 0.8)});  // a table
  scene.solids.push_back({Vector3d(1.0, 3.5, 0), Vector3d(1.6, 4.1, 1.8)});  // a cupboard
  return scene;
}

TEST(ExplorerMission, AfterAHoldTheNextPlanStartsWhereTheVehicleIs) {
  const auto scene = two_rooms();
  // Following perfectly, every plan starts on the running trajectory.
  const auto tracked =
      fly(scene, Vector3d(0, 0, 0), Vector3d(10, 5, 2.6), Vector3d(1.5, 1.5, 1.2), 12.0);
  EXPECT_EQ(tracked.replans_from_odometry, 0u);
  // The vehicle holds for 4 s at 3 s (a VOXL bridge HOLD): the plans made meanwhile start
  // at the vehicle, not where the old trajectory would have taken it.
  const auto held = fly(scene, Vector3d(0, 0, 0), Vector3d(10, 5, 2.6), Vector3d(1.5, 1.5, 1.2),
                        12.0, "falcon", {Vector3d::Zero(), Vector3d::Zero()}, 3.0, 4.0);
  EXPECT_GE(held.replans_from_odometry, 1u);
  EXPECT_LT(held.max_start_jump_m, 0.3);
  EXPECT_GT(held.min_clearance_m, 0.0);
}

TEST(ExplorerMission, TwoRoomsFinishesCoveredWithoutCollision) {
  const auto r = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                     Vector3d(2, 2, 1.2), 300.0);
  std::printf(
      "two rooms: %s after %.1f s sim, %u replans, explored %.1f m^3, known free %.1f of "
      "%.1f m^3, min clearance %.2f m\n",
      std::string(to_string(r.state)).c_str(), r.sim_s, r.replans, r.explored_m3, r.known_free_m3,
      r.free_m3, r.min_clearance_m);
  EXPECT_EQ(r.state, State::kFinished) << to_string(r.state);
  EXPECT_GE(r.known_free_m3, 0.95 * r.free_m3) << r.known_free_m3 << " of " << r.free_m3;
  EXPECT_GT(r.min_clearance_m, 0.2);  // never closer than 0.2 m to a surface
  EXPECT_GT(r.replans, 3u);
  EXPECT_LT(r.sim_s, 300.0);
}

// A keep-out zone over the far end of the second room (around the table): the mission
// maps everything else and finishes, and the vehicle never comes within the trajectory
// check's safety radius of the zone.
TEST(ExplorerMission, AKeepOutZoneIsNeverEnteredAndTheRestIsMapped) {
  const mission::TaskBox zone{Vector3d(7.0, 0.0, 0.0), Vector3d(10.0, 2.5, 2.6)};
  const auto r =
      fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8), Vector3d(2, 2, 1.2),
          300.0, "falcon", {Vector3d::Zero(), Vector3d::Zero()}, -1.0, 0.0, std::nullopt, {zone});
  std::printf(
      "keep-out: %s after %.1f s sim, %u replans, %ld locked voxels, nearest %.2f m to "
      "the zone, known free %.1f of %.1f m^3\n",
      std::string(to_string(r.state)).c_str(), r.sim_s, r.replans,
      static_cast<long>(r.keep_out_voxels), r.min_keep_out_distance_m, r.known_free_m3, r.free_m3);
  EXPECT_EQ(r.state, State::kFinished) << r.message;
  EXPECT_GT(r.keep_out_voxels, 0);
  EXPECT_GT(r.min_keep_out_distance_m, 0.25);  // outside it by about the safety radius
  EXPECT_GT(r.min_clearance_m, 0.2);
  EXPECT_GE(r.known_free_m3, 0.95 * r.free_m3);  // the free space outside the zone
}

// A 12 s budget on the two rooms (the whole map takes about 17 s): the vehicle explores,
// turns back in time and finishes hovering at the start, within the budget.
TEST(ExplorerMission, ATimeBudgetBringsTheVehicleBackToTheStartInTime) {
  const Vector3d start(2, 2, 1.2);
  const auto r =
      fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8), start, 60.0, "falcon",
          {Vector3d::Zero(), Vector3d::Zero()}, -1.0, 0.0, std::nullopt, {}, 12.0);
  std::printf("budget: %s after %.1f s sim: %s; %.2f m from the start, explored %.1f m^3\n",
              std::string(to_string(r.state)).c_str(), r.sim_s, r.message.c_str(),
              (r.final_position - start).norm(), r.explored_m3);
  EXPECT_EQ(r.state, State::kFinished) << r.message;
  EXPECT_NE(r.message.find("returned to the start for the time budget"), std::string::npos)
      << r.message;
  EXPECT_LE(r.sim_s, 12.0);
  EXPECT_LT((r.final_position - start).norm(), 0.3);
  EXPECT_GT(r.explored_m3, 30.0);  // it did explore before turning back
  EXPECT_GT(r.min_clearance_m, 0.2);
  // Without a budget the same mission maps everything and ends elsewhere.
  const auto free =
      fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8), start, 60.0);
  EXPECT_GT(free.sim_s, 12.0);
  EXPECT_GT(free.explored_m3, r.explored_m3);
}

// Search mode: SAGE ends the mission once it has reached the table (the only instance whose
// patches match the query), well before the map is complete; with nothing matching in the
// rooms the same search covers the whole map and finishes as a map mission does.
TEST(ExplorerMission, ASearchEndsWhenTheTargetIsReachedOrTheMapIsComplete) {
  const mapping::testing::Box table{Vector3d(7.5, 1.0, 0), Vector3d(8.3, 1.8, 0.8)};
  const auto map_mode = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                            Vector3d(2, 2, 1.2), 300.0, "sage", table);
  const auto search =
      fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8), Vector3d(2, 2, 1.2),
          300.0, "sage", table, -1.0, 0.0, std::nullopt, {}, 0.0, mission::Mode::kSearch);
  std::printf("search: %s after %.1f s (map mode %.1f s): %s\n",
              std::string(to_string(search.state)).c_str(), search.sim_s, map_mode.sim_s,
              search.message.c_str());
  EXPECT_EQ(search.state, State::kFinished) << search.message;
  EXPECT_NE(search.message.find("search: 1 instance matching 'table' reached"), std::string::npos)
      << search.message;
  EXPECT_LT(search.sim_s, map_mode.sim_s);
  EXPECT_LT(search.explored_m3, map_mode.explored_m3);
  // Nothing in the rooms matches: the search maps everything.
  const mapping::testing::Box nowhere{Vector3d(-9, -9, -9), Vector3d(-8, -8, -8)};
  const auto none =
      fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8), Vector3d(2, 2, 1.2),
          300.0, "sage", nowhere, -1.0, 0.0, std::nullopt, {}, 0.0, mission::Mode::kSearch);
  EXPECT_EQ(none.state, State::kFinished) << none.message;
  EXPECT_EQ(none.message.find("search:"), std::string::npos) << none.message;
  EXPECT_GE(none.known_free_m3, 0.95 * none.free_m3);
}

// Search with several queries ends only when every query has its instances: table + wall
// (every surface) ends at the table; table + lamp (nothing is a lamp) maps everything.
TEST(ExplorerMission, ASearchForSeveralQueriesNeedsEveryOne) {
  const mapping::testing::Box table{Vector3d(7.5, 1.0, 0), Vector3d(8.3, 1.8, 0.8)};
  const auto both = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                        Vector3d(2, 2, 1.2), 300.0, "sage", table, -1.0, 0.0, std::nullopt, {}, 0.0,
                        mission::Mode::kSearch, {{"table", 1.0}, {"wall", 0.5}});
  std::printf("search table + wall: %s after %.1f s: %s\n",
              std::string(to_string(both.state)).c_str(), both.sim_s, both.message.c_str());
  EXPECT_EQ(both.state, State::kFinished) << both.message;
  EXPECT_NE(both.message.find("search: every query has 1 reached instance (table 1, wall"),
            std::string::npos)
      << both.message;
  const auto lamp = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                        Vector3d(2, 2, 1.2), 300.0, "sage", table, -1.0, 0.0, std::nullopt, {}, 0.0,
                        mission::Mode::kSearch, {{"table", 1.0}, {"lamp", 1.0}});
  std::printf("search table + lamp: %s after %.1f s: %s\n",
              std::string(to_string(lamp.state)).c_str(), lamp.sim_s, lamp.message.c_str());
  EXPECT_EQ(lamp.state, State::kFinished) << lamp.message;
  EXPECT_EQ(lamp.message.find("search:"), std::string::npos) << lamp.message;
  EXPECT_GE(lamp.known_free_m3, 0.95 * lamp.free_m3);
  EXPECT_GT(lamp.sim_s, both.sim_s);
}

// The queries of a mission: the first plan waits for every START query's embedding; ADD_QUERY,
// REMOVE_QUERY and SET_QUERY change them while it flies; bad changes change nothing.
TEST(ExplorerQueries, QueriesJoinWithTheirEmbeddingsAndChangeWhileItFlies) {
  common::ManualClock clock(Time::from_seconds(10));
  auto e = std::move(Explorer::create(test_config(), clock)).value();
  mission::MissionRequest m;
  m.box = mission::TaskBox{Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8)};
  m.planner = mission::Planner::kSage;
  m.queries = {{"table", 1.0}, {"lamp", 2.0}};
  ASSERT_TRUE(e.start(m).ok());
  EXPECT_EQ(e.pending_queries(), (std::vector<std::string>{"table", "lamp"}));
  EXPECT_TRUE(e.waiting_for_query());
  EXPECT_EQ(e.status().query, "table, lamp:2");
  ASSERT_EQ(e.status().queries.size(), 2u);
  EXPECT_FALSE(e.status().queries[1].embedded);
  const auto K = small_camera();
  ASSERT_TRUE(e.on_camera_info(K, Time()).ok());
  const Eigen::Isometry3d T_body_camera =
      std::move(mapping::DepthIntegrator::create(test_config().integrator)).value().T_body_camera();
  auto feed = [&](double t_s) {
    const Time t = Time::from_seconds(t_s);
    clock.set(t);
    EXPECT_TRUE(e.on_odometry(odom_at(t, Vector3d(2, 2, 1.2), 0.0)).ok());
    Eigen::Isometry3d T_wb = Eigen::Isometry3d::Identity();
    T_wb.translation() = Vector3d(2, 2, 1.2);
    EXPECT_TRUE(
        e.on_depth(mapping::testing::render_depth(two_rooms(), K, T_wb * T_body_camera), t).ok());
    return e.step(t);
  };
  EXPECT_TRUE(e.on_query_embedding({"test-model", "table", test_embedding("table")}).ok());
  EXPECT_FALSE(e.on_query_embedding({"test-model", "sofa", test_embedding("sofa")}).ok())
      << "not a query of the mission";
  feed(10.0);
  feed(10.1);
  EXPECT_EQ(e.state(), State::kInit) << "the lamp's embedding is still awaited";
  EXPECT_TRUE(e.on_query_embedding({"test-model", "lamp", test_embedding("lamp")}).ok());
  EXPECT_FALSE(e.waiting_for_query());
  feed(10.2);
  EXPECT_NE(e.state(), State::kInit);
  const auto& mem = e.semantics()->memory();
  ASSERT_EQ(mem.queries().size(), 2u);
  EXPECT_FLOAT_EQ(mem.relative_weight(0), 0.5f);  // table 1 of lamp 2
  EXPECT_TRUE(e.status().queries[1].embedded);

  mission::MissionRequest c;
  c.command = mission::Command::kAddQuery;
  c.queries = {{"door", 3.0}, {"table", 6.0}};  // a new one, and the table reweighted
  auto add = e.change_queries(c);
  ASSERT_TRUE(add.ok()) << add.error().message;
  EXPECT_EQ(*add, std::vector<std::string>{"door"});
  EXPECT_EQ(e.pending_queries(), std::vector<std::string>{"door"});
  EXPECT_FLOAT_EQ(mem.relative_weight(*mem.query_index("table")), 1.0f);  // 6 is now the top
  EXPECT_EQ(e.status().query, "table:6, lamp:2, door:3");
  feed(10.3);
  EXPECT_NE(e.state(), State::kInit) << "a query added mid-flight does not hold the vehicle";
  EXPECT_TRUE(e.on_query_embedding({"test-model", "door", test_embedding("door")}).ok());
  EXPECT_EQ(mem.queries().size(), 3u);

  c.command = mission::Command::kRemoveQuery;
  c.queries = {{"table", 1.0}};
  ASSERT_TRUE(e.change_queries(c).ok());
  EXPECT_FALSE(mem.query_index("table"));
  EXPECT_EQ(e.status().query, "lamp:2, door:3");
  c.queries = {{"sofa", 1.0}};
  EXPECT_NE(e.change_queries(c).error().message.find("no query 'sofa'"), std::string::npos);
  c.queries = {{"lamp", 1.0}, {"door", 1.0}};
  EXPECT_NE(e.change_queries(c).error().message.find("at least one query"), std::string::npos);
  EXPECT_EQ(e.status().query, "lamp:2, door:3") << "a refused change changes nothing";
  c.command = mission::Command::kAddQuery;
  c.queries = {{"lamp", 0.0}};
  EXPECT_FALSE(e.change_queries(c).ok());

  // SET_QUERY: the old queries steer until the new embedding arrives, then go.
  c.command = mission::Command::kSetQuery;
  c.queries = {{"wall", 1.0}};
  auto set = e.change_queries(c);
  ASSERT_TRUE(set.ok());
  EXPECT_EQ(*set, std::vector<std::string>{"wall"});
  EXPECT_EQ(mem.queries().size(), 2u);
  EXPECT_TRUE(e.on_query_embedding({"test-model", "wall", test_embedding("wall")}).ok());
  ASSERT_EQ(mem.queries().size(), 1u);
  EXPECT_EQ(mem.queries()[0].text, "wall");
  EXPECT_EQ(e.status().query, "wall");

  // falcon is query-agnostic: query changes are refused.
  e.stop(clock.now(), "test");
  mission::MissionRequest f;
  f.box = m.box;
  f.planner = mission::Planner::kFalcon;
  ASSERT_TRUE(e.start(f).ok());
  EXPECT_NE(e.change_queries(c).error().message.find("query-agnostic"), std::string::npos);
  EXPECT_TRUE(e.pending_queries().empty());
}

// Save and resume: the explorer is replaced by a new one mid-mission (save, resume from the
// snapshot); the mission goes on from where it was (its mission time too) and finishes with
// the rooms mapped, without a collision. SAGE with its semantic memory, FALCON with a budget.
TEST(ExplorerMission, AResumedMissionGoesOnFromWhereItWas) {
  const mapping::testing::Box table{Vector3d(7.5, 1.0, 0), Vector3d(8.3, 1.8, 0.8)};
  const auto dir = (std::filesystem::temp_directory_path() / "sage_resume_test").string();
  std::filesystem::remove_all(dir);
  const auto r = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                     Vector3d(2, 2, 1.2), 300.0, "sage", table, -1.0, 0.0, std::nullopt, {}, 0.0,
                     mission::Mode::kMap, {{"table", 1.0}}, 8.0, dir);
  std::printf("sage resumed at %.1f s: %s after %.1f s, known free %.1f of %.1f m^3 (%s)\n",
              r.saved_elapsed_s, std::string(to_string(r.state)).c_str(), r.sim_s, r.known_free_m3,
              r.free_m3, r.resumed_message.c_str());
  EXPECT_EQ(r.state, State::kFinished) << r.message;
  EXPECT_GE(r.known_free_m3, 0.95 * r.free_m3);
  EXPECT_GT(r.min_clearance_m, 0.2);
  EXPECT_NE(r.resumed_message.find("resumed from"), std::string::npos) << r.resumed_message;
  EXPECT_NEAR(r.best_instance_similarity, 1.0, 1e-6) << "the table stays in the memory";
  for (const char* f : {"mission.json", "map.bin", "memory.bin", "map.bt"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + f)) << f;
  }
  std::filesystem::remove_all(dir);
}

// What resume refuses, with the reason, starting nothing: no snapshot, a foreign, malformed or
// newer mission.json, a truncated or corrupt map.
TEST(ExplorerMission, ResumeRefusesBadSnapshots) {
  common::ManualClock clock(Time::from_seconds(1));
  const auto dir = (std::filesystem::temp_directory_path() / "sage_resume_bad").string();
  std::filesystem::remove_all(dir);
  auto e = std::move(Explorer::create(test_config(), clock)).value();
  EXPECT_NE(e.save(dir).error().message.find("no mission"), std::string::npos);
  mission::MissionRequest m;
  m.box = mission::TaskBox{Vector3d(0, 0, 0), Vector3d(4, 4, 2.5)};
  m.planner = mission::Planner::kFalcon;
  ASSERT_TRUE(e.start(m).ok());
  ASSERT_TRUE(e.save(dir).ok());
  e.stop(clock.now(), "test");
  auto fresh = [&] { return std::move(Explorer::create(test_config(), clock)).value(); };
  {
    auto x = fresh();
    ASSERT_TRUE(x.resume(dir).ok());
    EXPECT_TRUE(x.running());
  }
  auto expect_refused = [&](const std::string& what) {
    auto x = fresh();
    const auto s = x.resume(dir);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.error().message.find(what), std::string::npos) << s.error().message;
    EXPECT_FALSE(x.running());
  };
  const std::string map = common::read_file(dir + "/map.bin").value();
  ASSERT_TRUE(common::write_file_atomically(dir + "/map.bin", map.substr(0, map.size() / 2)).ok());
  expect_refused("truncated");
  std::string corrupt = map;
  corrupt[corrupt.size() / 2] ^= 0x40;
  ASSERT_TRUE(common::write_file_atomically(dir + "/map.bin", corrupt).ok());
  expect_refused("checksum");
  ASSERT_TRUE(common::write_file_atomically(dir + "/map.bin", map).ok());
  const std::string json = common::read_file(dir + "/mission.json").value();
  std::string other = json;
  other.replace(other.find("\"version\": 1"), 12, "\"version\": 7");
  ASSERT_TRUE(common::write_file_atomically(dir + "/mission.json", other).ok());
  expect_refused("version 7");
  ASSERT_TRUE(
      common::write_file_atomically(dir + "/mission.json", "{\"format\": \"something else\"}")
          .ok());
  expect_refused("not a sage-mission-snapshot");
  ASSERT_TRUE(common::write_file_atomically(dir + "/mission.json", "{\"format\": ").ok());
  expect_refused("malformed");
  ASSERT_TRUE(common::write_file_atomically(dir + "/mission.json", json).ok());
  std::filesystem::remove(dir + "/mission.json");
  expect_refused("not a saved mission");
  std::filesystem::remove_all(dir);
}

TEST(ExplorerMission, StartingInsideAKeepOutZoneFailsWithTheReason) {
  const mission::TaskBox zone{Vector3d(1.0, 1.0, 0.0), Vector3d(3.0, 3.0, 2.6)};
  const auto r =
      fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8), Vector3d(2, 2, 1.2),
          10.0, "falcon", {Vector3d::Zero(), Vector3d::Zero()}, -1.0, 0.0, std::nullopt, {zone});
  EXPECT_EQ(r.state, State::kFailed);
  EXPECT_NE(r.message.find("inside keep-out box 1"), std::string::npos) << r.message;
  EXPECT_LT((r.final_position - Vector3d(2, 2, 1.2)).norm(), 0.05);  // it never moved
}

// SAGE on the two rooms: the mission waits for the query embedding, fuses the patches, stores
// the table as the most similar instance, finishes and covers the rooms as FALCON does; the
// Semantics ablation runs the same pipeline with its own costs.
TEST(ExplorerMission, SageAndSemanticsFinishAndFindTheTable) {
  const mapping::testing::Box table{Vector3d(7.5, 1.0, 0), Vector3d(8.3, 1.8, 0.8)};
  for (const std::string planner : {"sage", "semantics"}) {
    const auto r = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                       Vector3d(2, 2, 1.2), 300.0, planner, table);
    std::printf(
        "%s: %s after %.1f s sim, %u replans, %lu patch grids fused, best instance "
        "%.2f at (%.2f, %.2f, %.2f), known free %.1f of %.1f m^3\n",
        planner.c_str(), std::string(to_string(r.state)).c_str(), r.sim_s, r.replans,
        static_cast<unsigned long>(r.patches_fused), r.best_instance_similarity,
        r.best_instance_m.x(), r.best_instance_m.y(), r.best_instance_m.z(), r.known_free_m3,
        r.free_m3);
    EXPECT_EQ(r.state, State::kFinished) << planner << ": " << r.message;
    EXPECT_GE(r.known_free_m3, 0.95 * r.free_m3) << planner;
    EXPECT_GT(r.patches_fused, 10u) << planner;
    EXPECT_NEAR(r.best_instance_similarity, 1.0, 1e-6) << planner;
    EXPECT_GT(r.best_instance_m.x(), 7.3) << planner;
    EXPECT_LT(r.best_instance_m.x(), 8.5) << planner;
    EXPECT_GT(r.min_clearance_m, 0.2) << planner;
  }
}

TEST(ExplorerConfig, ObjectViewpointsKeepTheTrajectoryClearance) {
  // An object viewpoint nearer an obstacle than the trajectory check's safety radius has no
  // flyable trajectory (the first SAGE process missions failed on one 40 times in a row).
  const ExplorerConfig c;
  EXPECT_GT(c.semantics.object_frontiers.min_clearance_m, c.trajectory.collision.safety_radius_m);
}

TEST(ExplorerMission, SameInputsSameMission) {
  const auto a = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                     Vector3d(2, 2, 1.2), 120.0);
  const auto b = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                     Vector3d(2, 2, 1.2), 120.0);
  EXPECT_EQ(a.replans, b.replans);
  EXPECT_EQ(a.sim_s, b.sim_s);
  EXPECT_EQ(a.explored_m3, b.explored_m3);
  EXPECT_EQ(a.final_position, b.final_position);
}

// Patch fusion in real time (docs/sage.md): the patch grid of a colour frame is fused with an
// integrated depth frame of another stamp (a dropped frame, a slow encoder) and another camera
// (the VOXL's hi-res camera beside the ToF), through both poses and the colour camera's mount.
struct PatchFusionRig {
  common::ManualClock clock{Time::from_seconds(10)};
  Explorer e;
  common::PinholeIntrinsics K = small_camera();
  Eigen::Isometry3d T_body_depth, T_body_color;
  mapping::testing::Scene scene = two_rooms();
  mapping::testing::Box table{Vector3d(7.5, 1.0, 0), Vector3d(8.3, 1.8, 0.8)};

  explicit PatchFusionRig(ExplorerConfig cfg) : e(std::move(Explorer::create(cfg, clock)).value()) {
    T_body_depth =
        std::move(mapping::DepthIntegrator::create(cfg.integrator)).value().T_body_camera();
    T_body_color = cfg.color_camera_same_as_depth
                       ? T_body_depth
                       : common::T_body_optical(cfg.color_camera_position_body_m,
                                                cfg.color_camera_pitch_down_deg * M_PI / 180.0);
    mission::MissionRequest m;
    m.box = mission::TaskBox{Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8)};
    m.planner = mission::Planner::kSage;
    m.queries = {{"table", 1.0}};
    EXPECT_TRUE(e.start(m).ok());
    EXPECT_TRUE(e.on_camera_info(K, Time()).ok());
    EXPECT_TRUE(e.on_query_embedding({"test-model", "table", {1, 0, 0, 0}}).ok());
  }
  // The vehicle moves sideways (+y) at 1 m/s from (5.8, 1.0, 1.2), looking at the table (+x).
  static Eigen::Isometry3d body_at(double t_s) {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation() = Vector3d(5.8, 1.0 + (t_s - 10.0), 1.2);
    return T;
  }
  void odometry_until(double t_end_s) {
    for (double t = 10.0; t <= t_end_s + 1e-9; t += 1.0 / 30.0) {
      const Eigen::Isometry3d T = body_at(t);
      EXPECT_TRUE(e.on_odometry(odom_at(Time::from_seconds(t), T.translation(), 0.0)).ok());
    }
  }
  void depth_at(double t_s) {
    const auto img = mapping::testing::render_depth(scene, K, body_at(t_s) * T_body_depth);
    auto s = e.on_depth(img, Time::from_seconds(t_s));
    EXPECT_TRUE(s.ok()) << s.error().message;
  }
  common::Status patches_at(double t_s) {
    const Eigen::Isometry3d T_wc = body_at(t_s) * T_body_color;
    const auto color = mapping::testing::render_depth(scene, K, T_wc);
    return e.on_patches(test_patches(color, K, T_wc, table), Time::from_seconds(t_s));
  }
  // Centroid of the instances at full similarity (the table's patches).
  std::optional<Vector3d> table_instance() const {
    Vector3d sum = Vector3d::Zero();
    double n = 0;
    for (const auto& i : e.semantics()->memory().instances()) {
      if (i.normalized_similarity < 0.99f) continue;
      sum += static_cast<double>(i.voxel_count()) * i.centroid_m;
      n += static_cast<double>(i.voxel_count());
    }
    if (n == 0) return std::nullopt;
    return sum / n;
  }
};

TEST(ExplorerPatches, FusesAcrossStampsAndMountsThroughBothPoses) {
  ExplorerConfig cfg = test_config();
  cfg.color_camera_same_as_depth = false;
  cfg.color_camera_position_body_m = Vector3d(0.0, 0.4, 0.15);  // 40 cm to the left, above
  PatchFusionRig rig(cfg);
  rig.odometry_until(10.6);
  for (double t : {10.0, 10.1, 10.2}) rig.depth_at(t);
  // The colour frame of 10.45 s: its depth frames were lost; the nearest integrated one is
  // 0.25 s (25 cm sideways) older and from the other camera.
  auto s = rig.patches_at(10.45);
  ASSERT_TRUE(s.ok()) << s.error().message;
  EXPECT_EQ(rig.e.status().patches_fused, 1u);
  const auto c = rig.table_instance();
  ASSERT_TRUE(c.has_value());
  // On the table's visible face (x = 7.5 .. 8.3, y = 1.0 .. 1.8, z <= 0.8), within a voxel.
  EXPECT_GT(c->x(), 7.4);
  EXPECT_LT(c->x(), 8.4);
  EXPECT_GT(c->y(), 0.9);
  EXPECT_LT(c->y(), 1.9);
  EXPECT_LT(c->z(), 0.9);
}

TEST(ExplorerPatches, WithoutThePoseCorrectionThePatchesLandBesideTheObject) {
  // The same scene with the colour camera declared at the depth camera's mount (wrong by
  // 40 cm): the table patches are projected through the wrong camera and the most similar
  // instance moves off the table (this is what the mount model prevents). The paper's memory
  // (every component of a patch takes its embedding), so that where each patch lands shows.
  ExplorerConfig cfg = test_config();
  cfg.semantics.memory = semantics::paper_faithful(cfg.semantics.memory);
  cfg.color_camera_same_as_depth = false;
  cfg.color_camera_position_body_m = Vector3d(0.0, 0.4, 0.15);
  PatchFusionRig truth(cfg);
  ExplorerConfig wrong = test_config();  // colour = depth mount
  wrong.semantics.memory = cfg.semantics.memory;
  PatchFusionRig rig(wrong);
  rig.T_body_color = truth.T_body_color;  // the patches still come from the offset camera
  rig.odometry_until(10.6);
  for (double t : {10.0, 10.1, 10.2}) rig.depth_at(t);
  ASSERT_TRUE(rig.patches_at(10.45).ok());
  const auto c = rig.table_instance();
  ASSERT_TRUE(c.has_value());
  EXPECT_FALSE(c->x() > 7.4 && c->x() < 8.4 && c->y() > 0.9 && c->y() < 1.9 && c->z() < 0.9)
      << c->transpose();
}

TEST(ExplorerPatches, RejectionsAreCountedByReason) {
  ExplorerConfig cfg = test_config();
  cfg.patch_window_s = 0.3;
  cfg.patch_max_motion_m = 0.15;
  PatchFusionRig rig(cfg);
  rig.odometry_until(11.0);
  rig.depth_at(10.0);
  // 0.8 s after the only depth frame: outside the window.
  auto s = rig.patches_at(10.8);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(rig.e.status().patch_rejections.at("no depth frame in the window"), 1u);
  // 0.25 s after it (in the window) but 25 cm away (above 15 cm).
  s = rig.patches_at(10.25);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("0.25"), std::string::npos) << s.error().message;
  EXPECT_EQ(rig.e.status().patch_rejections.at("motion above the limit"), 1u);
  // No pose at the colour stamp (after the newest odometry).
  s = rig.patches_at(12.0);
  ASSERT_FALSE(s.ok());
  EXPECT_EQ(rig.e.status().patch_rejections.at("no pose at the colour stamp"), 1u);
  // 0.1 s: fused.
  EXPECT_TRUE(rig.patches_at(10.1).ok());
  EXPECT_EQ(rig.e.status().patches_fused, 1u);
  EXPECT_EQ(rig.e.status().patches_rejected, 3u);
}

// The object-approach check: the last metre of a trajectory must stay in known space.
TEST(ExplorerApproach, UnknownSpaceNearTheEndIsFound) {
  mapping::VoxelMapConfig mc;
  mc.box_min_m = Vector3d(0, 0, 0);
  mc.box_max_m = Vector3d(6, 3, 2);
  auto map = mapping::VoxelMap::create(mc).value();
  mapping::VoxelBox all;
  all.min = Eigen::Vector3i::Zero();
  all.max = map.dims() - Eigen::Vector3i::Ones();
  map.set_state(all, mapping::VoxelState::kFree);
  // A straight 4 m trajectory along x at y = 1.5, z = 1, from x = 1 to x = 5 in 4 s.
  trajectory::PolyTrajectory t;
  t.t0 = Time::from_seconds(1);
  trajectory::PolySegment seg;
  seg.duration_s = 4.0;
  seg.cx = {1.0, 1.0};
  seg.cy = {1.5};
  seg.cz = {1.0};
  seg.cyaw = {0.0};
  t.segments.push_back(seg);
  EXPECT_FALSE(unknown_near_end(t, map, 1.0, 0.15).has_value());
  // Unknown wall just past the end (x 5.2 .. 5.4): within 0.15 m + a voxel of the last point.
  mapping::VoxelBox wall;
  wall.min = map.voxel_of(Vector3d(5.15, 0.0, 0.0));
  wall.max = map.voxel_of(Vector3d(5.35, 2.95, 1.95));
  map.set_state(wall, mapping::VoxelState::kUnknown);
  const auto why = unknown_near_end(t, map, 1.0, 0.15);
  ASSERT_TRUE(why.has_value());
  EXPECT_NE(why->find("unknown"), std::string::npos);
  // Unknown only 2 m before the end (x 2.9 .. 3.1, beside the path): not in the last metre.
  map.set_state(wall, mapping::VoxelState::kFree);
  mapping::VoxelBox side;
  side.min = map.voxel_of(Vector3d(2.9, 1.65, 0.9));
  side.max = map.voxel_of(Vector3d(3.1, 1.75, 1.1));
  map.set_state(side, mapping::VoxelState::kUnknown);
  EXPECT_FALSE(unknown_near_end(t, map, 1.0, 0.15).has_value());
  EXPECT_TRUE(unknown_near_end(t, map, 2.5, 0.15).has_value());
}

// Every rule beyond the paper switched on in the config changes nothing for sage-paper: it
// flies exactly the mission of sage with every such rule off.
TEST(ExplorerMission, SagePaperIgnoresTheRulesBeyondThePaper) {
  ExplorerConfig beyond = test_config();
  beyond.semantics.memory.largest_component_only = true;
  beyond.semantics.memory.region_gate_fraction = 0.5;
  beyond.semantics.object_frontiers.max_box_distance_m = 1.0;
  beyond.semantics.object_frontiers.require_line_of_sight = true;
  beyond.semantics.object_frontiers.min_instance_voxels = 20;
  beyond.semantics.object_frontiers.min_instance_observations = 2;
  beyond.semantics.object_frontiers.similarity_fraction = 0.8;
  beyond.semantics.object_frontiers.ring_viewpoints = true;
  beyond.semantics.object_reach_m = 1.0;
  beyond.sage_policy.scale_object_viewpoints = true;
  beyond.object_approach_known_free_m = 1.0;
  beyond.commit_to_object_goals = true;
  ExplorerConfig off = test_config();
  off.semantics = semantics::paper_faithful(off.semantics);
  off.sage_policy = semantics::paper_faithful(off.sage_policy);
  off.object_approach_known_free_m = 0.0;
  off.commit_to_object_goals = false;
  const mapping::testing::Box table{Vector3d(7.5, 1.0, 0), Vector3d(8.3, 1.8, 0.8)};
  const auto a = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                     Vector3d(2, 2, 1.2), 40.0, "sage-paper", table, -1.0, 0.0, beyond);
  const auto b = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                     Vector3d(2, 2, 1.2), 40.0, "sage", table, -1.0, 0.0, off);
  EXPECT_GT(a.replans, 3u);
  EXPECT_EQ(a.replans, b.replans);
  EXPECT_EQ(a.sim_s, b.sim_s);
  EXPECT_EQ(a.explored_m3, b.explored_m3);
  EXPECT_EQ(a.final_position, b.final_position);
  EXPECT_EQ(a.patches_fused, b.patches_fused);
  // ... while sage with them on flies another mission (the rules do something here).
  const auto c = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                     Vector3d(2, 2, 1.2), 40.0, "sage", table, -1.0, 0.0, beyond);
  EXPECT_TRUE(c.replans != a.replans || c.final_position != a.final_position ||
              c.explored_m3 != a.explored_m3);
}

// Committing to object goals: after an object goal, the next replan comes from the end of
// that trajectory (or a predicted collision), never from the period or a frontier change.
TEST(ExplorerMission, CommittedObjectApproachesAreFlownToTheEnd) {
  const mapping::testing::Box table{Vector3d(7.5, 1.0, 0), Vector3d(8.3, 1.8, 0.8)};
  ExplorerConfig cfg = test_config();
  cfg.commit_to_object_goals = true;
  const auto r = fly(two_rooms(), Vector3d(-0.2, -0.2, -0.2), Vector3d(10.2, 5.2, 2.8),
                     Vector3d(2, 2, 1.2), 300.0, "sage", table, -1.0, 0.0, cfg);
  EXPECT_EQ(r.state, State::kFinished) << r.message;
  int object_goals = 0;
  for (size_t i = 0; i + 1 < r.decisions.size(); ++i) {
    const auto& d = r.decisions[i];
    if (d.end != mission::CycleEnd::kGoal || d.kind != mission::GoalKind::kObject) continue;
    ++object_goals;
    const std::string& next = r.decisions[i + 1].trigger;
    EXPECT_TRUE(next == "trajectory end" || next.rfind("predicted collision", 0) == 0) << next;
  }
  EXPECT_GT(object_goals, 0);
}

}  // namespace
}  // namespace sage::explorer
