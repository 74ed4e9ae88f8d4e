#include "components/transport/convert.h"

#include <cmath>
#include <cstring>

#include "components/transport/sequence.h"

namespace sage::transport {

builtin_interfaces_msg_dds__Time_ to_msg(common::Time t) {
  auto [sec, nanosec] = t.to_sec_nanosec();
  builtin_interfaces_msg_dds__Time_ m;
  m.sec = sec;
  m.nanosec = nanosec;
  return m;
}

common::Time from_msg(const builtin_interfaces_msg_dds__Time_& t) {
  return common::Time::from_sec_nanosec(t.sec, t.nanosec);
}

Checked<common::Image> from_msg(const sensor_msgs_msg_dds__Image_& m) {
  using R = Checked<common::Image>;
  const std::string_view enc = view_string(m.encoding);
  const auto encoding = common::parse_encoding(enc);
  if (!encoding)
    return R::reject("unknown encoding", "unknown encoding '" + std::string(enc) + "'");
  const uint32_t bpp = common::bytes_per_pixel(*encoding);
  if (m.is_bigendian && bpp / common::channels(*encoding) > 1) {
    return R::reject("big-endian", "big-endian " + std::string(enc) + " is not supported");
  }
  const auto data = view(m.data);
  common::Status s = common::validate_image(m.width, m.height, m.step, enc, data.size());
  if (!s.ok()) {
    const std::string& msg = s.error().message;
    std::string reason = "bad geometry";
    if (msg.find("data length") != std::string::npos) reason = "data length";
    return R::reject(reason, msg);
  }
  common::Image img;
  img.stamp = from_msg(m.header.stamp);
  img.frame_id = view_string(m.header.frame_id);
  img.width = m.width;
  img.height = m.height;
  img.step = m.step;
  img.encoding = *encoding;
  img.data.assign(data.begin(), data.end());
  return R{std::move(img), {}};
}

sensor_msgs_msg_dds__Image_ borrow_msg(const common::Image& img) {
  sensor_msgs_msg_dds__Image_ m;
  std::memset(&m, 0, sizeof(m));
  m.header.stamp = to_msg(img.stamp);
  m.header.frame_id = borrow(img.frame_id);
  m.height = img.height;
  m.width = img.width;
  // Encoding names are static strings.
  m.encoding = const_cast<char*>(common::to_string(img.encoding).data());
  m.is_bigendian = 0;
  m.step = img.step;
  borrow(m.data, img.data.data(), img.data.size());
  return m;
}

namespace {
bool finite3(double a, double b, double c) {
  return std::isfinite(a) && std::isfinite(b) && std::isfinite(c);
}
}  // namespace

Checked<common::Odometry> from_msg(const nav_msgs_msg_dds__Odometry_& m) {
  using R = Checked<common::Odometry>;
  const auto& p = m.pose.pose.position;
  const auto& q = m.pose.pose.orientation;
  const auto& v = m.twist.twist.linear;
  const auto& w = m.twist.twist.angular;
  if (!finite3(p.x, p.y, p.z)) return R::reject("non-finite position", "position is not finite");
  auto quat = common::checked_quaternion(q.x, q.y, q.z, q.w);
  if (!quat.ok()) return R::reject("bad quaternion", quat.error().message);
  if (!finite3(v.x, v.y, v.z) || !finite3(w.x, w.y, w.z)) {
    return R::reject("non-finite twist", "twist is not finite");
  }
  common::Odometry o;
  o.stamp = from_msg(m.header.stamp);
  o.frame_id = view_string(m.header.frame_id);
  o.child_frame_id = view_string(m.child_frame_id);
  if (o.frame_id.empty() || o.child_frame_id.empty()) {
    return R::reject("missing frame id", "frame_id and child_frame_id must be set");
  }
  o.T_world_body.position = common::Vec3(p.x, p.y, p.z);
  o.T_world_body.orientation = quat.value();
  o.linear_velocity_body = common::Vec3(v.x, v.y, v.z);
  o.angular_velocity_body = common::Vec3(w.x, w.y, w.z);
  return R{std::move(o), {}};
}

nav_msgs_msg_dds__Odometry_ borrow_msg(const common::Odometry& o) {
  nav_msgs_msg_dds__Odometry_ m;
  std::memset(&m, 0, sizeof(m));
  m.header.stamp = to_msg(o.stamp);
  m.header.frame_id = borrow(o.frame_id);
  m.child_frame_id = borrow(o.child_frame_id);
  const auto& p = o.T_world_body.position;
  const auto& q = o.T_world_body.orientation;
  m.pose.pose.position = {p.x(), p.y(), p.z()};
  m.pose.pose.orientation = {q.x(), q.y(), q.z(), q.w()};
  const auto& v = o.linear_velocity_body;
  const auto& w = o.angular_velocity_body;
  m.twist.twist.linear = {v.x(), v.y(), v.z()};
  m.twist.twist.angular = {w.x(), w.y(), w.z()};
  return m;
}

std::optional<Rejection> validate(const sage_msgs_msg_dds__PatchEmbeddings_& m) {
  const uint64_t rows = m.grid_rows, cols = m.grid_cols, dim = m.dim;
  if (rows == 0 || cols == 0 || dim == 0) {
    return Rejection{"empty grid", "embedding grid " + std::to_string(rows) + "x" +
                                       std::to_string(cols) + "x" + std::to_string(dim) +
                                       " is empty"};
  }
  const auto patches = view(m.patches);
  if (patches.size() != rows * cols * dim) {
    return Rejection{"patch length", "patches length " + std::to_string(patches.size()) +
                                         " != rows*cols*dim " + std::to_string(rows * cols * dim)};
  }
  const auto global = view(m.global_embedding);
  if (!global.empty() && global.size() != dim) {
    return Rejection{"global length", "global embedding length " + std::to_string(global.size()) +
                                          " != dim " + std::to_string(dim)};
  }
  for (float f : patches) {
    if (!std::isfinite(f)) return Rejection{"non-finite embedding", "patch embedding has NaN/Inf"};
  }
  for (float f : global) {
    if (!std::isfinite(f)) return Rejection{"non-finite embedding", "global embedding has NaN/Inf"};
  }
  if (!(m.crop_width > 0.0F) || !(m.crop_height > 0.0F)) {
    return Rejection{"bad crop", "crop region must have positive size"};
  }
  return std::nullopt;
}

Checked<StampedPatches> from_msg(const sage_msgs_msg_dds__PatchEmbeddings_& m) {
  using R = Checked<StampedPatches>;
  if (auto r = validate(m)) return R::reject(r->reason, r->detail);
  StampedPatches out;
  out.stamp = from_msg(m.header.stamp);
  out.frame_id = std::string(view_string(m.header.frame_id));
  auto& p = out.patches;
  p.model_id = std::string(view_string(m.model_id));
  p.feature_type = std::string(view_string(m.feature_type));
  p.rows = m.grid_rows;
  p.cols = m.grid_cols;
  p.dim = m.dim;
  p.image_width = m.image_width;
  p.image_height = m.image_height;
  p.crop = {m.crop_x, m.crop_y, m.crop_width, m.crop_height};
  const auto g = view(m.global_embedding);
  p.global.assign(g.begin(), g.end());
  const auto pt = view(m.patches);
  p.patches.assign(pt.begin(), pt.end());
  if (p.global.empty()) return R::reject("global length", "global embedding missing");
  if (p.image_width == 0 || p.image_height == 0) {
    return R::reject("image size", "source image size is zero");
  }
  if (auto s = p.validate(); !s.ok()) return R::reject("not normalised", s.error().message);
  return R{std::move(out), {}};
}

sage_msgs_msg_dds__PatchEmbeddings_ borrow_msg(const clip::PatchEmbeddings& p, common::Time stamp,
                                               const std::string& frame_id) {
  sage_msgs_msg_dds__PatchEmbeddings_ m;
  std::memset(&m, 0, sizeof(m));
  m.header.stamp = to_msg(stamp);
  m.header.frame_id = borrow(frame_id);
  m.model_id = borrow(p.model_id);
  m.feature_type = borrow(p.feature_type);
  m.grid_rows = p.rows;
  m.grid_cols = p.cols;
  m.dim = p.dim;
  m.image_width = p.image_width;
  m.image_height = p.image_height;
  m.crop_x = p.crop.x;
  m.crop_y = p.crop.y;
  m.crop_width = p.crop.width;
  m.crop_height = p.crop.height;
  borrow(m.global_embedding, const_cast<float*>(p.global.data()), p.global.size());  // NOLINT
  borrow(m.patches, const_cast<float*>(p.patches.data()), p.patches.size());         // NOLINT
  return m;
}

PolyTrajectoryMsg::PolyTrajectoryMsg(const trajectory::PolyTrajectory& t,
                                     const std::string& frame_id)
    : segments_(t.segments.size()) {
  std::memset(&msg_, 0, sizeof(msg_));
  msg_.header.stamp = to_msg(t.t0);
  msg_.header.frame_id = borrow(frame_id);
  msg_.trajectory_id = t.id;
  for (size_t i = 0; i < segments_.size(); ++i) {
    const auto& s = t.segments[i];
    auto& m = segments_[i];
    std::memset(&m, 0, sizeof(m));
    m.duration_s = s.duration_s;
    borrow(m.coef_x, s.cx.data(), s.cx.size());
    borrow(m.coef_y, s.cy.data(), s.cy.size());
    borrow(m.coef_z, s.cz.data(), s.cz.size());
    borrow(m.coef_yaw, s.cyaw.data(), s.cyaw.size());
  }
  borrow(msg_.segments, segments_.data(), segments_.size());
}

sensor_msgs_msg_dds__CameraInfo_ camera_info_msg(const common::PinholeIntrinsics& K,
                                                 const std::string& frame_id,
                                                 const std::string& model, common::Time stamp) {
  sensor_msgs_msg_dds__CameraInfo_ m;
  std::memset(&m, 0, sizeof(m));
  m.header.stamp = to_msg(stamp);
  m.header.frame_id = borrow(frame_id);
  m.width = static_cast<uint32_t>(K.width);
  m.height = static_cast<uint32_t>(K.height);
  m.distortion_model = borrow(model);
  const double k[9] = {K.fx, 0, K.cx, 0, K.fy, K.cy, 0, 0, 1};
  std::memcpy(m.k, k, sizeof(k));
  m.r[0] = m.r[4] = m.r[8] = 1;
  m.p[0] = K.fx;
  m.p[2] = K.cx;
  m.p[5] = K.fy;
  m.p[6] = K.cy;
  m.p[10] = 1;
  return m;
}

Checked<trajectory::PolyTrajectory> from_msg(const sage_msgs_msg_dds__PolyTrajectory_& m) {
  trajectory::PolyTrajectory t;
  t.t0 = from_msg(m.header.stamp);
  t.id = m.trajectory_id;
  auto copy = [](const auto& seq) {
    auto v = view(seq);
    return std::vector<double>(v.begin(), v.end());
  };
  for (const auto& s : view(m.segments)) {
    trajectory::PolySegment seg;
    seg.duration_s = s.duration_s;
    seg.cx = copy(s.coef_x);
    seg.cy = copy(s.coef_y);
    seg.cz = copy(s.coef_z);
    seg.cyaw = copy(s.coef_yaw);
    t.segments.push_back(std::move(seg));
  }
  if (auto st = t.validate(); !st.ok()) {
    return Checked<trajectory::PolyTrajectory>::reject("invalid trajectory", st.error().message);
  }
  return Checked<trajectory::PolyTrajectory>{std::move(t), {}};
}

// ---- goal decisions ----

namespace {
geometry_msgs_msg_dds__Point_ point(const Eigen::Vector3d& p) { return {p.x(), p.y(), p.z()}; }
Eigen::Vector3d vec(const geometry_msgs_msg_dds__Point_& p) { return {p.x, p.y, p.z}; }

sage_msgs_msg_dds__ObjectCandidate_ candidate_msg(const mission::ObjectCandidate& c) {
  sage_msgs_msg_dds__ObjectCandidate_ m;
  std::memset(&m, 0, sizeof(m));
  m.instance_id = static_cast<uint32_t>(c.instance_id);
  m.position = point(c.position_m);
  m.similarity = c.similarity;
  m.similarity_normalized = c.similarity_normalized;
  m.box_min = point(c.box_min_m);
  m.box_max = point(c.box_max_m);
  m.geometric_cost_s = c.geometric_cost_s;
  m.cost = c.cost;
  m.withheld = c.withheld;
  return m;
}
mission::ObjectCandidate candidate_of(const sage_msgs_msg_dds__ObjectCandidate_& c) {
  mission::ObjectCandidate oc;
  oc.instance_id = c.instance_id;
  oc.position_m = vec(c.position);
  oc.similarity = c.similarity;
  oc.similarity_normalized = c.similarity_normalized;
  oc.box_min_m = vec(c.box_min);
  oc.box_max_m = vec(c.box_max);
  oc.geometric_cost_s = c.geometric_cost_s;
  oc.cost = c.cost;
  oc.withheld = c.withheld;
  return oc;
}
}  // namespace

Checked<common::Image> color_image_from_msg(const sensor_msgs_msg_dds__Image_& m) {
  auto c = from_msg(m);
  if (c.ok() && c.value->encoding != common::Encoding::kRgb8 &&
      c.value->encoding != common::Encoding::kBgr8) {
    return Checked<common::Image>::reject("encoding",
                                          "colour image must be rgb8 or bgr8, got " +
                                              std::string(common::to_string(c.value->encoding)));
  }
  return c;
}

Checked<common::Image> instance_image_from_msg(const sensor_msgs_msg_dds__Image_& m) {
  auto c = from_msg(m);
  if (c.ok() && c.value->encoding != common::Encoding::kInstance32SC1) {
    return Checked<common::Image>::reject("encoding", "instance image must be 32SC1");
  }
  return c;
}

Checked<detection::DetectionFrame> from_msg(const sage_msgs_msg_dds__Detections_& m) {
  using R = Checked<detection::DetectionFrame>;
  detection::DetectionFrame f;
  f.stamp = from_msg(m.header.stamp);
  f.frame_id = std::string(view_string(m.header.frame_id));
  f.detector_id = std::string(view_string(m.detector_id));
  f.image_width = m.image_width;
  f.image_height = m.image_height;
  for (const auto& d : view(m.detections)) {
    detection::Detection out;
    out.label = std::string(view_string(d.label));
    out.confidence = d.confidence;
    out.box = {d.box_x, d.box_y, d.box_width, d.box_height};
    const auto rle = view(d.mask_rle);
    out.mask_rle.assign(rle.begin(), rle.end());
    f.detections.push_back(std::move(out));
  }
  if (auto s = detection::validate(f); !s.ok())
    return R::reject("bad detection", s.error().message);
  return R{std::move(f), {}};
}

std::vector<GroundTruthObject> ground_truth_objects(const sage_msgs_msg_dds__SimGroundTruth_& m) {
  std::vector<GroundTruthObject> out;
  for (const auto& o : view(m.objects)) {
    GroundTruthObject x;
    x.instance_id = o.instance_id;
    x.category = std::string(view_string(o.category));
    const Eigen::Quaterniond q(o.pose.orientation.w, o.pose.orientation.x, o.pose.orientation.y,
                               o.pose.orientation.z);
    const Eigen::Matrix3d R =
        q.norm() > 0.5 ? q.normalized().toRotationMatrix() : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d half(o.size.x / 2, o.size.y / 2, o.size.z / 2);
    x.box_center_m = {o.pose.position.x, o.pose.position.y, o.pose.position.z};
    x.box_size_m = 2.0 * (R.cwiseAbs() * half);
    out.push_back(std::move(x));
  }
  return out;
}

DetectionsMsg::DetectionsMsg(const detection::DetectionFrame& f)
    : msg_(zeroed<sage_msgs_msg_dds__Detections_>()) {
  msg_.header.stamp = to_msg(f.stamp);
  msg_.header.frame_id = borrow(f.frame_id);
  msg_.detector_id = borrow(f.detector_id);
  msg_.image_width = f.image_width;
  msg_.image_height = f.image_height;
  for (const auto& d : f.detections) {
    auto m = zeroed<sage_msgs_msg_dds__Detection_>();
    m.label = borrow(d.label);
    m.confidence = d.confidence;
    m.box_x = d.box.x;
    m.box_y = d.box.y;
    m.box_width = d.box.width;
    m.box_height = d.box.height;
    borrow(m.mask_rle, d.mask_rle.data(), d.mask_rle.size());
    detections_.push_back(m);
  }
  borrow(msg_.detections, detections_.data(), detections_.size());
}

GoalDecisionMsg::GoalDecisionMsg(const mission::GoalDecision& d, const std::string& frame_id) {
  std::memset(&msg_, 0, sizeof(msg_));
  msg_.header.stamp = to_msg(d.stamp);
  msg_.header.frame_id = borrow(frame_id);
  msg_.replan = d.replan;
  msg_.trigger = borrow(d.trigger);
  msg_.end = static_cast<uint8_t>(d.end);
  msg_.goal_kind = static_cast<uint8_t>(d.kind);
  msg_.frontier_id = static_cast<uint32_t>(d.frontier_id);
  msg_.instance_id = static_cast<uint32_t>(d.instance_id);
  msg_.start = point(d.start_m);
  msg_.goal = point(d.goal_m);
  msg_.goal_yaw_rad = d.goal_yaw_rad;
  msg_.path_length_m = d.path_length_m;
  msg_.geometric_cost_s = d.geometric_cost_s;
  msg_.cost = d.cost;
  msg_.first_choice = d.first_choice;
  msg_.frontier_similarity = d.frontier_similarity;
  msg_.frontier_confidence = d.frontier_confidence;
  msg_.instance_similarity = d.instance_similarity;
  msg_.instance_similarity_normalized = d.instance_similarity_normalized;
  msg_.instance_box_min = point(d.instance_box_min_m);
  msg_.instance_box_max = point(d.instance_box_max_m);
  msg_.has_zone = d.has_zone;
  msg_.zone_id = static_cast<uint32_t>(d.zone_id);
  msg_.zone_similarity = d.zone_similarity;
  msg_.sop_frontiers = d.sop_frontiers;
  msg_.sop_objects = d.sop_objects;
  for (const mission::ObjectCandidate& c : d.candidates) candidates_.push_back(candidate_msg(c));
  for (const mission::ObjectCandidate& c : d.withheld) withheld_.push_back(candidate_msg(c));
  borrow(msg_.candidates, candidates_.data(), candidates_.size());
  borrow(msg_.withheld, withheld_.data(), withheld_.size());
}

Checked<mission::GoalDecision> from_msg(const sage_msgs_msg_dds__GoalDecision_& m) {
  using R = Checked<mission::GoalDecision>;
  if (m.end > sage_msgs_msg_dds__GoalDecision_Constants_END_ERROR) {
    return R::reject("unknown end", "end " + std::to_string(m.end));
  }
  if (m.goal_kind > sage_msgs_msg_dds__GoalDecision_Constants_GOAL_OBJECT) {
    return R::reject("unknown goal kind", "goal_kind " + std::to_string(m.goal_kind));
  }
  mission::GoalDecision d;
  d.stamp = from_msg(m.header.stamp);
  d.replan = m.replan;
  d.trigger = std::string(view_string(m.trigger));
  d.end = static_cast<mission::CycleEnd>(m.end);
  d.kind = static_cast<mission::GoalKind>(m.goal_kind);
  d.frontier_id = m.frontier_id;
  d.instance_id = m.instance_id;
  d.start_m = vec(m.start);
  d.goal_m = vec(m.goal);
  d.goal_yaw_rad = m.goal_yaw_rad;
  d.path_length_m = m.path_length_m;
  d.geometric_cost_s = m.geometric_cost_s;
  d.cost = m.cost;
  d.first_choice = m.first_choice;
  d.frontier_similarity = m.frontier_similarity;
  d.frontier_confidence = m.frontier_confidence;
  d.instance_similarity = m.instance_similarity;
  d.instance_similarity_normalized = m.instance_similarity_normalized;
  d.instance_box_min_m = vec(m.instance_box_min);
  d.instance_box_max_m = vec(m.instance_box_max);
  d.has_zone = m.has_zone;
  d.zone_id = m.zone_id;
  d.zone_similarity = m.zone_similarity;
  d.sop_frontiers = m.sop_frontiers;
  d.sop_objects = m.sop_objects;
  for (const auto& c : view(m.candidates)) d.candidates.push_back(candidate_of(c));
  for (const auto& c : view(m.withheld)) d.withheld.push_back(candidate_of(c));
  if (auto s = mission::validate(d); !s.ok())
    return R::reject("invalid decision", s.error().message);
  return R{std::move(d), {}};
}

// ---- mission commands ----

Checked<mission::MissionRequest> from_msg(const sage_msgs_msg_dds__MissionCommand_& m) {
  using R = Checked<mission::MissionRequest>;
  mission::MissionRequest r;
  switch (m.command) {
    case sage_msgs_msg_dds__MissionCommand_Constants_START:
      r.command = mission::Command::kStart;
      break;
    case sage_msgs_msg_dds__MissionCommand_Constants_STOP:
      r.command = mission::Command::kStop;
      break;
    case sage_msgs_msg_dds__MissionCommand_Constants_SET_QUERY:
      r.command = mission::Command::kSetQuery;
      break;
    case sage_msgs_msg_dds__MissionCommand_Constants_ADD_QUERY:
      r.command = mission::Command::kAddQuery;
      break;
    case sage_msgs_msg_dds__MissionCommand_Constants_REMOVE_QUERY:
      r.command = mission::Command::kRemoveQuery;
      break;
    case sage_msgs_msg_dds__MissionCommand_Constants_SAVE:
      r.command = mission::Command::kSave;
      r.path = std::string(view_string(m.path));
      break;
    default:
      return R::reject("unknown command", std::to_string(m.command));
  }
  r.mission_id = std::string(view_string(m.mission_id));
  const auto queries = view(m.queries);
  if (queries.size() > mission::kMaxQueries) {  // before copying an oversized sequence
    return R::reject("command refused", "at most " + std::to_string(mission::kMaxQueries) +
                                            " queries (got " + std::to_string(queries.size()) +
                                            ")");
  }
  for (const auto& q : queries) {
    r.queries.push_back(mission::Query{std::string(view_string(q.text)), q.weight});
  }
  if (r.command == mission::Command::kStart) {
    auto p = mission::parse_planner(view_string(m.planner));
    if (!p.ok()) return R::reject("unknown planner", p.error().message);
    r.planner = *p;
    const Eigen::Vector3d lo = vec(m.task_box_min), hi = vec(m.task_box_max);
    if (!(lo.isZero() && hi.isZero())) r.box = mission::TaskBox{lo, hi};  // zeros: unset
    const auto boxes = view(m.keep_out);
    if (boxes.size() > mission::kMaxKeepOutBoxes) {  // before copying an oversized sequence
      return R::reject("START refused", "at most " + std::to_string(mission::kMaxKeepOutBoxes) +
                                            " keep-out boxes (got " + std::to_string(boxes.size()) +
                                            ")");
    }
    for (const auto& b : boxes) {
      r.keep_out.push_back(mission::TaskBox{vec(b.min_corner), vec(b.max_corner)});
    }
    r.time_budget_s = m.time_budget_s;
    if (m.mode == sage_msgs_msg_dds__MissionCommand_Constants_MODE_SEARCH) {
      r.mode = mission::Mode::kSearch;
    } else if (m.mode != sage_msgs_msg_dds__MissionCommand_Constants_MODE_MAP) {
      return R::reject("START refused", "unknown mission mode " + std::to_string(m.mode));
    }
    r.search_count = m.search_count == 0 ? 1 : m.search_count;  // 0: unset
  }
  if (auto s = mission::validate(r); !s.ok()) {
    static const char* const kNames[] = {"START",     "STOP",         "SET_QUERY",
                                         "ADD_QUERY", "REMOVE_QUERY", "SAVE"};
    return R::reject(std::string(kNames[static_cast<int>(r.command)]) + " refused",
                     s.error().message);
  }
  return R{std::move(r), {}};
}

MissionCommandMsg::MissionCommandMsg(const mission::MissionRequest& r, common::Time stamp)
    : planner_(mission::to_string(r.planner)) {
  std::memset(&msg_, 0, sizeof(msg_));
  msg_.header.stamp = to_msg(stamp);
  msg_.header.frame_id = borrow(empty_);
  msg_.command = static_cast<uint8_t>(r.command);
  msg_.mission_id = borrow(r.mission_id);
  msg_.path = borrow(r.path);
  for (const auto& q : r.queries) queries_.push_back({borrow(q.text), q.weight});
  borrow(msg_.queries, queries_.data(), queries_.size());
  msg_.planner = borrow(planner_);
  if (r.box) {
    msg_.task_box_min = point(r.box->min_m);
    msg_.task_box_max = point(r.box->max_m);
  }
  for (const auto& b : r.keep_out) {
    keep_out_.push_back({point(b.min_m), point(b.max_m)});
  }
  borrow(msg_.keep_out, keep_out_.data(), keep_out_.size());
  msg_.time_budget_s = r.time_budget_s;
  msg_.mode = static_cast<uint8_t>(r.mode);
  msg_.search_count = r.search_count;
}

// ---- text queries and their embeddings ----

namespace {
const std::string kNoFrame;
}  // namespace

Checked<TextQuery> from_msg(const sage_msgs_msg_dds__TextQuery_& m) {
  using R = Checked<TextQuery>;
  TextQuery q{m.query_id, from_msg(m.header.stamp), std::string(view_string(m.text))};
  if (q.query_id == 0) return R::reject("query id", "query id 0 (ids start at 1)");
  if (auto s = mission::validate_query(q.text); !s.ok()) {
    return R::reject("invalid query", s.error().message);
  }
  return R{std::move(q), {}};
}

sage_msgs_msg_dds__TextQuery_ borrow_msg(const TextQuery& q) {
  sage_msgs_msg_dds__TextQuery_ m;
  std::memset(&m, 0, sizeof(m));
  m.header.stamp = to_msg(q.stamp);
  m.header.frame_id = borrow(kNoFrame);
  m.query_id = q.query_id;
  m.text = borrow(q.text);
  return m;
}

Checked<QueryAnswer> from_msg(const sage_msgs_msg_dds__QueryEmbedding_& m) {
  using R = Checked<QueryAnswer>;
  QueryAnswer a;
  a.query_id = m.query_id;
  a.stamp = from_msg(m.header.stamp);
  a.embedding.model_id = std::string(view_string(m.model_id));
  a.embedding.text = std::string(view_string(m.text));
  const auto e = view(m.embedding);
  a.embedding.embedding.assign(e.begin(), e.end());
  double n2 = 0.0;
  bool finite = true;
  for (float x : a.embedding.embedding) {
    finite = finite && std::isfinite(x);
    n2 += static_cast<double>(x) * static_cast<double>(x);
  }
  if (a.embedding.embedding.empty()) {
    return R::reject("invalid embedding", "query '" + a.embedding.text + "': empty embedding");
  }
  if (!finite) {
    return R::reject("invalid embedding", "query '" + a.embedding.text + "': non-finite values");
  }
  if (std::abs(std::sqrt(n2) - 1.0) > 1e-3) {
    return R::reject("invalid embedding", "query '" + a.embedding.text + "': norm " +
                                              std::to_string(std::sqrt(n2)) + ", not unit length");
  }
  return R{std::move(a), {}};
}

sage_msgs_msg_dds__QueryEmbedding_ borrow_msg(const QueryAnswer& a) {
  sage_msgs_msg_dds__QueryEmbedding_ m;
  std::memset(&m, 0, sizeof(m));
  m.header.stamp = to_msg(a.stamp);
  m.header.frame_id = borrow(kNoFrame);
  m.query_id = a.query_id;
  m.text = borrow(a.embedding.text);
  m.model_id = borrow(a.embedding.model_id);
  borrow(m.embedding, a.embedding.embedding.data(), a.embedding.embedding.size());
  return m;
}

// ---- lockstep ----

sage_msgs_msg_dds__Heartbeat_ registration_msg(const std::string& node, uint64_t sequence,
                                               common::Time stamp) {
  sage_msgs_msg_dds__Heartbeat_ m;
  std::memset(&m, 0, sizeof(m));
  m.header.stamp = to_msg(stamp);
  m.header.frame_id = borrow(kNoFrame);
  m.node = borrow(node);
  m.sequence = sequence;
  m.lockstep = true;
  return m;
}

sage_msgs_msg_dds__Ack_ borrow_msg(const lockstep::Ack& a, const std::string& node) {
  sage_msgs_msg_dds__Ack_ m;
  std::memset(&m, 0, sizeof(m));
  m.header.stamp = to_msg(a.stamp);
  m.header.frame_id = borrow(kNoFrame);
  m.node = borrow(node);
  m.frame = a.frame;
  m.last_command_id = a.last_command_id;
  m.outputs = a.outputs;
  return m;
}

}  // namespace sage::transport
