// SAGE's unified semantic-geometric cost (paper §3.5) and the semantic-only ablation
// ("Semantics", paper §4.1) as planning::CostPolicy implementations (docs/sage.md).
//
//   auto field = std::make_shared<MySemanticField>(...);      // memory + temporal cache
//   auto sage = SagePolicy::create(field).value();             // or make_cost_policy("sage")
//   manager.plan(map, robot, *sage);
//
// Equations (inputs sanitised first: NaN -> 0 = "no semantic cue", i.e. the value the paper's
// zero embedding gives; similarities clamped to [-1, 1], confidences to [0, 1]):
//   u_frontier(s_F, c_F) = (4.0 s_F + 0.5 c_F) / 4.5                      eq. utility_function
//   m_sop(s_F, c_F)      = max(0.2, 1 - u_frontier)          in [0.2, 1.889] eq. sop_scale_factor
//   m_tsp(s_R)           = 1 - 0.8 (s_R - 0.5) / 0.5          s_R > 0.5     eq. tsp_scale_factor
//                          1                                  s_R = 0.5
//                          1 + 5 ((0.5 - s_R) / 1.5)^2        s_R < 0.5     in [0.2, 6]
// The clamp matters: similarities are normalised by the running max of patch-query
// similarity, and a pooled (averaged, re-normalised) embedding can score above every single
// patch, so s > 1 is possible; m_tsp would reach 0 at s = 1.25 and go negative beyond.
//
// SagePolicy ("sage"), destination-based and therefore asymmetric:
//   ATSP  d_mod(i, j) = d_geo(i, j) m_tsp(s_R(j)) for zone destinations (eq. tsp_mod_cost);
//         unknown zones have e_R = 0, i.e. s_R = 0 and m_tsp = 1 + 5/9 = 1.556 (enforced here
//         whatever the field says); the robot (never a destination in practice) unscaled.
//   SOP   d_mod(i, j) = d_geo(i, j) m_sop(s_F(j), c_F(j)) for frontier viewpoints
//         (eq. sop_mod_cost); object-frontier (extra) viewpoints, coverage nodes and the free
//         end are unscaled (the paper: extras are similarity-gated at generation, scaling them
//         would double-count the semantic bias).
//   Both scales are finite and in [0.2, 6], so a finite geometric cost >= 0 stays finite and
//   >= 0; a non-finite geometric cost is returned as FALCON's identity would (the solvers
//   reject it with a message naming the entry).
//
// SemanticsPolicy ("semantics"): edge cost 1 - s with no travel distance, s = the normalised
// similarity at the destination (s_R of a zone / coverage node, s_F of a frontier, the
// instance similarity of an object viewpoint; robot 1, unknown zone 0), in [0, 2]. A cost that
// depends on the destination only is the same for every Hamiltonian path (each node is
// entered exactly once), which would leave the order to solver tie-breaking; with
// order_by_similarity (default) the arc cost is 1 - min(s(from), s(to)) instead: equal to
// 1 - s(to) on every arc that does not climb in similarity, and the path cost is
// sum_j (1 - s_j) + sum of the climbs, so the optimum is exactly the descending-similarity
// order (as far as the SOP precedences allow). The free end of the SOP costs 0.
//
// Temporal-cache reset: the paper resets the cache "immediately after SOP is completed".
// The manager has no hook after the SOP, so begin_cycle() calls field.on_cycle_begin()
// (which must compute every s_R, s_F, c_F of the cycle) and then field.on_sop_done(). This is
// equivalent as long as the cache is read only in on_cycle_begin() and no frame is added to
// it while ExplorationManager::plan() runs (the explorer integrates and plans on one thread).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include "components/common/config_fwd.h"
#include "components/common/result.h"
#include "components/mission/mission.h"
#include "components/planning/cost_policy.h"
#include "components/planning/frontiers.h"
#include "components/planning/space_decomposition.h"

