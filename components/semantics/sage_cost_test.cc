// SAGE cost (paper §3.5) and the Semantics ablation: the equations at hand-picked points and
// over their stated ranges, the policies against a fake SemanticField, orders from the real
// ATSP / SOP solvers (checked against brute force), and one cycle of the ExplorationManager.
#include "components/semantics/sage_cost.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "components/common/clock.h"
#include "components/planning/atsp_solver.h"
#include "components/planning/exploration_manager.h"
#include "components/planning/testing/hand_built_maps.h"
#include "components/planning/sop_solver.h"

namespace sage::semantics {
namespace {

using Eigen::Vector3d;
using planning::CostMatrix;
using planning::CoverageNode;
using planning::ExtraViewpoint;
using planning::LocalNode;
using planning::PolicyContext;

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---- equations ------------------------------------------------------------------------------

TEST(SageEquations, HandPickedValues) {
  EXPECT_DOUBLE_EQ(u_frontier(0.0, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(u_frontier(1.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(u_frontier(0.5, 0.2), 2.1 / 4.5);
  EXPECT_DOUBLE_EQ(u_frontier(-1.0, 0.0), -4.0 / 4.5);

  EXPECT_DOUBLE_EQ(m_sop(0.0, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(m_sop(0.5, 0.5), 0.5);               // U = 2.25 / 4.5
  EXPECT_DOUBLE_EQ(m_sop(0.0, 1.0), 1.0 - 0.5 / 4.5);   // confidence alone: 0.889
  EXPECT_DOUBLE_EQ(m_sop(-1.0, 0.0), 1.0 + 4.0 / 4.5);  // 1.888.., the paper's 1.89
  EXPECT_DOUBLE_EQ(m_sop(-1.0, 1.0), 1.0 + 3.5 / 4.5);
  EXPECT_DOUBLE_EQ(m_sop(0.775, 1.0), 0.2);  // U = 0.8 exactly: 1 - U = 0.2 (the floor's edge)
  EXPECT_DOUBLE_EQ(m_sop(0.7, 0.0), 1.0 - 2.8 / 4.5);  // 0.378, above the floor
  EXPECT_DOUBLE_EQ(m_sop(0.9, 1.0), 0.2);              // 1 - U = 0.089 -> floored
  EXPECT_DOUBLE_EQ(m_sop(1.0, 1.0), 0.2);              // 1 - U = 0 -> floored

  EXPECT_EQ(m_tsp(1.0), 0.2);  // exactly the stated bound
  EXPECT_DOUBLE_EQ(m_tsp(0.75), 0.6);
  EXPECT_DOUBLE_EQ(m_tsp(0.5), 1.0);
  EXPECT_DOUBLE_EQ(m_tsp(0.0), 1.0 + 5.0 / 9.0);  // e_R = 0: unknown zones, no object near
  EXPECT_DOUBLE_EQ(m_tsp(-0.25), 2.25);           // 1 + 5 * 0.5^2
  EXPECT_DOUBLE_EQ(m_tsp(-1.0), 6.0);
  EXPECT_NEAR(m_tsp(0.0), 1.5556, 1e-4);
}

TEST(SageEquations, PaperRangesOnADenseGrid) {
  double sop_lo = kInf, sop_hi = -kInf, tsp_lo = kInf, tsp_hi = -kInf;
  constexpr int kS = 2000, kC = 400;
  for (int i = 0; i <= kS; ++i) {
    const double s = -1.0 + 2.0 * i / kS;
    const double t = m_tsp(s);
    tsp_lo = std::min(tsp_lo, t);
    tsp_hi = std::max(tsp_hi, t);
    for (int k = 0; k <= kC; ++k) {
      const double m = m_sop(s, static_cast<double>(k) / kC);
      sop_lo = std::min(sop_lo, m);
      sop_hi = std::max(sop_hi, m);
    }
  }
  EXPECT_DOUBLE_EQ(sop_lo, kMsopMin);
  EXPECT_DOUBLE_EQ(sop_hi, kMsopMax);
  EXPECT_NEAR(sop_hi, 1.89, 0.005);  // the paper's rounded bound
  EXPECT_DOUBLE_EQ(tsp_lo, kMtspMin);
  EXPECT_DOUBLE_EQ(tsp_hi, kMtspMax);
  // The corners.
  EXPECT_DOUBLE_EQ(m_sop(-1.0, 0.0), kMsopMax);
  EXPECT_DOUBLE_EQ(m_sop(1.0, 0.0), 0.2);
  EXPECT_DOUBLE_EQ(m_sop(1.0, 1.0), kMsopMin);
  EXPECT_DOUBLE_EQ(m_sop(-1.0, 1.0), 1.0 + 3.5 / 4.5);
  EXPECT_DOUBLE_EQ(m_tsp(-1.0), kMtspMax);
  EXPECT_DOUBLE_EQ(m_tsp(1.0), kMtspMin);
}

TEST(SageEquations, MonotoneAndContinuous) {
  constexpr int kS = 4000;
  for (int i = 0; i < kS; ++i) {
    const double s0 = -1.0 + 2.0 * i / kS, s1 = -1.0 + 2.0 * (i + 1) / kS;
    EXPECT_LE(m_tsp(s1), m_tsp(s0)) << s0;
    for (double c : {0.0, 0.3, 1.0}) EXPECT_LE(m_sop(s1, c), m_sop(s0, c)) << s0 << " " << c;
    EXPECT_LE(m_sop(s0, 1.0), m_sop(s0, 0.0)) << s0;  // confidence never raises the cost
  }
  // Continuity at the 0.5 breakpoint (both pieces are 1 there); piecewise steps of 1e-9
  // move the value by O(1e-9).
  for (double eps : {1e-3, 1e-6, 1e-9}) {
    EXPECT_NEAR(m_tsp(0.5 + eps), 1.0, 2.0 * eps);
    EXPECT_NEAR(m_tsp(0.5 - eps), 1.0, 2.0 * eps);
  }
  // The floor of m_sop is continuous too.
  EXPECT_NEAR(m_sop(0.775 + 1e-9, 1.0), 0.2, 1e-12);
  EXPECT_NEAR(m_sop(0.775 - 1e-9, 1.0), 0.2, 1e-8);
}

TEST(SageEquations, BadInputIsSanitised) {
  // NaN = no semantic cue = what the zero embedding gives (similarity 0, confidence 0).
  EXPECT_DOUBLE_EQ(m_tsp(kNan), m_tsp(0.0));
  EXPECT_DOUBLE_EQ(m_sop(kNan, kNan), 1.0);
  EXPECT_DOUBLE_EQ(m_sop(kNan, 1.0), m_sop(0.0, 1.0));
  EXPECT_DOUBLE_EQ(m_sop(1.0, kNan), m_sop(1.0, 0.0));
  EXPECT_DOUBLE_EQ(u_frontier(kNan, kNan), 0.0);
  // Out of range: clamped (normalised similarities can exceed 1). Unclamped, m_tsp(1.3)
  // would be -0.04 and m_sop(-3, 0) 3.67.
  EXPECT_DOUBLE_EQ(m_tsp(1.3), 0.2);
  EXPECT_DOUBLE_EQ(m_tsp(kInf), 0.2);
  EXPECT_DOUBLE_EQ(m_tsp(-kInf), 6.0);
  EXPECT_DOUBLE_EQ(m_sop(-3.0, 0.0), kMsopMax);
  EXPECT_DOUBLE_EQ(m_sop(5.0, 0.0), 0.2);
  EXPECT_DOUBLE_EQ(m_sop(0.0, 7.0), m_sop(0.0, 1.0));
  EXPECT_DOUBLE_EQ(m_sop(0.0, -1.0), 1.0);
  EXPECT_DOUBLE_EQ(sanitize_similarity(-kInf), -1.0);
  EXPECT_DOUBLE_EQ(sanitize_confidence(kInf), 1.0);
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  for (int i = 0; i < 2000; ++i) {
    const double s = i % 7 == 0 ? kNan : u(rng), c = i % 5 == 0 ? kNan : u(rng);
    const double a = m_sop(s, c), b = m_tsp(s);
    EXPECT_TRUE(std::isfinite(a) && a >= kMsopMin && a <= kMsopMax) << s << " " << c;
    EXPECT_TRUE(std::isfinite(b) && b >= kMtspMin && b <= kMtspMax) << s;
  }
}

// ---- a fake field ---------------------------------------------------------------------------

class FakeField final : public SemanticField {
 public:
  // When set, on_cycle_begin() fills zones / frontiers from it: free zones and frontiers get
  // s_at(active centre / mean), confidence 1; unknown zones nullopt (e_R = 0).
  std::function<double(const Vector3d&)> s_at;
  std::optional<double> unknown_zone_s;  // with s_at: what it (wrongly) says of unknown zones
  std::map<planning::ZoneId, double> zones;
  std::map<planning::FrontierId, FrontierSemantics> frontiers;
  std::vector<ExtraViewpoint> objects;
  std::map<uint64_t, double> object_s;
  std::vector<std::string> calls;
  mutable int lookups_before_begin = 0;
  int object_viewpoint_calls = 0;

  void on_cycle_begin(const PolicyContext& ctx) override {
    calls.push_back("begin");
    begun_ = true;
    if (!s_at) return;
    zones.clear();
    frontiers.clear();
    if (ctx.decomposition != nullptr) {
      for (const auto& cell : ctx.decomposition->cells()) {
        for (const auto& z : cell.zones) {
          if (z.kind == planning::ZoneKind::kFree) {
            zones[z.id] = s_at(z.active ? z.active_centre_m : z.centre_m);
          } else if (unknown_zone_s) {
            zones[z.id] = *unknown_zone_s;
          }
        }
      }
    }
    if (ctx.frontiers != nullptr) {
      for (const planning::Frontier* f : ctx.frontiers->frontiers()) {
        frontiers[f->id] = {s_at(f->mean_m), 1.0};
      }
    }
  }
  void on_sop_done() override { calls.push_back("sop_done"); }
  std::optional<double> region_similarity(planning::ZoneId zone) const override {
    if (!begun_) ++lookups_before_begin;
    auto it = zones.find(zone);
    if (it == zones.end()) return std::nullopt;
    return it->second;
  }
  FrontierSemantics frontier_semantics(planning::FrontierId id) const override {
    if (!begun_) ++lookups_before_begin;
    auto it = frontiers.find(id);
    return it == frontiers.end() ? FrontierSemantics{} : it->second;
  }
  std::vector<ExtraViewpoint> object_viewpoints(const PolicyContext&) override {
    ++object_viewpoint_calls;
    return objects;
  }
  std::optional<double> object_similarity(uint64_t tag) const override {
    auto it = object_s.find(tag);
    if (it == object_s.end()) return std::nullopt;
    return it->second;
  }

 private:
  bool begun_ = false;
};

CoverageNode robot_node(double x = 0.0) {
  return {CoverageNode::Kind::kRobot, 0, Vector3d(x, 0, 1)};
}
CoverageNode free_zone(planning::ZoneId id, double x = 0.0) {
  return {CoverageNode::Kind::kFreeZone, id, Vector3d(x, 0, 1)};
}
CoverageNode unknown_zone(planning::ZoneId id, double x = 0.0) {
  return {CoverageNode::Kind::kUnknownZone, id, Vector3d(x, 0, 1)};
}
LocalNode local_node(LocalNode::Kind kind, double x = 0.0, planning::FrontierId f = -1,
                     int extra = -1, planning::ZoneId zone = 0) {
  return {kind, f, extra, zone, Vector3d(x, 0, 1), 0.0};
}

// ---- SagePolicy ----------------------------------------------------------------------------

TEST(SagePolicy, NullFieldIsAnError) {
  auto p = SagePolicy::create(nullptr);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.error().message.find("no semantic field"), std::string::npos);
}

TEST(SagePolicy, BeginCycleComputesThenResetsTheCacheOnce) {
  auto field = std::make_shared<FakeField>();
  auto p = SagePolicy::create(field).value();
  EXPECT_EQ(p->name(), "sage");
  p->begin_cycle(PolicyContext{});
  EXPECT_EQ(field->calls, (std::vector<std::string>{"begin", "sop_done"}));
  field->objects = {{Vector3d(1, 2, 3), 0.5, 42}};
  const auto ex = p->extra_viewpoints(PolicyContext{});
  ASSERT_EQ(ex.size(), 1u);
  EXPECT_EQ(ex[0].tag, 42u);
  EXPECT_EQ(ex[0].position_m, Vector3d(1, 2, 3));
}

TEST(SagePolicy, CoverageCostsScaleByTheDestinationZone) {
  auto field = std::make_shared<FakeField>();
  field->zones = {{10, 1.0}, {20, 0.75}, {30, -1.0}, {40, 0.5}, {50, 0.9}};
  auto p = SagePolicy::create(field).value();
  p->begin_cycle(PolicyContext{});
  const double g = 7.0;
  EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), free_zone(10), g), g * 0.2);
  EXPECT_DOUBLE_EQ(p->coverage_cost(free_zone(30), free_zone(20), g), g * 0.6);
  EXPECT_DOUBLE_EQ(p->coverage_cost(free_zone(10), free_zone(30), g), g * 6.0);
  EXPECT_DOUBLE_EQ(p->coverage_cost(free_zone(10), free_zone(40), g), g);
  // Unknown id in the field: e_R = 0.
  EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), free_zone(99), g), g * (1.0 + 5.0 / 9.0));
  // Unknown zones have e_R = 0 whatever the field says about their id.
  EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), unknown_zone(50), g), g * (1.0 + 5.0 / 9.0));
  // The robot as a destination (never asked by the open path): unscaled.
  EXPECT_DOUBLE_EQ(p->coverage_cost(free_zone(10), robot_node(), g), g);
  // Destination-based: the origin does not matter.
  EXPECT_DOUBLE_EQ(p->coverage_cost(free_zone(30), free_zone(10), g),
                   p->coverage_cost(robot_node(), free_zone(10), g));
}

