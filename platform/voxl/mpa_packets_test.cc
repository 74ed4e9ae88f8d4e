#include "platform/voxl/mpa_packets.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <random>

#include <gtest/gtest.h>

namespace sage::voxl {
namespace {

// Test-only little-endian byte access by shifting (independent of the memcpy codec), at
// offsets hand-computed from voxl-mpa-reference.md.
void put_u(std::vector<uint8_t>& b, size_t off, uint64_t v, int n) {
  for (int i = 0; i < n; ++i) b.at(off + static_cast<size_t>(i)) = (v >> (8 * i)) & 0xFF;
}
uint64_t get_u(const std::vector<uint8_t>& b, size_t off, int n) {
  uint64_t v = 0;
  for (int i = 0; i < n; ++i)
    v |= static_cast<uint64_t>(b.at(off + static_cast<size_t>(i))) << (8 * i);
  return v;
}
void put_f(std::vector<uint8_t>& b, size_t off, float f) {
  put_u(b, off, std::bit_cast<uint32_t>(f), 4);
}
float get_f(const std::vector<uint8_t>& b, size_t off) {
  return std::bit_cast<float>(static_cast<uint32_t>(get_u(b, off, 4)));
}
double get_d(const std::vector<uint8_t>& b, size_t off) {
  return std::bit_cast<double>(get_u(b, off, 8));
}
void put_d(std::vector<uint8_t>& b, size_t off, double d) {
  put_u(b, off, std::bit_cast<uint64_t>(d), 8);
}

std::span<const uint8_t> S(const std::vector<uint8_t>& v) { return {v.data(), v.size()}; }

bool contains(const std::string& s, const std::string& sub) {
  return s.find(sub) != std::string::npos;
}

// ---------------------------------------------------------------- camera

std::vector<uint8_t> hand_camera(int w, int h, int size, int stride, int fmt) {
  std::vector<uint8_t> b(40 + static_cast<size_t>(std::max(size, 0)), 0);
  put_u(b, 0, 0x564F584C, 4);
  put_u(b, 4, 123456789012345ULL, 8);
  put_u(b, 12, 77, 4);
  put_u(b, 16, static_cast<uint64_t>(w), 2);
  put_u(b, 18, static_cast<uint64_t>(h), 2);
  put_u(b, 20, static_cast<uint32_t>(size), 4);
  put_u(b, 24, static_cast<uint32_t>(stride), 4);
  put_u(b, 28, 5000000, 4);
  put_u(b, 32, 300, 2);
  put_u(b, 34, static_cast<uint64_t>(fmt), 2);
  put_u(b, 36, 30, 2);
  for (size_t i = 40; i < b.size(); ++i) b[i] = static_cast<uint8_t>(i * 7);
  return b;
}

TEST(CameraDecode, HandBuiltRaw8) {
  auto b = hand_camera(4, 3, 12, 4, 0);
  auto r = decode_camera(S(b));
  ASSERT_TRUE(r.ok()) << r.error().message;
  const auto& m = r->packet.meta;
  EXPECT_EQ(r->bytes_consumed, 52u);
  EXPECT_EQ(m.timestamp_ns, 123456789012345LL);
  EXPECT_EQ(m.frame_id, 77);
  EXPECT_EQ(m.width, 4);
  EXPECT_EQ(m.height, 3);
  EXPECT_EQ(m.size_bytes, 12);
  EXPECT_EQ(m.stride, 4);
  EXPECT_EQ(m.exposure_ns, 5000000);
  EXPECT_EQ(m.gain, 300);
  EXPECT_EQ(m.format, ImageFormat::kRaw8);
  EXPECT_EQ(m.framerate, 30);
  ASSERT_EQ(r->packet.data.size(), 12u);
  EXPECT_EQ(r->packet.data[0], static_cast<uint8_t>(40 * 7));
  EXPECT_EQ(r->packet.data[11], static_cast<uint8_t>(51 * 7));
}

TEST(CameraDecode, ExpectedSizePerFormat) {
  struct Case {
    int fmt, w, h, size, stride;
  };
  const Case ok[] = {{0, 8, 6, 48, 0},    {0, 8, 6, 60, 10},   {5, 8, 6, 96, 16},
                     {1, 8, 6, 72, 8},    {6, 8, 6, 72, 0},    {1, 8, 6, 90, 10},
                     {10, 8, 6, 144, 24}, {11, 8, 6, 192, 32}, {7, 8, 6, 17, 0}};
  for (const auto& c : ok) {
    auto b = hand_camera(c.w, c.h, c.size, c.stride, c.fmt);
    auto r = decode_camera(S(b));
    EXPECT_TRUE(r.ok()) << "fmt " << c.fmt << ": " << r.error().message;
  }
  const Case bad[] = {{0, 8, 6, 47, 0},  {5, 8, 6, 48, 0},   {1, 8, 6, 48, 0},
                      {10, 8, 6, 48, 0}, {11, 8, 6, 144, 0}, {0, 8, 6, 48, 10}};
  for (const auto& c : bad) {
    auto b = hand_camera(c.w, c.h, c.size, c.stride, c.fmt);
    auto r = decode_camera(S(b));
    ASSERT_FALSE(r.ok()) << "fmt " << c.fmt << " size " << c.size;
    EXPECT_TRUE(contains(r.error().message, "size_bytes " + std::to_string(c.size)))
        << r.error().message;
  }
}

TEST(CameraDecode, Errors) {
  {
    auto b = hand_camera(4, 3, 12, 0, 0);
    auto r = decode_camera(std::span<const uint8_t>(b.data(), 39));
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.error().message, "expected 40 bytes, have 39")) << r.error().message;
  }
  {
    auto b = hand_camera(4, 3, 12, 0, 0);
    auto r = decode_camera(std::span<const uint8_t>(b.data(), 51));
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.error().message, "needs 52 bytes, have 51")) << r.error().message;
  }
  {
    auto b = hand_camera(4, 3, 12, 0, 0);
    b[0] = 0x4D;
    auto r = decode_camera(S(b));
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.error().message, "bad magic 0x564F584D")) << r.error().message;
  }
  {
    auto b = hand_camera(4, 3, 121, 0, 7);
    auto r = decode_camera(S(b));
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.error().message, "size_bytes 121 outside 0..width*height*10 = 120"))
        << r.error().message;
  }
  {
    auto b = hand_camera(4, 3, 12, 0, 3);
    auto r = decode_camera(S(b));
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.error().message, "unsupported format 3")) << r.error().message;
  }
  {
    auto b = hand_camera(4, 3, 12, 0, 2);  // stereo raw8: not supported
    EXPECT_FALSE(decode_camera(S(b)).ok());
  }
  {
    auto b = hand_camera(4, 3, 24, 3, 5);
    auto r = decode_camera(S(b));
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.error().message, "stride 3 < width 4 * 2")) << r.error().message;
  }
  {
    auto b = hand_camera(0, 3, 0, 0, 0);
    EXPECT_TRUE(contains(decode_camera(S(b)).error().message, "width 0"));
  }
  {
    auto b = hand_camera(-4, 3, 0, 0, 0);
    EXPECT_FALSE(decode_camera(S(b)).ok());
  }
  {
    auto b = hand_camera(4, 3, 0, 0, 7);
    EXPECT_TRUE(contains(decode_camera(S(b)).error().message, "JPG size_bytes 0"));
  }
  {
    auto b = hand_camera(5, 3, 22, 0, 1);  // odd NV12
    auto r = decode_camera(S(b));
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.error().message, "even")) << r.error().message;
  }
  {
    auto b = hand_camera(4, 3, -1, 0, 0);
    b.resize(40);
    put_u(b, 20, 0xFFFFFFFF, 4);
    EXPECT_TRUE(contains(decode_camera(S(b)).error().message, "size_bytes -1"));
  }
}

