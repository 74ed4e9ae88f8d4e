// Explorer: the mission state machine of sage-explorer (docs/exploration.md), no DDS.
//
//   Result<Explorer> e = Explorer::create(config, planning_clock);
//   e->start(mission);                      // START: map over the task box, INIT
//   e->on_odometry(odom);                   // inputs as they arrive
//   e->on_camera_info(K, stamp);
//   e->on_depth(depth, stamp);              // integrates into the map
//   ExplorerStep s = e->step(now);          // map update, triggers, replanning
//   if (s.trajectory) publish(*s.trajectory);
//
// States (IDL MissionStatus): IDLE -> INIT (mission accepted; waiting for odometry, camera
// info and a first depth frame) -> PLAN_TRAJ (first plan) -> EXEC_TRAJ <-> PLAN_TRAJ ->
// FINISHED (no frontier left / coverage path of one node) | STOPPED (stop()) | FAILED
// (max_consecutive_failures cycles without a flyable trajectory).
//
// Replanning (FALCON §9) while executing, when any of:
//   - a frontier the current goal was chosen for changed by >= frontier_change_fraction (or
//     vanished), at least min_replan_interval_s after the last plan;
//   - less than end_margin_s of the trajectory is left;
//   - replan_period_s since the last plan;
//   - the collision check of the rest of the trajectory against the current map fails.
// Each plan starts from the commanded trajectory's state future_offset_s ahead (0.05 /
// 0.1 / 0.2 s when the previous plan took < 50 ms / < 200 ms / longer on the planning
// clock), or from odometry (at rest) without one. A plan that fails (no reachable viewpoint
// or the trajectory planner stops) publishes a stop trajectory; a frontier whose trajectory
// failed twice in a row is blacklisted; planning is retried at retry_interval_s. When frontiers
// exist but none has a usable viewpoint (all dormant or blacklisted), the vehicle turns in place by
// 90 deg up to look_around_turns times (new views give new viewpoints), then the blacklist is
// cleared once, and only then the mission finishes ("N frontiers left without a reachable
// viewpoint").
//
// Determinism: decisions use only input stamps and the injected planning clock (in lockstep
// a simulated clock, so planning takes 0 s on it); stage timings are steady-clock figures.
#pragma once

#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "components/common/clock.h"
#include "components/common/config_fwd.h"
#include "components/common/frames.h"
#include "components/common/image.h"
#include "components/common/odometry.h"
#include "components/common/result.h"
#include "components/common/time.h"
#include "components/detection/detection.h"
#include "components/explorer/found_objects.h"
#include "components/ftu/object_map.h"
#include "components/ftu/planner.h"
#include "components/mapping/depth_integrator.h"
#include "components/mapping/pose_buffer.h"
#include "components/mapping/voxel_map.h"
#include "components/mission/goal_decision.h"
#include "components/mission/mission.h"
#include "components/planning/cost_policy.h"
#include "components/planning/exploration_manager.h"
#include "components/semantics/sage_cost.h"
#include "components/semantics/semantic_pipeline.h"
#include "components/trajectory/poly_trajectory.h"
#include "components/trajectory/trajectory_planner.h"