TEST(SagePolicy, LocalCostsScaleFrontiersOnly) {
  auto field = std::make_shared<FakeField>();
  field->frontiers = {{1, {1.0, 1.0}}, {2, {-1.0, 0.0}}, {3, {0.5, 0.5}}};
  field->zones = {{10, 1.0}};
  auto p =
      SagePolicy::create(field, paper_faithful(SagePolicyConfig{})).value();  // the paper: unscaled
  p->begin_cycle(PolicyContext{});
  const double g = 3.0;
  const auto robot = local_node(LocalNode::Kind::kRobot);
  EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kFrontier, 0, 1), g), 0.6);
  EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kFrontier, 0, 2), g),
                   g * kMsopMax);
  EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kFrontier, 0, 3), g), 1.5);
  // No semantics for the frontier: m_sop = 1.
  EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kFrontier, 0, 77), g), g);
  // Object-frontier viewpoints are not scaled (already similarity-gated), even in a zone of
  // high similarity; neither are coverage nodes and the free end.
  field->objects = {{Vector3d(1, 0, 1), 0.0, 5}};
  (void)p->extra_viewpoints(PolicyContext{});
  EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kExtra, 0, -1, 0, 10), g), g);
  EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kCoverage, 0, -1, -1, 10), g),
                   g);
  EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kEnd), 0.0), 0.0);
  EXPECT_DOUBLE_EQ(p->local_factor(local_node(LocalNode::Kind::kExtra, 0, -1, 0, 10)), 1.0);
}

