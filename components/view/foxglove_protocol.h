// The Foxglove WebSocket protocol, v1 (subprotocol "foxglove.websocket.v1"; docs/viewer.md):
// what sage-view says to a client and how it reads what a client says. Core, no DDS, no
// sockets: the server (components/view_node) moves the strings.
//
//   Hub hub("sage-view");
//   uint32_t ch = hub.add_channel({"/sage/odometry", "cdr", "nav_msgs/msg/Odometry", msg,
//   "ros2msg"}); auto hello = hub.open(conn);                 // serverInfo + advertise, to send
//   auto r = hub.on_text(conn, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":1}]})");
//   for (auto& [conn, frame] : hub.frames(ch, stamp_ns, payload)) send_binary(conn, frame);
//
// Server -> client: serverInfo, advertise, unadvertise, status (JSON); Message Data (binary:
// opcode 0x01, uint32 subscription id, uint64 receive time ns, payload, little-endian).
// Client -> server: subscribe, unsubscribe, advertise, unadvertise (JSON); Client Message Data
// (binary: opcode 0x01, uint32 client channel id, payload). Anything else - not JSON, an
// unknown op, a subscription to an unknown channel, a frame too short - is answered with a
// status message (level warning or error) and changes nothing; a client that keeps doing it
// is reported by errors() so the server can drop it.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace sage::view {

inline constexpr std::string_view kSubprotocol = "foxglove.websocket.v1";

struct ChannelInfo {
  std::string topic;
  std::string encoding;         // "cdr" | "json"
  std::string schema_name;      // "nav_msgs/msg/Odometry"
  std::string schema;           // the schema text (ros2msg) or JSON Schema
  std::string schema_encoding;  // "ros2msg" | "jsonschema"
};

struct ClientChannel {
  std::string topic, encoding, schema_name;
};

// A message a client published on one of its advertised channels.
struct ClientMessage {
  uint64_t connection = 0;
  ClientChannel channel;
  std::string payload;
};

enum class StatusLevel { kInfo = 0, kWarning = 1, kError = 2 };
std::string status_json(StatusLevel level, std::string_view message);

// One binary Message Data frame.
std::string message_data_frame(uint32_t subscription_id, uint64_t timestamp_ns,
                               std::span<const uint8_t> payload);

class Hub {
 public:
  explicit Hub(std::string server_name) : name_(std::move(server_name)) {}

  // Channel ids from 1. Sessions opened later get it in their first advertise; open ones get
  // advertise_json({id}) from the caller.
  uint32_t add_channel(ChannelInfo c);
  std::string advertise_json(const std::vector<uint32_t>& ids) const;
  const std::map<uint32_t, ChannelInfo>& channels() const { return channels_; }

  // A new connection: the serverInfo and the advertise of every channel (texts to send).
  std::vector<std::string> open(uint64_t connection);
  void close(uint64_t connection);

  struct Reply {
    std::vector<std::string> texts;                         // to send back (status messages)
    std::optional<ClientMessage> published;                 // a client message to act on
    std::vector<std::pair<uint32_t, uint32_t>> subscribed;  // new (subscription, channel)
  };
  Reply on_text(uint64_t connection, std::string_view text);
  Reply on_binary(uint64_t connection, std::span<const uint8_t> data);

  // The frames of a message on channel `id`: one per subscription to it.
  std::vector<std::pair<uint64_t, std::string>> frames(uint32_t id, uint64_t timestamp_ns,
                                                       std::span<const uint8_t> payload) const;
  bool subscribed(uint32_t id) const;  // whether any session wants channel id
  // Protocol errors a connection has made (for dropping clients that misbehave).
  uint32_t errors(uint64_t connection) const;
  size_t sessions() const { return sessions_.size(); }

 private:
  struct Session {
    std::map<uint32_t, uint32_t> subscriptions;  // subscription id -> channel id
    std::map<uint32_t, ClientChannel> client_channels;
    uint32_t errors = 0;
  };
  Reply error(Session& s, StatusLevel level, const std::string& message);

  std::string name_;
  std::map<uint32_t, ChannelInfo> channels_;
  std::map<uint64_t, Session> sessions_;
};

}  // namespace sage::view