namespace sage::explorer {

struct ExplorerConfig {
  mapping::VoxelMapConfig map = [] {  // the task box comes from the mission
    mapping::VoxelMapConfig c;
    c.esdf_max_distance_m = 1.0;  // every consumer looks at most 0.7 m out (optimiser hinge)
    c.esdf_box_faces_are_obstacles = true;  // never fly along the unmapped outer walls
    return c;
  }();
  mapping::DepthIntegratorConfig integrator;
  mapping::PoseBufferConfig poses;
  planning::ExplorationManagerConfig exploration;
  trajectory::TrajectoryPlannerConfig trajectory;
  double replan_period_s = 3.0;
  double frontier_change_fraction = 0.25;
  double min_replan_interval_s = 0.2;
  double end_margin_s = 0.05;
  double future_offset_fast_s = 0.05;  // previous plan < fast_plan_ms
  double future_offset_mid_s = 0.1;    // previous plan < slow_plan_ms
  double future_offset_slow_s = 0.2;
  double fast_plan_ms = 50.0;
  double slow_plan_ms = 200.0;
  double retry_interval_s = 0.5;
  int max_consecutive_failures = 40;
  double start_free_radius_m = 0.5;  // box around the first pose marked FREE (the vehicle)
  int look_around_turns = 4;         // 90 deg turns in place when no frontier is plannable
  // Hard clearance (vehicle radius): trajectories from a start closer to an obstacle than the
  // trajectory collision check's safety radius are checked against this one instead (so the
  // vehicle can leave), and the predicted-collision replan trigger uses it.
  double escape_safety_radius_m = 0.15;
  double mission_time_limit_s = 0.0;  // 0 = none; FAILED past this
  // A mission's time budget (MissionRequest.time_budget_s): every return_check_interval_s
  // the way home (A* over known free space from the vehicle to where the mission started,
  // at trajectory.limits.max_velocity_m_s) is costed; when the time left is <=
  // return_margin x that + return_reserve_s, the vehicle flies home and hovers (FINISHED).
  double return_margin = 1.3;
  double return_reserve_s = 5.0;
  double return_check_interval_s = 1.0;
  double home_tolerance_m = 0.3;
  double home_path_clearance_m = 0.6;  // tried first (then exploration.goal_clearance_m, 0)
  // Search mode (MissionRequest.mode): an instance counts as found when the vehicle came
  // within search_reach_m of its box (the paper's looser reach threshold) and it matches:
  // normalised similarity (to the running max) >= search_min_normalized AND raw similarity
  // >= search_min_similarity. The absolute floor is needed: the running max alone makes the
  // first thing seen a perfect match (0 would end every search at once). 0.25 sits between
  // a true match's instances (0.27-0.30 in the objects reports of the dev-set missions) and
  // related furniture (~0.21) at CLIP ViT-B/32's cosine levels, which the oracle models
  // (docs/clip.md); calibrate it for another encoder (docs/missions.md).
  double search_min_normalized = 0.75;
  double search_min_similarity = 0.25;
  double search_reach_m = 1.5;
  // A replan starts from the running trajectory at t0, unless the vehicle is farther than
  // this from where that trajectory says it is now (a HOLD by the vehicle, a disturbance, a
  // slow simulator): then it starts from the odometry (position and velocity).
  double max_tracking_error_m = 0.6;
  // SAGE (planners sage / semantics; docs/sage.md).
  semantics::SemanticPipelineConfig semantics;
  semantics::SagePolicyConfig sage_policy;
  semantics::SemanticsPolicyConfig semantics_policy;
  // Beyond the paper (planner sage-paper: 0): a trajectory to an object viewpoint must stay in
  // KNOWN free space (with the escape safety radius around it) over its last this many
  // metres; the collision check treats unknown space as free (FALCON's optimistic rule), and
  // objects stand next to walls the map may not have seen yet. 0: not checked.
  double object_approach_known_free_m = 1.0;
  // ... and such an approach is not a failure: the vehicle keeps flying what it flies, the
  // instance gets no viewpoint for this many replanning cycles (the frontiers near it get
  // explored meanwhile) and the next cycle plans at once. 0: a failure like any other (two in
  // a row drop the instance).
  int object_approach_defer_cycles = 10;
  // Beyond the paper (sage-paper: false): while the vehicle flies to an object viewpoint, only
  // the end of that trajectory or a predicted collision triggers a replan, not the period or
  // a change of the frontiers the SOP selected (FALCON's triggers, which abandoned half of the
  // object approaches on targets before they arrived, docs/sage.md).
  bool commit_to_object_goals = true;
  // Patch fusion (docs/sage.md, "Patches in real time"). A PatchEmbeddings_ (stamped with its
  // colour frame) is fused with the integrated depth frame nearest its stamp within
  // patch_window_s whose body pose differs from the body pose at the colour stamp by at most
  // patch_max_motion_m and patch_max_rotation_deg (else the next nearest); depth pixels are
  // projected into the colour camera through both poses and the colour camera's own mount,
  // so colour and depth need not share a stamp (dropped frames, a slow encoder) or a camera
  // (the VOXL's ToF and hi-res camera).
  double patch_window_s = 0.5;
  double patch_max_motion_m = 0.3;
  double patch_max_rotation_deg = 15.0;
  int depth_history_frames = 20;  // integrated frames kept for fusion (patches arrive later)
  // Found-object reports (found_objects.h; sage / semantics): colour frames kept for the crops
  // (at 5 Hz, 16 frames are about 3 s: longer than a patch grid takes to come back), the
  // crop's margin around the projected box, its smallest side, its JPEG quality.
  int found_color_frames = 16;
  double found_crop_pad = 0.15;
  int found_crop_min_px = 24;
  int found_jpeg_quality = 85;
  // The colour camera's mount in the body (FLU position, pitch down; the depth camera's model,
  // integrator.camera_*). color_camera_same_as_depth: the depth camera's mount (one RGB-D
  // camera, or depth aligned to colour).
  bool color_camera_same_as_depth = true;
  Eigen::Vector3d color_camera_position_body_m = Eigen::Vector3d::Zero();
  double color_camera_pitch_down_deg = 0.0;
  // The FTU-style baseline (planner ftu; docs/ftu.md): its gains, sampling, objects, stop and
  // go, the detector's closed class set. Detections are fused like patches (patch_window_s,
  // patch_max_motion_m, patch_max_rotation_deg).
  ftu::FtuConfig ftu;
};
void declare_config(ExplorerConfig& c, common::ConfigDeclarer& d);

// `c` without its wall-clock caps (the Ceres solve-time limits of the trajectory and yaw
// optimisers), so that every plan depends only on its inputs and the iteration caps. What
// lockstep runs use: with the caps, a loaded machine stops the optimiser at a different
// iteration and the mission does not repeat.
ExplorerConfig without_wall_clock_caps(ExplorerConfig c);

// Where the last `length_m` of path of `t` comes within `radius_m` of an UNKNOWN voxel of
// `map` (positions every 10 ms from the end backwards), as a message; nullopt when that end
// stays in known space. The object-approach check (object_approach_known_free_m).
std::optional<std::string> unknown_near_end(const trajectory::PolyTrajectory& t,
                                            const mapping::VoxelMap& map, double length_m,
                                            double radius_m);

// Same values as the IDL MissionStatus_Constants.
enum class State : uint8_t {
  kIdle = 0,
  kInit = 1,
  kWaitTrigger = 2,
  kPlanTraj = 3,
  kExecTraj = 4,
  kFinished = 5,
  kStopped = 6,
  kFailed = 7
};
std::string_view to_string(State s);

// One query of the running mission.
struct QueryStatus {
  std::string text;
  double weight = 1.0;
  bool embedded = false;              // its CLIP embedding arrived (sage / semantics)
  float running_max = 0.0f;           // of patch-query similarity since it was set
  uint32_t instances_above_gate = 0;  // instances with its normalised similarity >= 0.5
  uint32_t search_found = 0;          // search: matching instances reached
};

struct ExplorerStatus {
  State state = State::kIdle;
  // query: the mission's queries as mission::query_label ("chair, door:2"); queries: each.
  std::string mission_id, planner, query, message;
  std::vector<QueryStatus> queries;
  double elapsed_s = 0.0;
  double explored_m3 = 0.0;
  uint32_t frontier_count = 0;
  uint32_t replan_count = 0;
  double last_replan_ms = 0.0;                   // steady clock, whole cycle
  std::vector<planning::StageTime> last_stages;  // of the latest replan
  uint64_t frames_integrated = 0;
  uint64_t frames_rejected = 0;
  uint64_t patches_fused = 0;     // PatchEmbeddings fused into the semantic memory
  uint64_t patches_rejected = 0;  // ... refused, by reason (patch_rejections)
  std::map<std::string, uint64_t> patch_rejections;  // reason -> count
  uint64_t object_approaches_deferred = 0;           // object_approach_defer_cycles
  uint32_t keep_out_boxes = 0;                       // the mission's keep-out zones
  int64_t keep_out_voxels = 0;                       // ... as locked map voxels
  uint64_t keep_out_refusals = 0;                    // trajectories refused for crossing one
  double time_budget_s = 0.0;                        // the mission's (0 = none)
  double home_time_s = -1.0;  // the latest cost of the way home (-1: none yet / no path)
  bool returning = false;     // flying home for the budget
  mission::Mode mode = mission::Mode::kMap;
  uint32_t search_count = 1;           // search: instances to reach
  uint32_t search_found = 0;           // search: the least of the queries' search_found
  uint64_t replans_from_odometry = 0;  // the vehicle was off its trajectory (max_tracking_error_m)
  uint32_t found_events = 0;           // found-object events so far (found_objects.h)
};

// Whether the vehicle has come within 1 m / 1.5 m of an object instance's box (the paper's
// reach thresholds), tracked from every odometry of a sage / semantics mission against the
// instance's box at that time.
struct InstanceReach {
  bool within_1m = false;
  bool within_1_5m = false;
};

struct ExplorerStep {
  std::optional<trajectory::PolyTrajectory> trajectory;  // publish when set
  bool replanned = false;
  // What the replan decided (set when replanned): the goal trace.
  std::optional<mission::GoalDecision> decision;
  bool state_changed = false;
  std::string reason;             // replan trigger, for logs
  std::vector<FoundEvent> found;  // found-object events of this step, with their crops
};

class Explorer {
 public:
  // `planning_clock` measures plan durations for the future offset; must outlive the explorer.
  static common::Result<Explorer> create(const ExplorerConfig& config,
                                         const common::Clock& planning_clock);

