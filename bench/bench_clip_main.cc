// sage-bench-clip (`./sage bench clip`): LibTorchEncoder (C++) against the same TorchScript
// module called from PyTorch (tools/clip/bench_torch.py), in the same run, with the same
// thread settings, batch 1.
//
// Model: --model, or the seeded random full-size ViT-B/32 that tools/clip/make_test_model.py
// generates (or reuses) in the build tree (random weights time exactly like real ones).
// Measured, wall clock per call after warm-up (the encoder runs on several threads, so CPU
// time would mislead; the machine may be shared: see the load average printed first):
//   frame:  a 640x480 rgb8 frame -> encode_image (preprocessing + dense + global + split
//           + normalisation); PyTorch: uint8 tensor crop -> F.interpolate(bicubic,
//           antialias) -> normalise -> encode_image_dense
//   tensor: a preprocessed [3,224,224] input -> encode_image_tensor / encode_image_dense
//   preprocess: the frame -> input tensor step alone
//   text:   77 token ids -> encode_tokens / encode_text
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <numeric>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "components/clip/libtorch_encoder.h"
#include "components/clip/preprocess.h"
#include "components/common/args.h"
#include "components/common/bench_report.h"
#include "components/common/image.h"

namespace sage::clip {
namespace {

constexpr const char* kHelp =
    R"(sage-bench-clip: SAGE's LibTorch CLIP encoder vs PyTorch on the same module

usage: sage-bench-clip [--model FILE.pt] [--images N] [--texts N] [--warmup N]
                       [--threads T] [--blas-threads B] [--crop-mode center|squash]
                       [--python PATH] [--no-pytorch] [--out FILE.json]

  --model FILE.pt     a SAGE TorchScript CLIP module (tools/clip/convert_openai.py); default:
                      the seeded random-weight ViT-B/32 in the build tree, generated with
                      tools/clip/make_test_model.py on first use (~1 min, ~600 MB)
  --images N          timed image calls per measurement (default 20)
  --texts N           timed text calls (default 20)
  --warmup N          untimed calls before each measurement (default 3)
  --threads T         torch intra-op threads, both sides (default 1)
  --blas-threads B    OpenBLAS threads, both sides (default 2; 0 = leave as is)
  --crop-mode M       frame crop: center (default) | squash
  --python PATH       Python with python3-torch for the baseline (default )" SAGE_TORCH_PYTHON
    R"()
  --no-pytorch        skip the PyTorch baseline
  --out FILE.json     also write the BenchReport JSON
)";

using Clock = std::chrono::steady_clock;

struct Timing {
  double p50_ms = 0, mean_ms = 0, per_s = 0;
  int n = 0;
};

template <typename Fn>
Timing timed(int n, int warmup, Fn&& fn) {
  for (int k = 0; k < warmup; ++k) fn();
  std::vector<double> ms;
  const auto t_all = Clock::now();
  for (int k = 0; k < n; ++k) {
    const auto t0 = Clock::now();
    fn();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  const double total_s = std::chrono::duration<double>(Clock::now() - t_all).count();
  Timing t;
  t.n = n;
  t.mean_ms = std::accumulate(ms.begin(), ms.end(), 0.0) / n;
  std::sort(ms.begin(), ms.end());
  t.p50_ms = n % 2 ? ms[static_cast<size_t>(n / 2)]
                   : 0.5 * (ms[static_cast<size_t>(n / 2 - 1)] + ms[static_cast<size_t>(n / 2)]);
  t.per_s = n / total_s;
  return t;
}

Timing from_json(const nlohmann::json& j) {
  Timing t;
  t.p50_ms = j.at("p50_ms").get<double>();
  t.mean_ms = j.at("mean_ms").get<double>();
  t.per_s = j.at("per_s").get<double>();
  t.n = j.at("n").get<int>();
  return t;
}

std::string quote(const std::string& s) { return "'" + s + "'"; }

std::string run_capture(const std::string& cmd) {
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) throw std::runtime_error("cannot run: " + cmd);
  std::string out;
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof(buf), p)) out.append(buf, n);
  const int rc = pclose(p);
  if (rc != 0) throw std::runtime_error("failed (status " + std::to_string(rc) + "): " + cmd);
  return out;
}

