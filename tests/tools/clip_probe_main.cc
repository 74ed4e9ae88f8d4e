// sage-test-clip-probe: drives sage-clip-server in multi-process tests. Optionally
// publishes synthetic colour frames (raw rgb8 or JPEG, stamps k / rate), a few malformed
// ones, and a text query; collects rt/sage/clip/patches, rt/sage/clip/query_embedding and
// rt/sage/clip/health; prints one JSON object with what arrived.
#include <chrono>
#include <cmath>
#include <cstring>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "components/codec/image_codec.h"
#include "components/common/args.h"
#include "components/common/log.h"
#include "components/transport/convert.h"
#include "components/transport/endpoint.h"
#include "components/transport/sequence.h"
#include "components/transport/topics.h"
#include "components/transport/waitset.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-test-clip-probe [options]
  --images N        publish N synthetic 640x480 colour frames (0: publish none)
  --rate-hz R       frame rate of the published frames, stamps k / R s (10)
  --jpeg            publish them as JPEG CompressedImage instead of raw rgb8
  --malformed       also publish a truncated raw frame and a corrupt JPEG first
  --query TEXT      publish a TextQuery (query_id 7) once a reader matched
  --listen-s S      keep collecting for S s after the last frame (5)
  --until-patches N stop as soon as N PatchEmbeddings arrived
  --quiet-s Q       stop when patches have arrived and none came for Q s (0 = off)
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
Prints {"sent": [stamps], "patches": [...], "query": {...}, "health": {...}}.
)";

using sage::common::Time;

