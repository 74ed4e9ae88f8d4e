#include "components/semantics/sage_cost.h"

#include "components/common/config.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

namespace sage::semantics {

using planning::CoverageNode;
using planning::LocalNode;

double sanitize_similarity(double s) { return std::isnan(s) ? 0.0 : std::clamp(s, -1.0, 1.0); }

double sanitize_confidence(double c) { return std::isnan(c) ? 0.0 : std::clamp(c, 0.0, 1.0); }

double u_frontier(double s_f, double c_f) {
  return (4.0 * sanitize_similarity(s_f) + 0.5 * sanitize_confidence(c_f)) / 4.5;
}

double m_sop(double s_f, double c_f) { return std::max(0.2, 1.0 - u_frontier(s_f, c_f)); }

double m_tsp(double s_r) {
  const double s = sanitize_similarity(s_r);
  // max(): 1 - 0.8 rounds to 0.2 - 2^-55; keep the stated bound exact.
  if (s > 0.5) return std::max(kMtspMin, 1.0 - 0.8 * (s - 0.5) / 0.5);
  if (s == 0.5) return 1.0;
  const double t = (0.5 - s) / 1.5;
  return 1.0 + 5.0 * t * t;
}

// ---- SagePolicy -----------------------------------------------------------------------------

void declare_config(SagePolicyConfig& c, common::ConfigDeclarer& d) {
  d.name("SagePolicyConfig");
  d.field("scale_object_viewpoints", c.scale_object_viewpoints);
  d.field("first_object_similarity", c.first_object_similarity, "1").in_range(0.0, 1.0);
}

SagePolicyConfig paper_faithful(SagePolicyConfig c) {
  c.scale_object_viewpoints = false;
  c.first_object_similarity = 0.0;
  return c;
}

common::Result<std::unique_ptr<SagePolicy>> SagePolicy::create(std::shared_ptr<SemanticField> field,
                                                               const SagePolicyConfig& config) {
  if (!field) return common::Error{"SagePolicy: no semantic field"};
  if (common::Status s = common::validate(config); !s.ok()) return s.error();
  return std::unique_ptr<SagePolicy>(new SagePolicy(std::move(field), config));
}

void SagePolicy::begin_cycle(const planning::PolicyContext& context) {
  extras_.clear();
  field_->on_cycle_begin(context);
  // No hook after the SOP: the cache is only read in on_cycle_begin (see the header).
  field_->on_sop_done();
}

double SagePolicy::coverage_factor(const CoverageNode& to) const {
  switch (to.kind) {
    case CoverageNode::Kind::kRobot:
      return 1.0;
    case CoverageNode::Kind::kUnknownZone:
      return m_tsp(0.0);  // e_R = 0 for unknown zones
    case CoverageNode::Kind::kFreeZone:
      return m_tsp(field_->region_similarity(to.zone).value_or(0.0));
  }
  return 1.0;
}

double SagePolicy::local_factor(const LocalNode& to) const {
  if (to.kind == LocalNode::Kind::kExtra && config_.scale_object_viewpoints) {
    if (to.extra_index < 0 || static_cast<size_t>(to.extra_index) >= extras_.size()) return 1.0;
    const uint64_t tag = extras_[static_cast<size_t>(to.extra_index)].tag;
    return m_sop(field_->object_similarity(tag).value_or(0.0), 1.0);
  }
  if (to.kind != LocalNode::Kind::kFrontier) return 1.0;  // extras, coverage, end: unscaled
  const FrontierSemantics f = field_->frontier_semantics(to.frontier);
  return m_sop(f.similarity, f.confidence);
}

bool SagePolicy::visit_first(const LocalNode& node) const {
  if (!(config_.first_object_similarity > 0.0) || node.kind != LocalNode::Kind::kExtra) {
    return false;
  }
  if (node.extra_index < 0 || static_cast<size_t>(node.extra_index) >= extras_.size()) {
    return false;
  }
  const auto s = field_->object_similarity(extras_[static_cast<size_t>(node.extra_index)].tag);
  return s && std::isfinite(*s) && *s >= config_.first_object_similarity;
}

double SagePolicy::coverage_cost(const CoverageNode&, const CoverageNode& to,
                                 double geometric_s) const {
  return geometric_s * coverage_factor(to);
}

double SagePolicy::local_cost(const LocalNode&, const LocalNode& to, double geometric_s) const {
  return geometric_s * local_factor(to);
}

std::vector<planning::ExtraViewpoint> SagePolicy::extra_viewpoints(
    const planning::PolicyContext& context) {
  extras_ = field_->object_viewpoints(context);
  return extras_;
}

// ---- SemanticsPolicy ------------------------------------------------------------------------

void declare_config(SemanticsPolicyConfig& c, common::ConfigDeclarer& d) {
  d.name("SemanticsPolicyConfig");
  d.field("order_by_similarity", c.order_by_similarity);
  d.field("object_viewpoints", c.object_viewpoints);
  d.field("distance_tie_break_per_s", c.distance_tie_break_per_s, "1/s").in_range(0.0, 0.01);
}

common::Result<std::unique_ptr<SemanticsPolicy>> SemanticsPolicy::create(
    const SemanticsPolicyConfig& config, std::shared_ptr<SemanticField> field) {
  if (common::Status s = common::validate(config); !s.ok()) return s.error();
  if (!field) return common::Error{"SemanticsPolicy: no semantic field"};
  return std::unique_ptr<SemanticsPolicy>(new SemanticsPolicy(config, std::move(field)));
}

void SemanticsPolicy::begin_cycle(const planning::PolicyContext& context) {
  unknown_zones_.clear();
  if (context.decomposition != nullptr) {
    for (const planning::Cell& cell : context.decomposition->cells()) {
      for (const planning::Zone& z : cell.zones) {
        if (z.kind == planning::ZoneKind::kUnknown) unknown_zones_.push_back(z.id);
      }
    }
    std::sort(unknown_zones_.begin(), unknown_zones_.end());
  }
  extras_.clear();
  field_->on_cycle_begin(context);
  field_->on_sop_done();
}

double SemanticsPolicy::zone_similarity(planning::ZoneId zone) const {
  if (std::binary_search(unknown_zones_.begin(), unknown_zones_.end(), zone)) return 0.0;
  return sanitize_similarity(field_->region_similarity(zone).value_or(0.0));
}

double SemanticsPolicy::coverage_similarity(const CoverageNode& node) const {
  switch (node.kind) {
    case CoverageNode::Kind::kRobot:
      return 1.0;
    case CoverageNode::Kind::kUnknownZone:
      return 0.0;
    case CoverageNode::Kind::kFreeZone:
      return zone_similarity(node.zone);
  }
  return 0.0;
}

double SemanticsPolicy::local_similarity(const LocalNode& node) const {
  switch (node.kind) {
    case LocalNode::Kind::kRobot:
      return 1.0;
    case LocalNode::Kind::kFrontier:
      return sanitize_similarity(field_->frontier_semantics(node.frontier).similarity);
    case LocalNode::Kind::kExtra: {
      if (node.extra_index < 0 || static_cast<size_t>(node.extra_index) >= extras_.size()) {
        return 0.0;
      }
      const uint64_t tag = extras_[static_cast<size_t>(node.extra_index)].tag;
      return sanitize_similarity(field_->object_similarity(tag).value_or(0.0));
    }
    case LocalNode::Kind::kCoverage:
      return zone_similarity(node.zone);
    case LocalNode::Kind::kEnd:
      return 0.0;
  }
  return 0.0;
}

double SemanticsPolicy::arc_cost(double s_from, double s_to) const {
  return 1.0 - (config_.order_by_similarity ? std::min(s_from, s_to) : s_to);
}

double SemanticsPolicy::tie_break(double geometric_s) const {
  if (!(config_.distance_tie_break_per_s > 0.0) || !std::isfinite(geometric_s)) return 0.0;
  return config_.distance_tie_break_per_s * std::max(0.0, geometric_s);
}

double SemanticsPolicy::coverage_cost(const CoverageNode& from, const CoverageNode& to,
                                      double geometric_s) const {
  return arc_cost(coverage_similarity(from), coverage_similarity(to)) + tie_break(geometric_s);
}

double SemanticsPolicy::local_cost(const LocalNode& from, const LocalNode& to,
                                   double geometric_s) const {
  if (to.kind == LocalNode::Kind::kEnd) return 0.0;  // the free end of the local path
  return arc_cost(local_similarity(from), local_similarity(to)) + tie_break(geometric_s);
}

std::vector<planning::ExtraViewpoint> SemanticsPolicy::extra_viewpoints(
    const planning::PolicyContext& context) {
  extras_.clear();
  if (config_.object_viewpoints) extras_ = field_->object_viewpoints(context);
  return extras_;
}

// ---- factory --------------------------------------------------------------------------------

common::Result<std::unique_ptr<planning::CostPolicy>> make_cost_policy(
    mission::Planner planner, std::shared_ptr<SemanticField> field,
    const SemanticsPolicyConfig& semantics_config, const SagePolicyConfig& sage_config) {
  switch (planner) {
    case mission::Planner::kFalcon:
    // ftu chooses its goals itself (components/ftu); the exploration manager only keeps the
    // frontiers it samples, with FALCON's geometric costs.
    case mission::Planner::kFtu:
      return std::unique_ptr<planning::CostPolicy>(new planning::GeometricCostPolicy());
    case mission::Planner::kSage:
    case mission::Planner::kSagePaper: {
      // sage-paper: the paper's cost exactly (object viewpoints unscaled).
      auto p = SagePolicy::create(std::move(field), planner == mission::Planner::kSagePaper
                                                        ? paper_faithful(sage_config)
                                                        : sage_config);
      if (!p.ok()) return p.error();
      return std::unique_ptr<planning::CostPolicy>(std::move(*p));
    }
    case mission::Planner::kSemantics: {
      auto p = SemanticsPolicy::create(semantics_config, std::move(field));
      if (!p.ok()) return p.error();
      return std::unique_ptr<planning::CostPolicy>(std::move(*p));
    }
  }
  return common::Error{"unknown planner"};
}

}  // namespace sage::semantics
