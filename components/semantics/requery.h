// Re-querying a saved map offline (docs/missions.md, "Asking a saved map"): the semantic
// memory an explorer saved (DIR/memory.bin, Explorer::save) ranked for a text it was not
// flown for, without flying. Core, no DDS: the text embedding comes from the caller (the CLI
// asks a CLIP server for it over DDS).
//
//   Result<SemanticMemory> mem = load_saved_memory("/data/flight1");
//   Result<Requery> r = rank_instances(*mem, embedding_of_tv);   // r->ranked[0]: the best
//
// Ranking: each stored instance's raw similarity <e_i, q> (its fused, L2-normalised CLIP
// embedding against the query's), highest first, ties by id. The normalised value follows the
// mission's own rule when it can: for a query the mission flew with (same text) it is
// clamp(raw / that query's running max, -1, 1), the number the mission's costs read. A new
// query has no running max (no patch was compared with it in flight), so it is normalised by
// the best stored instance instead (the first of the ranking is 1 by construction; compare raw
// values across queries to tell a query with a match from one without).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "components/clip/encoder.h"
#include "components/common/result.h"
#include "components/semantics/semantic_memory.h"

namespace sage::semantics {

// DIR/memory.bin (framed "SAGEMEM" v1) into a memory of the default configuration. Errors
// name the file: missing (a map-only mission saves no memory), foreign, truncated, corrupt.
common::Result<SemanticMemory> load_saved_memory(const std::string& dir);

struct RankedInstance {
  const ObjectInstance* instance = nullptr;  // into the memory ranked (valid while it lives)
  float similarity = 0.0f;                   // <e_i, q>
  float normalized_similarity = 0.0f;        // see the header comment
};

enum class Normalization {
  kMissionRunningMax,  // the mission flew this query: its running max
  kBestInstance,       // a new query: the best stored instance's raw similarity
  kNone,               // no positive reference (every value 0)
};
const char* to_string(Normalization n);

struct Requery {
  std::string text;
  Normalization normalization = Normalization::kNone;
  float reference = 0.0f;  // the divisor (running max or best raw similarity)
  std::vector<RankedInstance> ranked;
};

// Errors: an empty or non-finite embedding, a memory without instances' model (nothing
// stored), a model id or dimension other than the memory's (embeddings of different models
// are never compared).
common::Result<Requery> rank_instances(const SemanticMemory& memory,
                                       const clip::TextEmbedding& query);

}  // namespace sage::semantics
