// Parity and error tests of LibTorchEncoder against models and reference outputs that
// tools/clip/make_test_model.py generates into ${SAGE_BINARY_DIR}/clip-models (seeded random
// weights; regenerated only when the tools change). Python reference outputs are raw; both
// sides are L2-normalised row by row before comparing: max |diff| <= 1e-4, cosine > 0.99999.
// Built twice: clip_libtorch_test (tiny preset, 7x7 grid, D = 32) and, with
// SAGE_CLIP_FULL_SIZE_TEST, clip_libtorch_full_test (full ViT-B/32 size, ~600 MB, label
// full_size): committed parameter list + parity once.
// Skipped with a message when SAGE_TORCH_PYTHON cannot import torch.
#include "components/clip/libtorch_encoder.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace sage::clip {
namespace {

namespace fs = std::filesystem;
using common::Encoding;
using common::Image;
using nlohmann::json;

#ifdef SAGE_CLIP_FULL_SIZE_TEST
constexpr const char* kPreset = "vit-b-32";
constexpr const char* kCheckpoints = "none";
constexpr uint32_t kDim = 512;
#else
constexpr const char* kPreset = "tiny";
constexpr const char* kCheckpoints = "both";
constexpr uint32_t kDim = 32;
#endif
constexpr int kSeed = 1;
constexpr uint32_t kGrid = 7;

std::string quote(const std::string& s) { return "'" + s + "'"; }

int run_python(const std::string& args) {
  const std::string cmd = quote(SAGE_TORCH_PYTHON) + " -B " + args;
  return std::system(cmd.c_str());
}

bool python_has_torch() {
  static const bool ok = run_python("-c 'import torch, numpy' >/dev/null 2>&1") == 0;
  return ok;
}

// The generated model directory; empty (with `why`) when it cannot be made.
fs::path model_dir(std::string* why) {
  static std::string error;
  static fs::path dir;
  static bool done = false;
  if (!done) {
    done = true;
    const fs::path d =
        fs::path(SAGE_CLIP_MODEL_DIR) / (std::string(kPreset) + "-seed" + std::to_string(kSeed));
    // Up to date when stamp.json is newer than every tool source (make_test_model.py
    // checks the exact stamp itself; this only saves starting Python).
    bool fresh = fs::exists(d / "stamp.json");
    if (fresh) {
      const auto stamp = fs::last_write_time(d / "stamp.json");
      for (const auto& e : fs::directory_iterator(SAGE_CLIP_TOOLS_DIR)) {
        if (e.path().extension() == ".py" && e.last_write_time() > stamp) fresh = false;
      }
    }
    if (!fresh) {
      if (!python_has_torch()) {
        error = std::string(SAGE_TORCH_PYTHON) +
                " cannot import torch and numpy (install python3-torch): cannot generate the "
                "test models";
        return {};
      }
      const int rc =
          run_python(quote(std::string(SAGE_CLIP_TOOLS_DIR) + "/make_test_model.py") +
                     " --preset " + kPreset + " --seed " + std::to_string(kSeed) +
                     " --checkpoints " + kCheckpoints + " --out " + quote(SAGE_CLIP_MODEL_DIR));
      if (rc != 0) {
        error = "make_test_model.py failed (exit " + std::to_string(rc) + ")";
        return {};
      }
    }
    dir = d;
  }
  if (why) *why = error;
  return dir;
}

json load_index(const fs::path& d) {
  std::ifstream f(d / "index.json");
  return json::parse(f);
}

template <typename T>
std::vector<T> read_raw(const fs::path& p) {
  std::ifstream f(p, std::ios::binary | std::ios::ate);
  EXPECT_TRUE(f.good()) << p;
  const auto bytes = static_cast<size_t>(f.tellg());
  std::vector<T> v(bytes / sizeof(T));
  f.seekg(0);
  f.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(T)));
  return v;
}

struct Diff {
  double max_abs = 0.0;
  double cosine = 1.0;
};

// `got` is normalised by the encoder; `ref` is a raw reference row.
Diff compare(std::span<const float> got, std::span<const float> ref) {
  EXPECT_EQ(got.size(), ref.size());
  double n2 = 0.0;
  for (float v : ref) n2 += static_cast<double>(v) * static_cast<double>(v);
  const double inv = 1.0 / std::sqrt(n2);
  Diff d;
  double dot = 0.0, g2 = 0.0;
  for (size_t k = 0; k < got.size() && k < ref.size(); ++k) {
    const double r = static_cast<double>(ref[k]) * inv;
    const double g = static_cast<double>(got[k]);
    d.max_abs = std::max(d.max_abs, std::abs(g - r));
    dot += g * r;
    g2 += g * g;
  }
  d.cosine = dot / std::sqrt(g2);
  return d;
}

