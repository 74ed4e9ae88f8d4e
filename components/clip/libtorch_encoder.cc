#include "components/clip/libtorch_encoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <optional>
#include <string>
#include <utility>

#include <ATen/Parallel.h>
#include <c10/core/InferenceMode.h>
#include <dlfcn.h>
#include <torch/cuda.h>
#include <torch/script.h>
#include <torch/version.h>

#include "components/clip/preprocess.h"
#include "components/common/config.h"

namespace sage::clip {

using common::Error;
using common::Result;
using common::Status;

namespace {

constexpr int64_t kFormat = 1;
constexpr const char* kFeatureType = "maskclip_dense";
constexpr uint32_t kTokens = 77;  // CLIP's text context, = TokenizeFn's array size

bool valid_device(const std::string& d) {
  if (d == "cpu" || d == "cuda") return true;
  if (d.rfind("cuda:", 0) != 0 || d.size() == 5 || d.size() > 8) return false;
  return std::all_of(d.begin() + 5, d.end(), [](char c) { return c >= '0' && c <= '9'; });
}

// c10::Error texts are long (TorchScript tracebacks): the first line, and the last one when
// it differs (the interpreter puts the Python-level exception there).
std::string short_message(const char* what) {
  std::string s(what ? what : "unknown error");
  std::vector<std::string> lines;
  size_t start = 0;
  while (start <= s.size()) {
    size_t end = s.find('\n', start);
    if (end == std::string::npos) end = s.size();
    std::string line = s.substr(start, end - start);
    if (line.find_first_not_of(" \t") != std::string::npos) lines.push_back(line);
    start = end + 1;
  }
  if (lines.empty()) return s;
  if (lines.size() == 1) return lines.front();
  return lines.front() + " ... " + lines.back();
}

template <typename Fn>
auto guarded(const std::string& what, Fn&& fn) -> decltype(fn()) {
  try {
    return fn();
  } catch (const c10::Error& e) {
    return Error{what + ": " + short_message(e.what_without_backtrace())};
  } catch (const std::exception& e) {
    return Error{what + ": " + short_message(e.what())};
  }
}

Result<std::string> string_attr(const torch::jit::Module& m, const char* name) {
  if (!m.hasattr(name)) return Error{std::string("attribute '") + name + "' missing"};
  const c10::IValue v = m.attr(name);
  if (!v.isString()) return Error{std::string("attribute '") + name + "' is not a string"};
  return v.toStringRef();
}

Result<uint32_t> int_attr(const torch::jit::Module& m, const char* name) {
  if (!m.hasattr(name)) return Error{std::string("attribute '") + name + "' missing"};
  const c10::IValue v = m.attr(name);
  if (!v.isInt()) return Error{std::string("attribute '") + name + "' is not an int"};
  const int64_t i = v.toInt();
  if (i < 1 || i > (int64_t{1} << 24)) {
    return Error{std::string("attribute '") + name + "' = " + std::to_string(i) + " out of range"};
  }
  return static_cast<uint32_t>(i);
}

Result<ClipModelInfo> read_info(const torch::jit::Module& m) {
  if (!m.hasattr("sage_clip_format")) {
    return Error{
        "not a SAGE CLIP module (no attribute 'sage_clip_format'); convert checkpoints with "
        "tools/clip/convert_openai.py"};
  }
  const c10::IValue fmt = m.attr("sage_clip_format");
  if (!fmt.isInt() || fmt.toInt() != kFormat) {
    return Error{"unsupported sage_clip_format (this build reads format " +
                 std::to_string(kFormat) + ")"};
  }
  ClipModelInfo info;
  std::optional<Error> err;
  auto s = [&](const char* name, std::string& out) {
    auto r = string_attr(m, name);
    if (!r.ok()) {
      if (!err) err = r.error();
    } else {
      out = std::move(r).value();
    }
  };
  auto i = [&](const char* name, uint32_t& out) {
    auto r = int_attr(m, name);
    if (!r.ok()) {
      if (!err) err = r.error();
    } else {
      out = r.value();
    }
  };
  s("model_id", info.model_id);
  s("feature_type", info.feature_type);
  s("dense_head", info.dense_head);
  s("activation", info.activation);
  i("input_resolution", info.input_resolution);
  i("patch_size", info.patch_size);
  i("grid_size", info.grid_size);
  i("embed_dim", info.embed_dim);
  i("context_length", info.context_length);
  i("vocab_size", info.vocab_size);
  if (err) return *err;
  for (const char* method : {"encode_image_dense", "encode_text"}) {
    if (!m.find_method(method)) return Error{std::string("method '") + method + "' missing"};
  }
  if (info.model_id.empty()) return Error{"empty model_id"};
  if (info.feature_type != kFeatureType) {
    return Error{"feature_type '" + info.feature_type + "', expected '" + kFeatureType + "'"};
  }
  if (info.grid_size * info.patch_size != info.input_resolution) {
    return Error{"input_resolution " + std::to_string(info.input_resolution) +
                 " != grid_size * patch_size"};
  }
  if (info.context_length != kTokens) {
    return Error{"context_length " + std::to_string(info.context_length) + ", expected " +
                 std::to_string(kTokens)};
  }
  if (info.vocab_size < 2) return Error{"vocab_size < 2"};
  return info;
}

// Converts [n, rows, D] float CPU output rows into normalised vectors.
Status normalise_into(const float* src, uint32_t d, std::vector<float>& dst,
                      const std::string& what) {
  const size_t start = dst.size();
  dst.insert(dst.end(), src, src + d);
  if (!l2_normalize(std::span<float>(dst.data() + start, d))) {
    return Error{what + " has zero or non-finite norm"};
  }
  return common::ok_status();
}

}  // namespace

void declare_config(LibTorchConfig& c, common::ConfigDeclarer& d) {
  d.name("LibTorchConfig");
  // Checked by create() (empty is valid in a config whose backend is not libtorch).
  d.field("model_path", c.model_path, "path");
  d.field("device", c.device).satisfies(valid_device, "be 'cpu', 'cuda' or 'cuda:<index>'");
  d.field("crop_mode", c.crop_mode).one_of({"center", "squash"});
  d.field("intra_op_threads", c.intra_op_threads, "threads").in_range(1, 256);
  d.field("blas_threads", c.blas_threads, "threads").in_range(0, 256);
  d.field("max_batch", c.max_batch, "inputs").in_range(1, 256);
}

Result<int> set_openblas_threads(int threads) {
  using SetFn = void (*)(int);
  using GetFn = int (*)();
  void* set = dlsym(RTLD_DEFAULT, "openblas_set_num_threads");
  void* get = dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
  if (!set || !get) {
    // Loaded with RTLD_LOCAL (e.g. through a plugin): ask the library itself.
    static void* handle = dlopen("libopenblas.so.0", RTLD_NOW | RTLD_NOLOAD);
    if (handle) {
      set = dlsym(handle, "openblas_set_num_threads");
      get = dlsym(handle, "openblas_get_num_threads");
    }
  }
  if (!set || !get) {
    return Error{
        "openblas_set_num_threads not found: the BLAS in use is not OpenBLAS (the reference "
        "BLAS is ~30x slower for CLIP; install libopenblas0-pthread)"};
  }
  if (threads > 0) reinterpret_cast<SetFn>(set)(threads);
  return reinterpret_cast<GetFn>(get)();
}

struct LibTorchEncoder::Impl {
  LibTorchConfig config;
  CropMode crop_mode = CropMode::kCenter;
  TokenizeFn tokenize;
  torch::jit::Module module;
  torch::Device device{torch::kCPU};
  ClipModelInfo info;
  std::string backend;
  std::string blas;
  std::optional<ImagePreprocessor> pre;
  std::vector<float> input;  // max_batch x 3 x R x R