TEST(CameraEncode, FieldOffsetsAndRoundTrip) {
  CameraFrame f;
  f.meta.timestamp_ns = -5;
  f.meta.frame_id = 0x01020304;
  f.meta.width = 640;
  f.meta.height = 480;
  f.meta.stride = 640;
  f.meta.exposure_ns = 1234;
  f.meta.gain = -2;
  f.meta.format = ImageFormat::kNv12;
  f.meta.framerate = 30;
  f.meta.reserved = 9;
  f.data.resize(640 * 480 * 3 / 2);
  for (size_t i = 0; i < f.data.size(); ++i) f.data[i] = static_cast<uint8_t>(i * 31 + 1);
  auto e = encode_camera(f);
  ASSERT_TRUE(e.ok());
  const auto& b = *e;
  ASSERT_EQ(b.size(), 40u + 460800u);
  EXPECT_EQ(b[0], 0x4C);  // "VOXL" little-endian: L X O V
  EXPECT_EQ(b[1], 0x58);
  EXPECT_EQ(b[2], 0x4F);
  EXPECT_EQ(b[3], 0x56);
  EXPECT_EQ(static_cast<int64_t>(get_u(b, 4, 8)), -5);
  EXPECT_EQ(get_u(b, 12, 4), 0x01020304u);
  EXPECT_EQ(b[16], 0x80);  // width 640 = 0x0280 at offset 16
  EXPECT_EQ(b[17], 0x02);
  EXPECT_EQ(get_u(b, 18, 2), 480u);
  EXPECT_EQ(get_u(b, 20, 4), 460800u);
  EXPECT_EQ(get_u(b, 24, 4), 640u);
  EXPECT_EQ(get_u(b, 28, 4), 1234u);
  EXPECT_EQ(get_u(b, 32, 2), 0xFFFEu);
  EXPECT_EQ(get_u(b, 34, 2), 1u);
  EXPECT_EQ(get_u(b, 36, 2), 30u);
  EXPECT_EQ(get_u(b, 38, 2), 9u);
  EXPECT_EQ(b[40], f.data[0]);
  auto d = decode_camera(S(b));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->packet.data, f.data);
  EXPECT_EQ(d->packet.meta.frame_id, f.meta.frame_id);
  EXPECT_EQ(d->packet.meta.gain, -2);
  EXPECT_EQ(d->packet.meta.size_bytes, 460800);
}

