#include "components/view_node/view_node.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include <dds/ddsi/ddsi_cdrstream.h>
#include <dds/ddsi/ddsi_serdata.h>
#include <nlohmann/json.hpp>

#include "sage_msgs/printers.h"

#include "components/codec/image_codec.h"
#include "components/mapping/octomap_io.h"
#include "components/record/recorder.h"
#include "components/record_node/record_node.h"
#include "components/record_node/replay_node.h"
#include "components/transport/convert.h"
#include "components/transport/sequence.h"
#include "components/view/console.h"

namespace sage::view {

extern const char* const kConsolePage;  // console_page.cc, generated from console.html

namespace {

using nlohmann::json;
namespace t = transport::topics;

struct ConsoleChannel {
  const char* topic;
  const char* what;
};
constexpr ConsoleChannel kConsole[] = {
    {"/console/status", "the mission status (MissionStatus as JSON)"},
    {"/console/map", "occupied voxels of the explorer's map: centre and edge"},
    {"/console/pose", "the vehicle's pose"},
    {"/console/markers", "frontiers, viewpoints, path, object boxes (MarkerArray as JSON)"},
    {"/console/objects", "object instances with their similarities (ObjectInstances as JSON)"},
    {"/console/found", "found-object events with their JPEG crop (base64)"},
    {"/console/image", "the colour camera, JPEG (base64)"},
};

}  // namespace

ViewNode::ViewNode(const transport::Participant& p, const ViewNodeOptions& o,
                   std::shared_ptr<spdlog::logger> log)
    : o_(o), log_(std::move(log)), command_w_(p, t::kMissionCommand) {
  page_ = kConsolePage;
  {
    std::ifstream f(o_.three_js, std::ios::binary);
    std::stringstream ss;
    ss << f.rdbuf();
    three_ = ss.str();
    if (three_.empty()) {
      throw std::runtime_error("the console needs three.js at " + o_.three_js +
                               " (Debian package libjs-three)");
    }
  }
  waitset_ = transport::Entity(transport::check(dds_create_waitset(p.get()), "dds_create_waitset"));
  for (const auto& info : transport::all_topics()) {
    const msgs::TypeInfo* type = msgs::find_type(info.type_name);
    if (type == nullptr) continue;
    Topic tp;
    tp.info = &info;
    tp.type = type;
    tp.reader = std::make_unique<transport::RawReader>(p, type->descriptor, info.name, info.qos);
    tp.channel =
        hub_.add_channel({record::ros_topic_name(info.name), "cdr", std::string(type->ros2_name),
                          std::string(type->ros2msg), "ros2msg"});
    const dds_entity_t cond = transport::check(
        dds_create_readcondition(tp.reader->get(), DDS_ANY_STATE), "dds_create_readcondition");
    transport::check(dds_waitset_attach(waitset_.get(), cond, 0), "dds_waitset_attach");
    topics_.push_back(std::move(tp));
  }
  for (const auto& c : kConsole) {
    console_[c.topic] = hub_.add_channel({c.topic, "json", c.topic, "{}", "jsonschema"});
  }
  WsServer::Options so;
  so.bind = o_.bind;
  so.port = o_.port;
  so.subprotocol = std::string(kSubprotocol);
  WsServer::Handlers h;
  h.on_open = [this](uint64_t c) { on_client_open(c); };
  h.on_close = [this](uint64_t c) { on_client_close(c); };
  h.on_message = [this](uint64_t c, bool b, const std::string& m) { on_client_message(c, b, m); };
  h.on_http = [this](const std::string& path, std::string& body, std::string& type) {
    return on_http(path, body, type);
  };
  server_ = std::make_unique<WsServer>(so, std::move(h));
  server_->start();
}

ViewNode::~ViewNode() {
  if (server_) server_->stop();
}

bool ViewNode::on_http(const std::string& path, std::string& body, std::string& type) {
  if (path == "/" || path == "/index.html") {
    body = page_;
    type = "text/html; charset=utf-8";
    return true;
  }
  if (path == "/three.min.js") {
    body = three_;
    type = "text/javascript";
    return true;
  }
  return false;
}

void ViewNode::send_replies(uint64_t c, const Hub::Reply& r) {
  for (const auto& text : r.texts) server_->send_text(c, text);
}

void ViewNode::on_client_open(uint64_t c) {
  std::vector<std::string> hello;
  {
    std::lock_guard lk(mu_);
    hello = hub_.open(c);
  }
  for (auto& h : hello) server_->send_text(c, std::move(h));
  log_->info("client {} connected", c);
}

void ViewNode::on_client_close(uint64_t c) {
  std::lock_guard lk(mu_);
  hub_.close(c);
  log_->info("client {} left", c);
}

void ViewNode::on_client_message(uint64_t c, bool binary, const std::string& payload) {
  Hub::Reply r;
  uint32_t errors = 0;
  std::vector<std::string> latched;
  {
    std::lock_guard lk(mu_);
    const auto* data = reinterpret_cast<const uint8_t*>(payload.data());
    r = binary ? hub_.on_binary(c, {data, payload.size()}) : hub_.on_text(c, payload);
    errors = hub_.errors(c);
    // A new subscription to a console channel gets its latest value at once (the found
    // events: all of them, as the explorer's transient-local writer gives late joiners).
    for (const auto& [sub, ch] : r.subscribed) {
      if (ch == console_["/console/found"]) {
        for (const auto& e : found_) {
          const auto* b = reinterpret_cast<const uint8_t*>(e.data());
          latched.push_back(message_data_frame(sub, 0, {b, e.size()}));
        }
        continue;
      }
      const auto it = latest_.find(ch);
      if (it == latest_.end()) continue;
      const auto* b = reinterpret_cast<const uint8_t*>(it->second.data());
      latched.push_back(message_data_frame(sub, 0, {b, it->second.size()}));
    }
  }
  send_replies(c, r);
  for (auto& f : latched) server_->send_binary(c, std::move(f));
  if (errors > o_.max_client_errors) {
    log_->warn("client {} sent {} bad messages: closed", c, errors);
    server_->close(c, "too many protocol errors");
    return;
  }
  if (!r.published) return;
  if (r.published->channel.topic != "/console/query") {
    server_->send_text(c, status_json(StatusLevel::kWarning,
                                      "nothing listens to '" + r.published->channel.topic + "'"));
    return;
  }
  auto req = query_request(r.published->payload);
  if (!req.ok()) {
    server_->send_text(c, status_json(StatusLevel::kError, req.error().message));
    return;
  }
  const transport::MissionCommandMsg msg(*req, common::WallClock().now());
  command_w_.write(msg.get());
  const std::string what = std::string(mission::to_string(req->command)) + " '" +
                           mission::query_label(req->queries) + "'";
  log_->info("client {}: {} sent to the explorer", c, what);
  server_->send_text(c, status_json(StatusLevel::kInfo, what + " sent"));
}

void ViewNode::publish(uint32_t channel, uint64_t stamp_ns, const std::string& payload, Keep keep) {
  std::vector<std::pair<uint64_t, std::string>> frames;
  {
    std::lock_guard lk(mu_);
    if (keep == Keep::kLatest) latest_[channel] = payload;
    if (keep == Keep::kAll && found_.size() < 256) found_.push_back(payload);
    frames = hub_.frames(channel, stamp_ns,
                         {reinterpret_cast<const uint8_t*>(payload.data()), payload.size()});
  }
  for (auto& [c, f] : frames) {
    server_->send_binary(c, std::move(f));
    ++forwarded_;
  }
}

void ViewNode::console(const Topic& tp, const void* sample, uint64_t stamp_ns) {
  const std::string_view name = tp.info->name;
  const auto now = std::chrono::steady_clock::now();
  if (name == t::kMissionStatus.name) {
    publish(console_["/console/status"], stamp_ns, msgs::to_json(*tp.type, sample), Keep::kLatest);
  } else if (name == t::kMarkers.name) {
    msgs::PrintOptions po;
    po.max_array_elements = 1u << 20;
    publish(console_["/console/markers"], stamp_ns, msgs::to_json(*tp.type, sample, po),
            Keep::kLatest);
  } else if (name == t::kObjects.name) {
    publish(console_["/console/objects"], stamp_ns, msgs::to_json(*tp.type, sample), Keep::kLatest);
  } else if (name == t::kOctomap.name) {
    const auto& m = *static_cast<const octomap_msgs_msg_dds__Octomap_*>(sample);
    const auto d = transport::view(m.data);
    auto leaves = mapping::octomap_leaf_boxes(
        std::string_view(reinterpret_cast<const char*>(d.data()), d.size()), m.resolution);
    if (!leaves.ok()) {
      log_->warn("octomap: {}", leaves.error().message);
      return;
    }
    publish(console_["/console/map"], stamp_ns, map_json(*leaves, m.resolution), Keep::kLatest);
  } else if (name == t::kOdometry.name) {
    if (now - last_pose_ < std::chrono::duration<double>(1.0 / o_.pose_rate_hz)) return;
    last_pose_ = now;
    const auto& m = *static_cast<const nav_msgs_msg_dds__Odometry_*>(sample);
    const auto& q = m.pose.pose.orientation;
    const double yaw =
        std::atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z));
    const auto& pp = m.pose.pose.position;
    publish(console_["/console/pose"], stamp_ns,
            pose_json(transport::from_msg(m.header.stamp).seconds(), {pp.x, pp.y, pp.z}, yaw),
            Keep::kLatest);
  } else if (name == t::kFound.name) {
    const auto& m = *static_cast<const sage_msgs_msg_dds__FoundObject_*>(sample);
    static const char* const kKinds[] = {"sighted", "reached 1.5 m", "reached 1 m"};
    const auto crop = transport::view(m.crop.data);
    json j{{"mission_id", transport::view_string(m.mission_id)},
           {"kind", m.kind < 3 ? kKinds[m.kind] : "unknown"},
           {"instance_id", m.instance_id},
           {"query", transport::view_string(m.query)},
           {"elapsed_s", m.elapsed_s},
           {"centroid_m", {m.centroid.x, m.centroid.y, m.centroid.z}},
           {"similarity", m.similarity},
           {"similarity_normalized", m.similarity_normalized},
           {"jpeg", base64({crop.data(), crop.size()})}};
    publish(console_["/console/found"], stamp_ns, j.dump(), Keep::kAll);
  } else if (name == t::kColor.name || name == t::kColorCompressed.name) {
    if (now - last_image_ < std::chrono::duration<double>(1.0 / o_.image_rate_hz)) return;
    std::vector<uint8_t> jpeg;
    if (name == t::kColorCompressed.name) {
      const auto& m = *static_cast<const sensor_msgs_msg_dds__CompressedImage_*>(sample);
      const auto d = transport::view(m.data);
      jpeg.assign(d.begin(), d.end());
    } else {
      auto img = transport::from_msg(*static_cast<const sensor_msgs_msg_dds__Image_*>(sample));
      if (!img.ok()) return;
      auto enc = codec::encode(*img.value, codec::ImageFormat::kJpeg, 80);
      if (!enc.ok()) return;
      jpeg = std::move(*enc);
    }
    last_image_ = now;
    publish(console_["/console/image"], stamp_ns, json{{"jpeg", base64(jpeg)}}.dump(),
            Keep::kLatest);
  }
}