TEST(SagePolicy, CostsAreAsymmetric) {
  auto field = std::make_shared<FakeField>();
  field->zones = {{10, 1.0}, {20, 0.0}};
  field->frontiers = {{1, {0.9, 1.0}}, {2, {-0.2, 0.0}}};
  auto p = SagePolicy::create(field).value();
  p->begin_cycle(PolicyContext{});
  const double g = 4.0;  // symmetric geometric cost
  const double ij = p->coverage_cost(free_zone(10), free_zone(20), g);
  const double ji = p->coverage_cost(free_zone(20), free_zone(10), g);
  EXPECT_NE(ij, ji);
  EXPECT_DOUBLE_EQ(ij, g * m_tsp(0.0));
  EXPECT_DOUBLE_EQ(ji, g * 0.2);
  const auto f1 = local_node(LocalNode::Kind::kFrontier, 0, 1);
  const auto f2 = local_node(LocalNode::Kind::kFrontier, 0, 2);
  EXPECT_NE(p->local_cost(f1, f2, g), p->local_cost(f2, f1, g));
  EXPECT_DOUBLE_EQ(p->local_cost(f1, f2, g), g * m_sop(-0.2, 0.0));
  EXPECT_DOUBLE_EQ(p->local_cost(f2, f1, g), g * 0.2);
}

TEST(SagePolicy, FiniteNonNegativeCostsWithinTheFactorBounds) {
  auto field = std::make_shared<FakeField>();
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> s(-3.0, 3.0), g(0.0, 5000.0);
  for (planning::ZoneId z = 0; z < 50; ++z) field->zones[z] = z % 9 == 0 ? kNan : s(rng);
  for (planning::FrontierId f = 0; f < 50; ++f) {
    field->frontiers[f] = {f % 7 == 0 ? kNan : s(rng), f % 5 == 0 ? kInf : s(rng)};
  }
  auto p = SagePolicy::create(field).value();
  p->begin_cycle(PolicyContext{});
  for (int i = 0; i < 2000; ++i) {
    const double geo = i % 100 == 0 ? 0.0 : g(rng);
    const auto z = static_cast<planning::ZoneId>(i % 50);
    const double c = p->coverage_cost(free_zone(0), free_zone(z), geo);
    EXPECT_TRUE(std::isfinite(c));
    EXPECT_GE(c, kMtspMin * geo);
    EXPECT_LE(c, kMtspMax * geo);
    const double l = p->local_cost(local_node(LocalNode::Kind::kRobot),
                                   local_node(LocalNode::Kind::kFrontier, 0, i % 50), geo);
    EXPECT_TRUE(std::isfinite(l));
    EXPECT_GE(l, kMsopMin * geo);
    EXPECT_LE(l, kMsopMax * geo);
  }
  // A non-finite geometric cost is not hidden (the solvers reject it, as with FALCON).
  EXPECT_TRUE(std::isinf(p->coverage_cost(robot_node(), free_zone(1), kInf)));
}