void expect_rows_match(const PatchEmbeddings& p, const std::vector<float>& ref,
                       const std::string& what) {
  ASSERT_EQ(ref.size(), static_cast<size_t>(1 + kGrid * kGrid) * kDim) << what;
  ASSERT_EQ(p.rows, kGrid);
  ASSERT_EQ(p.cols, kGrid);
  ASSERT_EQ(p.dim, kDim);
  EXPECT_TRUE(p.validate().ok()) << what;
  const std::span<const float> r(ref);
  Diff g = compare(p.global, r.subspan(0, kDim));
  EXPECT_LE(g.max_abs, 1e-4) << what << " global";
  EXPECT_GT(g.cosine, 0.99999) << what << " global";
  for (uint32_t row = 0; row < kGrid; ++row) {
    for (uint32_t col = 0; col < kGrid; ++col) {
      const Diff d = compare(p.patch(row, col), r.subspan((1 + row * kGrid + col) * kDim, kDim));
      EXPECT_LE(d.max_abs, 1e-4) << what << " patch " << row << "," << col;
      EXPECT_GT(d.cosine, 0.99999) << what << " patch " << row << "," << col;
    }
  }
}

Image load_frame(const fs::path& d, const json& f, Encoding enc) {
  const auto bytes = read_raw<uint8_t>(d / f["rgb8"].get<std::string>());
  Image img = Image::create(f["width"].get<uint32_t>(), f["height"].get<uint32_t>(), enc);
  EXPECT_EQ(bytes.size(), img.data.size());
  img.data = bytes;
  if (enc == Encoding::kBgr8) {
    for (size_t k = 0; k + 2 < img.data.size(); k += 3) std::swap(img.data[k], img.data[k + 2]);
  }
  return img;
}

std::vector<int32_t> load_tokens(const fs::path& d, const json& t) {
  const auto ids = read_raw<int64_t>(d / t["tokens"].get<std::string>());
  return std::vector<int32_t>(ids.begin(), ids.end());
}

class LibTorchEncoderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    dir_ = model_dir(&why);
    if (dir_.empty()) GTEST_SKIP() << why;
    index_ = load_index(dir_);
  }
  LibTorchConfig config(const std::string& crop = "center") const {
    LibTorchConfig c;
    c.model_path = (dir_ / "model.pt").string();
    c.crop_mode = crop;
    return c;
  }
  std::unique_ptr<LibTorchEncoder> make(const LibTorchConfig& c, TokenizeFn tok = {}) {
    auto e = LibTorchEncoder::create(c, std::move(tok));
    EXPECT_TRUE(e.ok()) << e.error().message;
    return e.ok() ? std::move(e).value() : nullptr;
  }
  fs::path tmp_dir() {
    const fs::path t = fs::temp_directory_path() / ("sage_clip_test_" + std::to_string(getpid()));
    fs::create_directories(t);
    return t;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("sage_clip_test_" + std::to_string(getpid())), ec);
  }
  fs::path dir_;
  json index_;
};

// Distinct test names per executable (CTest keys test properties by name).
#ifdef SAGE_CLIP_FULL_SIZE_TEST
class LibTorchEncoderFullSizeTest : public LibTorchEncoderTest {};
#define SAGE_CLIP_FIXTURE LibTorchEncoderFullSizeTest
#else
#define SAGE_CLIP_FIXTURE LibTorchEncoderTest
#endif

TEST_F(SAGE_CLIP_FIXTURE, ReportsTheModuleAttributes) {
  auto enc = make(config());
  ASSERT_TRUE(enc);
  EXPECT_EQ(enc->model_id(), index_["model_id"].get<std::string>());
  EXPECT_EQ(enc->feature_type(), "maskclip_dense");
  EXPECT_EQ(enc->backend(), "libtorch-cpu");
  EXPECT_EQ(enc->dim(), kDim);
  EXPECT_EQ(enc->info().grid_size, kGrid);
  EXPECT_EQ(enc->info().input_resolution, 224u);
  EXPECT_EQ(enc->info().patch_size, 32u);
  EXPECT_EQ(enc->info().context_length, 77u);
  EXPECT_EQ(enc->info().vocab_size, 49408u);
  EXPECT_EQ(enc->info().dense_head, "value_residual_mlp");
  EXPECT_FALSE(enc->needs_simulated_perception());
  const std::string rt = enc->runtime_info();
  EXPECT_NE(rt.find("intra-op threads 1"), std::string::npos) << rt;
  EXPECT_NE(rt.find("OpenBLAS 2 threads"), std::string::npos) << rt;
}