TEST(CameraDecode, SeveralPacketsInOneBuffer) {
  auto a = hand_camera(4, 3, 12, 0, 0);
  auto c = hand_camera(2, 2, 8, 0, 5);
  std::vector<uint8_t> all = a;
  all.insert(all.end(), c.begin(), c.end());
  auto r1 = decode_camera(S(all));
  ASSERT_TRUE(r1.ok());
  EXPECT_EQ(r1->bytes_consumed, 52u);
  auto r2 = decode_camera(std::span<const uint8_t>(all).subspan(r1->bytes_consumed));
  ASSERT_TRUE(r2.ok()) << r2.error().message;
  EXPECT_EQ(r2->packet.meta.format, ImageFormat::kRaw16);
  EXPECT_EQ(r2->bytes_consumed, 48u);
  auto sz = camera_packet_size(S(all));
  ASSERT_TRUE(sz.ok());
  EXPECT_EQ(*sz, 52u);
}

// ---------------------------------------------------------------- point cloud

PointCloud random_cloud(PointFormat f, size_t n, std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-10.f, 10.f);
  PointCloud pc;
  pc.timestamp_ns = 987654321;
  pc.format = f;
  pc.id = 42;
  pc.server_name = "voxl-camera-server";
  pc.reserved = 7;
  for (size_t i = 0; i < n; ++i) {
    pc.xyz.emplace_back(u(rng), u(rng), point_format_has_z(f) ? u(rng) : 0.0f);
    if (point_format_has_confidence(f)) pc.confidence.push_back(u(rng));
    if (point_format_has_rgb(f)) {
      pc.rgb.push_back(
          {static_cast<uint8_t>(rng()), static_cast<uint8_t>(rng()), static_cast<uint8_t>(rng())});
    }
  }
  return pc;
}

TEST(PointCloud, RoundTripEveryFormat) {
  std::mt19937 rng(3);
  const std::pair<PointFormat, size_t> formats[] = {
      {PointFormat::kXyz, 12},     {PointFormat::kXyzc, 16}, {PointFormat::kXyzRgb, 15},
      {PointFormat::kXyzcRgb, 19}, {PointFormat::kXy, 8},    {PointFormat::kXyc, 12}};
  for (auto [f, pb] : formats) {
    EXPECT_EQ(point_bytes(f), pb);
    auto pc = random_cloud(f, 37, rng);
    auto e = encode_point_cloud(pc);
    ASSERT_TRUE(e.ok()) << e.error().message;
    ASSERT_EQ(e->size(), 60 + 37 * pb);
    // Point 1's x at 60 + pb, hand offset.
    EXPECT_EQ(get_f(*e, 60 + pb), pc.xyz[1].x());
    auto d = decode_point_cloud(S(*e));
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->bytes_consumed, e->size());
    EXPECT_EQ(d->packet.xyz, pc.xyz);
    EXPECT_EQ(d->packet.confidence, pc.confidence);
    EXPECT_EQ(d->packet.rgb, pc.rgb);
    EXPECT_EQ(d->packet.server_name, pc.server_name);
    EXPECT_EQ(d->packet.id, 42u);
    EXPECT_EQ(d->packet.timestamp_ns, 987654321);
  }
}

TEST(PointCloud, HandBuiltXyzcRgb) {
  std::vector<uint8_t> b(60 + 2 * 19, 0);
  put_u(b, 0, 0x564F584C, 4);
  put_u(b, 4, 11, 8);
  put_u(b, 12, 2, 4);  // n_points
  put_u(b, 16, 3, 4);  // XYZCRGB
  put_u(b, 20, 5, 4);
  std::memcpy(b.data() + 24, "tof", 3);
  put_f(b, 60 + 19 + 0, 1.5f);
  put_f(b, 60 + 19 + 4, -2.0f);
  put_f(b, 60 + 19 + 8, 3.25f);
  put_f(b, 60 + 19 + 12, 0.75f);
  b[60 + 19 + 16] = 10;
  b[60 + 19 + 17] = 20;
  b[60 + 19 + 18] = 30;
  auto d = decode_point_cloud(S(b));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->packet.server_name, "tof");
  ASSERT_EQ(d->packet.xyz.size(), 2u);
  EXPECT_EQ(d->packet.xyz[1], Eigen::Vector3f(1.5f, -2.0f, 3.25f));
  EXPECT_EQ(d->packet.confidence[1], 0.75f);
  EXPECT_EQ(d->packet.rgb[1], (std::array<uint8_t, 3>{10, 20, 30}));
  // 32-char server name without NUL stays within the field.
  std::memset(b.data() + 24, 'a', 32);
  put_u(b, 56, 0x11111111, 4);
  EXPECT_EQ(decode_point_cloud(S(b))->packet.server_name, std::string(32, 'a'));
}

