#include "components/view/console.h"

#include <cmath>

#include <nlohmann/json.hpp>

namespace sage::view {

using common::Error;
using nlohmann::json;

std::string base64(std::span<const uint8_t> b) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((b.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < b.size(); i += 3) {
    const uint32_t v = (uint32_t{b[i]} << 16) | (uint32_t{b[i + 1]} << 8) | b[i + 2];
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += kAlphabet[v & 63];
  }
  if (i + 1 == b.size()) {
    const uint32_t v = uint32_t{b[i]} << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == b.size()) {
    const uint32_t v = (uint32_t{b[i]} << 16) | (uint32_t{b[i + 1]} << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

std::string map_json(std::span<const mapping::OctomapLeafBox> leaves, double resolution_m,
                     size_t max_boxes) {
  json boxes = json::array();
  size_t count = 0, dropped = 0;
  for (const auto& l : leaves) {
    if (!l.occupied) continue;
    if (count >= max_boxes) {
      ++dropped;
      continue;
    }
    const Eigen::Vector3d c = 0.5 * (l.min_m + l.max_m);
    const auto r = [](double v) { return std::round(v * 1000.0) / 1000.0; };
    boxes.push_back(r(c.x()));
    boxes.push_back(r(c.y()));
    boxes.push_back(r(c.z()));
    boxes.push_back(r(l.max_m.x() - l.min_m.x()));
    ++count;
  }
  return json{
      {"resolution_m", resolution_m}, {"count", count}, {"dropped", dropped}, {"boxes", boxes}}
      .dump();
}

std::string pose_json(double t_s, const Eigen::Vector3d& p_m, double yaw_rad) {
  return json{{"t", t_s}, {"x", p_m.x()}, {"y", p_m.y()}, {"z", p_m.z()}, {"yaw", yaw_rad}}.dump();
}

common::Result<mission::MissionRequest> query_request(std::string_view payload) {
  json j;
  try {
    j = json::parse(payload);
  } catch (const std::exception&) {
    return Error{"the query request is not JSON"};
  }
  if (!j.is_object() || !j.contains("text") || !j["text"].is_string()) {
    return Error{"the query request has no \"text\""};
  }
  const std::string mode = j.value("mode", std::string("add"));
  mission::MissionRequest r;
  if (mode == "add") {
    r.command = mission::Command::kAddQuery;
  } else if (mode == "set") {
    r.command = mission::Command::kSetQuery;
  } else if (mode == "remove") {
    r.command = mission::Command::kRemoveQuery;
  } else {
    return Error{"unknown mode '" + mode + "' (add, set or remove)"};
  }
  auto q = mission::parse_query(j["text"].get<std::string>());
  if (!q.ok()) return q.error();
  r.queries.push_back(*q);
  if (auto s = mission::validate(r); !s.ok()) return s.error();
  return r;
}

std::string_view query_schema() {
  return R"({"type":"object","properties":{"text":{"type":"string"},"mode":{"type":"string","enum":["add","set","remove"]}},"required":["text"]})";
}

}  // namespace sage::view