TEST_F(SAGE_CLIP_FIXTURE, PreprocessedInputsMatchTheReference) {
  auto enc = make(config());
  ASSERT_TRUE(enc);
  ASSERT_FALSE(index_["images"].empty());
  for (const auto& im : index_["images"]) {
    const auto input = read_raw<float>(dir_ / im["input"].get<std::string>());
    const auto ref = read_raw<float>(dir_ / im["output"].get<std::string>());
    auto p = enc->encode_image_tensor(input);
    ASSERT_TRUE(p.ok()) << p.error().message;
    EXPECT_EQ(p->image_width, 224u);
    EXPECT_EQ(p->crop.width, 224.0f);
    expect_rows_match(*p, ref, im["name"].get<std::string>());
  }
}

TEST_F(SAGE_CLIP_FIXTURE, GridIsRowMajorAndGlobalIsItsOwnRow) {
  auto enc = make(config());
  ASSERT_TRUE(enc);
  const auto& im = index_["images"][0];
  const auto input = read_raw<float>(dir_ / im["input"].get<std::string>());
  const auto ref = read_raw<float>(dir_ / im["output"].get<std::string>());
  auto p = enc->encode_image_tensor(input);
  ASSERT_TRUE(p.ok()) << p.error().message;
  const std::span<const float> r(ref);
  // patch(row, col) is reference row 1 + row*G + col, and not the transposed one.
  for (uint32_t row = 0; row < kGrid; ++row) {
    for (uint32_t col = 0; col < kGrid; ++col) {
      if (row == col) continue;
      EXPECT_GT(compare(p->patch(row, col), r.subspan((1 + row * kGrid + col) * kDim, kDim)).cosine,
                0.99999);
      EXPECT_LT(compare(p->patch(row, col), r.subspan((1 + col * kGrid + row) * kDim, kDim)).cosine,
                0.9999);
    }
  }
  // The global embedding is none of the patches.
  for (uint32_t k = 0; k < kGrid * kGrid; ++k) {
    EXPECT_LT(dot(p->global, p->patch(k / kGrid, k % kGrid)), 0.9999f) << k;
  }
}

TEST_F(SAGE_CLIP_FIXTURE, FramesMatchTheReferenceEndToEnd) {
  ASSERT_EQ(index_["frames"].size(), 2u);
  for (const auto& f : index_["frames"]) {
    const std::string mode = f["crop_mode"].get<std::string>();
    auto enc = make(config(mode));
    ASSERT_TRUE(enc);
    const auto ref = read_raw<float>(dir_ / f["output"].get<std::string>());
    for (Encoding e : {Encoding::kRgb8, Encoding::kBgr8}) {
      const Image img = load_frame(dir_, f, e);
      auto p = enc->encode_image(img, nullptr);
      ASSERT_TRUE(p.ok()) << p.error().message;
      EXPECT_EQ(p->image_width, 640u);
      EXPECT_EQ(p->image_height, 480u);
      const auto crop = f["crop"];
      EXPECT_EQ(p->crop.x, crop[0].get<float>());
      EXPECT_EQ(p->crop.y, crop[1].get<float>());
      EXPECT_EQ(p->crop.width, crop[2].get<float>());
      EXPECT_EQ(p->crop.height, crop[3].get<float>());
      expect_rows_match(*p, ref, mode + (e == Encoding::kBgr8 ? " bgr8" : " rgb8"));
    }
  }
}