TEST(PointCloud, Errors) {
  std::vector<uint8_t> b(60 + 12, 0);
  put_u(b, 0, 0x564F584C, 4);
  put_u(b, 12, 1, 4);
  put_u(b, 16, 6, 4);
  auto r = decode_point_cloud(S(b));
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, "unsupported point format 6")) << r.error().message;
  put_u(b, 16, 0, 4);
  put_u(b, 12, 2, 4);
  r = decode_point_cloud(S(b));
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, "n_points 2 needs 84 bytes, have 72"))
      << r.error().message;
  r = decode_point_cloud(std::span<const uint8_t>(b.data(), 10));
  EXPECT_TRUE(contains(r.error().message, "expected 60 bytes, have 10"));
  PointCloud pc;
  pc.format = PointFormat::kXy;
  pc.xyz.emplace_back(1.f, 2.f, 3.f);
  EXPECT_FALSE(encode_point_cloud(pc).ok());
  pc.format = PointFormat::kXyzc;
  EXPECT_TRUE(contains(encode_point_cloud(pc).error().message, "confidence has 0"));
}

// ---------------------------------------------------------------- tof2

Tof2Frame make_tof(int w, int h) {
  Tof2Frame f;
  f.timestamp_ns = 555;
  f.width = static_cast<int16_t>(w);
  f.height = static_cast<int16_t>(h);
  const size_t n = static_cast<size_t>(w * h);
  for (size_t i = 0; i < n; ++i) {
    const float x = static_cast<float>(i);
    f.points.emplace_back(x, -x, 0.5f * x);
    f.noises.push_back(x * 0.25f);
    f.gray_values.push_back(static_cast<uint8_t>(i));
    f.confidences.push_back(static_cast<uint8_t>(i * 3));
  }
  return f;
}

TEST(Tof2, RoundTripAndOffsetsBothSensors) {
  for (auto [w, h] : {std::pair{224, 172}, std::pair{240, 180}}) {
    auto f = make_tof(w, h);
    auto e = encode_tof2(f);
    ASSERT_TRUE(e.ok()) << e.error().message;
    const auto& b = *e;
    ASSERT_EQ(b.size(), 777620u);
    EXPECT_EQ(get_u(b, 0, 4), 0x564F584Du);
    EXPECT_EQ(get_u(b, 12, 2), static_cast<uint64_t>(w));
    EXPECT_EQ(get_u(b, 14, 2), static_cast<uint64_t>(h));
    const size_t last = static_cast<size_t>(w * h - 1);
    EXPECT_EQ(get_f(b, 20 + 12 * 5 + 4), -5.0f);                  // points[5].y
    EXPECT_EQ(get_f(b, 20 + 518400 + 4 * last), f.noises[last]);  // noises
    EXPECT_EQ(b[20 + 518400 + 172800 + 7], 7);                    // grayValues[7]
    EXPECT_EQ(b[20 + 518400 + 172800 + 43200 + 7], 21);           // confidences[7]
    auto d = decode_tof2(S(b));
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->bytes_consumed, 777620u);
    EXPECT_EQ(d->packet.points, f.points);
    EXPECT_EQ(d->packet.noises, f.noises);
    EXPECT_EQ(d->packet.gray_values, f.gray_values);
    EXPECT_EQ(d->packet.confidences, f.confidences);
  }
}

TEST(Tof2, Errors) {
  auto f = make_tof(224, 172);
  auto b = *encode_tof2(f);
  put_u(b, 12, 100, 2);
  auto r = decode_tof2(S(b));
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, "100x172")) << r.error().message;
  r = decode_tof2(std::span<const uint8_t>(b.data(), 777619));
  EXPECT_TRUE(contains(r.error().message, "expected 777620 bytes, have 777619"));
  f.noises.pop_back();
  EXPECT_FALSE(encode_tof2(f).ok());
}

// ---------------------------------------------------------------- vio

VioData random_vio(std::mt19937& rng) {
  std::uniform_real_distribution<float> u(-5.f, 5.f);
  VioData v;
  v.quality = static_cast<int32_t>(rng() % 100);
  v.timestamp_ns = static_cast<int64_t>(rng()) * 1000;
  for (auto* a : {&v.T_imu_wrt_vio, &v.vel_imu_wrt_vio, &v.imu_angular_vel, &v.gravity_vector,
                  &v.T_cam_wrt_imu}) {
    for (auto& x : *a) x = u(rng);
  }
  for (auto& x : v.R_imu_to_vio) x = u(rng);
  for (auto& x : v.R_cam_to_imu) x = u(rng);
  for (auto& x : v.pose_covariance) x = u(rng);
  for (auto& x : v.velocity_covariance) x = u(rng);
  v.error_code = static_cast<uint32_t>(rng()) & 0x3FFFFF;
  v.n_feature_points = static_cast<uint16_t>(rng());
  v.state = static_cast<VioState>(rng() % 3);
  v.frame = static_cast<VioFrame>(rng() % 3);
  return v;
}