  Explorer(Explorer&&) = default;
  Explorer& operator=(Explorer&&) = default;

  // A START request (mission::MissionRequest, the one mission type); its box unset = the
  // configured map box. Errors: a mission while one runs, not a START, what
  // mission::validate() refuses (an empty / non-finite box, a semantic planner without a
  // query). falcon: geometric costs; sage / sage-paper / semantics: a SemanticPipeline fed by
  // on_patches() and the planner's policy (the mission waits in INIT for
  // on_query_embedding()). `policy` overrides the planner's policy. The mission clock
  // (elapsed_s) starts at the first step() after it.
  common::Status start(const mission::MissionRequest& mission,
                       std::unique_ptr<planning::CostPolicy> policy = nullptr);
  // Save and resume (docs/missions.md "Save and resume"). save() writes the running
  // mission into `dir` (created): mission.json (the request, mission time, where it started;
  // format "sage-mission-snapshot" version 1), map.bin (the voxel layers), memory.bin (the
  // semantic memory with its queries and instances; sage / semantics) and map.bt (the
  // OctoMap, for other tools); each file through a temporary name and a rename, mission.json
  // last, so a directory is either the previous snapshot or the new one. Errors: no mission,
  // a file that cannot be written.
  common::Status save(const std::string& dir) const;
  // Starts the saved mission again from `dir`: its request, map, semantic memory, mission
  // time (the clock goes on from the saved elapsed time) and start position (the way home).
  // Frontiers, zones and the ESDF rebuild from the map at the first step. Errors (nothing
  // starts): a missing, truncated, corrupt or foreign file, another format version, a
  // snapshot of another map layout than this explorer's config gives, a mission running.
  common::Status resume(const std::string& dir,
                        std::unique_ptr<planning::CostPolicy> policy = nullptr);
  // The mission request of the running (or last) mission.
  const mission::MissionRequest& request() const { return request_; }