std::string load_average() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return f ? a + " " + b + " " + c : "unknown";
}

common::Image synthetic_frame(uint32_t w, uint32_t h) {
  common::Image img = common::Image::create(w, h, common::Encoding::kRgb8);
  std::mt19937 rng(1);
  std::uniform_int_distribution<int> u(0, 255);
  for (auto& b : img.data) b = static_cast<uint8_t>(u(rng));
  return img;
}

std::string fmt(double v, int digits = 1) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", digits, v);
  return buf;
}

int run(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  std::string model, out, python = SAGE_TORCH_PYTHON, crop_mode = "center";
  int images = 20, texts = 20, warmup = 3, threads = 1, blas_threads = 2;
  bool pytorch = true;
  for (common::ArgCursor a(args); a.next();) {
    if (a.is_help()) {
      std::cout << kHelp;
      return 0;
    } else if (a.is("--model")) {
      model = a.value();
    } else if (a.is("--images")) {
      images = std::stoi(a.value());
    } else if (a.is("--texts")) {
      texts = std::stoi(a.value());
    } else if (a.is("--warmup")) {
      warmup = std::stoi(a.value());
    } else if (a.is("--threads")) {
      threads = std::stoi(a.value());
    } else if (a.is("--blas-threads")) {
      blas_threads = std::stoi(a.value());
    } else if (a.is("--crop-mode")) {
      crop_mode = a.value();
    } else if (a.is("--python")) {
      python = a.value();
    } else if (a.is("--no-pytorch")) {
      pytorch = false;
    } else if (a.is("--out")) {
      out = a.value();
    } else {
      a.unknown();
    }
  }
  if (images < 1 || texts < 1 || warmup < 0) {
    throw std::invalid_argument("--images / --texts must be >= 1, --warmup >= 0");
  }
  const std::string tools = SAGE_CLIP_TOOLS_DIR;
  if (model.empty()) {
    std::cout << "model: seeded random ViT-B/32 (make_test_model.py, reused when up to date)\n"
              << std::flush;
    run_capture(quote(python) + " -B " + quote(tools + "/make_test_model.py") +
                " --preset vit-b-32 --seed 1 --checkpoints none --out " +
                quote(SAGE_CLIP_MODEL_DIR) + " >&2");
    model = std::string(SAGE_CLIP_MODEL_DIR) + "/vit-b-32-seed1/model.pt";
  }
  std::cout << "load average " << load_average() << "\n";

  LibTorchConfig cfg;
  cfg.model_path = model;
  cfg.crop_mode = crop_mode;
  cfg.intra_op_threads = threads;
  cfg.blas_threads = blas_threads;
  auto created = LibTorchEncoder::create(cfg);
  if (!created.ok()) throw std::runtime_error(created.error().message);
  LibTorchEncoder& enc = *created.value();
  std::cout << "model " << enc.model_id() << " (" << enc.info().grid_size << "x"
            << enc.info().grid_size << " patches, dim " << enc.dim() << "); " << enc.runtime_info()
            << "\n";

  const common::Image frame = synthetic_frame(640, 480);
  auto pre = ImagePreprocessor::create(enc.info().input_resolution);
  if (!pre.ok()) throw std::runtime_error(pre.error().message);
  std::vector<float> input(pre->output_size());
  const CropMode mode = enc.crop_mode();
  if (!pre->run(frame, mode, input).ok()) throw std::runtime_error("preprocessing failed");
  std::vector<int32_t> ids(enc.info().context_length, 0);
  const int32_t cat[] = {49406, 320, 1125, 539, 320, 2368, 49407};
  std::copy(std::begin(cat), std::end(cat), ids.begin());

  auto check = [](const auto& r) {
    if (!r.ok()) throw std::runtime_error(r.error().message);
  };
  std::cout << "C++: frame\n" << std::flush;
  const Timing c_frame = timed(images, warmup, [&] { check(enc.encode_image(frame, nullptr)); });
  std::cout << "C++: tensor\n" << std::flush;
  const Timing c_tensor = timed(images, warmup, [&] { check(enc.encode_image_tensor(input)); });
  const Timing c_pre = timed(images, warmup, [&] { check(pre->run(frame, mode, input)); });
  std::cout << "C++: text\n" << std::flush;
  const Timing c_text = timed(texts, warmup, [&] { check(enc.encode_tokens(ids)); });

  std::optional<nlohmann::json> py;
  if (pytorch) {
    std::cout << "PyTorch: " << python << " bench_torch.py\n" << std::flush;
    const std::string cmd = quote(python) + " -B " + quote(tools + "/bench_torch.py") + " " +
                            quote(model) + " --images " + std::to_string(images) + " --texts " +
                            std::to_string(texts) + " --warmup " + std::to_string(warmup) +
                            " --threads " + std::to_string(threads) + " --blas-threads " +
                            std::to_string(blas_threads) + " --crop-mode " + crop_mode;
    py = nlohmann::json::parse(run_capture(cmd));
    std::cout << "PyTorch: torch " << py->at("torch").get<std::string>() << ", threads "
              << py->at("threads").get<int>() << ", " << py->at("blas").get<std::string>() << "\n";
  }

  common::BenchReport report("clip");
  const std::string threads_note =
      "intra-op " + std::to_string(threads) + ", OpenBLAS " + std::to_string(blas_threads);
  auto add = [&](const std::string& name, double value, const std::string& unit,
                 common::Better better, const char* py_key, bool per_s, const std::string& note) {
    common::BenchResult r;
    r.name = name;
    r.value = value;
    r.unit = unit;
    r.better = better;
    if (py) {
      const Timing b = from_json(py->at(py_key));
      r.baseline_name = "pytorch";
      r.baseline_value = per_s ? b.per_s : b.p50_ms;
    }
    r.note = note;
    report.add(std::move(r));
  };
  using common::Better;
  add("image_frame_latency_p50", c_frame.p50_ms, "ms", Better::kLower, "frame", false,
      "640x480 rgb8 -> dense 7x7 + global, incl. preprocessing (" + crop_mode + "); " +
          threads_note);
  add("image_frame_throughput", c_frame.per_s, "images/s", Better::kHigher, "frame", true,
      "batch 1, mean ms " + fmt(c_frame.mean_ms));
  add("image_tensor_latency_p50", c_tensor.p50_ms, "ms", Better::kLower, "image", false,
      "preprocessed [3,224,224] input");
  add("image_tensor_throughput", c_tensor.per_s, "images/s", Better::kHigher, "image", true,
      "mean ms " + fmt(c_tensor.mean_ms));
  add("preprocess_latency_p50", c_pre.p50_ms, "ms", Better::kLower, "preprocess", false,
      "crop + antialiased bicubic + normalise; PyTorch: F.interpolate(antialias=True)");
  add("text_latency_p50", c_text.p50_ms, "ms", Better::kLower, "text", false,
      "77 token ids -> 512-D (encode_tokens; tokenizer not included)");
  add("text_throughput", c_text.per_s, "texts/s", Better::kHigher, "text", true,
      "mean ms " + fmt(c_text.mean_ms));
  std::cout << "\n";
  report.print_table(std::cout);
  if (!out.empty()) {
    report.write_json(out);
    std::cout << "wrote " << out << "\n";
  }
  return 0;
}

}  // namespace
}  // namespace sage::clip

int main(int argc, char** argv) {
  try {
    return sage::clip::run(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "sage-bench-clip: " << e.what() << "\n";
    return 1;
  }
}