// Coverage ATSP through the real solver: the robot at x = 0, zones A, B, C at x = 10, 11, 12
// (geometric cost = distance). FALCON sweeps A, B, C (C last). With C similar to the query
// (s_R = 1, m = 0.2) and A, B neutral (s_R = 0.5, m = 1), SAGE takes the long arc into C,
// where it is cheap, and sweeps back: C, B, A (cost 2.4 + 1 + 1 against 10 + 1 + 0.2).
TEST(SagePolicy, HighSimilarityZoneIsVisitedFirstByTheAtsp) {
  const std::vector<CoverageNode> nodes{robot_node(0), free_zone(10, 10), free_zone(20, 11),
                                        free_zone(30, 12)};
  auto field = std::make_shared<FakeField>();
  field->zones = {{10, 0.5}, {20, 0.5}, {30, 1.0}};
  auto sage = SagePolicy::create(field).value();
  sage->begin_cycle(PolicyContext{});
  planning::GeometricCostPolicy falcon;
  auto matrix = [&](const planning::CostPolicy& policy) {
    const int n = static_cast<int>(nodes.size());
    CostMatrix m(n, 0.0);
    for (int i = 0; i < n; ++i) {
      for (int j = 1; j < n; ++j) {
        if (i == j) continue;
        const auto &a = nodes[static_cast<size_t>(i)], &b = nodes[static_cast<size_t>(j)];
        m.set(i, j, policy.coverage_cost(a, b, (a.position_m - b.position_m).norm()));
      }
    }
    return m;
  };
  auto solver = planning::AtspSolver::create({}).value();
  common::SettableClock clock(common::Time::from_seconds(1.0));
  auto f = solver.solve(matrix(falcon), clock, planning::AtspMode::kOpenPath, 0);
  auto s = solver.solve(matrix(*sage), clock, planning::AtspMode::kOpenPath, 0);
  ASSERT_TRUE(f.ok() && s.ok());
  EXPECT_EQ(f->tour, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(s->tour, (std::vector<int>{0, 3, 2, 1}));
  EXPECT_NEAR(f->length, 12.0, 1e-9);
  EXPECT_NEAR(s->length, 2.4 + 2.0, 1e-9);
}

// Brute-force reference for open paths from node 0 (all permutations of 1..n-1).
struct BruteForce {
  double best = kInf;
  std::vector<std::vector<int>> argmin;  // every optimal order (ties within 1e-12)
  double worst = -kInf;
};
BruteForce brute_force_open_path(const CostMatrix& c) {
  BruteForce out;
  std::vector<int> p(static_cast<size_t>(c.size() - 1));
  std::iota(p.begin(), p.end(), 1);
  do {
    double len = c(0, p[0]);
    for (size_t k = 1; k < p.size(); ++k) len += c(p[k - 1], p[k]);
    std::vector<int> tour{0};
    tour.insert(tour.end(), p.begin(), p.end());
    if (len < out.best - 1e-12) {
      out.best = len;
      out.argmin = {tour};
    } else if (len <= out.best + 1e-12) {
      out.argmin.push_back(tour);
    }
    out.worst = std::max(out.worst, len);
  } while (std::next_permutation(p.begin(), p.end()));
  return out;
}

// Random zones in the plane with random similarities: the solver's SAGE tour is the
// brute-force optimum of the rescaled matrix, and the rescaled matrix is exactly the
// geometric one times the destination factor.
TEST(SagePolicy, SolverMatchesBruteForceOnRandomRescaledInstances) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> xy(0.0, 20.0), s(-1.0, 1.0);
  auto solver = planning::AtspSolver::create({}).value();
  common::SettableClock clock(common::Time::from_seconds(1.0));
  int order_changed = 0;
  for (int trial = 0; trial < 40; ++trial) {
    auto field = std::make_shared<FakeField>();
    std::vector<CoverageNode> nodes{robot_node()};
    nodes[0].position_m = Vector3d(xy(rng), xy(rng), 1);
    for (planning::ZoneId z = 1; z <= 6; ++z) {
      nodes.push_back({CoverageNode::Kind::kFreeZone, z, Vector3d(xy(rng), xy(rng), 1)});
      field->zones[z] = s(rng);
    }
    auto sage = SagePolicy::create(field).value();
    sage->begin_cycle(PolicyContext{});
    const int n = static_cast<int>(nodes.size());
    CostMatrix geo(n, 0.0), mod(n, 0.0);
    for (int i = 0; i < n; ++i) {
      for (int j = 1; j < n; ++j) {
        if (i == j) continue;
        const auto &a = nodes[static_cast<size_t>(i)], &b = nodes[static_cast<size_t>(j)];
        const double g = (a.position_m - b.position_m).norm();
        geo.set(i, j, g);
        mod.set(i, j, sage->coverage_cost(a, b, g));
        ASSERT_DOUBLE_EQ(mod(i, j), g * m_tsp(field->zones[b.zone]));
      }
    }
    auto r = solver.solve(mod, clock, planning::AtspMode::kOpenPath, 0);
    ASSERT_TRUE(r.ok());
    const BruteForce bf = brute_force_open_path(mod);
    EXPECT_NEAR(r->length, bf.best, 1e-9 * (1.0 + bf.best)) << trial;
    auto g = solver.solve(geo, clock, planning::AtspMode::kOpenPath, 0);
    ASSERT_TRUE(g.ok());
    order_changed += g->tour != r->tour ? 1 : 0;
  }
  EXPECT_GT(order_changed, 0);  // semantics reorders at least some tours
}