  size_t input_floats() const {
    return 3 * static_cast<size_t>(info.input_resolution) * info.input_resolution;
  }
  uint32_t rows() const { return 1 + info.grid_size * info.grid_size; }

  // encode_image_dense on n preprocessed inputs -> CPU float [n, rows, D].
  Result<at::Tensor> run_images(const float* data, int64_t n) {
    return guarded("encode_image_dense", [&]() -> Result<at::Tensor> {
      c10::InferenceMode guard;
      const int64_t r = info.input_resolution;
      at::Tensor in = torch::from_blob(const_cast<float*>(data), {n, 3, r, r}, torch::kFloat32);
      if (!device.is_cpu()) in = in.to(device);
      const c10::IValue out = module.run_method("encode_image_dense", in);
      if (!out.isTensor()) return Error{"did not return a tensor"};
      at::Tensor t = out.toTensor().to(torch::kCPU, torch::kFloat32).contiguous();
      if (t.dim() != 3 || t.size(0) != n || t.size(1) != rows() || t.size(2) != info.embed_dim) {
        return Error{"returned shape " + c10::str(t.sizes()) + ", expected [" + std::to_string(n) +
                     ", " + std::to_string(rows()) + ", " + std::to_string(info.embed_dim) + "]"};
      }
      return t;
    });
  }

