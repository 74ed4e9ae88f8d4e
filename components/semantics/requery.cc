#include "components/semantics/requery.h"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "components/common/bytes.h"

namespace sage::semantics {

using common::Error;

common::Result<SemanticMemory> load_saved_memory(const std::string& dir) {
  const std::string path = dir + "/memory.bin";
  if (!std::filesystem::exists(dir)) return Error{dir + ": no such directory"};
  if (!std::filesystem::exists(path)) {
    return Error{path +
                 " does not exist: not a saved mission, or one flown without semantics "
                 "(falcon saves only the map)"};
  }
  auto file = common::read_file(path);
  if (!file.ok()) return file.error();
  auto payload = common::unframe_file(*file, "SAGEMEM", 1);
  if (!payload.ok()) return Error{path + ": " + payload.error().message};
  auto memory = SemanticMemory::create(SemanticMemoryConfig{});
  if (!memory.ok()) return memory.error();
  common::ByteReader r(*payload);
  if (auto s = memory->load(r); !s.ok()) return Error{path + ": " + s.error().message};
  return memory;
}

const char* to_string(Normalization n) {
  switch (n) {
    case Normalization::kMissionRunningMax:
      return "the mission's running max";
    case Normalization::kBestInstance:
      return "the best stored instance";
    case Normalization::kNone:
      return "nothing (no positive reference)";
  }
  return "?";
}

common::Result<Requery> rank_instances(const SemanticMemory& memory,
                                       const clip::TextEmbedding& query) {
  if (query.embedding.empty()) return Error{"the embedding of '" + query.text + "' is empty"};
  for (float x : query.embedding) {
    if (!std::isfinite(x)) return Error{"the embedding of '" + query.text + "' is not finite"};
  }
  if (memory.model_id().empty()) return Error{"the saved memory holds no model (nothing stored)"};
  if (query.model_id != memory.model_id()) {
    return Error{"the map's instances were embedded by model '" + memory.model_id() +
                 "', the query by '" + query.model_id +
                 "': embeddings of different models are not comparable (ask a CLIP server "
                 "running the mission's model)"};
  }
  if (query.embedding.size() != memory.dim()) {
    return Error{"the query has " + std::to_string(query.embedding.size()) +
                 " values, the map's instances " + std::to_string(memory.dim())};
  }
  std::vector<float> q = query.embedding;
  if (!clip::l2_normalize(q)) return Error{"the embedding of '" + query.text + "' is zero"};

  Requery out;
  out.text = query.text;
  out.ranked.reserve(memory.instances().size());
  for (const ObjectInstance& inst : memory.instances()) {
    out.ranked.push_back({&inst, clip::dot(inst.embedding, q), 0.0f});
  }
  std::stable_sort(out.ranked.begin(), out.ranked.end(), [](const auto& a, const auto& b) {
    return a.similarity > b.similarity;  // stable: ties keep the ascending ids
  });
  const auto flown = memory.query_index(query.text);
  if (flown && memory.has_running_max(*flown) && memory.running_max(*flown) > 0.0f) {
    out.normalization = Normalization::kMissionRunningMax;
    out.reference = memory.running_max(*flown);
  } else if (!out.ranked.empty() && out.ranked.front().similarity > 0.0f) {
    out.normalization = Normalization::kBestInstance;
    out.reference = out.ranked.front().similarity;
  }
  if (out.normalization != Normalization::kNone) {
    for (auto& r : out.ranked) {
      r.normalized_similarity = std::clamp(r.similarity / out.reference, -1.0f, 1.0f);
    }
  }
  return out;
}

}  // namespace sage::semantics