// Local SOP through the real solver: robot at 0, viewpoints at 10, 11, 12, free end. The one
// at 12 similar (s_F = 1, c_F = 1): as a frontier it is visited first (reverse sweep), as an
// object-frontier viewpoint (unscaled) the geometric order stands.
TEST(SagePolicy, SopVisitsTheSimilarFrontierFirstButLeavesObjectViewpointsUnscaled) {
  auto field = std::make_shared<FakeField>();
  field->frontiers = {{1, {0.0, 0.0}}, {2, {0.0, 0.0}}, {3, {1.0, 1.0}}};
  field->objects = {{Vector3d(12, 0, 1), 0.0, 9}};
  field->object_s = {{9, 1.0}};
  auto sage =
      SagePolicy::create(field, paper_faithful(SagePolicyConfig{})).value();  // the paper: unscaled
  sage->begin_cycle(PolicyContext{});
  ASSERT_EQ(sage->extra_viewpoints(PolicyContext{}).size(), 1u);
  auto solve = [&](const std::vector<LocalNode>& ln) {
    const int n = static_cast<int>(ln.size());
    planning::SopProblem sp{CostMatrix(n, 0.0), {}};
    for (int i = 0; i < n; ++i) {
      for (int j = 1; j < n; ++j) {
        if (i == j) continue;
        const auto &a = ln[static_cast<size_t>(i)], &b = ln[static_cast<size_t>(j)];
        const double g =
            b.kind == LocalNode::Kind::kEnd ? 0.0 : (a.position_m - b.position_m).norm();
        sp.cost.set(i, j, sage->local_cost(a, b, g));
      }
    }
    common::SettableClock clock(common::Time::from_seconds(1.0));
    auto r = planning::SopSolver::create({}).value().solve(sp, clock);
    EXPECT_TRUE(r.ok());
    return r->order;
  };
  const auto robot = local_node(LocalNode::Kind::kRobot, 0);
  const auto end = local_node(LocalNode::Kind::kEnd, 0);
  const std::vector<LocalNode> frontiers{robot, local_node(LocalNode::Kind::kFrontier, 10, 1),
                                         local_node(LocalNode::Kind::kFrontier, 11, 2),
                                         local_node(LocalNode::Kind::kFrontier, 12, 3), end};
  EXPECT_EQ(solve(frontiers), (std::vector<int>{0, 3, 2, 1, 4}));
  const std::vector<LocalNode> with_object{robot, local_node(LocalNode::Kind::kFrontier, 10, 1),
                                           local_node(LocalNode::Kind::kFrontier, 11, 2),
                                           local_node(LocalNode::Kind::kExtra, 12, -1, 0), end};
  EXPECT_EQ(solve(with_object), (std::vector<int>{0, 1, 2, 3, 4}));
}

// Beyond the paper: object viewpoints scaled like a fully seen frontier of the instance's
// similarity; the paper-faithful planner keeps them unscaled.
TEST(SagePolicy, ObjectViewpointScalingIsMsopOfTheInstanceSimilarity) {
  auto field = std::make_shared<FakeField>();
  field->objects = {{Vector3d(12, 0, 1), 0.0, 9}, {Vector3d(5, 0, 1), 0.0, 4}};
  field->object_s = {{9, 1.0}, {4, 0.5}};
  SagePolicyConfig cfg;
  cfg.scale_object_viewpoints = true;
  auto scaled = SagePolicy::create(field, cfg).value();
  scaled->begin_cycle(PolicyContext{});
  ASSERT_EQ(scaled->extra_viewpoints(PolicyContext{}).size(), 2u);
  const auto obj9 = local_node(LocalNode::Kind::kExtra, 12, -1, 0);
  const auto obj4 = local_node(LocalNode::Kind::kExtra, 5, -1, 1);
  EXPECT_DOUBLE_EQ(scaled->local_factor(obj9), m_sop(1.0, 1.0));  // 0.2
  EXPECT_DOUBLE_EQ(scaled->local_factor(obj4), m_sop(0.5, 1.0));
  EXPECT_DOUBLE_EQ(scaled->local_cost(local_node(LocalNode::Kind::kRobot), obj9, 10.0), 2.0);
  // An index outside this cycle's extras: unscaled.
  EXPECT_DOUBLE_EQ(scaled->local_factor(local_node(LocalNode::Kind::kExtra, 1, -1, 7)), 1.0);
  auto paper = make_cost_policy(mission::Planner::kSagePaper, field, {}, cfg).value();
  paper->begin_cycle(PolicyContext{});
  (void)paper->extra_viewpoints(PolicyContext{});
  EXPECT_DOUBLE_EQ(paper->local_cost(local_node(LocalNode::Kind::kRobot), obj9, 10.0), 10.0);
  auto sage = make_cost_policy(mission::Planner::kSage, field, {}, cfg).value();
  sage->begin_cycle(PolicyContext{});
  (void)sage->extra_viewpoints(PolicyContext{});
  EXPECT_DOUBLE_EQ(sage->local_cost(local_node(LocalNode::Kind::kRobot), obj9, 10.0), 2.0);
}

// ---- SemanticsPolicy ------------------------------------------------------------------------

TEST(SemanticsPolicy, CreateAndFactory) {
  EXPECT_FALSE(SemanticsPolicy::create({}, nullptr).ok());
  auto field = std::make_shared<FakeField>();
  auto p = SemanticsPolicy::create({}, field);
  ASSERT_TRUE(p.ok());
  EXPECT_EQ((*p)->name(), "semantics");
  for (auto planner : {mission::Planner::kFalcon, mission::Planner::kSage,
                       mission::Planner::kSemantics}) {
    auto q = make_cost_policy(planner, field);
    ASSERT_TRUE(q.ok()) << mission::to_string(planner);
    EXPECT_EQ((*q)->name(), mission::to_string(planner));
  }
  EXPECT_TRUE(make_cost_policy(mission::Planner::kFalcon, nullptr).ok());  // no field needed
  EXPECT_FALSE(make_cost_policy(mission::Planner::kSage, nullptr).ok());
  EXPECT_FALSE(make_cost_policy(mission::Planner::kSemantics, nullptr).ok());
}

