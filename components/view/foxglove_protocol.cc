#include "components/view/foxglove_protocol.h"

#include <cstring>

#include <nlohmann/json.hpp>

namespace sage::view {

using nlohmann::json;

std::string status_json(StatusLevel level, std::string_view message) {
  return json{{"op", "status"}, {"level", static_cast<int>(level)}, {"message", message}}.dump();
}

std::string message_data_frame(uint32_t subscription_id, uint64_t timestamp_ns,
                               std::span<const uint8_t> payload) {
  std::string f(1 + 4 + 8 + payload.size(), '\0');
  f[0] = 0x01;
  std::memcpy(f.data() + 1, &subscription_id, 4);  // little-endian host (checked in bytes.h)
  std::memcpy(f.data() + 5, &timestamp_ns, 8);
  if (!payload.empty()) std::memcpy(f.data() + 13, payload.data(), payload.size());
  return f;
}

uint32_t Hub::add_channel(ChannelInfo c) {
  const uint32_t id = channels_.empty() ? 1 : channels_.rbegin()->first + 1;
  channels_[id] = std::move(c);
  return id;
}

std::string Hub::advertise_json(const std::vector<uint32_t>& ids) const {
  json chans = json::array();
  for (uint32_t id : ids) {
    const auto it = channels_.find(id);
    if (it == channels_.end()) continue;
    const ChannelInfo& c = it->second;
    chans.push_back({{"id", id},
                     {"topic", c.topic},
                     {"encoding", c.encoding},
                     {"schemaName", c.schema_name},
                     {"schema", c.schema},
                     {"schemaEncoding", c.schema_encoding}});
  }
  return json{{"op", "advertise"}, {"channels", chans}}.dump();
}

std::vector<std::string> Hub::open(uint64_t connection) {
  sessions_[connection] = Session{};
  std::vector<std::string> out;
  out.push_back(json{{"op", "serverInfo"},
                     {"name", name_},
                     {"capabilities", json::array({"clientPublish"})},
                     {"supportedEncodings", json::array({"json"})},
                     {"metadata", json::object()},
                     {"sessionId", std::to_string(connection)}}
                    .dump());
  std::vector<uint32_t> ids;
  for (const auto& [id, c] : channels_) ids.push_back(id);
  if (!ids.empty()) out.push_back(advertise_json(ids));
  return out;
}

void Hub::close(uint64_t connection) { sessions_.erase(connection); }

Hub::Reply Hub::error(Session& s, StatusLevel level, const std::string& message) {
  ++s.errors;
  Reply r;
  r.texts.push_back(status_json(level, message));
  return r;
}

Hub::Reply Hub::on_text(uint64_t connection, std::string_view text) {
  auto sit = sessions_.find(connection);
  if (sit == sessions_.end()) return {};
  Session& s = sit->second;
  json j;
  try {
    j = json::parse(text);
  } catch (const std::exception&) {
    return error(s, StatusLevel::kError, "not JSON: the message was ignored");
  }
  if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
    return error(s, StatusLevel::kError, "a message without \"op\" was ignored");
  }
  const std::string op = j["op"];
  Reply r;
  try {
    if (op == "subscribe") {
      for (const auto& sub : j.at("subscriptions")) {
        const uint32_t id = sub.at("id").get<uint32_t>();
        const uint32_t ch = sub.at("channelId").get<uint32_t>();
        if (!channels_.count(ch)) {
          r.texts.push_back(
              status_json(StatusLevel::kWarning, "subscribe: no channel " + std::to_string(ch)));
          ++s.errors;
          continue;
        }
        s.subscriptions[id] = ch;
        r.subscribed.emplace_back(id, ch);
      }
    } else if (op == "unsubscribe") {
      for (const auto& id : j.at("subscriptionIds")) s.subscriptions.erase(id.get<uint32_t>());
    } else if (op == "advertise") {
      for (const auto& c : j.at("channels")) {
        s.client_channels[c.at("id").get<uint32_t>()] = {c.at("topic").get<std::string>(),
                                                         c.at("encoding").get<std::string>(),
                                                         c.value("schemaName", std::string())};
      }
    } else if (op == "unadvertise") {
      for (const auto& id : j.at("channelIds")) s.client_channels.erase(id.get<uint32_t>());
    } else {
      return error(s, StatusLevel::kWarning, "unknown op '" + op + "' (ignored)");
    }
  } catch (const std::exception& e) {
    return error(s, StatusLevel::kError, "malformed '" + op + "': " + e.what());
  }
  return r;
}

Hub::Reply Hub::on_binary(uint64_t connection, std::span<const uint8_t> data) {
  auto sit = sessions_.find(connection);
  if (sit == sessions_.end()) return {};
  Session& s = sit->second;
  if (data.size() < 5 || data[0] != 0x01) {
    return error(s, StatusLevel::kError, "a binary message that is not Client Message Data");
  }
  uint32_t channel = 0;
  std::memcpy(&channel, data.data() + 1, 4);
  const auto it = s.client_channels.find(channel);
  if (it == s.client_channels.end()) {
    return error(s, StatusLevel::kError,
                 "client message on channel " + std::to_string(channel) + ", never advertised");
  }
  Reply r;
  r.published =
      ClientMessage{connection, it->second,
                    std::string(reinterpret_cast<const char*>(data.data()) + 5, data.size() - 5)};
  return r;
}

std::vector<std::pair<uint64_t, std::string>> Hub::frames(uint32_t id, uint64_t timestamp_ns,
                                                          std::span<const uint8_t> payload) const {
  std::vector<std::pair<uint64_t, std::string>> out;
  for (const auto& [conn, s] : sessions_) {
    for (const auto& [sub, ch] : s.subscriptions) {
      if (ch == id) out.emplace_back(conn, message_data_frame(sub, timestamp_ns, payload));
    }
  }
  return out;
}

bool Hub::subscribed(uint32_t id) const {
  for (const auto& [conn, s] : sessions_) {
    for (const auto& [sub, ch] : s.subscriptions) {
      if (ch == id) return true;
    }
  }
  return false;
}

uint32_t Hub::errors(uint64_t connection) const {
  const auto it = sessions_.find(connection);
  return it == sessions_.end() ? 0 : it->second.errors;
}

}  // namespace sage::view