TEST_F(SAGE_CLIP_FIXTURE, TextsMatchTheReferenceAndPoolAtEot) {
  auto enc = make(config());
  ASSERT_TRUE(enc);
  std::map<std::string, std::vector<float>> got;
  for (const auto& t : index_["texts"]) {
    const std::string name = t["name"].get<std::string>();
    const auto ids = load_tokens(dir_, t);
    const auto ref = read_raw<float>(dir_ / t["output"].get<std::string>());
    auto e = enc->encode_tokens(ids);
    ASSERT_TRUE(e.ok()) << e.error().message;
    EXPECT_EQ(e->model_id, enc->model_id());
    const Diff d = compare(e->embedding, ref);
    EXPECT_LE(d.max_abs, 1e-4) << name;
    EXPECT_GT(d.cosine, 0.99999) << name;
    got[name] = e->embedding;
  }
  ASSERT_EQ(got.size(), 5u);
  // Tokens after EOT change nothing; moving EOT changes the embedding.
  EXPECT_GT(dot(got["a_photo_of_a_cat"], got["a_photo_of_a_cat_junk_after_eot"]), 0.999999f);
  EXPECT_LT(dot(got["a_photo_of_a_cat"], got["a_photo_of_a"]), 0.9999f);
  EXPECT_LT(dot(got["a_photo_of_a_cat"], got["empty"]), 0.9999f);
}

#ifndef SAGE_CLIP_FULL_SIZE_TEST

TEST_F(SAGE_CLIP_FIXTURE, EncodeTextGoesThroughTheTokenizer) {
  const auto& t = index_["texts"][0];
  ASSERT_EQ(t["name"].get<std::string>(), "a_photo_of_a_cat");
  const auto ids = load_tokens(dir_, t);
  TokenizeFn tok = [&](std::string_view text) -> common::Result<std::array<int32_t, 77>> {
    if (text != "a photo of a cat") return common::Error{"unknown text"};
    std::array<int32_t, 77> a{};
    std::copy(ids.begin(), ids.end(), a.begin());
    return a;
  };
  auto enc = make(config(), tok);
  ASSERT_TRUE(enc);
  auto e = enc->encode_text("a photo of a cat");
  ASSERT_TRUE(e.ok()) << e.error().message;
  EXPECT_EQ(e->text, "a photo of a cat");
  auto direct = enc->encode_tokens(ids);
  ASSERT_TRUE(direct.ok());
  EXPECT_EQ(e->embedding, direct->embedding);
  auto bad = enc->encode_text("something else");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.error().message.find("unknown text"), std::string::npos);
  auto none = make(config());
  ASSERT_TRUE(none);
  auto no_tok = none->encode_text("a photo of a cat");
  ASSERT_FALSE(no_tok.ok());
  EXPECT_NE(no_tok.error().message.find("no tokenizer"), std::string::npos);
}

TEST_F(SAGE_CLIP_FIXTURE, BatchesEqualSingleCalls) {
  LibTorchConfig c = config("squash");
  c.max_batch = 2;
  const auto& f = index_["frames"][1];
  ASSERT_EQ(f["crop_mode"].get<std::string>(), "squash");
  std::vector<Image> frames = {load_frame(dir_, f, Encoding::kRgb8),
                               load_frame(dir_, f, Encoding::kBgr8),
                               load_frame(dir_, f, Encoding::kRgb8)};
  // A different third frame: mirrored.
  for (uint32_t y = 0; y < frames[2].height; ++y) {
    auto row = frames[2].row<common::Rgb8>(y);
    std::reverse(row.begin(), row.end());
  }
  const auto& texts = index_["texts"];
  std::map<std::string, std::array<int32_t, 77>> table;
  std::vector<std::string> names;
  for (const auto& t : texts) {
    const auto ids = load_tokens(dir_, t);
    std::array<int32_t, 77> a{};
    std::copy(ids.begin(), ids.end(), a.begin());
    table[t["name"].get<std::string>()] = a;
    names.push_back(t["name"].get<std::string>());
  }
  auto enc = make(c, [&](std::string_view s) -> common::Result<std::array<int32_t, 77>> {
    return table.at(std::string(s));
  });
  ASSERT_TRUE(enc);
  auto batch = enc->encode_images(frames);
  ASSERT_TRUE(batch.ok()) << batch.error().message;
  ASSERT_EQ(batch->size(), 3u);
  for (size_t k = 0; k < 3; ++k) {
    auto one = enc->encode_image(frames[k], nullptr);
    ASSERT_TRUE(one.ok());
    for (size_t j = 0; j < one->patches.size(); ++j) {
      ASSERT_NEAR((*batch)[k].patches[j], one->patches[j], 1e-5) << k;
    }
    EXPECT_EQ((*batch)[k].crop.width, 640.0f);
  }
  EXPECT_LT(dot((*batch)[0].global, (*batch)[2].global), 0.9999f);  // mirrored differs
  auto tb = enc->encode_texts(names);
  ASSERT_TRUE(tb.ok()) << tb.error().message;
  ASSERT_EQ(tb->size(), names.size());
  for (size_t k = 0; k < names.size(); ++k) {
    auto one = enc->encode_text(names[k]);
    ASSERT_TRUE(one.ok());
    EXPECT_EQ((*tb)[k].text, names[k]);
    for (size_t j = 0; j < kDim; ++j) ASSERT_NEAR((*tb)[k].embedding[j], one->embedding[j], 1e-5);
  }
}

