#include <cstring>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "components/view/console.h"
#include "components/view/foxglove_protocol.h"

namespace sage::view {
namespace {

using nlohmann::json;

std::vector<uint8_t> bytes(std::string_view s) { return {s.begin(), s.end()}; }

TEST(FoxgloveProtocol, AClientIsGreetedWithServerInfoAndEveryChannel) {
  Hub hub("sage-view");
  const uint32_t a =
      hub.add_channel({"/sage/odometry", "cdr", "nav_msgs/msg/Odometry", "float64 x\n", "ros2msg"});
  const uint32_t b = hub.add_channel({"/console/status", "json", "status", "{}", "jsonschema"});
  EXPECT_EQ(a, 1u);
  EXPECT_EQ(b, 2u);
  const auto hello = hub.open(7);
  ASSERT_EQ(hello.size(), 2u);
  const auto info = json::parse(hello[0]);
  EXPECT_EQ(info["op"], "serverInfo");
  EXPECT_EQ(info["name"], "sage-view");
  EXPECT_EQ(info["capabilities"][0], "clientPublish");
  const auto adv = json::parse(hello[1]);
  EXPECT_EQ(adv["op"], "advertise");
  ASSERT_EQ(adv["channels"].size(), 2u);
  EXPECT_EQ(adv["channels"][0]["topic"], "/sage/odometry");
  EXPECT_EQ(adv["channels"][0]["encoding"], "cdr");
  EXPECT_EQ(adv["channels"][0]["schemaEncoding"], "ros2msg");
  EXPECT_EQ(adv["channels"][0]["schema"], "float64 x\n");
}

// Message Data: opcode 0x01, uint32 subscription id, uint64 timestamp, payload (spec layout).
TEST(FoxgloveProtocol, MessagesGoToTheirSubscriptionsInTheSpecsFrame) {
  Hub hub("s");
  const uint32_t ch = hub.add_channel({"/t", "json", "t", "", "jsonschema"});
  hub.open(1);
  hub.open(2);
  EXPECT_FALSE(hub.subscribed(ch));
  auto r = hub.on_text(1, R"({"op":"subscribe","subscriptions":[{"id":42,"channelId":1}]})");
  EXPECT_TRUE(r.texts.empty());
  ASSERT_EQ(r.subscribed.size(), 1u);
  EXPECT_EQ(r.subscribed[0], std::make_pair(42u, ch));
  EXPECT_TRUE(hub.subscribed(ch));
  const auto payload = bytes("{\"a\":1}");
  auto f = hub.frames(ch, 0x0102030405060708ull, payload);
  ASSERT_EQ(f.size(), 1u);
  EXPECT_EQ(f[0].first, 1u);
  const std::string& frame = f[0].second;
  ASSERT_EQ(frame.size(), 13u + payload.size());
  EXPECT_EQ(static_cast<uint8_t>(frame[0]), 0x01);
  uint32_t sub = 0;
  uint64_t ts = 0;
  std::memcpy(&sub, frame.data() + 1, 4);
  std::memcpy(&ts, frame.data() + 5, 8);
  EXPECT_EQ(sub, 42u);
  EXPECT_EQ(ts, 0x0102030405060708ull);
  EXPECT_EQ(frame.substr(13), "{\"a\":1}");
  hub.on_text(1, R"({"op":"unsubscribe","subscriptionIds":[42]})");
  EXPECT_TRUE(hub.frames(ch, 0, payload).empty());
  hub.close(1);
  EXPECT_EQ(hub.sessions(), 1u);
}

TEST(FoxgloveProtocol, ClientPublishOnlyOnAdvertisedChannels) {
  Hub hub("s");
  hub.open(3);
  std::vector<uint8_t> msg = {0x01, 5, 0, 0, 0};
  const std::string body = R"({"text":"door"})";
  msg.insert(msg.end(), body.begin(), body.end());
  auto refused = hub.on_binary(3, msg);
  EXPECT_FALSE(refused.published);
  ASSERT_EQ(refused.texts.size(), 1u);
  EXPECT_EQ(json::parse(refused.texts[0])["level"], 2);
  hub.on_text(
      3,
      R"({"op":"advertise","channels":[{"id":5,"topic":"/console/query","encoding":"json","schemaName":"q"}]})");
  auto ok = hub.on_binary(3, msg);
  ASSERT_TRUE(ok.published);
  EXPECT_EQ(ok.published->channel.topic, "/console/query");
  EXPECT_EQ(ok.published->payload, body);
  hub.on_text(3, R"({"op":"unadvertise","channelIds":[5]})");
  EXPECT_FALSE(hub.on_binary(3, msg).published);
}

// Bad clients: every kind of bad message gets a status and changes nothing; errors count.
TEST(FoxgloveProtocol, BadMessagesAreAnsweredAndChangeNothing) {
  Hub hub("s");
  const uint32_t ch = hub.add_channel({"/t", "json", "t", "", "jsonschema"});
  hub.open(9);
  const char* bad[] = {"not json",
                       "[1,2]",
                       R"({"no":"op"})",
                       R"({"op":"fly"})",
                       R"({"op":"subscribe"})",
                       R"({"op":"subscribe","subscriptions":[{"id":"x"}]})",
                       R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":99}]})"};
  uint32_t n = 0;
  for (const char* b : bad) {
    auto r = hub.on_text(9, b);
    ASSERT_EQ(r.texts.size(), 1u) << b;
    EXPECT_EQ(json::parse(r.texts[0])["op"], "status") << b;
    EXPECT_EQ(hub.errors(9), ++n) << b;
  }
  EXPECT_FALSE(hub.subscribed(ch));
  EXPECT_FALSE(hub.on_binary(9, std::vector<uint8_t>{0x02, 0, 0}).published);
  EXPECT_FALSE(hub.on_binary(9, std::vector<uint8_t>{}).published);
  EXPECT_TRUE(hub.on_text(404, R"({"op":"subscribe"})").texts.empty()) << "an unknown connection";
}

TEST(Console, Base64IsRfc4648) {
  EXPECT_EQ(base64(bytes("")), "");
  EXPECT_EQ(base64(bytes("f")), "Zg==");
  EXPECT_EQ(base64(bytes("fo")), "Zm8=");
  EXPECT_EQ(base64(bytes("foo")), "Zm9v");
  EXPECT_EQ(base64(bytes("foobar")), "Zm9vYmFy");
  EXPECT_EQ(base64(std::vector<uint8_t>{0xff, 0xd8, 0xff}), "/9j/");
}

TEST(Console, MapPoseAndQueries) {
  std::vector<mapping::OctomapLeafBox> leaves(3);
  leaves[0] = {{0, 0, 0}, {0.1, 0.1, 0.1}, true};
  leaves[1] = {{1, 1, 1}, {1.2, 1.2, 1.2}, false};
  leaves[2] = {{2, 0, 0}, {2.4, 0.4, 0.4}, true};
  const auto m = json::parse(map_json(leaves, 0.1));
  EXPECT_EQ(m["count"], 2);
  EXPECT_EQ(m["boxes"].size(), 8u);
  EXPECT_DOUBLE_EQ(m["boxes"][4].get<double>(), 2.2);
  EXPECT_DOUBLE_EQ(m["boxes"][7].get<double>(), 0.4);
  EXPECT_EQ(json::parse(map_json(leaves, 0.1, 1))["dropped"], 1);
  EXPECT_EQ(json::parse(pose_json(1.5, {1, 2, 3}, 0.25))["yaw"], 0.25);

  auto add = query_request(R"({"text":"fire extinguisher:2"})");
  ASSERT_TRUE(add.ok()) << add.error().message;
  EXPECT_EQ(add->command, mission::Command::kAddQuery);
  EXPECT_EQ(add->queries[0].text, "fire extinguisher");
  EXPECT_EQ(add->queries[0].weight, 2.0);
  auto set = query_request(R"({"text":"tv","mode":"set"})");
  ASSERT_TRUE(set.ok());
  EXPECT_EQ(set->command, mission::Command::kSetQuery);
  for (const char* bad : {"x", R"({"mode":"add"})", R"({"text":"tv","mode":"fly"})",
                          R"({"text":""})", R"({"text":"door:0"})", R"({"text":5})"}) {
    EXPECT_FALSE(query_request(bad).ok()) << bad;
  }
  EXPECT_TRUE(json::accept(query_schema()));
}

}  // namespace
}  // namespace sage::view