void expect_vio_eq(const VioData& a, const VioData& b) {
  EXPECT_EQ(a.quality, b.quality);
  EXPECT_EQ(a.timestamp_ns, b.timestamp_ns);
  EXPECT_EQ(a.T_imu_wrt_vio, b.T_imu_wrt_vio);
  EXPECT_EQ(a.R_imu_to_vio, b.R_imu_to_vio);
  EXPECT_EQ(a.pose_covariance, b.pose_covariance);
  EXPECT_EQ(a.vel_imu_wrt_vio, b.vel_imu_wrt_vio);
  EXPECT_EQ(a.velocity_covariance, b.velocity_covariance);
  EXPECT_EQ(a.imu_angular_vel, b.imu_angular_vel);
  EXPECT_EQ(a.gravity_vector, b.gravity_vector);
  EXPECT_EQ(a.T_cam_wrt_imu, b.T_cam_wrt_imu);
  EXPECT_EQ(a.R_cam_to_imu, b.R_cam_to_imu);
  EXPECT_EQ(a.error_code, b.error_code);
  EXPECT_EQ(a.n_feature_points, b.n_feature_points);
  EXPECT_EQ(a.state, b.state);
  EXPECT_EQ(a.frame, b.frame);
}

TEST(Vio, OffsetsAndRoundTrip) {
  std::mt19937 rng(11);
  for (int k = 0; k < 20; ++k) {
    const VioData v = random_vio(rng);
    const auto b = encode_vio(v);
    ASSERT_EQ(b.size(), 324u);
    EXPECT_EQ(get_u(b, 0, 4), 0x05455524u);
    EXPECT_EQ(static_cast<int32_t>(get_u(b, 4, 4)), v.quality);
    EXPECT_EQ(static_cast<int64_t>(get_u(b, 8, 8)), v.timestamp_ns);
    EXPECT_EQ(get_f(b, 16), v.T_imu_wrt_vio[0]);
    EXPECT_EQ(get_f(b, 28 + 4 * 5), v.R_imu_to_vio[5]);
    EXPECT_EQ(get_f(b, 64 + 4 * 20), v.pose_covariance[20]);
    EXPECT_EQ(get_f(b, 148 + 8), v.vel_imu_wrt_vio[2]);
    EXPECT_EQ(get_f(b, 160), v.velocity_covariance[0]);
    EXPECT_EQ(get_f(b, 244 + 4), v.imu_angular_vel[1]);
    EXPECT_EQ(get_f(b, 256), v.gravity_vector[0]);
    EXPECT_EQ(get_f(b, 268 + 8), v.T_cam_wrt_imu[2]);
    EXPECT_EQ(get_f(b, 280 + 32), v.R_cam_to_imu[8]);
    EXPECT_EQ(get_u(b, 316, 4), v.error_code);
    EXPECT_EQ(get_u(b, 320, 2), v.n_feature_points);
    EXPECT_EQ(b[322], static_cast<uint8_t>(v.state));
    EXPECT_EQ(b[323], static_cast<uint8_t>(v.frame));
    auto d = decode_vio(S(b));
    ASSERT_TRUE(d.ok()) << d.error().message;
    EXPECT_EQ(d->bytes_consumed, 324u);
    expect_vio_eq(d->packet, v);
  }
}

TEST(Vio, Errors) {
  std::mt19937 rng(1);
  auto b = encode_vio(random_vio(rng));
  b[322] = 3;
  EXPECT_TRUE(contains(decode_vio(S(b)).error().message, "state 3"));
  b[322] = 2;
  b[323] = 9;
  EXPECT_TRUE(contains(decode_vio(S(b)).error().message, "frame 9"));
  EXPECT_TRUE(contains(decode_vio(std::span<const uint8_t>(b.data(), 100)).error().message,
                       "expected 324 bytes, have 100"));
  put_u(b, 0, 0x564F584C, 4);
  EXPECT_TRUE(contains(decode_vio(S(b)).error().message, "bad magic 0x564F584C"));
}

TEST(Vio, CovarianceUpperTriangle) {
  std::array<float, 21> u{};
  for (size_t i = 0; i < 21; ++i) u[i] = static_cast<float>(i);
  const auto c = covariance_from_upper_triangle(u);
  EXPECT_EQ(c(0, 0), 0.0);
  EXPECT_EQ(c(0, 5), 5.0);
  EXPECT_EQ(c(1, 1), 6.0);
  EXPECT_EQ(c(1, 5), 10.0);
  EXPECT_EQ(c(2, 2), 11.0);
  EXPECT_EQ(c(5, 5), 20.0);
  EXPECT_EQ(c(4, 2), c(2, 4));
  EXPECT_TRUE(c.isApprox(c.transpose()));
}

// ---------------------------------------------------------------- pose_vel_6dof

