// FTU's candidate sampling (ftu-reference.md steps 1-3), core, no DDS; randomness injected.
//   candidate 0: the current pose (rotate in place);
//   then, until `candidates` valid ones (or max_rejections rejections, or nothing left):
//   with probability object_probability a random unfinished object's centre, else a random
//   frontier sample (frontier only when there are no objects, object only when there are no
//   frontiers); without replacement; clamped to the sampling box; rejected at random with
//   probability = the pose-history masked share at its position.
// Frontier samples are our frontier clusters' viewpoints (a documented substitution for
// FTU's frontier block centres: free and reachable, where the cluster is seen from).
#pragma once

#include <cstdint>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "components/common/config_fwd.h"

namespace sage::ftu {

struct SamplerConfig {
  int candidates = 20;  // valid samples besides the current pose
  int max_rejections = 100;
  double object_probability = 0.5;
};
void declare_config(SamplerConfig& c, common::ConfigDeclarer& d);

enum class CandidateKind : uint8_t { kCurrent, kFrontier, kObject };

struct Candidate {
  CandidateKind kind = CandidateKind::kCurrent;
  uint64_t id = 0;  // frontier id / object id
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
};

// A portable uniform [0, 1) source over std::mt19937_64 (whose output the standard fixes;
// std's distributions are not): the same seed gives the same candidates everywhere.
class UnitRandom {
 public:
  explicit UnitRandom(uint64_t seed) : engine_(seed) {}
  double next() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  size_t index(size_t n) {
    return std::min(n - 1, static_cast<size_t>(next() * static_cast<double>(n)));
  }

 private:
  std::mt19937_64 engine_;
};

// `masked_share(p)`: the pose-history rejection probability at p (0 = never rejected).
template <class MaskedShare>
std::vector<Candidate> sample_candidates(const Eigen::Vector3d& current_m,
                                         std::vector<Candidate> frontiers,
                                         std::vector<Candidate> objects,
                                         const Eigen::Vector3d& box_min_m,
                                         const Eigen::Vector3d& box_max_m,
                                         const MaskedShare& masked_share, const SamplerConfig& c,
                                         UnitRandom& rng) {
  std::vector<Candidate> out{{CandidateKind::kCurrent, 0, current_m}};
  int rejections = 0;
  while (static_cast<int>(out.size()) - 1 < c.candidates && rejections < c.max_rejections &&
         !(frontiers.empty() && objects.empty())) {
    const bool object =
        !objects.empty() && (frontiers.empty() || rng.next() < c.object_probability);
    auto& pool = object ? objects : frontiers;
    const size_t i = rng.index(pool.size());
    Candidate cand = pool[i];
    pool.erase(pool.begin() + static_cast<std::ptrdiff_t>(i));
    cand.position_m = cand.position_m.cwiseMax(box_min_m).cwiseMin(box_max_m);
    if (rng.next() < masked_share(cand.position_m)) {
      ++rejections;
      continue;
    }
    out.push_back(cand);
  }
  return out;
}

}  // namespace sage::ftu