void ViewNode::on_sample(Topic& tp, uint64_t stamp_ns, std::span<const uint8_t> cdr) {
  bool wanted = false;
  {
    std::lock_guard lk(mu_);
    wanted = hub_.subscribed(tp.channel);
  }
  if (wanted) publish(tp.channel, stamp_ns, std::string(cdr.begin(), cdr.end()), Keep::kNone);
  const std::string_view name = tp.info->name;
  const bool for_console = name == t::kMissionStatus.name || name == t::kMarkers.name ||
                           name == t::kObjects.name || name == t::kOctomap.name ||
                           name == t::kOdometry.name || name == t::kFound.name ||
                           name == t::kColor.name || name == t::kColorCompressed.name;
  if (!for_console) return;
  std::vector<char> sample(tp.type->descriptor->m_size, 0);
  if (record::decode_cdr(tp.type->descriptor, cdr, sample.data())) {
    console(tp, sample.data(), stamp_ns);
  }
  dds_stream_free_sample(sample.data(), tp.type->descriptor->m_ops);
}

void ViewNode::spin_once(std::chrono::milliseconds timeout) {
  dds_attach_t triggered[64];
  transport::check(dds_waitset_wait(waitset_.get(), triggered, 64, DDS_MSECS(timeout.count())),
                   "dds_waitset_wait");
  for (auto& tp : topics_) {
    record::take_serialized(tp.reader->get(), [&](std::span<const uint8_t> cdr, int64_t source_ns) {
      on_sample(tp, static_cast<uint64_t>(std::max<int64_t>(source_ns, 0)), cdr);
    });
  }
}

}  // namespace sage::view