TEST(PoseVel6Dof, OffsetsBothMagicsRoundTrip) {
  PoseVel6Dof p;
  p.timestamp_ns = 1000000007;
  p.T_child_wrt_parent = {1.f, 2.f, 3.f};
  p.R_child_to_parent = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  p.v_child_wrt_parent = {4.f, 5.f, 6.f};
  p.w_child_wrt_child = {7.f, 8.f, 9.f};
  for (uint32_t magic : {0x706F7365u, 0x564F584Cu}) {
    p.magic = magic;
    const auto b = encode_pose_vel_6dof(p);
    ASSERT_EQ(b.size(), 84u);
    EXPECT_EQ(get_u(b, 0, 4), magic);
    EXPECT_EQ(get_u(b, 4, 8), 1000000007u);
    EXPECT_EQ(get_f(b, 12), 1.f);
    EXPECT_EQ(get_f(b, 20), 3.f);
    EXPECT_EQ(get_f(b, 24), 1.f);
    EXPECT_EQ(get_f(b, 24 + 16), 1.f);
    EXPECT_EQ(get_f(b, 60), 4.f);
    EXPECT_EQ(get_f(b, 72 + 8), 9.f);
    auto d = decode_pose_vel_6dof(S(b));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->packet.magic, magic);
    EXPECT_EQ(d->packet.w_child_wrt_child, p.w_child_wrt_child);
    EXPECT_EQ(d->packet.R_child_to_parent, p.R_child_to_parent);
  }
  p.magic = 0x12345678;
  auto r = decode_pose_vel_6dof(S(encode_pose_vel_6dof(p)));
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.error().message, "bad magic 0x12345678")) << r.error().message;
}

// ---------------------------------------------------------------- commands

TEST(Trajectory, OffsetsAndRoundTrip) {
  Trajectory t;
  t.command = TrajCommand::kAppend;
  t.segment_split_id = 3;
  t.segment_split_time_s = 0.125;
  for (int i = 0; i < 3; ++i) {
    PolySegment s;
    s.id = 100 + i;
    s.n_coef = 6;
    s.duration_s = 1.5 + i;
    for (size_t k = 0; k < 12; ++k) {
      s.cx[k] = i + 0.1 * static_cast<double>(k);
      s.cy[k] = -s.cx[k];
      s.cz[k] = 2 * s.cx[k];
      s.cyaw[k] = 3 * s.cx[k];
    }
    t.segments.push_back(s);
  }
  auto e = encode_trajectory(t);
  ASSERT_TRUE(e.ok()) << e.error().message;
  const auto& b = *e;
  ASSERT_EQ(b.size(), 8024u);
  EXPECT_EQ(get_u(b, 0, 4), 0x5452414Au);
  EXPECT_EQ(get_u(b, 4, 4), 3u);
  EXPECT_EQ(get_u(b, 8, 4), 2u);
  EXPECT_EQ(get_u(b, 12, 4), 3u);
  EXPECT_EQ(get_d(b, 16), 0.125);
  const size_t s1 = 24 + 400;
  EXPECT_EQ(get_u(b, s1, 4), 101u);
  EXPECT_EQ(get_u(b, s1 + 4, 4), 6u);
  EXPECT_EQ(get_d(b, s1 + 8), 2.5);
  EXPECT_EQ(get_d(b, s1 + 16), t.segments[1].cx[0]);
  EXPECT_EQ(get_d(b, s1 + 16 + 96), t.segments[1].cy[0]);
  EXPECT_EQ(get_d(b, s1 + 16 + 2 * 96 + 8), t.segments[1].cz[1]);
  EXPECT_EQ(get_d(b, s1 + 16 + 3 * 96 + 88), t.segments[1].cyaw[11]);
  for (size_t i = 24 + 3 * 400; i < b.size(); ++i) ASSERT_EQ(b[i], 0) << i;
  auto d = decode_trajectory(S(b));
  ASSERT_TRUE(d.ok()) << d.error().message;
  ASSERT_EQ(d->packet.segments.size(), 3u);
  EXPECT_EQ(d->packet.command, TrajCommand::kAppend);
  EXPECT_EQ(d->packet.segments[2].cyaw, t.segments[2].cyaw);
  EXPECT_EQ(d->packet.segments[2].duration_s, 3.5);
}

TEST(Trajectory, Errors) {
  Trajectory t;
  PolySegment s;
  s.n_coef = 13;
  t.segments.push_back(s);
  EXPECT_TRUE(contains(encode_trajectory(t).error().message, "n_coef 13"));
  t.segments[0].n_coef = 4;
  t.segments[0].cx[2] = std::nan("");
  EXPECT_TRUE(contains(encode_trajectory(t).error().message, "non-finite"));
  t.segments[0].cx[2] = 0;
  t.segments[0].duration_s = -1;
  EXPECT_TRUE(contains(encode_trajectory(t).error().message, "duration_s"));
  t.segments.assign(21, PolySegment{0, 1, 1.0, {}, {}, {}, {}});
  EXPECT_TRUE(contains(encode_trajectory(t).error().message, "21 segments"));
  t.segments.resize(20);
  auto b = *encode_trajectory(t);
  put_u(b, 4, 21, 4);
  EXPECT_TRUE(contains(decode_trajectory(S(b)).error().message, "n_segments 21"));
}

