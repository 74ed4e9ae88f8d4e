// sage-clip: CLIP utilities on the command line (tokenize; embed a text with a model).
#include <iostream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "components/clip/tokenizer.h"
#include "components/clip_node/server_config.h"
#include "components/common/args.h"
#include "components/common/log.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-clip <command> [options]
  tokenize TEXT [--vocab FILE] [--truncate]
        print the 77 CLIP token ids of TEXT as JSON ([49406, ..., 49407, 0, ...]);
        too long a text is an error unless --truncate (keeps 75 tokens, EOT last)
  embed TEXT --model FILE.pt [--vocab FILE] [--backend libtorch|oracle]
        print the L2-normalised text embedding as JSON {"model_id", "text", "embedding"}
Vocabulary: --vocab, else $SAGE_CLIP_VOCAB (bpe_simple_vocab_16e6.txt.gz; docs/clip.md).
)";
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  std::vector<std::string> args(argv + 1, argv + argc);
  auto log = common::logger("sage-clip");
  try {
    if (args.empty() || args[0] == "--help" || args[0] == "-h") {
      std::cout << kHelp;
      return args.empty() ? 1 : 0;
    }
    const std::string command = args[0];
    std::vector<std::string> rest(args.begin() + 1, args.end());
    std::string text, vocab, model, backend = "libtorch";
    bool text_set = false, truncate = false;
    if (const char* env = std::getenv("SAGE_CLIP_VOCAB")) vocab = env;
    for (common::ArgCursor a(rest); a.next();) {
      if (a.is_help()) {
        std::cout << kHelp;
        return 0;
      } else if (a.is("--vocab")) {
        vocab = a.value();
      } else if (a.is("--model")) {
        model = a.value();
      } else if (a.is("--backend")) {
        backend = a.value();
      } else if (a.is("--truncate")) {
        truncate = true;
      } else if (!a.current().starts_with("--") && !text_set) {
        text = a.current();
        text_set = true;
      } else {
        a.unknown();
      }
    }
    if (!text_set) throw std::invalid_argument(command + ": TEXT is required (see --help)");
    if (command == "tokenize") {
      if (vocab.empty()) throw std::invalid_argument("tokenize: --vocab FILE (or SAGE_CLIP_VOCAB) is required");
      auto tok = clip::BpeTokenizer::load(vocab);
      if (!tok.ok()) throw std::runtime_error(tok.error().message);
      auto ids = tok->tokenize(text, truncate ? clip::TruncateMode::kTruncate
                                              : clip::TruncateMode::kError);
      if (!ids.ok()) throw std::runtime_error(ids.error().message);
      std::cout << nlohmann::json(std::vector<int32_t>(ids->begin(), ids->end())).dump() << "\n";
      return 0;
    }
    if (command == "embed") {
      clip::ClipServerConfig c;
      c.backend = backend;
      c.vocab_path = vocab;
      c.libtorch.model_path = model;
      auto enc = clip::make_encoder(c);
      if (!enc.ok()) throw std::runtime_error(enc.error().message);
      auto e = (*enc)->encode_text(text);
      if (!e.ok()) throw std::runtime_error(e.error().message);
      nlohmann::json j;
      j["model_id"] = e->model_id;
      j["text"] = e->text;
      j["embedding"] = e->embedding;
      std::cout << j.dump() << "\n";
      return 0;
    }
    throw std::invalid_argument("unknown command '" + command + "' (tokenize | embed)");
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 2;
  }
}