  // Stops the running mission: returns a stop trajectory from the current command.
  std::optional<trajectory::PolyTrajectory> stop(common::Time now, const std::string& why);

  // Errors are bad input (logged once by the caller); the explorer state is unchanged.
  common::Status on_odometry(const common::Odometry& odom);
  common::Status on_camera_info(const common::PinholeIntrinsics& K, common::Time stamp);
  // Integrates the frame when a mission runs (else ignored). Rejections (stamp mismatch, no
  // pose, ...) are errors and leave the map unchanged.
  common::Status on_depth(const common::Image& depth, common::Time stamp);
  // The CLIP embedding of one of the mission's queries, by its text (sage / semantics;
  // ignored by falcon and ftu): the query joins the semantic memory with its weight (a query
  // it has is replaced: its running max restarts). The first plan waits for every START
  // query's embedding. Error: a text that is not a query of the mission.
  common::Status on_query_embedding(const clip::TextEmbedding& query);
  // SET_QUERY (every query replaced), ADD_QUERY (new ones added, the weight of known ones
  // changed) and REMOVE_QUERY of the running mission: the texts whose CLIP embedding the
  // caller must now request (none for ftu, whose queries are detector classes). Queries the
  // mission drops keep steering until the next embedding arrives. Errors (nothing changes):
  // no mission, falcon (query-agnostic), what mission::validate() refuses, an unknown text to
  // remove, no query left, more than mission::kMaxQueries, an ftu class outside its set.
  common::Result<std::vector<std::string>> change_queries(const mission::MissionRequest& r);
  // The mission's queries whose embedding has not arrived yet (sage / semantics).
  std::vector<std::string> pending_queries() const;
  const std::vector<mission::Query>& queries() const { return queries_; }
  // The colour camera the patches were computed on (default: the depth camera: one camera).
  common::Status on_color_camera_info(const common::PinholeIntrinsics& K);
  // A colour frame (rgb8 / bgr8 / mono8; sage / semantics missions keep the last
  // found_color_frames for the found-object crops; ignored otherwise).
  common::Status on_color_image(const common::Image& image);
  // A PatchEmbeddings_ stamped with its colour frame: fused (semantic memory + temporal
  // cache) with the integrated depth frame nearest that stamp. Ignored by falcon.
  common::Status on_patches(std::shared_ptr<const clip::PatchEmbeddings> patches,
                            common::Time stamp);
  // The detections of a colour frame (ftu; ignored by the other planners): FTU's filters and
  // the query's class, then fused into the object map with the integrated depth frame
  // nearest their stamp (as patches are).
  common::Status on_detections(std::shared_ptr<const detection::DetectionFrame> detections,
                               common::Time stamp);

