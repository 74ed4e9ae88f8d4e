#include "sim/oracle/oracle_encoder.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <set>
#include <utility>

#include <Eigen/Dense>

#include "components/common/config.h"
#include "sim/oracle/oracle_random.h"
#include "sim/scene/geometry.h"

namespace sage::sim::oracle {

using common::Error;
using common::Result;
using common::Status;

namespace {

constexpr int32_t kDenseIdLimit = 1 << 20;  // ids below use a flat id -> slot table
constexpr size_t kMinFreeDims = 16;         // dims left for per-instance directions

double dot_d(const double* a, const double* b, size_t n) {
  double s = 0;
  for (size_t i = 0; i < n; ++i) s += a[i] * b[i];
  return s;
}

// Removes the components of v along the first `count` orthonormal rows of `basis`
// (classical Gram-Schmidt, applied twice for numerical orthogonality).
void project_out(std::span<double> v, const std::vector<double>& basis, size_t count) {
  if (count == 0) return;
  const auto n = static_cast<Eigen::Index>(v.size());
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> b(
      basis.data(), static_cast<Eigen::Index>(count), n);
  Eigen::Map<Eigen::VectorXd> x(v.data(), n);
  for (int pass = 0; pass < 2; ++pass) {
    const Eigen::VectorXd p = b * x;
    x.noalias() -= b.transpose() * p;
  }
}

bool normalize_d(std::span<double> v) {
  const double n = std::sqrt(dot_d(v.data(), v.data(), v.size()));
  if (!(n > 0.0) || !std::isfinite(n)) return false;
  for (double& x : v) x /= n;
  return true;
}

std::string group_key(const CategoryInfo& info) {
  return info.related_group.empty() ? "solo:" + info.name : "group:" + info.related_group;
}

}  // namespace

void declare_config(OracleConfig& c, common::ConfigDeclarer& d) {
  d.name("OracleConfig");
  d.field("dim", c.dim).in_range(32, 8192);
  d.field("grid_rows", c.grid_rows).in_range(1, 64);
  d.field("grid_cols", c.grid_cols).in_range(1, 64);
  d.field("crop_mode", c.crop_mode).one_of({"center", "squash"});
  d.field("same_category_similarity", c.same_category_similarity).in_range(0.0, 0.95);
  d.field("related_similarity", c.related_similarity).in_range(0.0, 0.95);
  d.field("unrelated_object_similarity", c.unrelated_object_similarity).in_range(0.0, 0.95);
  d.field("structure_similarity", c.structure_similarity).in_range(0.0, 0.95);
  d.field("no_return_similarity", c.no_return_similarity).in_range(0.0, 0.95);
  d.field("unknown_query_similarity", c.unknown_query_similarity).in_range(0.0, 0.95);
  d.field("image_unrelated_similarity", c.image_unrelated_similarity).in_range(0.05, 0.95);
  d.field("text_unrelated_similarity", c.text_unrelated_similarity).in_range(0.05, 0.95);
  d.field("falloff_near_m", c.falloff_near_m, "m").in_range(0.0, 1000.0);
  d.field("falloff_far_m", c.falloff_far_m, "m").in_range(0.0, 10000.0);
  d.field("noise_sigma", c.noise_sigma).in_range(0.0, 0.2);
  d.field("confusion_probability", c.confusion_probability).in_range(0.0, 1.0);
  d.field("confusion_weight", c.confusion_weight).in_range(0.0, 1.0);
  d.field("seed", c.seed);
  d.field("model_id", c.model_id).non_empty();
  d.check(c.same_category_similarity > c.related_similarity &&
              c.related_similarity > c.unrelated_object_similarity &&
              c.unrelated_object_similarity > c.structure_similarity &&
              c.structure_similarity >= c.no_return_similarity,
          "levels must satisfy same_category > related > unrelated_object > structure >= "
          "no_return");
  d.check(c.unknown_query_similarity < c.unrelated_object_similarity,
          "unknown_query_similarity must be < unrelated_object_similarity");
  d.check(c.falloff_near_m < c.falloff_far_m, "falloff_near_m must be < falloff_far_m");
}

std::vector<OracleObject> oracle_objects(const Scene& scene) {
  std::vector<OracleObject> out;
  out.reserve(scene.objects.size());
  for (const SceneObject& o : scene.objects) {
    const AxisAlignedBox box = aabb_of(o.bounds);
    out.push_back({o.instance_id, o.category, 0.5 * (box.min + box.max), box.max - box.min});
  }
  return out;
}

Result<std::unique_ptr<OracleEncoder>> OracleEncoder::create(const OracleConfig& config,
                                                             const CategoryTable& table) {
  if (Status s = common::validate(config); !s.ok()) {
    return Error{"OracleConfig: " + s.error().message};
  }
  std::unique_ptr<OracleEncoder> e(new OracleEncoder());
  e->config_ = config;
  e->table_ = table;
  e->crop_mode_ = *clip::parse_crop_mode(config.crop_mode);
  const size_t dim = config.dim;

  // ---- Mixing coefficients (see the header). Levels are scaled by the noise gain k so
  // that the mean similarity after noise + normalisation matches the configured level.
  const double k =
      std::sqrt(1.0 + static_cast<double>(dim) * config.noise_sigma * config.noise_sigma);
  const double S = k * config.same_category_similarity, R = k * config.related_similarity,
               U = k * config.unrelated_object_similarity, W = k * config.structure_similarity,
               B = k * config.no_return_similarity, Q = k * config.unknown_query_similarity;
  const double Iu = config.image_unrelated_similarity, Tu = config.text_unrelated_similarity;
  Coefficients& c = e->k_;
  c.beta = c.gamma = std::sqrt((1.0 - Tu) / 2.0);
  c.a = std::sqrt(U * std::sqrt(Iu / Tu));
  c.alpha = U / c.a;
  c.b = (R - U) / c.beta;
  c.c = (S - R) / c.gamma;
  const double mu2 = Iu - c.a * c.a;
  const double tau2 = Tu - c.alpha * c.alpha;
  const double nu2 = 1.0 - Iu - c.b * c.b - c.c * c.c;
  c.a_structure = W / c.alpha;
  c.a_no_return = B / c.alpha;
  c.alpha_unknown = Q / c.a;
  auto infeasible = [&](const std::string& what) -> Error {
    return Error{"OracleConfig: similarity levels cannot be realised (" + what +
                 "); lower the levels or noise_sigma, or change image_unrelated_similarity / "
                 "text_unrelated_similarity"};
  };
  if (mu2 < 0.0 || tau2 < 0.0) {
    return infeasible("unrelated_object * noise gain > sqrt(image_unrelated * text_unrelated)");
  }
  if (nu2 < 0.0) return infeasible("same_category - unrelated_object too large");
  if (c.a_structure * c.a_structure + mu2 > 1.0 || c.a_no_return * c.a_no_return + mu2 > 1.0) {
    return infeasible("structure / no_return too large");
  }
  if (c.alpha_unknown * c.alpha_unknown + tau2 > 1.0) {
    return infeasible("unknown_query too large");
  }
  c.mu = std::sqrt(mu2);
  c.tau = std::sqrt(tau2);
  c.nu = std::sqrt(nu2);

  // ---- Semantic basis: fixed directions, then groups and categories (sorted names).
  std::vector<std::pair<std::string, std::string>> entries = {
      {"offset", ""},         {"image_mean", ""},    {"text_mean", ""},
      {"structure", ""},      {"no_return", ""},     {"far", ""},
      {"unknown_object", ""}, {"unknown_query", ""}, {"mixture", ""}};
  std::set<std::string> groups, categories;
  for (const CategoryInfo& info : table.categories()) {
    groups.insert(group_key(info));
    categories.insert(info.name);
    e->group_of_[info.name] = group_key(info);
  }
  for (const auto& g : groups) entries.emplace_back("group", g);
  for (const auto& n : categories) entries.emplace_back("category", n);
  if (entries.size() + kMinFreeDims > dim) {
    return Error{"OracleConfig: dim " + std::to_string(dim) +
                 " too small for the category table (" + std::to_string(entries.size()) +
                 " semantic directions + " + std::to_string(kMinFreeDims) + " free)"};
  }
  e->basis_.assign(entries.size() * dim, 0.0);
  const uint64_t salt = hash_bytes(0, config.model_id);
  for (size_t i = 0; i < entries.size(); ++i) {
    std::span<double> v(e->basis_.data() + i * dim, dim);
    Rng rng(hash_bytes(hash_bytes(salt, entries[i].first), entries[i].second));
    rng.gaussians(v);
    project_out(v, e->basis_, i);
    if (!normalize_d(v)) return Error{"OracleEncoder: degenerate basis direction"};
    const auto& [kind, name] = entries[i];
    if (kind == "group") e->group_dir_[name] = i;
    if (kind == "category") e->category_dir_[name] = i;
  }
  e->basis_count_ = entries.size();
  e->offset_ = 0;
  e->image_mean_ = 1;
  e->text_mean_ = 2;
  e->structure_ = 3;
  e->no_return_ = 4;
  e->far_ = 5;
  e->unknown_object_ = 6;
  e->unknown_query_ = 7;
  e->mixture_index_ = 8;
  e->mixture_.assign(dim, 0.0f);
  for (size_t i = 0; i < dim; ++i) {
    e->mixture_[i] = static_cast<float>(e->basis_[e->mixture_index_ * dim + i]);
  }
  if (Status s = e->set_ground_truth({}); !s.ok()) return s.error();
  return e;
}

Status OracleEncoder::set_ground_truth(std::vector<OracleObject> objects) {
  std::set<int32_t> ids;
  int32_t max_id = 0;
  for (const OracleObject& o : objects) {
    const std::string what = "ground truth object " + std::to_string(o.instance_id);
    if (o.instance_id <= 0) return Error{what + ": instance id must be > 0"};
    if (!ids.insert(o.instance_id).second) return Error{what + ": duplicate instance id"};
    if (category_dir_.count(o.category) == 0) {
      return Error{what + ": category '" + o.category + "' is not in the category table"};
    }
    if (!o.box_center_m.allFinite() || !o.box_size_m.allFinite()) {
      return Error{what + ": non-finite box"};
    }
    if ((o.box_size_m.array() < 0.0).any()) return Error{what + ": negative box size"};
    max_id = std::max(max_id, o.instance_id);
  }

  const size_t dim = config_.dim;
  const size_t slots = kFirstObjectSlot + objects.size();
  image_protos_.assign(slots * dim, 0.0f);
  std::vector<double> v(dim);
  auto add = [&](size_t basis_row, double w) {
    const double* b = basis_.data() + basis_row * dim;
    for (size_t i = 0; i < dim; ++i) v[i] += w * b[i];
  };
  auto store = [&](uint32_t slot) {
    normalize_d(v);  // unit up to rounding already
    for (size_t i = 0; i < dim; ++i) image_protos_[slot * dim + i] = static_cast<float>(v[i]);
    std::fill(v.begin(), v.end(), 0.0);
  };
  const Coefficients& c = k_;
  auto offset_mean = [&](double a) {
    add(offset_, a);
    add(image_mean_, c.mu);
  };
  const double mu2 = c.mu * c.mu;
  offset_mean(c.a_structure);
  add(structure_, std::sqrt(std::max(0.0, 1.0 - c.a_structure * c.a_structure - mu2)));
  store(kStructureSlot);
  offset_mean(c.a_no_return);
  add(no_return_, std::sqrt(std::max(0.0, 1.0 - c.a_no_return * c.a_no_return - mu2)));
  store(kNoReturnSlot);
  offset_mean(c.a_structure);
  add(far_, std::sqrt(std::max(0.0, 1.0 - c.a_structure * c.a_structure - mu2)));
  store(kFarSlot);
  offset_mean(c.a);
  add(unknown_object_, std::sqrt(std::max(0.0, 1.0 - c.a * c.a - mu2)));
  store(kUnknownSlot);

  boxes_.clear();
  boxes_.reserve(objects.size());
  // Confusions: with confusion_probability, another category of the scene (sorted names, so
  // the choice depends only on the seed, the instance id and the scene's categories).
  std::vector<std::string> scene_categories;
  for (const OracleObject& o : objects) scene_categories.push_back(o.category);
  std::sort(scene_categories.begin(), scene_categories.end());
  scene_categories.erase(std::unique(scene_categories.begin(), scene_categories.end()),
                         scene_categories.end());
  confused_.assign(objects.size(), "");
  const uint64_t confusion_salt =
      hash_u64(hash_bytes(hash_bytes(0, config_.model_id), "confusion"), config_.seed);
  for (size_t j = 0; j < objects.size() && config_.confusion_probability > 0.0; ++j) {
    const uint64_t h = hash_u64(confusion_salt, static_cast<uint64_t>(objects[j].instance_id));
    const double u = static_cast<double>(h >> 11) * 0x1.0p-53;
    if (u >= config_.confusion_probability || scene_categories.size() < 2) continue;
    std::vector<const std::string*> others;
    for (const auto& cat : scene_categories) {
      if (cat != objects[j].category) others.push_back(&cat);
    }
    confused_[j] = *others[static_cast<size_t>(mix64(h) % others.size())];
  }
  std::vector<double> n(dim);
  const uint64_t salt = hash_bytes(hash_bytes(0, config_.model_id), "instance");
  for (size_t j = 0; j < objects.size(); ++j) {
    const OracleObject& o = objects[j];
    offset_mean(c.a);
    const double w = confused_[j].empty() ? 0.0 : config_.confusion_weight;
    add(group_dir_.at(group_of_.at(o.category)), c.b * (1.0 - w));
    add(category_dir_.at(o.category), c.c * (1.0 - w));
    if (w > 0.0) {
      add(group_dir_.at(group_of_.at(confused_[j])), c.b * w);
      add(category_dir_.at(confused_[j]), c.c * w);
    }
    if (c.nu > 0.0) {
      Rng rng(hash_bytes(hash_u64(salt, static_cast<uint64_t>(o.instance_id)), o.category));
      rng.gaussians(std::span<double>(n));
      project_out(n, basis_, basis_count_);
      if (!normalize_d(n)) return Error{"OracleEncoder: degenerate instance direction"};
      for (size_t i = 0; i < dim; ++i) v[i] += c.nu * n[i];
    }
    store(static_cast<uint32_t>(kFirstObjectSlot + j));
    const Eigen::Vector3d half = 0.5 * o.box_size_m;
    boxes_.push_back({o.box_center_m - half, o.box_center_m + half});
  }

  dense_slot_.assign(static_cast<size_t>(std::min(max_id, kDenseIdLimit)) + 1, 0);
  sparse_slot_.clear();
  for (size_t j = 0; j < objects.size(); ++j) {
    const int32_t id = objects[j].instance_id;
    const auto slot = static_cast<uint32_t>(kFirstObjectSlot + j);
    if (static_cast<size_t>(id) < dense_slot_.size()) {
      dense_slot_[static_cast<size_t>(id)] = static_cast<int32_t>(slot);
    } else {
      sparse_slot_[id] = slot;
    }
  }
  objects_ = std::move(objects);

  const size_t patches = static_cast<size_t>(config_.grid_rows) * config_.grid_cols;
  counts_.assign((patches + 1) * slots, 0);  // + the global accumulator
  touched_.assign(patches + 1, {});
  for (auto& t : touched_) t.reserve(16);
  touched_counts_.reserve(slots);
  strength_.assign(slots, 1.0f);
  mix_.assign(dim, 0.0);
  return common::ok_status();
}

std::string OracleEncoder::confused_category(int32_t instance_id) const {
  for (size_t j = 0; j < objects_.size(); ++j) {
    if (objects_[j].instance_id == instance_id) return confused_[j];
  }
  return "";
}

Result<OracleConfig> oracle_profile(std::string_view name) {
  OracleConfig c;
  if (name == "default") return c;
  if (name == "pessimistic") {
    // Closer to what dense CLIP patch features give (docs/clip.md, "Oracle profiles"): a
    // target only a few hundredths above related furniture, everything else close behind,
    // instance-level confusions, twice the noise, small and far objects fading sooner.
    c.same_category_similarity = 0.26;
    c.related_similarity = 0.22;
    c.unrelated_object_similarity = 0.16;
    c.structure_similarity = 0.12;
    c.no_return_similarity = 0.09;
    c.unknown_query_similarity = 0.10;
    c.noise_sigma = 0.02;
    c.falloff_near_m = 2.0;
    c.falloff_far_m = 7.0;
    c.confusion_probability = 0.2;
    c.confusion_weight = 0.8;
    c.model_id = "oracle-pessimistic-v1";
    return c;
  }
  return Error{"unknown oracle profile '" + std::string(name) + "' (default, pessimistic)"};
}

uint32_t OracleEncoder::slot_of(int32_t id) const {
  if (id < 0) return kNoReturnSlot;
  if (id == 0) return kStructureSlot;
  if (static_cast<size_t>(id) < dense_slot_.size()) {
    const int32_t s = dense_slot_[static_cast<size_t>(id)];
    return s != 0 ? static_cast<uint32_t>(s) : kUnknownSlot;
  }
  const auto it = sparse_slot_.find(id);
  return it != sparse_slot_.end() ? it->second : kUnknownSlot;
}

std::span<const float> OracleEncoder::image_prototype(int32_t instance_id) const {
  return row(slot_of(instance_id));
}

Status OracleEncoder::compose(std::span<const uint32_t> slots, std::span<const uint32_t> counts,
                              uint64_t noise_key, std::span<float> out) {
  const size_t dim = config_.dim;
  uint64_t total = 0;
  for (uint32_t n : counts) total += n;
  if (total == 0) return Error{"OracleEncoder: empty patch"};
  std::fill(mix_.begin(), mix_.end(), 0.0);
  double far_weight = 0.0;
  auto add = [&](std::span<const float> p, double w) {
    for (size_t i = 0; i < dim; ++i) mix_[i] += w * static_cast<double>(p[i]);
  };
  for (size_t i = 0; i < slots.size(); ++i) {
    const double w = static_cast<double>(counts[i]) / static_cast<double>(total);
    const uint32_t slot = slots[i];
    const double s = slot >= kFirstObjectSlot ? static_cast<double>(strength_[slot]) : 1.0;
    if (s > 0.0) add(row(slot), w * s);
    far_weight += w * (1.0 - s);
  }
  if (far_weight > 0.0) add(row(kFarSlot), far_weight);
  // Fill the norm lost by mixing with a direction that no text reaches.
  const double rest = 1.0 - dot_d(mix_.data(), mix_.data(), dim);
  if (rest > 1e-6) add(mixture_, std::sqrt(rest));
  if (config_.noise_sigma > 0.0) {
    Rng rng(noise_key);
    std::span<float> noise = out;  // reuse `out` as the noise buffer
    rng.gaussians(noise);
    for (size_t i = 0; i < dim; ++i) {
      mix_[i] += config_.noise_sigma * static_cast<double>(noise[i]);
    }
  }
  if (!normalize_d(mix_)) return Error{"OracleEncoder: zero embedding"};
  for (size_t i = 0; i < dim; ++i) out[i] = static_cast<float>(mix_[i]);
  return common::ok_status();
}

Result<clip::PatchEmbeddings> OracleEncoder::encode_image(const common::Image& rgb,
                                                          const clip::SimulatedPerception* sim) {
  using common::Encoding;
  if (rgb.encoding != Encoding::kRgb8 && rgb.encoding != Encoding::kBgr8) {
    return Error{"oracle encoder: colour image encoding must be rgb8 or bgr8, got " +
                 std::string(common::to_string(rgb.encoding))};
  }
  if (Status s = rgb.validate(); !s.ok())
    return Error{"oracle encoder: colour image: " + s.error().message};
  if (sim == nullptr || sim->instance == nullptr) {
    return Error{"oracle encoder: needs the simulator's instance image (simulated perception)"};
  }
  const common::Image& inst = *sim->instance;
  if (inst.encoding != Encoding::kInstance32SC1) {
    return Error{"oracle encoder: instance image encoding must be 32SC1, got " +
                 std::string(common::to_string(inst.encoding))};
  }
  if (Status s = inst.validate(); !s.ok()) {
    return Error{"oracle encoder: instance image: " + s.error().message};
  }
  if (inst.width != rgb.width || inst.height != rgb.height) {
    return Error{"oracle encoder: instance image " + std::to_string(inst.width) + "x" +
                 std::to_string(inst.height) + " != colour image " + std::to_string(rgb.width) +
                 "x" + std::to_string(rgb.height)};
  }
  if (sim->camera_position_m && !sim->camera_position_m->allFinite()) {
    return Error{"oracle encoder: non-finite camera position"};
  }
  const uint32_t rows = config_.grid_rows, cols = config_.grid_cols;
  const size_t dim = config_.dim;
  const clip::CropRect crop = clip::grid_crop(rgb.width, rgb.height, crop_mode_);
  if (crop.width < static_cast<float>(cols) || crop.height < static_cast<float>(rows)) {
    return Error{"oracle encoder: crop " + std::to_string(crop.width) + "x" +
                 std::to_string(crop.height) + " px is smaller than the " + std::to_string(rows) +
                 "x" + std::to_string(cols) + " grid"};
  }

  // ---- Pixel -> patch column / row (pixel centre inside the patch rectangle).
  auto build_lut = [](std::vector<int32_t>& lut, uint32_t n, double origin, double extent,
                      uint32_t cells) {
    lut.resize(n);
    for (uint32_t i = 0; i < n; ++i) {
      const double p = static_cast<double>(i) + 0.5 - origin;
      if (p < 0.0 || p >= extent) {
        lut[i] = -1;
      } else {
        const auto cell = static_cast<int32_t>(std::floor(p * cells / extent));
        lut[i] = std::min(cell, static_cast<int32_t>(cells) - 1);
      }
    }
  };
  build_lut(col_of_x_, inst.width, crop.x, crop.width, cols);
  build_lut(row_of_y_, inst.height, crop.y, crop.height, rows);
  uint32_t x_begin = 0, x_end = inst.width;
  while (x_begin < x_end && col_of_x_[x_begin] < 0) ++x_begin;
  while (x_end > x_begin && col_of_x_[x_end - 1] < 0) --x_end;

  // ---- Distance falloff per object slot.
  const size_t slots = kFirstObjectSlot + objects_.size();
  if (sim->camera_position_m) {
    const double near = config_.falloff_near_m, far = config_.falloff_far_m;
    for (size_t j = 0; j < boxes_.size(); ++j) {
      const double d = box_distance(boxes_[j].min_m, boxes_[j].max_m, *sim->camera_position_m);
      const double s = d <= near ? 1.0 : d >= far ? 0.0 : (far - d) / (far - near);
      strength_[kFirstObjectSlot + j] = static_cast<float>(s);
    }
  } else {
    std::fill(strength_.begin(), strength_.end(), 1.0f);
  }

  // ---- Histogram: one pass over the crop, per patch counts per slot.
  int32_t unknown_id = 0;
  for (uint32_t y = 0; y < inst.height; ++y) {
    const int32_t pr = row_of_y_[y];
    if (pr < 0) continue;
    const uint8_t* px = inst.data.data() + static_cast<size_t>(y) * inst.step;
    const size_t patch0 = static_cast<size_t>(pr) * cols;
    uint32_t* counts = counts_.data() + patch0 * slots;
    int32_t last_id = 0;
    uint32_t last_slot = slot_of(0);
    for (uint32_t x = x_begin; x < x_end; ++x) {
      int32_t id;
      std::memcpy(&id, px + static_cast<size_t>(x) * 4, 4);
      if (id != last_id) {
        last_id = id;
        last_slot = slot_of(id);
        if (last_slot == kUnknownSlot) unknown_id = id;
      }
      const auto pc = static_cast<size_t>(col_of_x_[x]);
      uint32_t& n = counts[pc * slots + last_slot];
      if (n++ == 0) touched_[patch0 + pc].push_back(last_slot);
    }
  }

  // ---- Compose every patch, accumulate the global histogram, reset the counts.
  clip::PatchEmbeddings out;
  out.model_id = config_.model_id;
  out.feature_type = "oracle";
  out.rows = rows;
  out.cols = cols;
  out.dim = config_.dim;
  out.image_width = rgb.width;
  out.image_height = rgb.height;
  out.crop = crop;
  out.global.resize(dim);
  out.patches.resize(static_cast<size_t>(rows) * cols * dim);
  const size_t patches = static_cast<size_t>(rows) * cols;
  const uint64_t frame_key = hash_u64(hash_u64(0x5A6E0AC1Eull, config_.seed),
                                      static_cast<uint64_t>(rgb.stamp.nanoseconds()));
  uint32_t* global = counts_.data() + patches * slots;
  std::vector<uint32_t>& global_touched = touched_[patches];
  Status status = common::ok_status();
  for (size_t p = 0; p < patches; ++p) {
    uint32_t* counts = counts_.data() + p * slots;
    touched_counts_.clear();
    for (uint32_t s : touched_[p]) {
      touched_counts_.push_back(counts[s]);
      if (global[s] == 0) global_touched.push_back(s);
      global[s] += counts[s];
      counts[s] = 0;
    }
    if (status.ok()) {
      status = compose(touched_[p], touched_counts_, hash_u64(frame_key, p),
                       std::span<float>(out.patches.data() + p * dim, dim));
    }
    touched_[p].clear();
  }
  touched_counts_.clear();
  for (uint32_t s : global_touched) touched_counts_.push_back(global[s]);
  const uint64_t unknown_pixels = global[kUnknownSlot];
  if (status.ok()) {
    status = compose(global_touched, touched_counts_, hash_u64(frame_key, patches), out.global);
  }
  for (uint32_t s : global_touched) global[s] = 0;
  global_touched.clear();
  if (!status.ok()) return status.error();

  ++stats_.frames;
  if (unknown_pixels > 0) {
    stats_.unknown_id_pixels += unknown_pixels;
    ++stats_.unknown_id_frames;
    stats_.last_unknown_id = unknown_id;
  }
  return out;
}

std::vector<double> OracleEncoder::text_vector(const std::set<std::string>& targets) const {
  const size_t dim = config_.dim;
  const Coefficients& c = k_;
  std::vector<double> v(dim, 0.0);
  auto add = [&](size_t basis_row, double w) {
    const double* b = basis_.data() + basis_row * dim;
    for (size_t i = 0; i < dim; ++i) v[i] += w * b[i];
  };
  if (targets.empty()) {
    add(offset_, c.alpha_unknown);
    add(text_mean_, c.tau);
    add(unknown_query_,
        std::sqrt(std::max(0.0, 1.0 - c.alpha_unknown * c.alpha_unknown - c.tau * c.tau)));
    return v;
  }
  std::set<std::string> groups;
  for (const auto& t : targets) groups.insert(group_of_.at(t));
  const double tau2 = 1.0 - c.alpha * c.alpha -
                      static_cast<double>(groups.size()) * c.beta * c.beta -
                      static_cast<double>(targets.size()) * c.gamma * c.gamma;
  if (tau2 >= 0.0) {
    add(offset_, c.alpha);
    add(text_mean_, std::sqrt(tau2));
    for (const auto& g : groups) add(group_dir_.at(g), c.beta);
    for (const auto& t : targets) add(category_dir_.at(t), c.gamma);
  } else {
    // Too many targets for one unit vector at full level: the normalised mean.
    for (const auto& t : targets) {
      const std::vector<double> one = text_vector({t});
      for (size_t i = 0; i < dim; ++i) v[i] += one[i];
    }
  }
  normalize_d(v);
  return v;
}

Result<clip::TextEmbedding> OracleEncoder::encode_text(std::string_view text) {
  const std::vector<double> v = text_vector(table_.relevant_categories(text));
  clip::TextEmbedding out;
  out.model_id = config_.model_id;
  out.text = std::string(text);
  out.embedding.resize(v.size());
  for (size_t i = 0; i < v.size(); ++i) out.embedding[i] = static_cast<float>(v[i]);
  if (!clip::l2_normalize(out.embedding)) return Error{"oracle encoder: zero text embedding"};
  return out;
}

}  // namespace sage::sim::oracle
