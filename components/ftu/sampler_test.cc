#include "components/ftu/sampler.h"

#include <set>

#include <gtest/gtest.h>

namespace sage::ftu {
namespace {

std::vector<Candidate> pool(CandidateKind kind, int n, double x0) {
  std::vector<Candidate> out;
  for (int i = 0; i < n; ++i) out.push_back({kind, static_cast<uint64_t>(i + 1), {x0 + i, 0, 1}});
  return out;
}
const Eigen::Vector3d kLo(-100, -100, 0), kHi(100, 100, 3);
auto never = [](const Eigen::Vector3d&) { return 0.0; };

TEST(FtuSampler, TheCurrentPoseFirstThenTwentyWithoutReplacement) {
  UnitRandom rng(7);
  const auto c = sample_candidates({1, 2, 1}, pool(CandidateKind::kFrontier, 30, 0),
                                   pool(CandidateKind::kObject, 30, 50), kLo, kHi, never,
                                   SamplerConfig{}, rng);
  ASSERT_EQ(c.size(), 21u);
  EXPECT_EQ(c[0].kind, CandidateKind::kCurrent);
  EXPECT_EQ(c[0].position_m, Eigen::Vector3d(1, 2, 1));
  std::set<std::pair<int, uint64_t>> seen;
  for (size_t i = 1; i < c.size(); ++i) {
    EXPECT_NE(c[i].kind, CandidateKind::kCurrent);
    EXPECT_TRUE(seen.insert({static_cast<int>(c[i].kind), c[i].id}).second) << "drawn twice";
  }
}

TEST(FtuSampler, SeededAndHalfObjectsWhenBothExist) {
  auto draw = [](uint64_t seed) {
    UnitRandom rng(seed);
    return sample_candidates({0, 0, 1}, pool(CandidateKind::kFrontier, 40, 0),
                             pool(CandidateKind::kObject, 40, 50), kLo, kHi, never, SamplerConfig{},
                             rng);
  };
  auto ids = [](const std::vector<Candidate>& v) {
    std::vector<std::pair<int, uint64_t>> out;
    for (const auto& c : v) out.push_back({static_cast<int>(c.kind), c.id});
    return out;
  };
  EXPECT_EQ(ids(draw(3)), ids(draw(3)));
  EXPECT_NE(ids(draw(3)), ids(draw(4)));
  int objects = 0, total = 0;
  for (uint64_t s = 0; s < 200; ++s) {
    for (const auto& c : draw(s)) {
      if (c.kind == CandidateKind::kCurrent) continue;
      ++total;
      objects += c.kind == CandidateKind::kObject;
    }
  }
  EXPECT_NEAR(static_cast<double>(objects) / total, 0.5, 0.03);
}

TEST(FtuSampler, OnePoolAloneAndRunningOut) {
  UnitRandom rng(1);
  auto f = sample_candidates({0, 0, 1}, pool(CandidateKind::kFrontier, 5, 0), {}, kLo, kHi, never,
                             SamplerConfig{}, rng);
  ASSERT_EQ(f.size(), 6u);  // all five, then nothing left
  for (size_t i = 1; i < f.size(); ++i) EXPECT_EQ(f[i].kind, CandidateKind::kFrontier);
  auto o = sample_candidates({0, 0, 1}, {}, pool(CandidateKind::kObject, 3, 0), kLo, kHi, never,
                             SamplerConfig{}, rng);
  ASSERT_EQ(o.size(), 4u);
  for (size_t i = 1; i < o.size(); ++i) EXPECT_EQ(o[i].kind, CandidateKind::kObject);
  EXPECT_EQ(sample_candidates({0, 0, 1}, {}, {}, kLo, kHi, never, SamplerConfig{}, rng).size(), 1u);
}

TEST(FtuSampler, ClampedToTheBoxAndRejectedByThePoseHistory) {
  UnitRandom rng(2);
  std::vector<Candidate> far{{CandidateKind::kObject, 9, {500, -500, 7}}};
  auto c = sample_candidates({0, 0, 1}, {}, far, kLo, kHi, never, SamplerConfig{}, rng);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[1].position_m, Eigen::Vector3d(100, -100, 3));
  // Everything masked: every sample rejected, until the pool is empty.
  auto all = [](const Eigen::Vector3d&) { return 1.0; };
  EXPECT_EQ(sample_candidates({0, 0, 1}, pool(CandidateKind::kFrontier, 50, 0), {}, kLo, kHi, all,
                              SamplerConfig{}, rng)
                .size(),
            1u);
  // Half masked: about half rejected (the pool is larger than what is drawn).
  auto half = [](const Eigen::Vector3d&) { return 0.5; };
  int kept = 0;
  SamplerConfig one;
  one.candidates = 1000;
  one.max_rejections = 100000;
  for (uint64_t s = 0; s < 20; ++s) {
    UnitRandom r(s);
    kept += static_cast<int>(sample_candidates({0, 0, 1}, pool(CandidateKind::kFrontier, 100, 0),
                                               {}, kLo, kHi, half, one, r)
                                 .size()) -
            1;
  }
  EXPECT_NEAR(kept / 2000.0, 0.5, 0.05);
}

}  // namespace
}  // namespace sage::ftu