  ExplorerStep step(common::Time now);

  const ExplorerStatus& status() const { return status_; }
  State state() const { return status_.state; }
  bool running() const;
  bool has_camera_info() const { return K_.has_value(); }
  const mapping::VoxelMap* map() const { return map_.get(); }
  const planning::ExplorationManager* manager() const { return manager_.get(); }
  const std::optional<planning::CycleResult>& last_cycle() const { return last_cycle_; }
  const std::optional<trajectory::PolyTrajectory>& current_trajectory() const {
    return trajectory_;
  }
  const ExplorerConfig& config() const { return config_; }
  // The semantic pipeline of a sage / semantics mission (nullptr otherwise).
  const semantics::SemanticPipeline* semantics() const { return semantics_.get(); }
  bool semantic() const { return semantics_ != nullptr; }
  // An ftu mission: its perception is the detector (components/ftu).
  bool ftu() const { return ftu_planner_ != nullptr; }
  const ftu::ObjectMap* ftu_objects() const { return ftu_objects_.get(); }
  // sage / semantics mission waiting for a query embedding (START or ADD_QUERY / SET_QUERY).
  bool waiting_for_query() const { return !pending_queries().empty(); }
  // Reach flags by instance id (instances of the semantic memory; empty for falcon).
  const std::map<uint64_t, InstanceReach>& instance_reach() const { return reach_; }

 private:
  Explorer(const ExplorerConfig& config, const common::Clock& clock, mapping::PoseBuffer poses)
      : config_(config), clock_(&clock), poses_(std::move(poses)) {}

  void set_state(State s, const std::string& message, ExplorerStep& out);
  std::optional<std::string> replan_trigger(common::Time now) const;
  void replan(common::Time now, ExplorerStep& out, std::vector<planning::StageTime> stages);
  trajectory::PolyTrajectory stop_trajectory(common::Time now);
  // The goal-trace record of a cycle (goal fields when the cycle has a goal).
  mission::GoalDecision decision(common::Time now, const std::string& trigger,
                                 mission::CycleEnd end, const planning::CycleResult* cycle,
                                 const Eigen::Vector3d& start) const;
  // Every frontier dormant / blacklisted: turn in place, then retry the blacklisted ones,
  // then finish.
  void look_around(common::Time now, common::Time t0, const trajectory::BoundaryState& start,
                   double yaw, int frontiers, ExplorerStep& out);
  // A trajectory that holds `start` and turns the yaw by `dyaw` (quintic profile).
  trajectory::PolyTrajectory turn_in_place(common::Time t0, const trajectory::BoundaryState& start,
                                           double yaw, double dyaw);
  // The RGB-D frame of a colour stamp: the integrated depth frame nearest it within
  // patch_window_s and the motion limits, with both poses; nullopt with (reason, detail).
  std::optional<semantics::DepthFrame> frame_for_color(
      common::Time stamp, std::pair<std::string, std::string>& why) const;
  // FTU's pose history, built from the depth camera on first use (ftu missions, K_ known).
  ftu::PoseHistory& ftu_history();
  // One FTU iteration as a cycle result (ftu missions).
  common::Result<planning::CycleResult> ftu_cycle(const Eigen::Vector3d& robot_m, double yaw);
  std::optional<std::string> ftu_trigger(common::Time now) const;