// A frame whose content depends on k (so different frames give different embeddings).
sage::common::Image synthetic(uint32_t k) {
  auto img = sage::common::Image::create(640, 480, sage::common::Encoding::kRgb8);
  for (uint32_t y = 0; y < 480; ++y) {
    for (uint32_t x = 0; x < 640; ++x) {
      uint8_t* p = img.data.data() + y * img.step + x * 3;
      p[0] = static_cast<uint8_t>((x + 7 * k) % 256);
      p[1] = static_cast<uint8_t>((y * 2 + 13 * k) % 256);
      p[2] = static_cast<uint8_t>(((x / 40 + y / 40) % 2) * 200 + 20);
    }
  }
  return img;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a test tool
  std::vector<std::string> args(argv + 1, argv + argc);
  auto log = common::logger("clip-probe");
  try {
    auto dds = transport::DomainOptions::from_environment();
    dds.consume_flags(args);
    int images = 0;
    double rate_hz = 10.0, listen_s = 5.0;
    bool jpeg = false, malformed = false;
    std::string query;
    size_t until = 0;
    double quiet_s = 0.0;
    for (common::ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << kHelp;
        return 0;
      } else if (a.is("--images")) {
        images = std::stoi(a.value());
      } else if (a.is("--rate-hz")) {
        rate_hz = std::stod(a.value());
      } else if (a.is("--jpeg")) {
        jpeg = true;
      } else if (a.is("--malformed")) {
        malformed = true;
      } else if (a.is("--query")) {
        query = a.value();
      } else if (a.is("--listen-s")) {
        listen_s = std::stod(a.value());
      } else if (a.is("--quiet-s")) {
        quiet_s = std::stod(a.value());
      } else if (a.is("--until-patches")) {
        until = std::stoul(a.value());
      } else {
        a.unknown();
      }
    }
    transport::Participant p(dds);
    namespace t = transport::topics;
    transport::Writer<sensor_msgs_msg_dds__Image_> raw_w(p, t::kColor);
    transport::Writer<sensor_msgs_msg_dds__CompressedImage_> jpeg_w(p, t::kColorCompressed);
    transport::Writer<sage_msgs_msg_dds__TextQuery_> query_w(p, t::kTextQuery);
    transport::Reader<sage_msgs_msg_dds__PatchEmbeddings_> patches_r(p, t::kPatches);
    transport::Reader<sage_msgs_msg_dds__QueryEmbedding_> qe_r(p, t::kQueryEmbedding);
    transport::Reader<sage_msgs_msg_dds__ComponentHealth_> health_r(p, t::kClipHealth);
    nlohmann::json out;
    out["sent"] = nlohmann::json::array();
    out["patches"] = nlohmann::json::array();
    out["rejected_patches"] = 0;
    const std::string frame_id = "probe_color_optical", empty;
    const std::string jpeg_format(codec::format_string(codec::ImageFormat::kJpeg));

    auto collect = [&] {
      patches_r.take([&](const sage_msgs_msg_dds__PatchEmbeddings_& m, const dds_sample_info_t&) {
        auto c = transport::from_msg(m);
        if (!c.ok()) {
          out["rejected_patches"] = out["rejected_patches"].get<int>() + 1;
          return;
        }
        const auto& e = c.value->patches;
        nlohmann::json j;
        j["stamp_ns"] = c.value->stamp.nanoseconds();
        j["frame_id"] = c.value->frame_id;
        j["model_id"] = e.model_id;
        j["feature_type"] = e.feature_type;
        j["rows"] = e.rows;
        j["cols"] = e.cols;
        j["dim"] = e.dim;
        j["image"] = {e.image_width, e.image_height};
        j["crop"] = {e.crop.x, e.crop.y, e.crop.width, e.crop.height};
        j["global_head"] = std::vector<float>(e.global.begin(), e.global.begin() + 4);
        out["patches"].push_back(j);
      });
      qe_r.take([&](const sage_msgs_msg_dds__QueryEmbedding_& m, const dds_sample_info_t&) {
        const auto e = transport::view(m.embedding);
        double n2 = 0;
        for (float f : e) n2 += static_cast<double>(f) * static_cast<double>(f);
        out["query"] = {{"query_id", m.query_id},
                        {"text", std::string(transport::view_string(m.text))},
                        {"model_id", std::string(transport::view_string(m.model_id))},
                        {"dim", e.size()},
                        {"norm", std::sqrt(n2)}};
      });
      health_r.take([&](const sage_msgs_msg_dds__ComponentHealth_& m, const dds_sample_info_t&) {
        out["health"] = {{"state", std::string(transport::view_string(m.state))},
                         {"backend", std::string(transport::view_string(m.backend))},
                         {"model_id", std::string(transport::view_string(m.model_id))},
                         {"processed", m.processed},
                         {"dropped", m.dropped},
                         {"rate_hz", m.rate_hz},
                         {"latency_ms", m.latency_ms},
                         {"message", std::string(transport::view_string(m.message))}};
      });
    };

    // The server's readers must be matched before anything volatile is sent.
    auto& w = jpeg ? jpeg_w.raw() : raw_w.raw();
    if (images > 0 && !w.wait_for_readers(1, std::chrono::seconds(20))) {
      throw std::runtime_error("no colour reader matched within 20 s");
    }
    if (!query.empty()) {
      if (!query_w.raw().wait_for_readers(1, std::chrono::seconds(20))) {
        throw std::runtime_error("no query reader matched within 20 s");
      }
      auto q = transport::zeroed<sage_msgs_msg_dds__TextQuery_>();
      q.header.frame_id = transport::borrow(empty);
      q.query_id = 7;
      q.text = transport::borrow(query);
      query_w.write(q);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    if (malformed) {
      auto img = synthetic(0);
      auto m = transport::borrow_msg(img);
      m.header.frame_id = transport::borrow(frame_id);
      m.data._length = 1000;  // truncated
      raw_w.write(m);
      std::vector<uint8_t> junk{0xFF, 0xD8, 0xFF, 0x00, 0x01, 0x02};
      auto c = transport::zeroed<sensor_msgs_msg_dds__CompressedImage_>();
      c.header.frame_id = transport::borrow(frame_id);
      c.format = transport::borrow(jpeg_format);
      transport::borrow(c.data, junk.data(), junk.size());
      jpeg_w.write(c);
    }
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < images; ++k) {
      const Time stamp = Time::from_seconds(1.0 + k / rate_hz);
      auto img = synthetic(static_cast<uint32_t>(k));
      if (jpeg) {
        auto bytes = codec::encode(img, codec::ImageFormat::kJpeg, 90);
        if (!bytes.ok()) throw std::runtime_error(bytes.error().message);
        auto c = transport::zeroed<sensor_msgs_msg_dds__CompressedImage_>();
        c.header.stamp = transport::to_msg(stamp);
        c.header.frame_id = transport::borrow(frame_id);
        c.format = transport::borrow(jpeg_format);
        transport::borrow(c.data, bytes->data(), bytes->size());
        jpeg_w.write(c);
      } else {
        auto m = transport::borrow_msg(img);
        m.header.stamp = transport::to_msg(stamp);
        m.header.frame_id = transport::borrow(frame_id);
        raw_w.write(m);
      }
      out["sent"].push_back(stamp.nanoseconds());
      collect();
      std::this_thread::sleep_until(t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                             std::chrono::duration<double>((k + 1) / rate_hz)));
    }
    const auto end = std::chrono::steady_clock::now() +
                     std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                         std::chrono::duration<double>(listen_s));
    size_t seen = 0;
    auto last_new = std::chrono::steady_clock::now();
    while (std::chrono::steady_clock::now() < end) {
      collect();
      if (out["patches"].size() != seen) {
        seen = out["patches"].size();
        last_new = std::chrono::steady_clock::now();
      }
      if (quiet_s > 0 && seen > 0 &&
          std::chrono::steady_clock::now() - last_new > std::chrono::duration<double>(quiet_s)) {
        break;
      }
      if (until > 0 && out["patches"].size() >= until && (query.empty() || out.contains("query"))) {
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    collect();
    std::cout << out.dump() << std::endl;
    return 0;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 2;
  }
}