namespace sage::semantics {

// ---- the paper's equations ----------------------------------------------------------------

inline constexpr double kMsopMin = 0.2;              // m_sop(1, 1) .. (floor of eq.)
inline constexpr double kMsopMax = 1.0 + 4.0 / 4.5;  // m_sop(-1, 0) = 1.888..
inline constexpr double kMtspMin = 0.2;              // m_tsp(1)
inline constexpr double kMtspMax = 6.0;              // m_tsp(-1)

// NaN -> 0, else clamped to [-1, 1] (+-inf included).
double sanitize_similarity(double s);
// NaN -> 0, else clamped to [0, 1].
double sanitize_confidence(double c);

// Eq. utility_function on sanitised inputs, in [-8/9, 1].
double u_frontier(double s_f, double c_f);
// Eq. sop_scale_factor on sanitised inputs, in [kMsopMin, kMsopMax].
double m_sop(double s_f, double c_f);
// Eq. tsp_scale_factor on a sanitised input, in [kMtspMin, kMtspMax], non-increasing,
// continuous (1 at 0.5 from both sides).
double m_tsp(double s_r);

// ---- what the policies read ---------------------------------------------------------------

// Pooled frontier semantics of the cycle (paper §3.3). Zero / zero = no cue (m_sop = 1).
struct FrontierSemantics {
  double similarity = 0.0;  // s_F: cosine(query, e_F) / running max of patch-query similarity
  double confidence = 0.0;  // c_F: fraction of frontier voxels with cache support (0.5 ray
                            // fallback, 0 none)
};

// The semantic memory + temporal cache as the policies see them (implemented elsewhere).
// Call order per planning cycle (ExplorationManager::plan):
//   on_cycle_begin(ctx); on_sop_done();          // from the policy's begin_cycle()
//   region_similarity / frontier_semantics ...   // ATSP and SOP costs (any number, any order)
//   object_viewpoints(ctx)                        // once, ctx.coverage_path set
//   object_similarity(tag) ...                    // SemanticsPolicy SOP costs
// The getters must return what on_cycle_begin() computed (not read the temporal cache,
// which on_sop_done() has cleared by then) and must be cheap (called O(n^2) times).
class SemanticField {
 public:
  virtual ~SemanticField() = default;
  // Computes e_R for every zone of ctx.decomposition and e_F / c_F for every frontier of
  // ctx.frontiers (the cache is read here only).
  virtual void on_cycle_begin(const planning::PolicyContext& context) = 0;
  // Resets the temporal cache (paper: right after the SOP of the cycle).
  virtual void on_sop_done() = 0;
  // s_R of a zone: cosine(query, e_R) / running max. nullopt = e_R is 0 (unknown zone, no
  // object within r, unknown id): read as s_R = 0.
  virtual std::optional<double> region_similarity(planning::ZoneId zone) const = 0;
  // s_F, c_F of a frontier of this cycle; {0, 0} for an id it has nothing for.
  virtual FrontierSemantics frontier_semantics(planning::FrontierId frontier) const = 0;
  // Object-frontier viewpoints for the current and next free zone of ctx.coverage_path
  // (paper §3.4); each tag identifies its object instance.
  virtual std::vector<planning::ExtraViewpoint> object_viewpoints(
      const planning::PolicyContext& context) = 0;
  // Normalised instance-query similarity of the instance an object viewpoint's tag names;
  // nullopt if unknown (read as 0).
  virtual std::optional<double> object_similarity(uint64_t tag) const = 0;
};

// ---- SAGE ---------------------------------------------------------------------------------

struct SagePolicyConfig {
  // Beyond the paper (docs/sage.md, "Changes"; planner sage-paper: false): object-frontier
  // viewpoints are scaled like a frontier of the instance's similarity seen in full,
  // m_sop(s_instance, 1), instead of not at all. The paper leaves them unscaled ("already
  // similarity-gated"), so that a frontier beside a similar object costs up to 5x less than
  // the object itself.
  bool scale_object_viewpoints = true;
  // Beyond the paper (sage-paper: 0): an object viewpoint whose instance's normalised
  // similarity is >= this is visited before every frontier and every other viewpoint of the
  // SOP (a precedence constraint). Destination scaling cannot do it: in a path through every
  // node each node is entered exactly once, so scaling a node's incoming arcs favours a long
  // arc into it, not an early visit; the goal traces showed targets offered for up to 25 s of
  // cycles before the SOP chose them. 0: off (the costs alone order the SOP).
  double first_object_similarity = 0.9;
};
// The paper's cost exactly: object viewpoints unscaled (planner sage-paper).
SagePolicyConfig paper_faithful(SagePolicyConfig c);
void declare_config(SagePolicyConfig& c, common::ConfigDeclarer& d);

class SagePolicy final : public planning::CostPolicy {
 public:
  // Error if `field` is null.
  static common::Result<std::unique_ptr<SagePolicy>> create(std::shared_ptr<SemanticField> field,
                                                            const SagePolicyConfig& config = {});

