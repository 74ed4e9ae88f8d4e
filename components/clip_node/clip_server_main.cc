// sage-clip-server: CLIP patch and text embeddings for the explorer (see clip_node.h).
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "components/clip_node/clip_node.h"
#include "components/transport/node_main.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-clip-server [options]
Encodes colour frames into 7x7 grids of CLIP patch embeddings (rt/sage/clip/patches, stamped
with the source frame) and text queries into query embeddings (rt/sage/clip/query ->
rt/sage/clip/query_embedding); reports health on rt/sage/clip/health.
  --config FILE        ClipServerConfig YAML (unknown keys are errors); see --print-config
  --section S          YAML section holding the config (default: the whole file)
  --print-config       print the configuration with units and exit
  --backend B          libtorch (real CLIP, TorchScript model) | oracle (SIMULATED perception
                       from the simulator's instance images; for simulation only)
  --model FILE.pt      TorchScript model made by tools/clip/convert_openai.py (libtorch)
  --vocab FILE         CLIP BPE vocabulary bpe_simple_vocab_16e6.txt.gz (libtorch; default
                       $SAGE_CLIP_VOCAB)
  --device D           cpu | cuda (libtorch; cuda needs a CUDA build of LibTorch)
  --input I            raw (rt/sage/camera/color) | compressed (.../color/compressed, JPEG/PNG)
  --rate-hz R          target encode rate from frame stamps (default 2, the paper's flights;
                       0 = every candidate frame)
  --every-n N          only every Nth frame is a candidate (default 1)
  --oracle-profile P   oracle levels: default | pessimistic (docs/clip.md, "Oracle profiles");
                       replaces the config's oracle section
  --lockstep           take part in the simulator's lockstep protocol
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
A missing or corrupt model or vocabulary is an error at start-up (exit code 2).
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  clip::ClipNodeOptions o;
  transport::ConfigFlags<clip::ClipServerConfig> config;
  std::optional<std::string> backend, model, vocab, device, input, oracle_profile;
  std::optional<double> rate_hz;
  std::optional<uint32_t> every_n;
  return transport::node_main(
      argc, argv, {"sage-clip-server", kHelp},
      [&](common::ArgCursor& a) {
        if (a.is("--backend")) {
          backend = a.value();
        } else if (a.is("--model")) {
          model = a.value();
        } else if (a.is("--vocab")) {
          vocab = a.value();
        } else if (a.is("--device")) {
          device = a.value();
        } else if (a.is("--input")) {
          input = a.value();
        } else if (a.is("--rate-hz")) {
          rate_hz = std::stod(a.value());
        } else if (a.is("--every-n")) {
          every_n = static_cast<uint32_t>(std::stoul(a.value()));
        } else if (a.is("--oracle-profile")) {
          oracle_profile = a.value();
        } else if (a.is("--lockstep")) {
          o.lockstep = true;
        } else {
          return config.parse(a);
        }
        return true;
      },
      [&](const transport::DomainOptions& dds) {
        o.config = config.load(o.config);
        // Flags override the file; the result is validated as a whole.
        if (backend) o.config.backend = *backend;
        if (model) o.config.libtorch.model_path = *model;
        if (vocab) o.config.vocab_path = *vocab;
        if (o.config.vocab_path.empty()) {
          if (const char* env = std::getenv("SAGE_CLIP_VOCAB")) o.config.vocab_path = env;
        }
        if (device) o.config.libtorch.device = *device;
        if (input) o.config.input = *input;
        if (rate_hz) o.config.frames.rate_hz = *rate_hz;
        if (every_n) o.config.frames.every_n_frames = *every_n;
        if (oracle_profile) {
          auto prof = sim::oracle::oracle_profile(*oracle_profile);
          if (!prof.ok()) throw std::invalid_argument(prof.error().message);
          o.config.oracle = *prof;
        }
        if (auto s = common::validate(o.config); !s.ok()) {
          throw std::invalid_argument(s.error().message);
        }
        if (config.print(o.config)) return transport::kExitOk;
        return clip::run_clip_node(o, dds);
      });
}
