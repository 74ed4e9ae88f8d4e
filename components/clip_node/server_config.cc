#include "components/clip_node/server_config.h"

#include <utility>

#include "components/clip/tokenizer.h"
#ifdef SAGE_HAVE_ORACLE
#include "components/common/config.h"
#include "sim/scene/categories.h"
#endif

namespace sage::clip {

void declare_config(ClipServerConfig& c, common::ConfigDeclarer& d) {
  d.name("ClipServerConfig");
  d.field("backend", c.backend).one_of({"libtorch", "oracle"});
  d.field("input", c.input).one_of({"raw", "compressed"});
  d.field("vocab_path", c.vocab_path, "path");
  d.field("health_rate_hz", c.health_rate_hz, "Hz").in_range(0.1, 100.0);
  d.nested("frames", c.frames);
  d.nested("libtorch", c.libtorch);
#ifdef SAGE_HAVE_ORACLE
  d.nested("oracle", c.oracle);
#endif
  d.field("oracle_camera_offset_m", c.oracle_camera_offset_m, "m");
}

common::Result<std::unique_ptr<Encoder>> make_encoder(const ClipServerConfig& config) {
  using common::Error;
  if (config.backend == "oracle") {
#ifdef SAGE_HAVE_ORACLE
    auto o = sim::oracle::OracleEncoder::create(config.oracle, sim::CategoryTable::default_table());
    if (!o.ok()) return Error{"oracle encoder: " + o.error().message};
    return std::unique_ptr<Encoder>(std::move(o.value()));
#else
    return Error{"the oracle backend needs the simulator (built with SAGE_BUILD_SIM=OFF)"};
#endif
  }
  if (config.backend != "libtorch") return Error{"unknown backend '" + config.backend + "'"};
  if (config.vocab_path.empty()) {
    return Error{
        "the libtorch backend needs the CLIP BPE vocabulary: set vocab_path (or --vocab) to "
        "bpe_simple_vocab_16e6.txt.gz (docs/clip.md says where to get it)"};
  }
  auto tok = BpeTokenizer::load(config.vocab_path);
  if (!tok.ok()) return Error{"tokenizer: " + tok.error().message};
  auto shared = std::make_shared<BpeTokenizer>(std::move(tok.value()));
  LibTorchConfig lc = config.libtorch;
  auto enc = LibTorchEncoder::create(
      lc, [shared](std::string_view text) { return shared->tokenize(text, TruncateMode::kError); });
  if (!enc.ok()) return Error{"libtorch encoder: " + enc.error().message};
  return std::unique_ptr<Encoder>(std::move(enc.value()));
}

}  // namespace sage::clip