TEST(SemanticsPolicy, CostsAreOneMinusSimilarityAndIgnoreDistance) {
  auto field = std::make_shared<FakeField>();
  field->zones = {{10, 0.8}, {20, 0.3}, {30, 2.0}, {40, kNan}};
  field->frontiers = {{1, {0.6, 0.0}}, {2, {-1.0, 1.0}}};
  field->objects = {{Vector3d(1, 0, 1), 0.0, 9}, {Vector3d(2, 0, 1), 0.0, 8}};
  field->object_s = {{9, 0.9}};
  SemanticsPolicyConfig literal;
  literal.order_by_similarity = false;
  auto ord = SemanticsPolicy::create({}, field).value();
  auto lit = SemanticsPolicy::create(literal, field).value();
  for (auto* p : {ord.get(), lit.get()}) {
    p->begin_cycle(PolicyContext{});
    ASSERT_EQ(p->extra_viewpoints(PolicyContext{}).size(), 2u);
  }
  for (double g : {0.0, 1.0, 1e6}) {
    // From the robot (similarity 1) both forms are 1 - s(to).
    for (auto* p : {ord.get(), lit.get()}) {
      EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), free_zone(10), g), 1.0 - 0.8);
      EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), free_zone(30), g), 0.0);  // clamped
      EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), free_zone(40), g), 1.0);  // NaN -> 0
      EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), free_zone(99), g), 1.0);  // e_R = 0
      EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), unknown_zone(10), g), 1.0);
      const auto robot = local_node(LocalNode::Kind::kRobot);
      EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kFrontier, 0, 1), g), 0.4);
      EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kFrontier, 0, 2), g), 2.0);
      EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kExtra, 0, -1, 0), g),
                       0.1);  // instance similarity of tag 9
      EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kExtra, 0, -1, 1), g),
                       1.0);  // tag 8: unknown instance
      EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kExtra, 0, -1, 7), g),
                       1.0);  // index out of range
      EXPECT_DOUBLE_EQ(
          p->local_cost(robot, local_node(LocalNode::Kind::kCoverage, 0, -1, -1, 20), g), 0.7);
      EXPECT_DOUBLE_EQ(p->local_cost(robot, local_node(LocalNode::Kind::kEnd), g), 0.0);
    }
    // Descending arcs: 1 - s(to) in both forms; climbing arcs: 1 - s(from) when ordering.
    EXPECT_DOUBLE_EQ(ord->coverage_cost(free_zone(10), free_zone(20), g), 0.7);
    EXPECT_DOUBLE_EQ(lit->coverage_cost(free_zone(10), free_zone(20), g), 0.7);
    EXPECT_DOUBLE_EQ(ord->coverage_cost(free_zone(20), free_zone(10), g), 0.7);
    EXPECT_DOUBLE_EQ(lit->coverage_cost(free_zone(20), free_zone(10), g), 0.2);
  }
}

TEST(SemanticsPolicy, ObjectViewpointsCanBeDisabled) {
  auto field = std::make_shared<FakeField>();
  field->objects = {{Vector3d(1, 0, 1), 0.0, 9}};
  SemanticsPolicyConfig c;
  c.object_viewpoints = false;
  auto p = SemanticsPolicy::create(c, field).value();
  p->begin_cycle(PolicyContext{});
  EXPECT_TRUE(p->extra_viewpoints(PolicyContext{}).empty());
  EXPECT_EQ(field->object_viewpoint_calls, 0);
}

TEST(SemanticsPolicy, CostsStayInZeroToTwo) {
  auto field = std::make_shared<FakeField>();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> s(-4.0, 4.0);
  for (planning::ZoneId z = 0; z < 40; ++z) field->zones[z] = z % 6 == 0 ? kNan : s(rng);
  auto p = SemanticsPolicy::create({}, field).value();
  p->begin_cycle(PolicyContext{});
  for (planning::ZoneId a = 0; a < 40; ++a) {
    for (planning::ZoneId b = 0; b < 40; ++b) {
      const double c = p->coverage_cost(free_zone(a), free_zone(b), kInf);  // g ignored
      EXPECT_TRUE(std::isfinite(c));
      EXPECT_GE(c, 0.0);
      EXPECT_LE(c, 2.0);
    }
  }
}

// The distance tie-break orders equally similar nodes by travel and nothing else: a
// difference in similarity still outweighs any travel it is allowed to.
TEST(SemanticsPolicy, DistanceTieBreakOnlyOrdersEqualSimilarities) {
  auto field = std::make_shared<FakeField>();
  field->zones = {{1, 0.0}, {2, 0.0}, {3, 0.3}};
  SemanticsPolicyConfig cfg;
  cfg.distance_tie_break_per_s = 1e-4;
  auto p = SemanticsPolicy::create(cfg, field).value();
  p->begin_cycle(PolicyContext{});
  // Equal similarity: the nearer one is cheaper.
  EXPECT_LT(p->coverage_cost(robot_node(), free_zone(1), 5.0),
            p->coverage_cost(robot_node(), free_zone(2), 50.0));
  EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), free_zone(1), 5.0), 1.0 + 5e-4);
  // More similar but 90 s farther: still first (0.3 of similarity > 0.009 of travel).
  EXPECT_LT(p->coverage_cost(robot_node(), free_zone(3), 100.0),
            p->coverage_cost(robot_node(), free_zone(1), 10.0));
  // A non-finite geometric cost adds nothing (the similarity cost stays finite).
  EXPECT_DOUBLE_EQ(p->coverage_cost(robot_node(), free_zone(1), kInf), 1.0);
  // Off by default: travel is omitted.
  auto off = SemanticsPolicy::create({}, field).value();
  off->begin_cycle(PolicyContext{});
  EXPECT_DOUBLE_EQ(off->coverage_cost(robot_node(), free_zone(1), 5.0),
                   off->coverage_cost(robot_node(), free_zone(2), 50.0));
}