  // encode_text on n x context_length ids -> CPU float [n, D].
  Result<at::Tensor> run_tokens(const std::vector<int64_t>& ids, int64_t n) {
    return guarded("encode_text", [&]() -> Result<at::Tensor> {
      c10::InferenceMode guard;
      at::Tensor in =
          torch::from_blob(const_cast<int64_t*>(ids.data()),
                           {n, static_cast<int64_t>(info.context_length)}, torch::kInt64);
      if (!device.is_cpu()) in = in.to(device);
      const c10::IValue out = module.run_method("encode_text", in);
      if (!out.isTensor()) return Error{"did not return a tensor"};
      at::Tensor t = out.toTensor().to(torch::kCPU, torch::kFloat32).contiguous();
      if (t.dim() != 2 || t.size(0) != n || t.size(1) != info.embed_dim) {
        return Error{"returned shape " + c10::str(t.sizes()) + ", expected [" + std::to_string(n) +
                     ", " + std::to_string(info.embed_dim) + "]"};
      }
      return t;
    });
  }

  Status check_ids(std::span<const int32_t> ids) const {
    if (ids.size() != info.context_length) {
      return Error{"expected " + std::to_string(info.context_length) + " token ids, got " +
                   std::to_string(ids.size())};
    }
    for (size_t k = 0; k < ids.size(); ++k) {
      if (ids[k] < 0 || static_cast<uint32_t>(ids[k]) >= info.vocab_size) {
        return Error{"token id " + std::to_string(ids[k]) + " at " + std::to_string(k) +
                     " outside [0, " + std::to_string(info.vocab_size) + ")"};
      }
    }
    return common::ok_status();
  }

  // One image's rows of `t` -> PatchEmbeddings (geometry filled by the caller).
  Result<PatchEmbeddings> split(const at::Tensor& t, int64_t b) const {
    const uint32_t d = info.embed_dim;
    const float* base = t.data_ptr<float>() + static_cast<size_t>(b) * rows() * d;
    PatchEmbeddings p;
    p.model_id = info.model_id;
    p.feature_type = info.feature_type;
    p.rows = p.cols = info.grid_size;
    p.dim = d;
    p.global.reserve(d);
    if (auto s = normalise_into(base, d, p.global, "global embedding"); !s.ok()) return s.error();
    p.patches.reserve(static_cast<size_t>(rows() - 1) * d);
    for (uint32_t k = 1; k < rows(); ++k) {
      if (auto s = normalise_into(base + static_cast<size_t>(k) * d, d, p.patches,
                                  "patch " + std::to_string(k - 1));
          !s.ok()) {
        return s.error();
      }
    }
    return p;
  }