TEST_F(SAGE_CLIP_FIXTURE, ConverterRoundTripsBothOpenaiFormats) {
  const fs::path t = tmp_dir();
  auto ref_enc = make(config());
  ASSERT_TRUE(ref_enc);
  const auto& im = index_["images"][0];
  const auto input = read_raw<float>(dir_ / im["input"].get<std::string>());
  const auto ref = read_raw<float>(dir_ / im["output"].get<std::string>());
  const auto ids = load_tokens(dir_, index_["texts"][0]);
  const auto tref = read_raw<float>(dir_ / index_["texts"][0]["output"].get<std::string>());
  for (const char* fmt : {"state_dict", "jit"}) {
    const fs::path src = dir_ / index_["checkpoints"][fmt].get<std::string>();
    const fs::path out = t / (std::string(fmt) + ".pt");
    ASSERT_EQ(run_python(quote(std::string(SAGE_CLIP_TOOLS_DIR) + "/convert_openai.py") + " " +
                         quote(src.string()) + " " + quote(out.string()) +
                         " --preset tiny --model-id converted-" + fmt),
              0);
    LibTorchConfig c = config();
    c.model_path = out.string();
    auto enc = make(c);
    ASSERT_TRUE(enc);
    EXPECT_EQ(enc->model_id(), std::string("converted-") + fmt);
    EXPECT_EQ(enc->parameter_list(), ref_enc->parameter_list());
    auto p = enc->encode_image_tensor(input);
    ASSERT_TRUE(p.ok());
    expect_rows_match(*p, ref, fmt);
    auto e = enc->encode_tokens(ids);
    ASSERT_TRUE(e.ok());
    EXPECT_LE(compare(e->embedding, tref).max_abs, 1e-4) << fmt;
  }
}

TEST_F(SAGE_CLIP_FIXTURE, BadModelsAreErrorsNotCrashes) {
  const fs::path t = tmp_dir();
  auto err = [&](const std::string& path) {
    LibTorchConfig c = config();
    c.model_path = path;
    auto e = LibTorchEncoder::create(c);
    EXPECT_FALSE(e.ok()) << path;
    return e.ok() ? std::string() : e.error().message;
  };
  EXPECT_NE(err((t / "missing.pt").string()).find("no such file"), std::string::npos);
  EXPECT_NE(err(t.string()).find("not a regular file"), std::string::npos);
  {
    std::ofstream f(t / "garbage.pt", std::ios::binary);
    for (int k = 0; k < 1000; ++k) f << "not a zip archive " << k;
  }
  EXPECT_NE(err((t / "garbage.pt").string()).find("not a loadable TorchScript archive"),
            std::string::npos);
  // openai's layout, not converted.
  EXPECT_NE(err((dir_ / "openai_jit.pt").string()).find("not a SAGE CLIP module"),
            std::string::npos);
  // A plain state_dict is not TorchScript either.
  EXPECT_FALSE(err((dir_ / "openai_state_dict.pt").string()).empty());
  // Modules with the attributes but a missing method / a wrong output shape.
  const fs::path script = t / "bad_modules.py";
  {
    std::ofstream f(script);
    f << R"(import sys, torch
from torch import nn
class Base(nn.Module):
    def __init__(self, rows):
        super().__init__()
        self.sage_clip_format = 1
        self.model_id = "bad"
        self.feature_type = "maskclip_dense"
        self.dense_head = "value_residual_mlp"
        self.activation = "quick_gelu"
        self.input_resolution = 224
        self.patch_size = 32
        self.grid_size = 7
        self.embed_dim = 8
        self.context_length = 77
        self.vocab_size = 49408
        self.rows = rows
    @torch.jit.export
    def encode_image_dense(self, images: torch.Tensor) -> torch.Tensor:
        return torch.ones(images.shape[0], self.rows, 8)
    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return x
class NoText(Base):
    pass
class WithText(Base):
    @torch.jit.export
    def encode_text(self, tokens: torch.Tensor) -> torch.Tensor:
        return torch.ones(tokens.shape[0], 8)
class Raises(WithText):
    @torch.jit.export
    def encode_text(self, tokens: torch.Tensor) -> torch.Tensor:
        raise ValueError("text tower exploded")
d = sys.argv[1]
torch.jit.save(torch.jit.script(NoText(50)), d + "/no_text.pt")
torch.jit.save(torch.jit.script(WithText(49)), d + "/wrong_shape.pt")
torch.jit.save(torch.jit.script(WithText(50)), d + "/ok.pt")
torch.jit.save(torch.jit.script(Raises(50)), d + "/raises.pt")
)";
  }
  ASSERT_EQ(run_python(quote(script.string()) + " " + quote(t.string())), 0);
  EXPECT_NE(err((t / "no_text.pt").string()).find("method 'encode_text' missing"),
            std::string::npos);
  const std::string shape = err((t / "wrong_shape.pt").string());
  EXPECT_NE(shape.find("warm-up image"), std::string::npos) << shape;
  EXPECT_NE(shape.find("expected [1, 50, 8]"), std::string::npos) << shape;
  const std::string raises = err((t / "raises.pt").string());
  EXPECT_NE(raises.find("text tower exploded"), std::string::npos) << raises;
  // The well-formed dummy loads (the checks are not over-strict).
  LibTorchConfig c = config();
  c.model_path = (t / "ok.pt").string();
  auto ok = LibTorchEncoder::create(c);
  EXPECT_TRUE(ok.ok()) << ok.error().message;
}