  ExplorerConfig config_;
  const common::Clock* clock_;
  mapping::PoseBuffer poses_;
  std::unique_ptr<mapping::VoxelMap> map_;
  std::unique_ptr<mapping::DepthIntegrator> integrator_;
  std::unique_ptr<planning::ExplorationManager> manager_;
  std::unique_ptr<trajectory::TrajectoryPlanner> planner_;
  std::unique_ptr<trajectory::TrajectoryPlanner> escape_planner_;
  planning::FrontierId last_failed_frontier_ = planning::kNoFrontier;
  std::optional<uint64_t> last_failed_tag_;  // object viewpoint of the last failed plan
  std::unique_ptr<planning::CostPolicy> policy_;
  std::optional<common::PinholeIntrinsics> K_;
  common::Time K_stamp_;
  std::optional<common::Odometry> odom_;
  bool map_dirty_ = false;
  bool bubble_done_ = false;
  common::Time mission_start_;
  bool time_started_ = false;
  common::Time last_plan_;
  common::Time next_retry_;
  std::optional<std::string> pending_trigger_;  // replan at the next step, for this reason
  bool have_plan_ = false;
  double last_plan_duration_ms_ = 0.0;  // on the planning clock
  int failures_ = 0;
  int look_arounds_ = 0;
  bool blacklist_retried_ = false;
  uint32_t next_trajectory_id_ = 1;
  std::optional<trajectory::PolyTrajectory> trajectory_;
  std::optional<planning::CycleResult> last_cycle_;
  std::vector<std::pair<planning::FrontierId, int64_t>> goal_frontiers_;  // id, voxel count
  ExplorerStatus status_;
  std::shared_ptr<semantics::SemanticPipeline> semantics_;
  std::optional<common::PinholeIntrinsics> color_K_;
  std::deque<std::pair<common::Time, common::Image>> depth_history_;  // integrated frames
  Eigen::Isometry3d T_body_color_ = Eigen::Isometry3d::Identity();    // colour camera mount
  std::map<uint64_t, InstanceReach> reach_;
  bool paper_ = false;                // planner sage-paper: only the paper's rules
  std::optional<uint64_t> goal_tag_;  // the running trajectory's object goal, if any
  // ftu missions.
  std::unique_ptr<ftu::FtuPlanner> ftu_planner_;
  std::unique_ptr<ftu::ObjectMap> ftu_objects_;
  std::unique_ptr<ftu::PoseHistory> ftu_history_;
  std::optional<double> ftu_turn_;             // the chosen goal is a turn in place by this
  std::optional<uint64_t> ftu_goal_object_;    // the running goal was chosen for this object
  std::vector<Eigen::AlignedBox3d> keep_out_;  // the mission's keep-out zones (world, m)
  // Time budget: where the mission started, the next check, the A* for the way home.
  std::optional<Eigen::Vector3d> home_m_;
  std::map<uint64_t, bool> search_reached_;       // search mode: instance id -> reached (sticky)
  std::map<std::string, uint32_t> search_found_;  // search mode: query text -> found
  std::vector<mission::Query> queries_;           // the mission's queries
  std::set<std::string> stale_;  // queries whose new embedding is awaited (SET_QUERY)
  void refresh_query_status();
  // Search mode: whether the instance matches query index q (its own normalised similarity
  // >= search_min_normalized and its raw similarity >= search_min_similarity).
  bool is_search_match(const semantics::ObjectInstance& inst, size_t q) const {
    return static_cast<double>(inst.normalized_similarities[q]) >= config_.search_min_normalized &&
           static_cast<double>(inst.similarities[q]) >= config_.search_min_similarity;
  }
  common::Time next_home_check_;
  std::unique_ptr<planning::VoxelAstar> home_astar_;
  std::vector<double> home_clearances() const;
  std::optional<std::vector<Eigen::Vector3d>> home_path(const Eigen::Vector3d& from,
                                                        double clearance_m);
  void check_budget(common::Time now, ExplorerStep& out);
  // Plans the way home from `start` (replan() while returning).
  void return_home(common::Time now, common::Time t0, const trajectory::BoundaryState& start,
                   double yaw, double yaw_rate, ExplorerStep& out);
  // A trajectory request from `start` along `path` (its first point replaced by the start).
  trajectory::PlanRequest plan_request(common::Time t0, const trajectory::BoundaryState& start,
                                       double yaw, double yaw_rate,
                                       std::vector<Eigen::Vector3d> path) const;
  std::optional<common::Time> last_depth_;  // stamp of the last integrated depth frame
  FoundObjectTracker found_;
  mission::MissionRequest request_;         // what start() was given
  double resumed_elapsed_s_ = 0.0;          // mission time before a resume
  std::deque<common::Image> color_frames_;  // the latest colour frames, for the crops
  // The JPEG crop of the event's box in the colour frame it was last fused from.
  void attach_crop(FoundEvent& e) const;
  void update_reach(const Eigen::Vector3d& position_m);
};

}  // namespace sage::explorer