// Why order_by_similarity: with 1 - s(to) every open path costs the same (each node is entered
// once), so the "order" would be the solver's tie-breaking. With 1 - min(s(from), s(to)) the
// brute-force optima are exactly the descending-similarity orders, at cost sum (1 - s), and
// the real solver returns one of them, whatever the geometry.
TEST(SemanticsPolicy, OrderingTermMakesTheDescendingOrderTheOptimum) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> s(-1.0, 1.0), xy(0.0, 30.0);
  auto solver = planning::AtspSolver::create({}).value();
  common::SettableClock clock(common::Time::from_seconds(1.0));
  SemanticsPolicyConfig literal;
  literal.order_by_similarity = false;
  for (int trial = 0; trial < 30; ++trial) {
    auto field = std::make_shared<FakeField>();
    std::vector<CoverageNode> nodes{robot_node()};
    double sum = 0.0;
    for (planning::ZoneId z = 1; z <= 6; ++z) {
      nodes.push_back({CoverageNode::Kind::kFreeZone, z, Vector3d(xy(rng), xy(rng), 1)});
      field->zones[z] = trial == 0 && z <= 2 ? 0.25 : s(rng);  // trial 0: a tie
      sum += 1.0 - field->zones[z];
    }
    auto ord = SemanticsPolicy::create({}, field).value();
    auto lit = SemanticsPolicy::create(literal, field).value();
    ord->begin_cycle(PolicyContext{});
    lit->begin_cycle(PolicyContext{});
    const int n = static_cast<int>(nodes.size());
    CostMatrix co(n, 0.0), cl(n, 0.0);
    for (int i = 0; i < n; ++i) {
      for (int j = 1; j < n; ++j) {
        if (i == j) continue;
        const auto &a = nodes[static_cast<size_t>(i)], &b = nodes[static_cast<size_t>(j)];
        const double g = (a.position_m - b.position_m).norm();
        co.set(i, j, ord->coverage_cost(a, b, g));
        cl.set(i, j, lit->coverage_cost(a, b, g));
      }
    }
    const BruteForce bl = brute_force_open_path(cl);
    EXPECT_NEAR(bl.best, bl.worst, 1e-12) << "literal 1 - s(to) is degenerate";
    const BruteForce bo = brute_force_open_path(co);
    EXPECT_NEAR(bo.best, sum, 1e-12);
    auto descending = [&](const std::vector<int>& tour) {
      for (size_t k = 2; k < tour.size(); ++k) {
        if (field->zones[static_cast<planning::ZoneId>(tour[k])] >
            field->zones[static_cast<planning::ZoneId>(tour[k - 1])]) {
          return false;
        }
      }
      return true;
    };
    for (const auto& t : bo.argmin) EXPECT_TRUE(descending(t)) << trial;
    EXPECT_EQ(bo.argmin.size(), trial == 0 ? 2u : 1u);
    auto r = solver.solve(co, clock, planning::AtspMode::kOpenPath, 0);
    ASSERT_TRUE(r.ok());
    EXPECT_TRUE(descending(r->tour)) << trial;
  }
}

// ---- through the exploration manager -------------------------------------------------------

planning::ExplorationManagerConfig manager_config() {
  planning::ExplorationManagerConfig c;
  c.frontier.cluster_min_voxels = 30;
  return c;
}

// A 25 m corridor (known free, y in [0.8, 3.2]) with three unknown side pockets (y > 3.2)
// at x ~ 12, 17, 22; the robot at x = 1.5, far from all of them. FALCON's first goal is at
// the nearest pocket; a field that finds the query around the far pocket (x > 20) makes SAGE
// take the long arc there (where it is cheap) and sweep back.
struct CorridorRun {
  Vector3d goal = Vector3d::Zero();
  planning::CycleResult cycle;
};

CorridorRun run_corridor(planning::CostPolicy& policy) {
  using mapping::VoxelState;
  auto map = planning::testing::make_map(Vector3d(0, 0, 0), Vector3d(25, 5, 3));
  planning::testing::fill(map, Vector3d(0, 0, 0), Vector3d(25, 5, 3), VoxelState::kOccupied);
  planning::testing::fill(map, Vector3d(0, 0.8, 0.2), Vector3d(25, 3.2, 2.8), VoxelState::kFree);
  for (double x0 : {11.0, 16.0, 21.0}) {
    planning::testing::fill(map, Vector3d(x0, 3.2, 0.2), Vector3d(x0 + 2.5, 5.0, 2.8),
                            VoxelState::kUnknown);
  }
  static common::SettableClock clock(common::Time::from_seconds(1.0));
  auto m = planning::ExplorationManager::create(manager_config(), map, clock);
  EXPECT_TRUE(m.ok()) << m.error().message;
  EXPECT_TRUE(m->update_map(map).ok());
  planning::RobotState r;
  r.position_m = Vector3d(1.5, 2.0, 1.2);
  auto p = m->plan(map, r, policy);
  EXPECT_TRUE(p.ok()) << p.error().message;
  CorridorRun out;
  if (!p.ok()) return out;
  EXPECT_EQ(p->outcome, planning::CycleOutcome::kGoal) << p->message;
  out.goal = p->goal_m;
  out.cycle = *p;
  return out;
}

// "zone@x" per coverage node (u: unknown zone), for failure messages.
std::string describe(const planning::CycleResult& c) {
  std::string s = "coverage path:";
  for (const auto& n : c.coverage_path) {
    s += " " + std::to_string(n.zone) + "@" + std::to_string(n.position_m.x()) +
         (n.kind == CoverageNode::Kind::kUnknownZone ? "u" : "");
  }
  return s;
}

