// sage-view as a person and as bad clients meet it, against a running lockstep SAGE mission
// on the builtin house (simulator, CLIP oracle server, explorer): headless chromium opens the console, sees the map,
// the markers, the trajectory and the status, and a query typed into its box reaches the
// explorer; raw WebSocket clients that send garbage, unknown ops or never read are answered,
// closed or throttled while the mission and the page go on.
#include <sys/socket.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <nlohmann/json.hpp>

#include "tests/harness/process_group.h"

namespace sage::testing {
namespace {

std::string test_name() {
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  return std::string(info->test_suite_name()) + "_" + info->name();
}

// A minimal WebSocket client (RFC 6455): handshake, masked frames out, frames in.
class RawClient {
 public:
  RawClient(uint16_t port, bool with_subprotocol) {
    fd_ = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(port);
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    timeval tv{5, 0};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    if (::connect(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return;
    std::string req =
        "GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n";
    if (with_subprotocol) req += "Sec-WebSocket-Protocol: foxglove.websocket.v1\r\n";
    req += "\r\n";
    ::send(fd_, req.data(), req.size(), MSG_NOSIGNAL);
    std::string head;
    char c;
    while (head.find("\r\n\r\n") == std::string::npos && ::recv(fd_, &c, 1, 0) == 1) head += c;
    status_line_ = head.substr(0, head.find("\r\n"));
  }
  ~RawClient() {
    if (fd_ >= 0) ::close(fd_);
  }
  const std::string& status_line() const { return status_line_; }
  bool upgraded() const { return status_line_.find(" 101") != std::string::npos; }
  bool send(uint8_t opcode, const std::string& payload) {
    std::string f;
    f += static_cast<char>(0x80 | opcode);
    if (payload.size() < 126) {
      f += static_cast<char>(0x80 | payload.size());
    } else if (payload.size() < 65536) {
      f += static_cast<char>(0x80 | 126);
      f += static_cast<char>(payload.size() >> 8);
      f += static_cast<char>(payload.size() & 0xff);
    } else {
      f += static_cast<char>(0x80 | 127);
      for (int b = 7; b >= 0; --b)
        f += static_cast<char>((uint64_t{payload.size()} >> (8 * b)) & 0xff);
    }
    const char mask[4] = {0x11, 0x22, 0x33, 0x44};
    f.append(mask, 4);
    for (size_t i = 0; i < payload.size(); ++i) f += static_cast<char>(payload[i] ^ mask[i % 4]);
    return ::send(fd_, f.data(), f.size(), MSG_NOSIGNAL) == static_cast<ssize_t>(f.size());
  }
  // The next frame: (opcode, payload); nullopt on timeout or a closed socket.
  std::optional<std::pair<uint8_t, std::string>> read() {
    uint8_t h[2];
    if (!read_exact(h, 2)) return std::nullopt;
    uint64_t len = h[1] & 0x7f;
    if (len == 126) {
      uint8_t e[2];
      if (!read_exact(e, 2)) return std::nullopt;
      len = (uint64_t{e[0]} << 8) | e[1];
    } else if (len == 127) {
      uint8_t e[8];
      if (!read_exact(e, 8)) return std::nullopt;
      len = 0;
      for (uint8_t b : e) len = (len << 8) | b;
    }
    std::string p(len, '\0');
    if (len > 0 && !read_exact(reinterpret_cast<uint8_t*>(p.data()), len)) return std::nullopt;
    return std::make_pair(static_cast<uint8_t>(h[0] & 0x0f), std::move(p));
  }
  // Texts until one contains `needle` (or a timeout / close).
  bool read_text_containing(const std::string& needle, int max_frames = 200) {
    for (int i = 0; i < max_frames; ++i) {
      auto f = read();
      if (!f) return false;
      if (f->first == 1 && f->second.find(needle) != std::string::npos) return true;
    }
    return false;
  }

 private:
  bool read_exact(uint8_t* p, size_t n) {
    size_t got = 0;
    while (got < n) {
      const ssize_t r = ::recv(fd_, p + got, n - got, 0);
      if (r <= 0) return false;
      got += static_cast<size_t>(r);
    }
    return true;
  }
  int fd_ = -1;
  std::string status_line_;
};

TEST(ViewProcess, TheConsoleShowsALockstepMissionAndItsQueryReachesTheExplorer) {
  const std::filesystem::path check = std::filesystem::path(SAGE_NODE_TOOLS) / "view_check.mjs";
  const bool browser = std::filesystem::exists(std::filesystem::path(SAGE_NODE_TOOLS) /
                                               "node_modules" / "playwright-core") &&
                       std::filesystem::exists("/usr/bin/chromium") &&
                       std::system("node --version > /dev/null 2>&1") == 0;
  ProcessGroup g(DdsTestEnv::make_private(test_name()));
  const auto dir = std::filesystem::temp_directory_path() / ("sage-" + test_name());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  auto& view = g.start("sage-view", {"--port", "0"});
  ASSERT_TRUE(view.wait_for_output("console: http://", std::chrono::seconds(30)))
      << view.stderr_text();
  std::smatch m;
  const std::string vlog = view.stderr_text();
  ASSERT_TRUE(std::regex_search(vlog, m, std::regex("console: (http://127.0.0.1:([0-9]+)/)")));
  const std::string url = m[1];
  const auto port = static_cast<uint16_t>(std::stoi(m[2]));
  auto& clip = g.start("sage-clip-server", {"--backend", "oracle", "--lockstep"});
  auto& ex = g.start("sage-explorer", {"--lockstep", "--start", "--box", "0,0,0,12,9.5,2.7",
                                       "--planner", "sage", "--query", "chair", "--id", "v1"});
  auto& sim =
      g.start("sage-sim", {"--scene", "builtin:house", "--planner", "sage", "--query", "chair",
                           "--lockstep", "--require", "sage-explorer", "--require",
                           "sage-clip-server", "--max-mission-s", "120", "--color-every-n", "3"});
  (void)clip;

  // Bad clients. Without the Foxglove subprotocol: refused.
  {
    RawClient c(port, false);
    EXPECT_FALSE(c.upgraded()) << c.status_line();
  }
  // Garbage and unknown ops get a status message; a client that keeps at it is closed.
  {
    RawClient c(port, true);
    ASSERT_TRUE(c.upgraded()) << c.status_line();
    ASSERT_TRUE(c.read_text_containing("\"serverInfo\""));
    ASSERT_TRUE(c.send(1, "this is not json"));
    EXPECT_TRUE(c.read_text_containing("not JSON"));
    ASSERT_TRUE(c.send(1, R"({"op":"takeOff"})"));
    EXPECT_TRUE(c.read_text_containing("unknown op"));
    ASSERT_TRUE(c.send(2, std::string("\x07\x00", 2)));
    EXPECT_TRUE(c.read_text_containing("Client Message Data"));
    for (int i = 0; i < 25; ++i) c.send(1, "{");
    bool closed = false;
    for (int i = 0; i < 200 && !closed; ++i) {
      auto f = c.read();
      closed = !f || f->first == 8;
    }
    EXPECT_TRUE(closed) << "a client that keeps sending garbage is closed";
  }
  // A frame larger than 1 MiB: closed.
  {
    RawClient c(port, true);
    ASSERT_TRUE(c.upgraded());
    ASSERT_TRUE(c.read_text_containing("\"serverInfo\""));
    c.send(1, std::string(2u << 20, 'x'));
    bool closed = false;
    for (int i = 0; i < 200 && !closed; ++i) {
      auto f = c.read();
      closed = !f || f->first == 8;
    }
    EXPECT_TRUE(closed) << "a 2 MiB frame closes the connection";
  }
  // A slow reader: subscribes to the depth stream and never reads while the rest goes on.
  RawClient slow(port, true);
  ASSERT_TRUE(slow.upgraded());
  {
    uint32_t depth_channel = 0;
    for (int i = 0; i < 10 && depth_channel == 0; ++i) {
      auto f = slow.read();
      if (!f || f->first != 1) continue;
      const auto j = nlohmann::json::parse(f->second);
      if (j["op"] != "advertise") continue;
      for (const auto& ch : j["channels"]) {
        if (ch["topic"] == "/sage/camera/depth") depth_channel = ch["id"];
      }
    }
    ASSERT_NE(depth_channel, 0u);
    ASSERT_TRUE(slow.send(1, R"({"op":"subscribe","subscriptions":[{"id":1,"channelId":)" +
                                 std::to_string(depth_channel) + "}]}"));
  }

  if (!browser) {
    std::cerr << "skipped the browser half: needs node, playwright-core in " << SAGE_NODE_TOOLS
              << " (./sage setup) and /usr/bin/chromium (Debian chromium)\n";
  } else {
    const auto shot = dir / "console.png";
    const auto out = dir / "check.json";
    const std::string cmd = "node '" + check.string() + "' '" + url + "' '" + shot.string() +
                            "' 'door:2' > '" + out.string() + "' 2>&1";
    const int rc = std::system(cmd.c_str());
    std::ifstream f(out);
    std::stringstream text;
    text << f.rdbuf();
    ASSERT_EQ(rc, 0) << text.str() << "\n" << view.stderr_text();
    const auto j = nlohmann::json::parse(text.str());
    EXPECT_GT(j["after"]["n-voxels"].get<int>(), 1000) << j.dump();
    EXPECT_GT(j["after"]["n-markers"].get<int>(), 0);
    EXPECT_GT(j["after"]["n-poses"].get<int>(), 1);
    EXPECT_GT(j["after"]["n-status"].get<int>(), 1);
    EXPECT_GT(j["after"]["camera"].get<int>(), 0) << "the camera image";
    EXPECT_TRUE(j["query_listed"].get<bool>()) << j.dump();
    EXPECT_TRUE(j["errors"].empty()) << j["errors"].dump();
    EXPECT_GT(std::filesystem::file_size(shot), 20000u) << "a screenshot of the console";
    ASSERT_TRUE(ex.wait_for_output("door", std::chrono::seconds(30))) << ex.stderr_text();
    if (const char* keep = std::getenv("SAGE_VIEW_SCREENSHOT")) {
      std::filesystem::copy_file(shot, keep, std::filesystem::copy_options::overwrite_existing);
    }
  }
  // Foxglove's own protocol client (what the Foxglove app runs) subscribes and decodes every
  // message of the ROS 2 streams from their ros2msg schemas, and the console's JSON.
  const std::filesystem::path fox =
      std::filesystem::path(SAGE_NODE_TOOLS) / "foxglove_client_check.mjs";
  if (std::filesystem::exists(std::filesystem::path(SAGE_NODE_TOOLS) / "node_modules" /
                              "@foxglove" / "ws-protocol")) {
    const auto out = dir / "foxglove.json";
    const std::string cmd =
        "node '" + fox.string() + "' ws://127.0.0.1:" + std::to_string(port) +
        " /sage/odometry,/sage/mission/status,/sage/camera/depth,/console/status"
        " 60 > '" +
        out.string() + "' 2>&1";
    const int rc = std::system(cmd.c_str());
    std::ifstream f(out);
    std::stringstream text;
    text << f.rdbuf();
    ASSERT_EQ(rc, 0) << text.str();
    const auto j = nlohmann::json::parse(text.str());
    EXPECT_EQ(j["server"]["name"], "sage-view");
    EXPECT_EQ(j["topics"]["/sage/camera/depth"]["first"]["encoding"], "16UC1") << j.dump();
    EXPECT_EQ(j["topics"]["/sage/mission/status"]["first"]["mission_id"], "v1");
    EXPECT_GT(j["topics"]["/sage/odometry"]["decoded"].get<int>(), 0);
  } else {
    std::cerr << "skipped the Foxglove client check: no @foxglove/ws-protocol in "
              << SAGE_NODE_TOOLS << " (./sage setup installs it)\n";
  }
  // The mission went on through all this: the simulator is still flying it.
  EXPECT_FALSE(sim.wait(std::chrono::milliseconds(100)).has_value()) << sim.stderr_text();
  EXPECT_TRUE(view.wait_for_output("client", std::chrono::seconds(1)));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sage::testing