TEST(Setpoint, Offsets) {
  SetpointPosition sp;
  sp.coordinate_frame = 1;
  sp.type_mask = 0xABCD;
  sp.position = {1.f, 2.f, -3.f};
  sp.velocity = {0.5f, 0.f, 0.f};
  sp.acceleration = {0.f, 0.f, 9.f};
  sp.yaw = 1.25f;
  sp.yaw_rate = -0.5f;
  const auto b = encode_setpoint_position(sp);
  ASSERT_EQ(b.size(), 51u);
  EXPECT_EQ(get_u(b, 0, 4), 0x504F534Eu);
  EXPECT_EQ(b[4], 1);
  EXPECT_EQ(b[5], 0xCD);
  EXPECT_EQ(b[6], 0xAB);
  EXPECT_EQ(get_f(b, 7), 1.f);
  EXPECT_EQ(get_f(b, 15), -3.f);
  EXPECT_EQ(get_f(b, 19), 0.5f);
  EXPECT_EQ(get_f(b, 39), 9.f);
  EXPECT_EQ(get_f(b, 43), 1.25f);
  EXPECT_EQ(get_f(b, 47), -0.5f);
  auto d = decode_setpoint_position(S(b));
  ASSERT_TRUE(d.ok());
  EXPECT_EQ(d->packet.type_mask, 0xABCD);
  EXPECT_EQ(d->packet.acceleration, sp.acceleration);
}

std::vector<uint8_t> hand_traj_protocol(uint32_t type, int32_t seg, double t) {
  std::vector<uint8_t> b(20, 0);
  put_u(b, 0, 0x424F4F4B, 4);
  put_u(b, 4, type, 4);
  put_u(b, 8, static_cast<uint32_t>(seg), 4);
  put_d(b, 12, t);
  return b;
}

TEST(TrajProtocol, HandBuiltAndErrors) {
  auto b = hand_traj_protocol(2, -7, 0.75);
  auto d = decode_traj_protocol(S(b));
  ASSERT_TRUE(d.ok()) << d.error().message;
  EXPECT_EQ(d->packet.type, TrajProtocolType::kEvaluated);
  EXPECT_EQ(d->packet.segment_id, -7);
  EXPECT_EQ(d->packet.segment_t_s, 0.75);
  EXPECT_EQ(encode_traj_protocol(d->packet), b);
  b[4] = 4;
  EXPECT_TRUE(contains(decode_traj_protocol(S(b)).error().message, "type 4"));
  EXPECT_TRUE(contains(decode_traj_protocol(std::span<const uint8_t>(b.data(), 19)).error().message,
                       "expected 20 bytes, have 19"));
}

// ---------------------------------------------------------------- PacketStream

std::vector<uint8_t> concat(const std::vector<std::vector<uint8_t>>& parts) {
  std::vector<uint8_t> out;
  for (const auto& p : parts) out.insert(out.end(), p.begin(), p.end());
  return out;
}

TEST(PacketStream, SplitAtEveryOffset) {
  std::mt19937 rng(5);
  std::vector<VioData> vs;
  std::vector<std::vector<uint8_t>> parts;
  for (int i = 0; i < 3; ++i) {
    vs.push_back(random_vio(rng));
    parts.push_back(encode_vio(vs.back()));
  }
  const auto all = concat(parts);
  for (size_t k = 0; k <= all.size(); ++k) {
    auto s = make_vio_stream();
    auto got = s.push(std::span<const uint8_t>(all).first(k));
    auto more = s.push(std::span<const uint8_t>(all).subspan(k));
    got.insert(got.end(), more.begin(), more.end());
    ASSERT_EQ(got.size(), 3u) << "split at " << k;
    for (size_t i = 0; i < 3; ++i) expect_vio_eq(got[i], vs[i]);
    EXPECT_EQ(s.stats().bytes_discarded, 0u);
    EXPECT_EQ(s.buffered_bytes(), 0u);
  }
}

TEST(PacketStream, ByteAtATimeAndRandomChunksMatchOracle) {
  std::mt19937 rng(8);
  std::vector<PoseVel6Dof> ps;
  std::vector<std::vector<uint8_t>> parts;
  for (int i = 0; i < 50; ++i) {
    PoseVel6Dof p;
    p.magic = (i % 3 == 0) ? kMagicVoxl : kMagicPoseVel6Dof;
    p.timestamp_ns = i;
    p.T_child_wrt_parent = {static_cast<float>(i), 0.f, 0.f};
    ps.push_back(p);
    parts.push_back(encode_pose_vel_6dof(p));
  }
  const auto all = concat(parts);
  // Oracle: decode at the known offsets.
  for (size_t i = 0; i < ps.size(); ++i) {
    auto d = decode_pose_vel_6dof(std::span<const uint8_t>(all).subspan(i * 84));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d->packet.timestamp_ns, ps[i].timestamp_ns);
  }
  {
    auto s = make_pose_vel_6dof_stream();
    std::vector<PoseVel6Dof> got;
    for (uint8_t byte : all) {
      auto g = s.push(std::span<const uint8_t>(&byte, 1));
      got.insert(got.end(), g.begin(), g.end());
    }
    ASSERT_EQ(got.size(), ps.size());
    for (size_t i = 0; i < ps.size(); ++i) {
      EXPECT_EQ(got[i].timestamp_ns, ps[i].timestamp_ns);
      EXPECT_EQ(got[i].magic, ps[i].magic);
    }
  }
  for (int trial = 0; trial < 20; ++trial) {
    auto s = make_pose_vel_6dof_stream();
    std::vector<PoseVel6Dof> got;
    size_t pos = 0;
    while (pos < all.size()) {
      const size_t n = std::min<size_t>(1 + rng() % 300, all.size() - pos);
      auto g = s.push(std::span<const uint8_t>(all).subspan(pos, n));
      got.insert(got.end(), g.begin(), g.end());
      pos += n;
    }
    ASSERT_EQ(got.size(), ps.size());
    for (size_t i = 0; i < ps.size(); ++i) EXPECT_EQ(got[i].timestamp_ns, ps[i].timestamp_ns);
  }
}