  Result<std::vector<float>> text_row(const at::Tensor& t, int64_t b) const {
    std::vector<float> e;
    e.reserve(info.embed_dim);
    if (auto s = normalise_into(t.data_ptr<float>() + static_cast<size_t>(b) * info.embed_dim,
                                info.embed_dim, e, "text embedding");
        !s.ok()) {
      return s.error();
    }
    return e;
  }
};

LibTorchEncoder::LibTorchEncoder(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
LibTorchEncoder::~LibTorchEncoder() = default;

Result<std::unique_ptr<LibTorchEncoder>> LibTorchEncoder::create(const LibTorchConfig& config,
                                                                 TokenizeFn tokenize) {
  if (auto s = common::validate(config); !s.ok())
    return Error{"LibTorchConfig: " + s.error().message};
  auto impl = std::make_unique<Impl>();
  impl->config = config;
  impl->crop_mode = *parse_crop_mode(config.crop_mode);
  impl->tokenize = std::move(tokenize);
  const std::string& path = config.model_path;
  if (path.empty()) return Error{"LibTorchConfig: no CLIP model given (model_path / --model)"};
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return Error{"CLIP model " + path + ": no such file"};
  if (!std::filesystem::is_regular_file(path, ec)) {
    return Error{"CLIP model " + path + ": not a regular file"};
  }
  const std::string where = "CLIP model " + path;

  // Device.
  if (config.device != "cpu") {
    if (!torch::cuda::is_available()) {
      return Error{"device '" + config.device +
                   "' requested but torch::cuda::is_available() is false (a CPU-only LibTorch "
                   "build, or no GPU / driver visible)"};
    }
    auto dev = guarded("device", [&]() -> Result<torch::Device> {
      torch::Device dv(config.device);
      if (dv.has_index() && dv.index() >= static_cast<int>(torch::cuda::device_count())) {
        return Error{"no CUDA device " + std::to_string(dv.index())};
      }
      return dv;
    });
    if (!dev.ok()) return dev.error();
    impl->device = dev.value();
  }
  impl->backend = impl->device.is_cpu() ? "libtorch-cpu" : "libtorch-cuda";

  // Threads (process-wide).
  at::set_num_threads(config.intra_op_threads);
  if (config.blas_threads > 0) {
    auto b = set_openblas_threads(config.blas_threads);
    impl->blas = b.ok() ? "OpenBLAS " + std::to_string(b.value()) + " threads" : b.error().message;
  } else {
    auto b = set_openblas_threads(0);
    impl->blas = b.ok() ? "OpenBLAS " + std::to_string(b.value()) + " threads (left as is)"
                        : b.error().message;
  }

  auto loaded =
      guarded(where + ": not a loadable TorchScript archive", [&]() -> Result<torch::jit::Module> {
        torch::jit::Module m = torch::jit::load(path, impl->device);
        m.eval();
        return m;
      });
  if (!loaded.ok()) return loaded.error();
  impl->module = std::move(loaded).value();
  auto info = guarded(where, [&]() { return read_info(impl->module); });
  if (!info.ok()) return Error{where + ": " + info.error().message};
  impl->info = std::move(info).value();
  auto pre = ImagePreprocessor::create(impl->info.input_resolution);
  if (!pre.ok()) return Error{where + ": " + pre.error().message};
  impl->pre = std::move(pre).value();
  impl->input.assign(impl->input_floats() * static_cast<size_t>(config.max_batch), 0.0f);

  // Warm-up: one image and one text, checking shapes and values.
  auto img = impl->run_images(impl->input.data(), 1);
  if (!img.ok()) return Error{where + ": warm-up image: " + img.error().message};
  if (!torch::isfinite(img.value()).all().item<bool>()) {
    return Error{where + ": warm-up image: non-finite output"};
  }
  std::vector<int64_t> ids(impl->info.context_length, 0);
  ids[0] = std::min<int64_t>(49406, impl->info.vocab_size - 2);
  ids[1] = std::min<int64_t>(49407, impl->info.vocab_size - 1);
  auto txt = impl->run_tokens(ids, 1);
  if (!txt.ok()) return Error{where + ": warm-up text: " + txt.error().message};
  if (!torch::isfinite(txt.value()).all().item<bool>()) {
    return Error{where + ": warm-up text: non-finite output"};
  }
  return std::unique_ptr<LibTorchEncoder>(new LibTorchEncoder(std::move(impl)));
}

const std::string& LibTorchEncoder::model_id() const { return impl_->info.model_id; }
std::string_view LibTorchEncoder::backend() const { return impl_->backend; }
std::string_view LibTorchEncoder::feature_type() const { return impl_->info.feature_type; }
uint32_t LibTorchEncoder::dim() const { return impl_->info.embed_dim; }
const ClipModelInfo& LibTorchEncoder::info() const { return impl_->info; }
CropMode LibTorchEncoder::crop_mode() const { return impl_->crop_mode; }

Result<PatchEmbeddings> LibTorchEncoder::encode_image(const common::Image& rgb,
                                                      const SimulatedPerception* /*sim*/) {
  auto crop = impl_->pre->run(rgb, impl_->crop_mode,
                              std::span<float>(impl_->input.data(), impl_->input_floats()));
  if (!crop.ok()) return crop.error();
  auto t = impl_->run_images(impl_->input.data(), 1);
  if (!t.ok()) return t.error();
  auto p = impl_->split(t.value(), 0);
  if (!p.ok()) return p.error();
  p->image_width = rgb.width;
  p->image_height = rgb.height;
  p->crop = crop.value();
  return p;
}

Result<std::vector<PatchEmbeddings>> LibTorchEncoder::encode_images(
    std::span<const common::Image> frames) {
  std::vector<PatchEmbeddings> out;
  out.reserve(frames.size());
  const size_t per = impl_->input_floats();
  const size_t batch = static_cast<size_t>(impl_->config.max_batch);
  for (size_t start = 0; start < frames.size(); start += batch) {
    const size_t n = std::min(batch, frames.size() - start);
    std::vector<CropRect> crops(n);
    for (size_t k = 0; k < n; ++k) {
      auto c = impl_->pre->run(frames[start + k], impl_->crop_mode,
                               std::span<float>(impl_->input.data() + k * per, per));
      if (!c.ok()) return Error{"frame " + std::to_string(start + k) + ": " + c.error().message};
      crops[k] = c.value();
    }
    auto t = impl_->run_images(impl_->input.data(), static_cast<int64_t>(n));
    if (!t.ok()) return t.error();
    for (size_t k = 0; k < n; ++k) {
      auto p = impl_->split(t.value(), static_cast<int64_t>(k));
      if (!p.ok()) return Error{"frame " + std::to_string(start + k) + ": " + p.error().message};
      p->image_width = frames[start + k].width;
      p->image_height = frames[start + k].height;
      p->crop = crops[k];
      out.push_back(std::move(p).value());
    }
  }
  return out;
}

Result<PatchEmbeddings> LibTorchEncoder::encode_image_tensor(std::span<const float> chw) {
  if (chw.size() != impl_->input_floats()) {
    return Error{"encode_image_tensor: expected " + std::to_string(impl_->input_floats()) +
                 " floats (3 x " + std::to_string(impl_->info.input_resolution) + " x " +
                 std::to_string(impl_->info.input_resolution) + "), got " +
                 std::to_string(chw.size())};
  }
  auto t = impl_->run_images(chw.data(), 1);
  if (!t.ok()) return t.error();
  auto p = impl_->split(t.value(), 0);
  if (!p.ok()) return p.error();
  const uint32_t r = impl_->info.input_resolution;
  p->image_width = p->image_height = r;
  p->crop = CropRect{0.0f, 0.0f, static_cast<float>(r), static_cast<float>(r)};
  return p;
}

Result<TextEmbedding> LibTorchEncoder::encode_tokens(std::span<const int32_t> ids) {
  if (auto s = impl_->check_ids(ids); !s.ok()) return Error{"encode_tokens: " + s.error().message};
  std::vector<int64_t> ids64(ids.begin(), ids.end());
  auto t = impl_->run_tokens(ids64, 1);
  if (!t.ok()) return t.error();
  auto e = impl_->text_row(t.value(), 0);
  if (!e.ok()) return e.error();
  return TextEmbedding{impl_->info.model_id, {}, std::move(e).value()};
}

Result<TextEmbedding> LibTorchEncoder::encode_text(std::string_view text) {
  if (!impl_->tokenize) {
    return Error{
        "encode_text: no tokenizer configured (LibTorchEncoder::create(config, "
        "tokenize))"};
  }
  auto ids = impl_->tokenize(text);
  if (!ids.ok()) return Error{"tokenizing '" + std::string(text) + "': " + ids.error().message};
  auto e = encode_tokens(ids.value());
  if (!e.ok()) return e.error();
  e->text = std::string(text);
  return e;
}

Result<std::vector<TextEmbedding>> LibTorchEncoder::encode_texts(
    std::span<const std::string> texts) {
  if (!impl_->tokenize) {
    return Error{
        "encode_texts: no tokenizer configured (LibTorchEncoder::create(config, "
        "tokenize))"};
  }
  const size_t L = impl_->info.context_length;
  std::vector<TextEmbedding> out;
  out.reserve(texts.size());
  const size_t batch = static_cast<size_t>(impl_->config.max_batch);
  for (size_t start = 0; start < texts.size(); start += batch) {
    const size_t n = std::min(batch, texts.size() - start);
    std::vector<int64_t> ids;
    ids.reserve(n * L);
    for (size_t k = 0; k < n; ++k) {
      const std::string& text = texts[start + k];
      auto tok = impl_->tokenize(text);
      if (!tok.ok()) return Error{"tokenizing '" + text + "': " + tok.error().message};
      if (auto s = impl_->check_ids(tok.value()); !s.ok()) {
        return Error{"'" + text + "': " + s.error().message};
      }
      ids.insert(ids.end(), tok->begin(), tok->end());
    }
    auto t = impl_->run_tokens(ids, static_cast<int64_t>(n));
    if (!t.ok()) return t.error();
    for (size_t k = 0; k < n; ++k) {
      auto e = impl_->text_row(t.value(), static_cast<int64_t>(k));
      if (!e.ok()) return Error{"'" + texts[start + k] + "': " + e.error().message};
      out.push_back(TextEmbedding{impl_->info.model_id, texts[start + k], std::move(e).value()});
    }
  }
  return out;
}

std::string LibTorchEncoder::runtime_info() const {
  return std::string("torch ") + TORCH_VERSION + ", device " + impl_->device.str() +
         ", intra-op threads " + std::to_string(at::get_num_threads()) + ", " + impl_->blas;
}

std::vector<std::string> LibTorchEncoder::parameter_list() const {
  std::vector<std::string> out;
  auto add = [&](const std::string& name, const at::Tensor& t) {
    std::string shape;
    for (int64_t k = 0; k < t.dim(); ++k) shape += (k ? "x" : "") + std::to_string(t.size(k));
    out.push_back(name + " " + (shape.empty() ? std::string("scalar") : shape));
  };
  for (const auto& p : impl_->module.named_parameters(/*recurse=*/true)) add(p.name, p.value);
  for (const auto& b : impl_->module.named_buffers(/*recurse=*/true)) add(b.name, b.value);
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace sage::clip