TEST_F(SAGE_CLIP_FIXTURE, BadInputsAndConfigsAreErrors) {
  auto enc = make(config());
  ASSERT_TRUE(enc);
  std::vector<int32_t> ids(77, 0);
  ids[0] = 49406;
  ids[1] = 49407;
  EXPECT_TRUE(enc->encode_tokens(ids).ok());
  EXPECT_FALSE(enc->encode_tokens(std::vector<int32_t>(76, 1)).ok());
  ids[5] = 49408;
  EXPECT_FALSE(enc->encode_tokens(ids).ok());
  ids[5] = -1;
  EXPECT_FALSE(enc->encode_tokens(ids).ok());
  EXPECT_FALSE(enc->encode_image_tensor(std::vector<float>(100, 0.0f)).ok());
  std::vector<float> nan_input(3 * 224 * 224, NAN);
  auto n = enc->encode_image_tensor(nan_input);
  ASSERT_FALSE(n.ok());
  EXPECT_NE(n.error().message.find("non-finite"), std::string::npos) << n.error().message;
  EXPECT_FALSE(enc->encode_image(Image::create(64, 48, Encoding::kMono8), nullptr).ok());
  Image broken = Image::create(64, 48, Encoding::kRgb8);
  broken.data.resize(10);
  EXPECT_FALSE(enc->encode_image(broken, nullptr).ok());

  LibTorchConfig c = config();
  c.device = "cuda";
  auto cuda = LibTorchEncoder::create(c);
  ASSERT_FALSE(cuda.ok());  // this LibTorch build has no CUDA
  EXPECT_NE(cuda.error().message.find("torch::cuda::is_available() is false"), std::string::npos)
      << cuda.error().message;
  for (auto bad : {+[](LibTorchConfig& x) { x.device = "gpu"; },
                   +[](LibTorchConfig& x) { x.crop_mode = "fit"; },
                   +[](LibTorchConfig& x) { x.max_batch = 0; },
                   +[](LibTorchConfig& x) { x.intra_op_threads = 0; },
                   +[](LibTorchConfig& x) { x.model_path.clear(); }}) {
    LibTorchConfig b = config();
    bad(b);
    auto e = LibTorchEncoder::create(b);
    ASSERT_FALSE(e.ok());
    EXPECT_NE(e.error().message.find("LibTorchConfig"), std::string::npos) << e.error().message;
  }
}

#else  // SAGE_CLIP_FULL_SIZE_TEST

TEST_F(SAGE_CLIP_FIXTURE, ParametersEqualTheCommittedVitB32List) {
  auto enc = make(config());
  ASSERT_TRUE(enc);
  std::ifstream f(std::string(SAGE_SOURCE_DIR) + "/components/clip/vit_b32_params.txt");
  ASSERT_TRUE(f.good());
  std::vector<std::string> committed;
  for (std::string line; std::getline(f, line);) {
    if (!line.empty() && line[0] != '#') committed.push_back(line);
  }
  EXPECT_EQ(committed.size(), 302u);
  EXPECT_EQ(enc->parameter_list(), committed);
}

#endif

}  // namespace
}  // namespace sage::clip