  std::string_view name() const override { return "sage"; }
  void begin_cycle(const planning::PolicyContext& context) override;
  double coverage_cost(const planning::CoverageNode& from, const planning::CoverageNode& to,
                       double geometric_s) const override;
  double local_cost(const planning::LocalNode& from, const planning::LocalNode& to,
                    double geometric_s) const override;
  std::vector<planning::ExtraViewpoint> extra_viewpoints(
      const planning::PolicyContext& context) override;
  // An object viewpoint of an instance at >= first_object_similarity (normalised).
  bool visit_first(const planning::LocalNode& node) const override;

  // The destination factors (for logs and tests): m_tsp / m_sop, 1 where unscaled.
  double coverage_factor(const planning::CoverageNode& to) const;
  double local_factor(const planning::LocalNode& to) const;

 private:
  SagePolicy(std::shared_ptr<SemanticField> field, const SagePolicyConfig& config)
      : field_(std::move(field)), config_(config) {}
  std::shared_ptr<SemanticField> field_;
  SagePolicyConfig config_;
  std::vector<planning::ExtraViewpoint> extras_;  // of the current cycle
};

// ---- the semantic-only ablation -----------------------------------------------------------

struct SemanticsPolicyConfig {
  // 1 - min(s(from), s(to)) instead of the degenerate 1 - s(to) (see the header comment).
  bool order_by_similarity = true;
  // Ties broken by travel: + this x the geometric cost (s) of the arc. Small enough that
  // similarity decides the order wherever it differs (1e-4 / s: 100 s of travel weigh as much
  // as 0.01 of similarity), it only orders nodes of equal similarity (e.g. the unknown zones,
  // all s = 0) by distance instead of by solver tie-breaking. 0: distance fully omitted.
  double distance_tie_break_per_s = 0.0;
  // Keep SAGE's object-frontier viewpoints in the SOP (the ablation replaces the costs only).
  bool object_viewpoints = true;
};
void declare_config(SemanticsPolicyConfig& c, common::ConfigDeclarer& d);

class SemanticsPolicy final : public planning::CostPolicy {
 public:
  // Error if `field` is null or the config is invalid.
  static common::Result<std::unique_ptr<SemanticsPolicy>> create(
      const SemanticsPolicyConfig& config, std::shared_ptr<SemanticField> field);

  std::string_view name() const override { return "semantics"; }
  void begin_cycle(const planning::PolicyContext& context) override;
  // geometric_s is ignored (the baseline omits travel distance), but for the optional
  // distance_tie_break_per_s term.
  double coverage_cost(const planning::CoverageNode& from, const planning::CoverageNode& to,
                       double geometric_s) const override;
  double local_cost(const planning::LocalNode& from, const planning::LocalNode& to,
                    double geometric_s) const override;
  std::vector<planning::ExtraViewpoint> extra_viewpoints(
      const planning::PolicyContext& context) override;

  // The sanitised similarity the costs use for a node (robot 1, unknown zone 0; a coverage
  // node of the SOP is an unknown zone if ctx.decomposition said so at begin_cycle()).
  double coverage_similarity(const planning::CoverageNode& node) const;
  double local_similarity(const planning::LocalNode& node) const;

 private:
  SemanticsPolicy(const SemanticsPolicyConfig& config, std::shared_ptr<SemanticField> field)
      : config_(config), field_(std::move(field)) {}
  double zone_similarity(planning::ZoneId zone) const;
  double arc_cost(double s_from, double s_to) const;
  double tie_break(double geometric_s) const;

  SemanticsPolicyConfig config_;
  std::shared_ptr<SemanticField> field_;
  std::vector<planning::ZoneId> unknown_zones_;   // of the current cycle, ascending
  std::vector<planning::ExtraViewpoint> extras_;  // of the current cycle
};

// falcon: planning::GeometricCostPolicy (field unused); sage, sage-paper (paper_faithful
// costs), semantics: the field is required.
common::Result<std::unique_ptr<planning::CostPolicy>> make_cost_policy(
    mission::Planner planner, std::shared_ptr<SemanticField> field,
    const SemanticsPolicyConfig& semantics_config = {}, const SagePolicyConfig& sage_config = {});

}  // namespace sage::semantics