TEST(PacketStream, GarbageIsSkippedAndCounted) {
  std::mt19937 rng(9);
  std::vector<VioData> vs;
  std::vector<uint8_t> all;
  uint64_t garbage = 0;
  for (int i = 0; i < 10; ++i) {
    // Garbage without the VIO magic's first byte (0x24), so it cannot contain a false magic;
    // the last garbage run ends with a partial magic prefix.
    const size_t g = static_cast<size_t>(rng() % 50);
    for (size_t k = 0; k < g; ++k) {
      uint8_t x = static_cast<uint8_t>(rng());
      if (x == 0x24) x = 0x25;
      all.push_back(x);
    }
    if (i == 9) {
      all.insert(all.end(), {0x24, 0x55, 0x45});
      garbage += 3;
    }
    garbage += g;
    vs.push_back(random_vio(rng));
    auto p = encode_vio(vs.back());
    all.insert(all.end(), p.begin(), p.end());
  }
  for (size_t chunk : {size_t{1}, size_t{7}, size_t{324}, size_t{1000}, all.size()}) {
    auto s = make_vio_stream();
    std::vector<VioData> got;
    for (size_t pos = 0; pos < all.size(); pos += chunk) {
      auto g =
          s.push(std::span<const uint8_t>(all).subspan(pos, std::min(chunk, all.size() - pos)));
      got.insert(got.end(), g.begin(), g.end());
    }
    ASSERT_EQ(got.size(), vs.size()) << "chunk " << chunk;
    for (size_t i = 0; i < vs.size(); ++i) expect_vio_eq(got[i], vs[i]);
    EXPECT_EQ(s.stats().bytes_discarded, garbage) << "chunk " << chunk;
    EXPECT_EQ(s.stats().packets, vs.size());
    EXPECT_EQ(s.stats().decode_errors, 0u);
  }
}

TEST(PacketStream, FalseMagicRejectedByDecoderResyncs) {
  // A false magic followed by an invalid type: the decoder rejects the candidate, the stream
  // drops bytes up to the real packet's magic.
  std::vector<uint8_t> all = {0x4B, 0x4F, 0x4F, 0x42, 9, 0, 0, 0, 1, 2, 3, 4, 5};
  const auto a = hand_traj_protocol(0, 1, 0.5);
  const auto b = hand_traj_protocol(3, 2, 1.5);
  all.insert(all.end(), a.begin(), a.end());
  all.insert(all.end(), b.begin(), b.end());
  for (size_t k = 0; k <= all.size(); ++k) {
    auto s = make_traj_protocol_stream();
    auto got = s.push(std::span<const uint8_t>(all).first(k));
    auto more = s.push(std::span<const uint8_t>(all).subspan(k));
    got.insert(got.end(), more.begin(), more.end());
    ASSERT_EQ(got.size(), 2u) << k;
    EXPECT_EQ(got[0].segment_id, 1);
    EXPECT_EQ(got[1].type, TrajProtocolType::kEstop);
    EXPECT_EQ(s.stats().bytes_discarded, 13u);
    EXPECT_EQ(s.stats().decode_errors, 1u);
    EXPECT_TRUE(contains(s.stats().last_decode_error, "type 9")) << s.stats().last_decode_error;
    EXPECT_TRUE(contains(s.stats().last_error, "discarded 12 bytes")) << s.stats().last_error;
  }
}

TEST(PacketStream, Tof2SplitReads) {
  auto f = make_tof(224, 172);
  const auto p = *encode_tof2(f);
  std::vector<uint8_t> all = {1, 2, 3};
  all.insert(all.end(), p.begin(), p.end());
  all.insert(all.end(), p.begin(), p.end());
  for (size_t k : {size_t{1}, size_t{4}, size_t{40000}, size_t{777623}, size_t{777624}}) {
    auto s = make_tof2_stream();
    auto got = s.push(std::span<const uint8_t>(all).first(k));
    auto more = s.push(std::span<const uint8_t>(all).subspan(k));
    got.insert(got.end(), more.begin(), more.end());
    ASSERT_EQ(got.size(), 2u) << k;
    EXPECT_EQ(got[1].points, f.points);
    EXPECT_EQ(s.stats().bytes_discarded, 3u);
  }
}

}  // namespace
}  // namespace sage::voxl
