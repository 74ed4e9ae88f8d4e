// Tests of the CLIP preprocessing: known answers (constant frames, identity resampling, crop
// geometry, rgb8 vs bgr8), a brute-force 2-D oracle written straight from the formula, and
// tools/clip/preprocess_ref.py (numpy) on random frames and crops (skipped when
// SAGE_TORCH_PYTHON has no numpy).
#include "components/clip/preprocess.h"

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

namespace sage::clip {
namespace {

using common::Encoding;
using common::Image;

Image random_frame(uint32_t w, uint32_t h, Encoding enc, uint32_t seed) {
  Image img = Image::create(w, h, enc);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> u(0, 255);
  for (auto& b : img.data) b = static_cast<uint8_t>(u(rng));
  return img;
}

Image swap_rb(const Image& in) {
  Image out = in;
  out.encoding = in.encoding == Encoding::kRgb8 ? Encoding::kBgr8 : Encoding::kRgb8;
  for (size_t k = 0; k + 2 < out.data.size(); k += 3) std::swap(out.data[k], out.data[k + 2]);
  return out;
}

float normalised(uint8_t v, int c) {
  return (static_cast<float>(v) / 255.0f - kClipMean[c]) / kClipStd[c];
}

std::vector<float> run(ImagePreprocessor& p, const Image& img, const CropRect& crop) {
  std::vector<float> out(p.output_size());
  auto s = p.run(img, crop, out);
  EXPECT_TRUE(s.ok()) << s.error().message;
  return out;
}

// ---- brute-force oracle: every output pixel as a double sum over the whole frame.
double oracle_cubic(double x) {
  x = std::abs(x);
  const double a = -0.5;
  if (x < 1.0) return (a + 2.0) * x * x * x - (a + 3.0) * x * x + 1.0;
  if (x < 2.0) return a * x * x * x - 5.0 * a * x * x + 8.0 * a * x - 4.0 * a;
  return 0.0;
}

// Weights of output i over all n input pixels (zero outside the support window).
std::vector<double> oracle_weights(uint32_t n, double start, double len, uint32_t out, uint32_t i) {
  const double scale = len / out;
  const double s = scale > 1.0 ? scale : 1.0;
  const double c = start + (i + 0.5) * scale;
  std::vector<double> w(n, 0.0);
  double total = 0.0;
  for (uint32_t j = 0; j < n; ++j) {
    // The window [floor(c - 2s + 0.5), floor(c + 2s + 0.5)) clipped to the frame.
    if (j < std::floor(c - 2.0 * s + 0.5) || j >= std::floor(c + 2.0 * s + 0.5)) continue;
    w[j] = oracle_cubic((j + 0.5 - c) / s);
    total += w[j];
  }
  for (double& v : w) v /= total;
  return w;
}

std::vector<float> oracle(const Image& img, const CropRect& crop, uint32_t r) {
  std::vector<float> out(3 * static_cast<size_t>(r) * r);
  const bool bgr = img.encoding == Encoding::kBgr8;
  for (uint32_t o = 0; o < r; ++o) {
    const auto wy = oracle_weights(img.height, crop.y, crop.height, r, o);
    for (uint32_t i = 0; i < r; ++i) {
      const auto wx = oracle_weights(img.width, crop.x, crop.width, r, i);
      double acc[3] = {0, 0, 0};
      for (uint32_t y = 0; y < img.height; ++y) {
        if (wy[y] == 0.0) continue;
        for (uint32_t x = 0; x < img.width; ++x) {
          if (wx[x] == 0.0) continue;
          const uint8_t* p = img.row_bytes(y).data() + 3 * x;
          for (int c = 0; c < 3; ++c) acc[c] += wy[y] * wx[x] * p[c];
        }
      }
      for (int c = 0; c < 3; ++c) {
        const double v = bgr ? acc[2 - c] : acc[c];
        out[(static_cast<size_t>(c) * r + o) * r + i] = static_cast<float>(
            (v / 255.0 - static_cast<double>(kClipMean[c])) / static_cast<double>(kClipStd[c]));
      }
    }
  }
  return out;
}

float max_abs_diff(const std::vector<float>& a, const std::vector<float>& b) {
  EXPECT_EQ(a.size(), b.size());
  float m = 0.0f;
  for (size_t k = 0; k < a.size() && k < b.size(); ++k) m = std::max(m, std::abs(a[k] - b[k]));
  return m;
}

TEST(ResampleTable, WeightsSumToOneAndStayInTheFrame) {
  for (const auto& [in, start, len, out] :
       {std::tuple{640u, 80.0f, 480.0f, 224u}, std::tuple{480u, 0.0f, 480.0f, 224u},
        std::tuple{100u, 10.5f, 37.25f, 64u}, std::tuple{7u, 0.0f, 7.0f, 224u}}) {
    auto t = make_resample_table(in, start, len, out);
    ASSERT_TRUE(t.ok()) << t.error().message;
    for (uint32_t i = 0; i < out; ++i) {
      ASSERT_GE(t->first[i], 0);
      ASSERT_LE(t->first[i] + t->count[i], static_cast<int32_t>(in));
      ASSERT_GE(t->count[i], 1);
      double sum = 0.0;
      for (int32_t k = 0; k < t->count[i]; ++k)
        sum += static_cast<double>(t->weight[i * t->taps + k]);
      EXPECT_NEAR(sum, 1.0, 1e-6);
    }
  }
}

TEST(ResampleTable, RejectsBadRanges) {
  EXPECT_FALSE(make_resample_table(640, -1.0f, 100.0f, 224).ok());
  EXPECT_FALSE(make_resample_table(640, 600.0f, 100.0f, 224).ok());
  EXPECT_FALSE(make_resample_table(640, 0.0f, 0.0f, 224).ok());
  EXPECT_FALSE(make_resample_table(640, NAN, 10.0f, 224).ok());
  EXPECT_FALSE(make_resample_table(640, 0.0f, INFINITY, 224).ok());
  EXPECT_FALSE(make_resample_table(0, 0.0f, 1.0f, 224).ok());
  EXPECT_TRUE(make_resample_table(640, 0.0f, 640.0005f, 224).ok());  // within the 1e-3 slack
}

TEST(ImagePreprocessor, ConstantFrameGivesConstantNormalisedValues) {
  auto p = ImagePreprocessor::create(224);
  ASSERT_TRUE(p.ok());
  for (const auto& [w, h] : {std::pair{640u, 480u}, std::pair{101u, 333u}, std::pair{50u, 50u}}) {
    Image img = Image::create(w, h, Encoding::kRgb8);
    for (uint32_t y = 0; y < h; ++y) {
      for (uint32_t x = 0; x < w; ++x) img.set(x, y, common::Rgb8{10, 128, 250});
    }
    for (CropMode mode : {CropMode::kCenter, CropMode::kSquash}) {
      std::vector<float> out(p->output_size());
      ASSERT_TRUE(p->run(img, mode, out).ok());
      const uint8_t v[3] = {10, 128, 250};
      for (int c = 0; c < 3; ++c) {
        for (size_t k = 0; k < 224 * 224; ++k) {
          ASSERT_NEAR(out[c * 224 * 224 + k], normalised(v[c], c), 1e-5) << c << " " << k;
        }
      }
    }
  }
}

TEST(ImagePreprocessor, UnitScaleIsTheIdentity) {
  auto p = ImagePreprocessor::create(64);
  ASSERT_TRUE(p.ok());
  const Image img = random_frame(64, 64, Encoding::kRgb8, 3);
  const auto out = run(*p, img, CropRect{0, 0, 64, 64});
  for (uint32_t y = 0; y < 64; ++y) {
    for (uint32_t x = 0; x < 64; ++x) {
      const auto px = img.at<common::Rgb8>(x, y);
      const uint8_t v[3] = {px.r, px.g, px.b};
      for (int c = 0; c < 3; ++c) {
        ASSERT_NEAR(out[(c * 64 + y) * 64 + x], normalised(v[c], c), 1e-5);
      }
    }
  }
}

TEST(ImagePreprocessor, CropGeometryAndWhatTheGridSees) {
  // 640x480: left 80 px red, right 80 px blue, the centre square green.
  Image img = Image::create(640, 480, Encoding::kRgb8);
  for (uint32_t y = 0; y < 480; ++y) {
    for (uint32_t x = 0; x < 640; ++x) {
      img.set(x, y,
              x < 80 ? common::Rgb8{255, 0, 0}
                     : (x >= 560 ? common::Rgb8{0, 0, 255} : common::Rgb8{0, 255, 0}));
    }
  }
  auto p = ImagePreprocessor::create(224);
  ASSERT_TRUE(p.ok());
  std::vector<float> out(p->output_size());
  auto center = p->run(img, CropMode::kCenter, out);
  ASSERT_TRUE(center.ok());
  EXPECT_EQ(center->x, 80.0f);
  EXPECT_EQ(center->y, 0.0f);
  EXPECT_EQ(center->width, 480.0f);
  EXPECT_EQ(center->height, 480.0f);
  auto at = [&](int c, int row, int col) { return out[(c * 224 + row) * 224 + col]; };
  // Interior columns see only green; the filter reaches ~2 source px (~1 output px) past
  // the crop, so only the outermost output columns mix in red / blue.
  for (int col = 2; col < 222; ++col) {
    ASSERT_NEAR(at(0, 100, col), normalised(0, 0), 1e-5) << col;
    ASSERT_NEAR(at(1, 100, col), normalised(255, 1), 1e-5) << col;
  }
  EXPECT_GT(at(0, 100, 0), normalised(0, 0) + 0.1f);    // red leaks into column 0
  EXPECT_GT(at(2, 100, 223), normalised(0, 2) + 0.1f);  // blue into column 223
  auto squash = p->run(img, CropMode::kSquash, out);
  ASSERT_TRUE(squash.ok());
  EXPECT_EQ(squash->width, 640.0f);
  EXPECT_EQ(squash->height, 480.0f);
  // Squash: output column i covers source [i, i+1) * 640/224; red up to ~x=28 px.
  EXPECT_NEAR(at(0, 100, 10), normalised(255, 0), 1e-5);
  EXPECT_NEAR(at(2, 100, 213), normalised(255, 2), 1e-5);
  EXPECT_NEAR(at(1, 100, 112), normalised(255, 1), 1e-5);
}

TEST(ImagePreprocessor, Bgr8EqualsRgb8WithSwappedChannels) {
  auto p = ImagePreprocessor::create(224);
  ASSERT_TRUE(p.ok());
  const Image rgb = random_frame(320, 240, Encoding::kRgb8, 5);
  const Image bgr = swap_rb(rgb);
  const CropRect crop = grid_crop(320, 240, CropMode::kCenter);
  EXPECT_EQ(max_abs_diff(run(*p, rgb, crop), run(*p, bgr, crop)), 0.0f);
  // ...and a bgr8 frame read as rgb8 would differ.
  Image wrong = bgr;
  wrong.encoding = Encoding::kRgb8;
  EXPECT_GT(max_abs_diff(run(*p, rgb, crop), run(*p, wrong, crop)), 0.1f);
}

TEST(ImagePreprocessor, MatchesBruteForceOracle) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (int trial = 0; trial < 6; ++trial) {
    const uint32_t w = 20 + static_cast<uint32_t>(u(rng) * 120);
    const uint32_t h = 20 + static_cast<uint32_t>(u(rng) * 120);
    const uint32_t r = trial % 2 ? 16 : 48;  // down- and up-sampling
    const Image img =
        random_frame(w, h, trial % 3 ? Encoding::kRgb8 : Encoding::kBgr8, 100 + trial);
    CropRect crop;
    crop.x = u(rng) * static_cast<float>(w) * 0.3f;
    crop.y = u(rng) * static_cast<float>(h) * 0.3f;
    crop.width = (static_cast<float>(w) - crop.x) * (0.5f + 0.5f * u(rng));
    crop.height = (static_cast<float>(h) - crop.y) * (0.5f + 0.5f * u(rng));
    auto p = ImagePreprocessor::create(r);
    ASSERT_TRUE(p.ok());
    EXPECT_LT(max_abs_diff(run(*p, img, crop), oracle(img, crop, r)), 1e-4f) << trial;
  }
}

TEST(ImagePreprocessor, CachedTablesFollowTheGeometry) {
  auto p = ImagePreprocessor::create(32);
  ASSERT_TRUE(p.ok());
  const Image a = random_frame(100, 60, Encoding::kRgb8, 1);
  const Image b = random_frame(60, 100, Encoding::kRgb8, 2);
  const CropRect ca = grid_crop(100, 60, CropMode::kCenter);
  const CropRect cb = grid_crop(60, 100, CropMode::kSquash);
  const auto a1 = run(*p, a, ca);
  const auto b1 = run(*p, b, cb);
  EXPECT_EQ(max_abs_diff(run(*p, a, ca), a1), 0.0f);
  auto fresh = ImagePreprocessor::create(32);
  EXPECT_EQ(max_abs_diff(run(*fresh, b, cb), b1), 0.0f);
}

TEST(ImagePreprocessor, BadInputsAreErrors) {
  EXPECT_FALSE(ImagePreprocessor::create(0).ok());
  EXPECT_FALSE(ImagePreprocessor::create(5000).ok());
  auto p = ImagePreprocessor::create(16);
  ASSERT_TRUE(p.ok());
  std::vector<float> out(p->output_size());
  const Image mono = Image::create(32, 32, Encoding::kMono8);
  auto s = p->run(mono, CropMode::kCenter, out);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.error().message.find("rgb8 or bgr8"), std::string::npos) << s.error().message;
  Image broken = Image::create(32, 32, Encoding::kRgb8);
  broken.data.resize(100);
  EXPECT_FALSE(p->run(broken, CropMode::kCenter, out).ok());
  const Image ok = Image::create(32, 32, Encoding::kRgb8);
  EXPECT_FALSE(p->run(ok, CropRect{10, 10, 30, 30}, out).ok());  // outside the frame
  EXPECT_FALSE(p->run(ok, CropRect{0, 0, NAN, 10}, out).ok());
  EXPECT_FALSE(p->run(ok, CropRect{0, 0, -5, 10}, out).ok());
  std::vector<float> small(10);
  EXPECT_FALSE(p->run(ok, CropMode::kCenter, small).ok());
  EXPECT_TRUE(p->run(ok, CropMode::kCenter, out).ok());
}

