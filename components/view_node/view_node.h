// sage-view's DDS adapter (docs/viewer.md): every topic of the table read as the CDR that
// arrived and offered to Foxglove WebSocket clients as a "cdr" channel with its ros2msg schema
// (the Foxglove app and Lichtblick decode them), plus the console's JSON channels made from
// them (/console/status, /console/map, /console/pose, /console/markers, /console/objects,
// /console/found, /console/image) and the console page itself over HTTP on the same port. A
// client's message on /console/query (clientPublish) becomes a MissionCommand ADD / SET /
// REMOVE_QUERY. Nothing a client does reaches the mission's timing: frames for a reader that
// has max_buffered_bytes queued are dropped, a client that keeps sending bad messages is
// closed.
#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include <spdlog/spdlog.h>

#include "sage_msgs/reflection.h"

#include "components/transport/endpoint.h"
#include "components/transport/participant.h"
#include "components/transport/topics.h"
#include "components/view/foxglove_protocol.h"
#include "components/view_node/ws_server.h"

namespace sage::view {

struct ViewNodeOptions {
  std::string bind = "127.0.0.1";
  uint16_t port = 8765;
  std::string three_js = "/usr/share/javascript/three/three.min.js";  // Debian libjs-three
  double image_rate_hz = 2.0;                                         // /console/image
  double pose_rate_hz = 10.0;                                         // /console/pose
  uint32_t max_client_errors = 20;
};

class ViewNode {
 public:
  ViewNode(const transport::Participant& p, const ViewNodeOptions& o,
           std::shared_ptr<spdlog::logger> log);
  ~ViewNode();
  uint16_t port() const { return server_->port(); }
  // Waits up to `timeout` for DDS data and forwards what came.
  void spin_once(std::chrono::milliseconds timeout);
  uint64_t forwarded() const { return forwarded_; }

 private:
  struct Topic {
    const transport::TopicInfo* info = nullptr;
    const msgs::TypeInfo* type = nullptr;
    std::unique_ptr<transport::RawReader> reader;
    uint32_t channel = 0;  // its cdr channel
  };
  // Inputs.
  void on_sample(Topic& t, uint64_t stamp_ns, std::span<const uint8_t> cdr);
  void on_client_open(uint64_t c);
  void on_client_close(uint64_t c);
  void on_client_message(uint64_t c, bool binary, const std::string& payload);
  bool on_http(const std::string& path, std::string& body, std::string& type);
  // Console channels from decoded samples.
  void console(const Topic& t, const void* sample, uint64_t stamp_ns);
  enum class Keep { kNone, kLatest, kAll };
  void publish(uint32_t channel, uint64_t stamp_ns, const std::string& payload, Keep keep);
  void send_replies(uint64_t c, const Hub::Reply& r);

  ViewNodeOptions o_;
  std::shared_ptr<spdlog::logger> log_;
  std::mutex mu_;  // hub_, latest_
  Hub hub_{"sage-view"};
  std::map<std::string, uint32_t> console_;  // console topic -> channel
  std::map<uint32_t, std::string> latest_;   // channel -> last payload (console ones)
  std::vector<std::string> found_;           // every found event (at most 256)
  std::vector<Topic> topics_;
  transport::Entity waitset_;
  transport::Writer<sage_msgs_msg_dds__MissionCommand_> command_w_;
  std::string page_, three_;
  std::unique_ptr<WsServer> server_;
  std::chrono::steady_clock::time_point last_image_{}, last_pose_{};
  uint64_t forwarded_ = 0;
};

}  // namespace sage::view