TEST(SagePolicyInTheManager, SemanticsChangeWhereTheVehicleGoes) {
  planning::GeometricCostPolicy falcon;
  const CorridorRun f = run_corridor(falcon);
  EXPECT_LT(f.goal.x(), 15.0) << describe(f.cycle);

  auto field = std::make_shared<FakeField>();
  field->s_at = [](const Vector3d& p) { return p.x() > 20.0 ? 1.0 : 0.0; };
  auto sage = SagePolicy::create(field).value();
  const CorridorRun s = run_corridor(*sage);
  EXPECT_GT(s.goal.x(), 20.0) << describe(s.cycle);
  EXPECT_EQ(field->lookups_before_begin, 0);
  EXPECT_EQ(field->calls, (std::vector<std::string>{"begin", "sop_done"}));
  EXPECT_EQ(field->object_viewpoint_calls, 1);
  ASSERT_GE(s.cycle.coverage_path.size(), 2u);
  EXPECT_GT(s.cycle.coverage_path[1].position_m.x(), 20.0);

  // A field with no cue anywhere (e_R = e_F = 0) scales every zone by the same 1.556 and
  // every frontier by 1: the same choice as FALCON.
  auto flat = std::make_shared<FakeField>();  // nothing for any zone or frontier
  auto flat_sage = SagePolicy::create(flat).value();
  const CorridorRun n = run_corridor(*flat_sage);
  EXPECT_EQ(n.goal, f.goal) << n.goal.transpose() << " vs " << f.goal.transpose();
}

// The object viewpoint near the robot (unscaled, as a frontier with m_sop = 1 would be) is
// the nearest node: the vehicle flies to it.
TEST(SagePolicyInTheManager, ObjectViewpointsJoinTheLocalPath) {
  auto field = std::make_shared<FakeField>();
  field->objects = {{Vector3d(4.0, 2.0, 1.2), 0.0, 77}};
  auto sage = SagePolicy::create(field).value();
  const CorridorRun s = run_corridor(*sage);
  int extras = 0;
  for (const auto& n : s.cycle.local_path) {
    if (n.kind == LocalNode::Kind::kExtra) {
      ++extras;
      EXPECT_EQ(n.position_m, Vector3d(4.0, 2.0, 1.2));
      EXPECT_EQ(n.extra_index, 0);
    }
  }
  EXPECT_EQ(extras, 1);
  EXPECT_EQ(s.goal, Vector3d(4.0, 2.0, 1.2));
  EXPECT_EQ(s.cycle.goal_frontier, planning::kNoFrontier);
}

// Beyond the paper: an object viewpoint of an instance at >= first_object_similarity is the
// SOP's first node even at the far end of the corridor; the paper's costs (and a weaker
// instance) leave it for later and fly to the nearest pocket first.
TEST(SagePolicyInTheManager, AStrongObjectIsVisitedFirst) {
  auto field = std::make_shared<FakeField>();
  field->objects = {{Vector3d(24.0, 2.0, 1.2), 0.0, 77}};
  field->object_s = {{77, 0.95}};
  SagePolicyConfig cfg;  // sage: first_object_similarity 0.9
  auto sage = SagePolicy::create(field, cfg).value();
  const CorridorRun s = run_corridor(*sage);
  EXPECT_EQ(s.goal, Vector3d(24.0, 2.0, 1.2)) << describe(s.cycle);
  ASSERT_GE(s.cycle.local_path.size(), 2u);
  EXPECT_EQ(s.cycle.local_path[1].kind, LocalNode::Kind::kExtra);
  EXPECT_TRUE(sage->visit_first(s.cycle.local_path[1]));

  auto paper = SagePolicy::create(field, paper_faithful(SagePolicyConfig{})).value();
  const CorridorRun p = run_corridor(*paper);
  EXPECT_LT(p.goal.x(), 15.0) << describe(p.cycle);
  EXPECT_FALSE(paper->visit_first(s.cycle.local_path[1]));

  auto weak_field = std::make_shared<FakeField>();
  weak_field->objects = field->objects;
  weak_field->object_s = {{77, 0.8}};
  auto weak = SagePolicy::create(weak_field, cfg).value();
  const CorridorRun w = run_corridor(*weak);
  EXPECT_LT(w.goal.x(), 15.0) << describe(w.cycle);

  // Non-finite similarity or a node that is not an extra is never first.
  EXPECT_FALSE(sage->visit_first(local_node(LocalNode::Kind::kFrontier, 0, 1)));
}

TEST(SemanticsPolicyInTheManager, GoesToTheMostSimilarPocket) {
  auto field = std::make_shared<FakeField>();
  // Middle pocket most similar, the far one next, the near one least.
  field->s_at = [](const Vector3d& p) {
    return p.x() > 20.0 ? 0.6 : p.x() > 15.0 ? 0.9 : p.x() > 10.0 ? -0.5 : 0.0;
  };
  field->unknown_zone_s = 1.0;  // ignored: unknown zones have e_R = 0
  auto sem = SemanticsPolicy::create({}, field).value();
  const CorridorRun s = run_corridor(*sem);
  EXPECT_GT(s.goal.x(), 15.0) << describe(s.cycle);
  EXPECT_LT(s.goal.x(), 20.0) << describe(s.cycle);
  // The coverage path is in descending similarity (unknown zones 0), regardless of distance.
  ASSERT_GE(s.cycle.coverage_path.size(), 4u) << describe(s.cycle);
  for (size_t k = 2; k < s.cycle.coverage_path.size(); ++k) {
    EXPECT_LE(sem->coverage_similarity(s.cycle.coverage_path[k]),
              sem->coverage_similarity(s.cycle.coverage_path[k - 1]))
        << describe(s.cycle);
  }
  int unknown_coverage_nodes = 0;
  for (const auto& n : s.cycle.local_path) {
    if (n.kind != LocalNode::Kind::kCoverage) continue;
    for (const auto& c : s.cycle.coverage_path) {
      if (c.zone == n.zone && c.kind == CoverageNode::Kind::kUnknownZone) {
        ++unknown_coverage_nodes;
        EXPECT_EQ(sem->local_similarity(n), 0.0);
      }
    }
  }
  EXPECT_GT(unknown_coverage_nodes, 0) << describe(s.cycle);
}

}  // namespace
}  // namespace sage::semantics