// ---- against tools/clip/preprocess_ref.py

bool python_has_numpy() {
  const std::string cmd =
      std::string("'") + SAGE_TORCH_PYTHON + "' -c 'import numpy' >/dev/null 2>&1";
  return std::system(cmd.c_str()) == 0;
}

TEST(ImagePreprocessor, MatchesPythonReference) {
  if (!python_has_numpy()) {
    GTEST_SKIP() << SAGE_TORCH_PYTHON << " cannot import numpy; skipping the comparison with "
                 << "tools/clip/preprocess_ref.py";
  }
  const auto dir = std::filesystem::temp_directory_path() /
                   ("sage_clip_preprocess_test_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  struct Case {
    uint32_t w, h, r;
    Encoding enc;
    bool random_crop;
    CropMode mode;
  };
  const Case cases[] = {{640, 480, 224, Encoding::kRgb8, false, CropMode::kCenter},
                        {640, 480, 224, Encoding::kBgr8, false, CropMode::kSquash},
                        {333, 517, 224, Encoding::kRgb8, false, CropMode::kCenter},
                        {90, 70, 224, Encoding::kRgb8, true, CropMode::kCenter},
                        {1280, 720, 96, Encoding::kBgr8, true, CropMode::kCenter}};
  int n = 0;
  for (const Case& c : cases) {
    const Image img = random_frame(c.w, c.h, c.enc, 40 + static_cast<uint32_t>(n));
    CropRect crop = grid_crop(c.w, c.h, c.mode);
    if (c.random_crop) {
      crop.x = u(rng) * static_cast<float>(c.w) * 0.4f;
      crop.y = u(rng) * static_cast<float>(c.h) * 0.4f;
      crop.width = (static_cast<float>(c.w) - crop.x) * (0.3f + 0.7f * u(rng));
      crop.height = (static_cast<float>(c.h) - crop.y) * (0.3f + 0.7f * u(rng));
    }
    const auto in = dir / ("in" + std::to_string(n) + ".u8");
    const auto outp = dir / ("out" + std::to_string(n) + ".f32");
    {
      std::ofstream f(in, std::ios::binary);
      f.write(reinterpret_cast<const char*>(img.data.data()),
              static_cast<std::streamsize>(img.data.size()));
    }
    char crop_arg[128];
    std::snprintf(crop_arg, sizeof(crop_arg), "%.9g,%.9g,%.9g,%.9g", static_cast<double>(crop.x),
                  static_cast<double>(crop.y), static_cast<double>(crop.width),
                  static_cast<double>(crop.height));
    const std::string cmd = std::string("'") + SAGE_TORCH_PYTHON + "' -B '" + SAGE_CLIP_TOOLS_DIR +
                            "/preprocess_ref.py' --in '" + in.string() + "' --width " +
                            std::to_string(c.w) + " --height " + std::to_string(c.h) +
                            " --encoding " + std::string(common::to_string(c.enc)) + " --crop " +
                            crop_arg + " --resolution " + std::to_string(c.r) + " --out '" +
                            outp.string() + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::vector<float> ref(3 * static_cast<size_t>(c.r) * c.r);
    {
      std::ifstream f(outp, std::ios::binary);
      f.read(reinterpret_cast<char*>(ref.data()), static_cast<std::streamsize>(ref.size() * 4));
      ASSERT_TRUE(f.good()) << outp;
    }
    auto p = ImagePreprocessor::create(c.r);
    ASSERT_TRUE(p.ok());
    EXPECT_LT(max_abs_diff(run(*p, img, crop), ref), 1e-4f) << "case " << n;
    ++n;
  }
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace sage::clip
