// Tests of the simulation oracle CLIP encoder (simulated perception): similarity levels
// and their statistics under noise, text mapping through the category table, coverage
// weighting, distance falloff, determinism, errors, and the optimised patch accumulation
// against a brute-force per-pixel reference.
#include "sim/oracle/oracle_encoder.h"

#include "components/common/config.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <optional>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace sage::sim::oracle {
namespace {

using clip::PatchEmbeddings;
using clip::SimulatedPerception;
using common::Encoding;
using common::Image;
using common::Time;

const CategoryTable& table() { return CategoryTable::default_table(); }

std::unique_ptr<OracleEncoder> make(const OracleConfig& cfg = {}) {
  auto r = OracleEncoder::create(cfg, table());
  EXPECT_TRUE(r.ok()) << r.error().message;
  return std::move(r).value();
}

OracleConfig noise_free() {
  OracleConfig c;
  c.noise_sigma = 0.0;
  return c;
}

Image rgb_image(uint32_t w, uint32_t h, Time stamp = {}) {
  return Image::create(w, h, Encoding::kRgb8, stamp);
}
Image instance_image(uint32_t w, uint32_t h, int32_t fill) {
  Image img = Image::create(w, h, Encoding::kInstance32SC1);
  for (uint32_t y = 0; y < h; ++y) {
    for (uint32_t x = 0; x < w; ++x) img.set<int32_t>(x, y, fill);
  }
  return img;
}
// Paints pixels [x0, x1) x [y0, y1), clipped to the image.
void paint(Image& img, int64_t x0, int64_t y0, int64_t x1, int64_t y1, int32_t id) {
  for (int64_t y = std::max<int64_t>(0, y0); y < std::min<int64_t>(img.height, y1); ++y) {
    for (int64_t x = std::max<int64_t>(0, x0); x < std::min<int64_t>(img.width, x1); ++x) {
      img.set<int32_t>(static_cast<uint32_t>(x), static_cast<uint32_t>(y), id);
    }
  }
}

// Pixel ranges [first, last) whose centres lie in patch cell i of n over [origin, origin+extent).
std::pair<int64_t, int64_t> cell_pixels(double origin, double extent, uint32_t n, uint32_t i) {
  const double lo = origin + extent * i / n, hi = origin + extent * (i + 1) / n;
  return {static_cast<int64_t>(std::ceil(lo - 0.5)), static_cast<int64_t>(std::ceil(hi - 0.5))};
}
void paint_patch(Image& img, const clip::CropRect& crop, const OracleConfig& cfg, uint32_t r,
                 uint32_t c, int32_t id) {
  const auto [x0, x1] = cell_pixels(crop.x, crop.width, cfg.grid_cols, c);
  const auto [y0, y1] = cell_pixels(crop.y, crop.height, cfg.grid_rows, r);
  paint(img, x0, y0, x1, y1, id);
}

double sim(std::span<const float> a, std::span<const float> b) {
  return static_cast<double>(clip::dot(a, b));
}

std::vector<float> text(OracleEncoder& enc, const std::string& q) {
  auto r = enc.encode_text(q);
  EXPECT_TRUE(r.ok());
  EXPECT_EQ(r->embedding.size(), enc.dim());
  return r->embedding;
}

PatchEmbeddings encode(OracleEncoder& enc, const Image& inst, const Image& rgb,
                       std::optional<Eigen::Vector3d> cam = std::nullopt) {
  SimulatedPerception sp{&inst, cam};
  auto r = enc.encode_image(rgb, &sp);
  EXPECT_TRUE(r.ok()) << r.error().message;
  if (!r.ok()) return {};
  const common::Status v = r->validate();
  EXPECT_TRUE(v.ok()) << v.error().message;
  return std::move(r).value();
}

// One object per category (id = index + 1), boxes 0.5 m wide centred 1 m ahead.
std::vector<OracleObject> one_per_category() {
  std::vector<OracleObject> out;
  int32_t id = 1;
  for (const auto& c : table().categories()) {
    out.push_back({id++, c.name, Eigen::Vector3d(1.0, 0.0, 0.0), Eigen::Vector3d::Constant(0.5)});
  }
  return out;
}
int32_t id_of(const std::vector<OracleObject>& gt, const std::string& category) {
  for (const auto& o : gt) {
    if (o.category == category) return o.instance_id;
  }
  ADD_FAILURE() << "no object of " << category;
  return 0;
}

// ---------------------------------------------------------------- brute-force reference

double box_distance_ref(const OracleObject& o, const Eigen::Vector3d& p) {
  double d2 = 0;
  for (int i = 0; i < 3; ++i) {
    const double lo = o.box_center_m[i] - o.box_size_m[i] / 2,
                 hi = o.box_center_m[i] + o.box_size_m[i] / 2;
    const double d = p[i] < lo ? lo - p[i] : p[i] > hi ? p[i] - hi : 0.0;
    d2 += d * d;
  }
  return std::sqrt(d2);
}

// Recomputes embeddings (noise_sigma must be 0) from per-pixel counts, checking every pixel
// against every patch rectangle, and the encoder's public prototypes.
struct Reference {
  std::vector<std::vector<double>> patches;
  std::vector<double> global;
};
Reference reference_encode(const OracleEncoder& enc, const Image& inst,
                           std::optional<Eigen::Vector3d> cam,
                           const std::vector<OracleObject>& gt) {
  const OracleConfig& cfg = enc.config();
  const clip::CropRect crop =
      clip::grid_crop(inst.width, inst.height, *clip::parse_crop_mode(cfg.crop_mode));
  std::map<int32_t, const OracleObject*> by_id;
  for (const auto& o : gt) by_id[o.instance_id] = &o;
  auto embed = [&](const std::map<int32_t, int64_t>& counts) {
    int64_t total = 0;
    for (const auto& [id, n] : counts) total += n;
    std::vector<double> m(cfg.dim, 0.0);
    auto add = [&](std::span<const float> p, double w) {
      for (size_t i = 0; i < m.size(); ++i) m[i] += w * static_cast<double>(p[i]);
    };
    for (const auto& [id, n] : counts) {
      const double w = static_cast<double>(n) / static_cast<double>(total);
      double s = 1.0;
      const auto it = by_id.find(id);
      if (it != by_id.end() && cam) {
        const double d = box_distance_ref(*it->second, *cam);
        s = std::clamp((cfg.falloff_far_m - d) / (cfg.falloff_far_m - cfg.falloff_near_m), 0.0,
                       1.0);
      }
      add(enc.image_prototype(id), w * s);
      add(enc.far_prototype(), w * (1.0 - s));
    }
    double n2 = 0;
    for (double x : m) n2 += x * x;
    if (1.0 - n2 > 1e-6) add(enc.mixture_direction(), std::sqrt(1.0 - n2));
    double n = 0;
    for (double x : m) n += x * x;
    n = std::sqrt(n);
    for (double& x : m) x /= n;
    return m;
  };
  Reference ref;
  std::map<int32_t, int64_t> all;
  for (uint32_t r = 0; r < cfg.grid_rows; ++r) {
    for (uint32_t c = 0; c < cfg.grid_cols; ++c) {
      const double x0 =
          static_cast<double>(crop.x) + static_cast<double>(crop.width) * c / cfg.grid_cols;
      const double x1 =
          static_cast<double>(crop.x) + static_cast<double>(crop.width) * (c + 1) / cfg.grid_cols;
      const double y0 =
          static_cast<double>(crop.y) + static_cast<double>(crop.height) * r / cfg.grid_rows;
      const double y1 =
          static_cast<double>(crop.y) + static_cast<double>(crop.height) * (r + 1) / cfg.grid_rows;
      std::map<int32_t, int64_t> counts;
      for (uint32_t y = 0; y < inst.height; ++y) {
        for (uint32_t x = 0; x < inst.width; ++x) {
          const double cx = x + 0.5, cy = y + 0.5;
          if (cx >= x0 && cx < x1 && cy >= y0 && cy < y1) {
            int32_t id = inst.at<int32_t>(x, y);
            if (id < 0) id = -1;
            ++counts[id];
            ++all[id];
          }
        }
      }
      ref.patches.push_back(embed(counts));
    }
  }
  ref.global = embed(all);
  return ref;
}

double max_abs_diff(std::span<const float> a, const std::vector<double>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(static_cast<double>(a[i]) - b[i]));
  return m;
}

// ---------------------------------------------------------------- tests

TEST(OracleEncoder, InterfaceIdentity) {
  auto enc = make();
  EXPECT_EQ(enc->model_id(), "oracle-v1");
  EXPECT_EQ(enc->backend(), "oracle");
  EXPECT_EQ(enc->feature_type(), "oracle");
  EXPECT_EQ(enc->dim(), 512u);
  EXPECT_TRUE(enc->needs_simulated_perception());
  const clip::Encoder& base = *enc;
  EXPECT_TRUE(base.needs_simulated_perception());
}

TEST(OracleEncoder, NoiseFreeLevelsAreExact) {
  auto enc = make(noise_free());
  const auto gt = one_per_category();
  ASSERT_TRUE(enc->set_ground_truth(gt).ok());
  const auto chair = text(*enc, "chair");
  EXPECT_NEAR(sim(chair, enc->image_prototype(id_of(gt, "Chair"))), 0.30, 1e-5);
  EXPECT_NEAR(sim(chair, enc->image_prototype(id_of(gt, "Sofa"))), 0.20, 1e-5);
  EXPECT_NEAR(sim(chair, enc->image_prototype(id_of(gt, "ArmChair"))), 0.20, 1e-5);
  EXPECT_NEAR(sim(chair, enc->image_prototype(id_of(gt, "DiningTable"))), 0.12, 1e-5);
  EXPECT_NEAR(sim(chair, enc->image_prototype(id_of(gt, "Apple"))), 0.12, 1e-5);
  EXPECT_NEAR(sim(chair, enc->image_prototype(0)), 0.08, 1e-5);
  EXPECT_NEAR(sim(chair, enc->image_prototype(-1)), 0.05, 1e-5);
  EXPECT_NEAR(sim(chair, enc->image_prototype(99999)), 0.12, 1e-5);  // unknown id
  EXPECT_NEAR(sim(chair, enc->far_prototype()), 0.08, 1e-5);
  // An ungrouped category has no related categories: every other object is unrelated.
  const auto apple = text(*enc, "apple");
  EXPECT_NEAR(sim(apple, enc->image_prototype(id_of(gt, "Apple"))), 0.30, 1e-5);
  EXPECT_NEAR(sim(apple, enc->image_prototype(id_of(gt, "Bread"))), 0.12, 1e-5);
  // Modality-gap shape: image-image and text-text cosines.
  const auto p_chair = enc->image_prototype(id_of(gt, "Chair"));
  EXPECT_NEAR(sim(p_chair, enc->image_prototype(id_of(gt, "Bread"))), 0.50, 0.05);
  EXPECT_GT(sim(p_chair, enc->image_prototype(id_of(gt, "Sofa"))),
            sim(p_chair, enc->image_prototype(id_of(gt, "Bread"))));
  EXPECT_NEAR(sim(chair, text(*enc, "bread")), 0.75, 1e-5);
  EXPECT_GT(sim(chair, text(*enc, "sofa")), 0.75 + 0.05);
}

TEST(OracleEncoder, TwoInstancesOfOneCategoryShareSemanticsNotAppearance) {
  auto enc = make(noise_free());
  const std::vector<OracleObject> gt = {{1, "Chair", {1, 0, 0}, {0.5, 0.5, 0.9}},
                                        {2, "Chair", {2, 0, 0}, {0.5, 0.5, 0.9}},
                                        {3, "Sofa", {3, 0, 0}, {2, 1, 1}}};
  ASSERT_TRUE(enc->set_ground_truth(gt).ok());
  const auto q = text(*enc, "chair");
  EXPECT_NEAR(sim(q, enc->image_prototype(1)), sim(q, enc->image_prototype(2)), 1e-6);
  const double same_cat = sim(enc->image_prototype(1), enc->image_prototype(2));
  EXPECT_LT(same_cat, 0.9);
  EXPECT_GT(same_cat, sim(enc->image_prototype(1), enc->image_prototype(3)));
}

TEST(OracleEncoder, SimilarityStatisticsUnderDefaultNoise) {
  OracleConfig cfg;  // default noise
  auto enc = make(cfg);
  // Several instances per category.
  std::vector<OracleObject> gt;
  int32_t id = 1;
  for (int rep = 0; rep < 3; ++rep) {
    for (const auto& c : table().categories()) {
      gt.push_back(
          {id++, c.name, Eigen::Vector3d(1.0, 0.2 * rep, 0.0), Eigen::Vector3d::Constant(0.5)});
    }
  }
  ASSERT_TRUE(enc->set_ground_truth(gt).ok());
  std::map<std::string, std::vector<int32_t>> ids_of;
  for (const auto& o : gt) ids_of[o.category].push_back(o.instance_id);
  std::vector<std::string> grouped;
  for (const auto& c : table().categories()) {
    if (!table().related(c.name).empty()) grouped.push_back(c.name);
  }
  ASSERT_GT(grouped.size(), 10u);

  std::mt19937_64 rng(1234);
  const uint32_t W = 640, H = 480;
  const clip::CropRect crop = clip::grid_crop(W, H, clip::CropMode::kCenter);
  enum Kind { kSame, kRelated, kUnrelated, kStructure, kKinds };
  std::vector<double> values[kKinds];
  int chain_ok = 0, chain_total = 0;
  int64_t pair_ok[3] = {0, 0, 0}, pair_total[3] = {0, 0, 0};
  const int frames = 300;
  for (int f = 0; f < frames; ++f) {
    const std::string q = grouped[rng() % grouped.size()];
    const auto related = table().related(q);
    const std::string group = table().find(q)->related_group;
    std::vector<std::string> unrelated;
    for (const auto& c : table().categories()) {
      if (c.related_group != group || group.empty()) {
        if (c.name != q) unrelated.push_back(c.name);
      }
    }
    Image inst = instance_image(W, H, 0);
    std::vector<Kind> kinds(static_cast<size_t>(cfg.grid_rows) * cfg.grid_cols);
    for (uint32_t r = 0; r < cfg.grid_rows; ++r) {
      for (uint32_t c = 0; c < cfg.grid_cols; ++c) {
        const auto kind = static_cast<Kind>(rng() % kKinds);
        kinds[r * cfg.grid_cols + c] = kind;
        auto pick = [&](const std::string& cat) {
          const auto& v = ids_of[cat];
          return v[rng() % v.size()];
        };
        int32_t pid = 0;
        if (kind == kSame) pid = pick(q);
        if (kind == kRelated) pid = pick(related[rng() % related.size()]);
        if (kind == kUnrelated) pid = pick(unrelated[rng() % unrelated.size()]);
        paint_patch(inst, crop, cfg, r, c, pid);
      }
    }
    const Time stamp = Time::from_nanoseconds(1'000'000'000LL + f * 33'000'000LL);
    const PatchEmbeddings pe = encode(*enc, inst, rgb_image(W, H, stamp), Eigen::Vector3d::Zero());
    ASSERT_EQ(pe.patches.size(), kinds.size() * cfg.dim);
    const auto t = text(*enc, q);
    std::vector<double> by_kind[kKinds];
    for (uint32_t r = 0; r < cfg.grid_rows; ++r) {
      for (uint32_t c = 0; c < cfg.grid_cols; ++c) {
        const double s = sim(t, pe.patch(r, c));
        by_kind[kinds[r * cfg.grid_cols + c]].push_back(s);
        values[kinds[r * cfg.grid_cols + c]].push_back(s);
      }
    }
    for (int k = 0; k < 3; ++k) {
      for (double hi : by_kind[k]) {
        for (double lo : by_kind[k + 1]) {
          pair_ok[k] += hi > lo;
          ++pair_total[k];
        }
      }
    }
    // Random draws of one patch of each kind: the full chain.
    bool have_all = true;
    for (auto& v : by_kind) have_all = have_all && !v.empty();
    for (int draw = 0; have_all && draw < 20; ++draw) {
      double s[kKinds];
      for (int k = 0; k < kKinds; ++k) s[k] = by_kind[k][rng() % by_kind[k].size()];
      chain_ok += s[0] > s[1] && s[1] > s[2] && s[2] > s[3];
      ++chain_total;
    }
  }
  const char* names[kKinds] = {"same category", "related", "unrelated object", "structure"};
  const double targets[kKinds] = {0.30, 0.20, 0.12, 0.08};
  std::printf("%-17s %6s %7s %7s %7s %7s %7s %7s\n", "kind", "n", "mean", "std", "p1", "p50", "p99",
              "target");
  for (int k = 0; k < kKinds; ++k) {
    auto v = values[k];
    ASSERT_GT(v.size(), 1000u);
    std::sort(v.begin(), v.end());
    double mean = 0, var = 0;
    for (double x : v) mean += x;
    mean /= static_cast<double>(v.size());
    for (double x : v) var += (x - mean) * (x - mean);
    const double sd = std::sqrt(var / static_cast<double>(v.size() - 1));
    auto pct = [&](double p) {
      return v[static_cast<size_t>(p * static_cast<double>(v.size() - 1))];
    };
    std::printf("%-17s %6zu %7.4f %7.4f %7.4f %7.4f %7.4f %7.2f\n", names[k], v.size(), mean, sd,
                pct(0.01), pct(0.5), pct(0.99), targets[k]);
    EXPECT_NEAR(mean, targets[k], 0.004) << names[k];
    EXPECT_NEAR(pct(0.5), targets[k], 0.005) << names[k];
    EXPECT_NEAR(sd, cfg.noise_sigma, 0.004) << names[k];
  }
  for (int k = 0; k < 3; ++k) {
    const double frac = static_cast<double>(pair_ok[k]) / static_cast<double>(pair_total[k]);
    std::printf("P(%s > %s) = %.4f over %lld pairs\n", names[k], names[k + 1], frac,
                static_cast<long long>(pair_total[k]));
    EXPECT_GE(frac, 0.99);
  }
  const double chain = static_cast<double>(chain_ok) / chain_total;
  std::printf("P(same > related > unrelated > structure) = %.4f over %d draws\n", chain,
              chain_total);
  EXPECT_GE(chain, 0.99);
}

TEST(OracleEncoder, UnknownQueryIsSimilarToNothing) {
  OracleConfig cfg;
  auto enc = make(cfg);
  const auto gt = one_per_category();
  ASSERT_TRUE(enc->set_ground_truth(gt).ok());
  for (const std::string q : {"zebra crossing", "wall", "floor", "", "   "}) {
    EXPECT_TRUE(table().relevant_categories(q).empty()) << q;
    const auto t = text(*enc, q);
    double max_sim = -1;
    for (const auto& o : gt)
      max_sim = std::max(max_sim, sim(t, enc->image_prototype(o.instance_id)));
    max_sim = std::max(max_sim, sim(t, enc->image_prototype(0)));
    max_sim = std::max(max_sim, sim(t, enc->image_prototype(-1)));
    EXPECT_LT(max_sim, cfg.unrelated_object_similarity) << q;
    EXPECT_LE(max_sim, cfg.structure_similarity) << q;  // the defaults put it below walls
    // Every known query beats it on its own category.
    const auto chair = text(*enc, "chair");
    EXPECT_GT(sim(chair, enc->image_prototype(id_of(gt, "Chair"))) - 0.1, max_sim);
  }
  // Unknown queries all map to the same embedding.
  EXPECT_EQ(text(*enc, "zebra crossing"), text(*enc, "wall"));
}

TEST(OracleEncoder, SynonymsAndPluralsGiveTheCanonicalEmbedding) {
  auto enc = make();
  EXPECT_EQ(text(*enc, "chairs"), text(*enc, "chair"));
  EXPECT_EQ(text(*enc, "Chair"), text(*enc, "chair"));
  EXPECT_EQ(text(*enc, "couch"), text(*enc, "Sofa"));
  EXPECT_EQ(text(*enc, "the couches"), text(*enc, "sofa"));
  EXPECT_EQ(text(*enc, "a Dining-Table"), text(*enc, "DiningTable"));
  EXPECT_EQ(text(*enc, "boxes"), text(*enc, "box"));
  EXPECT_NE(text(*enc, "sofa"), text(*enc, "chair"));
  auto r = enc->encode_text("The Couches");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->text, "The Couches");
  EXPECT_EQ(r->model_id, "oracle-v1");
  double n2 = 0;
  for (float x : r->embedding) n2 += static_cast<double>(x) * static_cast<double>(x);
  EXPECT_NEAR(n2, 1.0, 1e-5);
}

TEST(OracleEncoder, MultiTargetQueryScoresEveryTarget) {
  auto enc = make(noise_free());
  const auto gt = one_per_category();
  ASSERT_TRUE(enc->set_ground_truth(gt).ok());
  ASSERT_EQ(table().relevant_categories("table"),
            (std::set<std::string>{"CoffeeTable", "DiningTable", "SideTable"}));
  const auto t = text(*enc, "tables");
  EXPECT_EQ(t, text(*enc, "table"));
  for (const char* c : {"DiningTable", "CoffeeTable", "SideTable"}) {
    EXPECT_NEAR(sim(t, enc->image_prototype(id_of(gt, c))), 0.30, 1e-5) << c;
  }
  EXPECT_NEAR(sim(t, enc->image_prototype(id_of(gt, "Desk"))), 0.20, 1e-5);
  EXPECT_NEAR(sim(t, enc->image_prototype(id_of(gt, "Chair"))), 0.12, 1e-5);
  EXPECT_NEAR(sim(t, enc->image_prototype(0)), 0.08, 1e-5);
}

TEST(OracleEncoder, CoverageFractionIsLinearAndMonotone) {
  OracleConfig cfg = noise_free();
  auto enc = make(cfg);
  ASSERT_TRUE(enc->set_ground_truth({{1, "Chair", {1, 0, 0}, {0.5, 0.5, 0.9}}}).ok());
  const auto t = text(*enc, "chair");
  const uint32_t W = 640, H = 480;
  const clip::CropRect crop = clip::grid_crop(W, H, clip::CropMode::kCenter);
  const auto [x0, x1] = cell_pixels(crop.x, crop.width, cfg.grid_cols, 3);
  const auto [y0, y1] = cell_pixels(crop.y, crop.height, cfg.grid_rows, 3);
  double prev = -1;
  for (int64_t rows_chair = 0; rows_chair <= y1 - y0; rows_chair += 4) {
    Image inst = instance_image(W, H, 0);
    paint(inst, x0, y0, x1, y0 + rows_chair, 1);
    const PatchEmbeddings pe = encode(*enc, inst, rgb_image(W, H));
    const double s = sim(t, pe.patch(3, 3));
    const double f = static_cast<double>(rows_chair) / static_cast<double>(y1 - y0);
    EXPECT_NEAR(s, f * 0.30 + (1 - f) * 0.08, 1e-5) << f;
    EXPECT_GE(s, 0.08 - 1e-5);
    EXPECT_LE(s, 0.30 + 1e-5);
    EXPECT_GT(s, prev);
    prev = s;
    // Neighbouring patches see only wall.
    EXPECT_NEAR(sim(t, pe.patch(3, 2)), 0.08, 1e-5);
    EXPECT_NEAR(sim(t, pe.patch(2, 3)), 0.08, 1e-5);
  }
  // Half chair, half wall with default noise: between the levels on average.
  auto noisy = make();
  ASSERT_TRUE(noisy->set_ground_truth({{1, "Chair", {1, 0, 0}, {0.5, 0.5, 0.9}}}).ok());
  double mean = 0;
  const int n = 200;
  for (int i = 0; i < n; ++i) {
    Image inst = instance_image(W, H, 0);
    paint(inst, x0, y0, x1, (y0 + y1) / 2, 1);
    const PatchEmbeddings pe = encode(*noisy, inst, rgb_image(W, H, Time::from_nanoseconds(i)));
    mean += sim(text(*noisy, "chair"), pe.patch(3, 3)) / n;
  }
  EXPECT_GT(mean, 0.16);
  EXPECT_LT(mean, 0.22);
}

TEST(OracleEncoder, DistanceFalloffIsMonotone) {
  OracleConfig cfg = noise_free();
  auto enc = make(cfg);
  const auto t = text(*enc, "chair");
  const uint32_t W = 64, H = 48;
  const Image inst = instance_image(W, H, 1);
  double prev = 1.0;
  for (double d = 0.0; d <= 14.0; d += 0.5) {
    // Box 0.5 m wide whose near face is d metres from the camera at the origin.
    ASSERT_TRUE(enc->set_ground_truth({{1, "Chair", {d + 0.25, 0, 0}, {0.5, 0.5, 0.5}}}).ok());
    const double s =
        sim(t, encode(*enc, inst, rgb_image(W, H), Eigen::Vector3d::Zero()).patch(0, 0));
    const double strength =
        std::clamp((cfg.falloff_far_m - d) / (cfg.falloff_far_m - cfg.falloff_near_m), 0.0, 1.0);
    EXPECT_NEAR(s, strength * 0.30 + (1 - strength) * 0.08, 1e-5) << d;
    if (d <= cfg.falloff_near_m) {
      EXPECT_NEAR(s, 0.30, 1e-5);
    }
    if (d >= cfg.falloff_far_m) {
      EXPECT_NEAR(s, 0.08, 1e-5);
    }
    EXPECT_LE(s, prev + 1e-6);
    if (d > cfg.falloff_near_m && d < cfg.falloff_far_m + 0.5) {
      EXPECT_LT(s, prev);
    }
    prev = s;
    // No camera position: no falloff.
    EXPECT_NEAR(sim(t, encode(*enc, inst, rgb_image(W, H)).patch(0, 0)), 0.30, 1e-5);
  }
  // Camera inside the box: distance 0.
  ASSERT_TRUE(enc->set_ground_truth({{1, "Chair", {0, 0, 0}, {0.5, 0.5, 0.5}}}).ok());
  EXPECT_NEAR(sim(t, encode(*enc, inst, rgb_image(W, H), Eigen::Vector3d(0.1, 0, 0)).patch(0, 0)),
              0.30, 1e-5);
}

TEST(OracleEncoder, MatchesBruteForceReferenceOnRandomFrames) {
  std::mt19937_64 rng(77);
  const auto& cats = table().categories();
  int frames = 0;
  for (const char* mode : {"center", "squash"}) {
    for (const auto& [w, h] :
         std::vector<std::pair<uint32_t, uint32_t>>{{160, 120}, {97, 61}, {50, 90}, {640, 480}}) {
      OracleConfig cfg = noise_free();
      cfg.crop_mode = mode;
      cfg.grid_rows = (w == 97) ? 5 : 7;
      cfg.grid_cols = (w == 97) ? 9 : 7;
      auto enc = make(cfg);
      std::vector<OracleObject> gt;
      std::uniform_real_distribution<double> u(-12.0, 12.0);
      for (int32_t i = 1; i <= 40; ++i) {
        const int32_t id = i == 40 ? 5'000'000 : i;  // one id beyond the dense table
        gt.push_back({id, cats[rng() % cats.size()].name,
                      Eigen::Vector3d(u(rng), u(rng), u(rng) / 4), Eigen::Vector3d(1.0, 0.6, 0.8)});
      }
      ASSERT_TRUE(enc->set_ground_truth(gt).ok());
      for (int rep = 0; rep < (w == 640 ? 1 : 3); ++rep) {
        Image inst = instance_image(w, h, 0);
        for (int k = 0; k < 25; ++k) {
          const int64_t x0 = static_cast<int64_t>(rng() % w), y0 = static_cast<int64_t>(rng() % h);
          const int64_t x1 = x0 + 1 + static_cast<int64_t>(rng() % (w / 2));
          const int64_t y1 = y0 + 1 + static_cast<int64_t>(rng() % (h / 2));
          const uint64_t pick = rng() % 10;
          const int32_t id = pick == 0   ? -1
                             : pick == 1 ? -7      // any negative id: no return
                             : pick == 2 ? 123456  // not in the ground truth
                             : pick == 3 ? 0
                                         : gt[rng() % gt.size()].instance_id;
          paint(inst, x0, y0, x1, y1, id);
        }
        std::optional<Eigen::Vector3d> cam;
        if (rep != 1) cam = Eigen::Vector3d(u(rng) / 2, u(rng) / 2, 1.0);
        const PatchEmbeddings pe = encode(*enc, inst, rgb_image(w, h), cam);
        const clip::CropRect crop = clip::grid_crop(w, h, *clip::parse_crop_mode(mode));
        EXPECT_EQ(pe.crop.x, crop.x);
        EXPECT_EQ(pe.crop.width, crop.width);
        EXPECT_EQ(pe.rows, cfg.grid_rows);
        EXPECT_EQ(pe.cols, cfg.grid_cols);
        const Reference ref = reference_encode(*enc, inst, cam, gt);
        for (uint32_t r = 0; r < cfg.grid_rows; ++r) {
          for (uint32_t c = 0; c < cfg.grid_cols; ++c) {
            EXPECT_LT(max_abs_diff(pe.patch(r, c), ref.patches[r * cfg.grid_cols + c]), 2e-5)
                << mode << " " << w << "x" << h << " patch " << r << "," << c;
          }
        }
        EXPECT_LT(max_abs_diff(pe.global, ref.global), 2e-5);
        ++frames;
      }
    }
  }
  EXPECT_EQ(frames, 20);
}

TEST(OracleEncoder, PixelsOutsideTheCenterCropAreIgnored) {
  auto enc = make();
  ASSERT_TRUE(enc->set_ground_truth({{1, "Chair", {1, 0, 0}, {0.5, 0.5, 0.9}}}).ok());
  const Image wall = instance_image(640, 480, 0);
  Image sides = wall;
  paint(sides, 0, 0, 80, 480, 1);     // left margin
  paint(sides, 560, 0, 640, 480, 1);  // right margin
  const Time stamp = Time::from_nanoseconds(42);
  const PatchEmbeddings a = encode(*enc, wall, rgb_image(640, 480, stamp));
  const PatchEmbeddings b = encode(*enc, sides, rgb_image(640, 480, stamp));
  EXPECT_EQ(a.patches, b.patches);
  EXPECT_EQ(a.global, b.global);
  EXPECT_EQ(a.crop.x, 80.0f);
  EXPECT_EQ(a.crop.width, 480.0f);
  // In squash mode the margins are seen.
  OracleConfig squash;
  squash.crop_mode = "squash";
  auto enc2 = make(squash);
  ASSERT_TRUE(enc2->set_ground_truth({{1, "Chair", {1, 0, 0}, {0.5, 0.5, 0.9}}}).ok());
  const PatchEmbeddings c = encode(*enc2, sides, rgb_image(640, 480, stamp));
  EXPECT_GT(sim(text(*enc2, "chair"), c.patch(3, 0)), 0.2);
  EXPECT_EQ(c.crop.width, 640.0f);
}

TEST(OracleEncoder, GlobalEmbeddingMixesTheWholeCrop) {
  auto enc = make(noise_free());
  ASSERT_TRUE(enc->set_ground_truth({{1, "Sofa", {1, 0, 0}, {2, 1, 1}}}).ok());
  Image inst = instance_image(100, 100, 0);
  paint(inst, 0, 0, 100, 25, 1);  // a quarter sofa
  const PatchEmbeddings pe = encode(*enc, inst, rgb_image(100, 100));
  EXPECT_NEAR(sim(text(*enc, "couch"), pe.global), 0.25 * 0.30 + 0.75 * 0.08, 1e-5);
}

TEST(OracleEncoder, UnknownInstanceIdsAreUnrelatedAndCounted) {
  auto enc = make(noise_free());
  ASSERT_TRUE(enc->set_ground_truth({{1, "Chair", {1, 0, 0}, {0.5, 0.5, 0.9}}}).ok());
  Image inst = instance_image(70, 70, 0);
  paint(inst, 0, 0, 10, 10, 777);  // exactly patch (0, 0)
  const PatchEmbeddings pe = encode(*enc, inst, rgb_image(70, 70));
  EXPECT_NEAR(sim(text(*enc, "chair"), pe.patch(0, 0)), 0.12, 1e-5);
  EXPECT_NEAR(sim(text(*enc, "apple"), pe.patch(0, 0)), 0.12, 1e-5);
  EXPECT_EQ(enc->stats().frames, 1u);
  EXPECT_EQ(enc->stats().unknown_id_pixels, 100u);
  EXPECT_EQ(enc->stats().unknown_id_frames, 1u);
  EXPECT_EQ(enc->stats().last_unknown_id, 777);
  (void)encode(*enc, instance_image(70, 70, 1), rgb_image(70, 70));
  EXPECT_EQ(enc->stats().frames, 2u);
  EXPECT_EQ(enc->stats().unknown_id_frames, 1u);
}

TEST(OracleEncoder, DeterministicForSeedAndStamp) {
  OracleConfig cfg;
  cfg.seed = 5;
  auto a = make(cfg);
  auto b = make(cfg);
  const auto gt = one_per_category();
  ASSERT_TRUE(a->set_ground_truth(gt).ok());
  ASSERT_TRUE(b->set_ground_truth(gt).ok());
  Image inst = instance_image(320, 240, 0);
  paint(inst, 40, 40, 200, 200, id_of(gt, "Chair"));
  paint(inst, 180, 20, 300, 100, -1);
  const Time stamp = Time::from_nanoseconds(123'456'789);
  const Eigen::Vector3d cam(0, 0, 1);
  const PatchEmbeddings p1 = encode(*a, inst, rgb_image(320, 240, stamp), cam);
  const PatchEmbeddings p2 = encode(*a, inst, rgb_image(320, 240, stamp), cam);
  const PatchEmbeddings p3 = encode(*b, inst, rgb_image(320, 240, stamp), cam);
  EXPECT_EQ(p1.patches, p2.patches);
  EXPECT_EQ(p1.global, p2.global);
  EXPECT_EQ(p1.patches, p3.patches);
  EXPECT_EQ(text(*a, "chair"), text(*b, "chair"));
  // Another stamp or seed: other noise; the text embedding does not depend on the seed.
  const PatchEmbeddings p4 =
      encode(*a, inst, rgb_image(320, 240, stamp + common::Duration::from_nanoseconds(1)), cam);
  EXPECT_NE(p1.patches, p4.patches);
  cfg.seed = 6;
  auto c = make(cfg);
  ASSERT_TRUE(c->set_ground_truth(gt).ok());
  const PatchEmbeddings p5 = encode(*c, inst, rgb_image(320, 240, stamp), cam);
  EXPECT_NE(p1.patches, p5.patches);
  EXPECT_EQ(text(*a, "chair"), text(*c, "chair"));
  // Noise is independent between patches showing the same thing.
  EXPECT_NE(std::vector<float>(p1.patch(6, 6).begin(), p1.patch(6, 6).end()),
            std::vector<float>(p1.patch(6, 5).begin(), p1.patch(6, 5).end()));
  // Another model_id: other directions (cosines unchanged).
  OracleConfig other;
  other.model_id = "oracle-v2";
  auto d = make(other);
  EXPECT_NE(text(*a, "chair"), text(*d, "chair"));
  EXPECT_EQ(d->model_id(), "oracle-v2");
}

TEST(OracleEncoder, NoiseFreeOutputDoesNotDependOnTheStamp) {
  auto enc = make(noise_free());
  const Image inst = instance_image(64, 64, 0);
  EXPECT_EQ(encode(*enc, inst, rgb_image(64, 64, Time::from_nanoseconds(1))).patches,
            encode(*enc, inst, rgb_image(64, 64, Time::from_nanoseconds(2))).patches);
}

TEST(OracleEncoder, RejectsBadInputs) {
  auto enc = make();
  const Image rgb = rgb_image(64, 48);
  const Image inst = instance_image(64, 48, 0);
  SimulatedPerception ok{&inst, std::nullopt};
  EXPECT_TRUE(enc->encode_image(rgb, &ok).ok());
  EXPECT_TRUE(enc->encode_image(Image::create(64, 48, Encoding::kBgr8), &ok).ok());

  EXPECT_FALSE(enc->encode_image(rgb, nullptr).ok());
  SimulatedPerception no_instance{};
  auto r = enc->encode_image(rgb, &no_instance);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("instance image"), std::string::npos) << r.error().message;

  const Image small = instance_image(32, 48, 0);
  SimulatedPerception mismatch{&small, std::nullopt};
  r = enc->encode_image(rgb, &mismatch);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("32x48"), std::string::npos) << r.error().message;

  const Image mono16 = Image::create(64, 48, Encoding::kMono16);
  SimulatedPerception wrong_enc{&mono16, std::nullopt};
  r = enc->encode_image(rgb, &wrong_enc);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("32SC1"), std::string::npos) << r.error().message;
  const Image depth = Image::create(64, 48, Encoding::kDepth32FC1);
  SimulatedPerception depth_sp{&depth, std::nullopt};
  EXPECT_FALSE(enc->encode_image(rgb, &depth_sp).ok());

  EXPECT_FALSE(enc->encode_image(Image::create(64, 48, Encoding::kMono8), &ok).ok());
  Image truncated = inst;
  truncated.data.resize(truncated.data.size() - 4);
  SimulatedPerception trunc_sp{&truncated, std::nullopt};
  EXPECT_FALSE(enc->encode_image(rgb, &trunc_sp).ok());
  Image bad_rgb = rgb;
  bad_rgb.data.pop_back();
  EXPECT_FALSE(enc->encode_image(bad_rgb, &ok).ok());

  SimulatedPerception nan_cam{&inst, Eigen::Vector3d(std::nan(""), 0, 0)};
  EXPECT_FALSE(enc->encode_image(rgb, &nan_cam).ok());

  const Image tiny = instance_image(6, 6, 0);  // 6 px < 7 patches
  SimulatedPerception tiny_sp{&tiny, std::nullopt};
  r = enc->encode_image(rgb_image(6, 6), &tiny_sp);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().message.find("smaller than"), std::string::npos) << r.error().message;
  const Image seven = instance_image(7, 7, 0);  // the smallest that works
  SimulatedPerception seven_sp{&seven, std::nullopt};
  EXPECT_TRUE(enc->encode_image(rgb_image(7, 7), &seven_sp).ok());
  EXPECT_EQ(enc->stats().frames, 3u);
}

TEST(OracleEncoder, RowPaddingIsHandled) {
  auto enc = make(noise_free());
  ASSERT_TRUE(enc->set_ground_truth({{1, "Chair", {1, 0, 0}, {0.5, 0.5, 0.9}}}).ok());
  Image packed = instance_image(70, 70, 0);
  paint(packed, 0, 0, 35, 70, 1);
  Image padded = packed;
  padded.step = packed.step + 12;
  padded.data.assign(static_cast<size_t>(padded.step) * padded.height, 0xFF);
  for (uint32_t y = 0; y < packed.height; ++y) {
    std::memcpy(padded.data.data() + y * padded.step, packed.row_bytes(y).data(), packed.step);
  }
  EXPECT_EQ(encode(*enc, packed, rgb_image(70, 70)).patches,
            encode(*enc, padded, rgb_image(70, 70)).patches);
}

TEST(OracleEncoder, GroundTruthValidation) {
  auto enc = make();
  ASSERT_TRUE(enc->set_ground_truth({{1, "Chair", {1, 0, 0}, {0.5, 0.5, 0.9}}}).ok());
  const Eigen::Vector3d c(1, 0, 0), s(0.5, 0.5, 0.5);
  auto fails = [&](std::vector<OracleObject> gt, const std::string& what) {
    const common::Status st = enc->set_ground_truth(std::move(gt));
    ASSERT_FALSE(st.ok()) << what;
    EXPECT_NE(st.error().message.find(what), std::string::npos) << st.error().message;
    EXPECT_EQ(enc->object_count(), 1u);  // previous ground truth kept
  };
  fails({{0, "Chair", c, s}}, "must be > 0");
  fails({{-3, "Chair", c, s}}, "must be > 0");
  fails({{2, "Chair", c, s}, {2, "Sofa", c, s}}, "duplicate");
  fails({{2, "Unicorn", c, s}}, "Unicorn");
  fails({{2, "Chair", Eigen::Vector3d(std::nan(""), 0, 0), s}}, "non-finite");
  fails({{2, "Chair", c, Eigen::Vector3d(0.5, -0.1, 0.5)}}, "negative");
  EXPECT_TRUE(enc->set_ground_truth({}).ok());
  EXPECT_EQ(enc->object_count(), 0u);
}

TEST(OracleEncoder, ConfigValidation) {
  auto fails = [](const OracleConfig& cfg, const std::string& what) {
    auto r = OracleEncoder::create(cfg, table());
    ASSERT_FALSE(r.ok()) << what;
    EXPECT_NE(r.error().message.find(what), std::string::npos) << r.error().message;
  };
  OracleConfig c;
  c.related_similarity = 0.35;
  fails(c, "same_category > related");
  c = {};
  c.structure_similarity = 0.15;
  fails(c, "unrelated_object > structure");
  c = {};
  c.unknown_query_similarity = 0.2;
  fails(c, "unknown_query_similarity");
  c = {};
  c.falloff_near_m = 10;
  c.falloff_far_m = 5;
  fails(c, "falloff_near_m must be < falloff_far_m");
  c = {};
  c.crop_mode = "stretch";
  fails(c, "crop_mode");
  c = {};
  c.dim = 64;
  fails(c, "too small for the category table");
  c = {};
  c.noise_sigma = 0.2;
  fails(c, "cannot be realised");
  c = {};
  c.model_id = "";
  fails(c, "model_id");
  c = {};
  c.grid_rows = 0;
  fails(c, "grid_rows");
  // A config loaded from YAML.
  auto loaded = common::load_config_from_string<OracleConfig>(
      "oracle: {noise_sigma: 0.02, falloff_far_m: 20, seed: 9}", "oracle");
  ASSERT_TRUE(loaded.ok()) << loaded.error().message;
  EXPECT_EQ(loaded->seed, 9u);
  EXPECT_TRUE(OracleEncoder::create(loaded.value(), table()).ok());
  const std::string desc = common::describe_config(OracleConfig{});
  EXPECT_NE(desc.find("same_category_similarity"), std::string::npos);
}

TEST(OracleEncoder, LevelsFollowTheConfig) {
  OracleConfig cfg = noise_free();
  cfg.same_category_similarity = 0.28;
  cfg.related_similarity = 0.24;
  cfg.unrelated_object_similarity = 0.18;
  cfg.structure_similarity = 0.15;
  cfg.no_return_similarity = 0.10;
  cfg.unknown_query_similarity = 0.12;
  cfg.image_unrelated_similarity = 0.7;
  cfg.text_unrelated_similarity = 0.85;
  auto enc = make(cfg);
  const auto gt = one_per_category();
  ASSERT_TRUE(enc->set_ground_truth(gt).ok());
  const auto t = text(*enc, "bed");
  EXPECT_NEAR(sim(t, enc->image_prototype(id_of(gt, "Bed"))), 0.28, 1e-5);
  EXPECT_NEAR(sim(t, enc->image_prototype(id_of(gt, "DogBed"))), 0.24, 1e-5);
  EXPECT_NEAR(sim(t, enc->image_prototype(id_of(gt, "Sofa"))), 0.18, 1e-5);
  EXPECT_NEAR(sim(t, enc->image_prototype(0)), 0.15, 1e-5);
  EXPECT_NEAR(sim(t, enc->image_prototype(-1)), 0.10, 1e-5);
  EXPECT_NEAR(sim(text(*enc, "nothing known"), enc->image_prototype(id_of(gt, "Bed"))), 0.12, 1e-5);
  EXPECT_NEAR(sim(t, text(*enc, "toilet")), 0.85, 1e-5);
}

TEST(OracleEncoder, ObjectsFromScene) {
  Scene scene;
  SceneObject o;
  o.instance_id = 4;
  o.category = "Sofa";
  o.bounds = OrientedBox::FromCenterSizeYaw({1, 2, 0.5}, {2, 1, 1}, M_PI / 2);
  scene.objects.push_back(o);
  const auto objs = oracle_objects(scene);
  ASSERT_EQ(objs.size(), 1u);
  EXPECT_EQ(objs[0].instance_id, 4);
  EXPECT_EQ(objs[0].category, "Sofa");
  EXPECT_NEAR((objs[0].box_center_m - Eigen::Vector3d(1, 2, 0.5)).norm(), 0, 1e-9);
  EXPECT_NEAR((objs[0].box_size_m - Eigen::Vector3d(1, 2, 1)).norm(), 0, 1e-9);  // rotated 90 deg
  auto enc = make();
  EXPECT_TRUE(enc->set_ground_truth(objs).ok());
}

// Confusions (the pessimistic profile's instance-level false positives and misses): a
// confused chair scores close to the target level for "tv" and well below it for "chair".
TEST(OracleEncoder, ConfusedObjectsScoreLikeTheOtherCategory) {
  OracleConfig cfg = noise_free();
  cfg.confusion_probability = 1.0;  // every object is confused (two categories: with the other)
  cfg.confusion_weight = 0.8;
  auto enc = make(cfg);
  const std::vector<OracleObject> gt = {{1, "Chair", {1, 0, 0}, {0.5, 0.5, 0.9}},
                                        {2, "TV", {2, 0, 1}, {1, 0.1, 0.6}}};
  ASSERT_TRUE(enc->set_ground_truth(gt).ok());
  EXPECT_EQ(enc->confused_category(1), "TV");
  EXPECT_EQ(enc->confused_category(2), "Chair");
  const auto tv = text(*enc, "tv"), chair = text(*enc, "chair");
  // Before normalisation: U + w (S - U) = 0.264 and U + (1 - w)(S - U) = 0.156; the
  // prototype's norm shrinks a little (the category / group parts mix), so a few percent up.
  const double as_tv = sim(tv, enc->image_prototype(1));
  const double as_chair = sim(chair, enc->image_prototype(1));
  EXPECT_GT(as_tv, 0.264);
  EXPECT_LT(as_tv, 0.264 * 1.1);
  EXPECT_GT(as_chair, 0.156);
  EXPECT_LT(as_chair, 0.156 * 1.1);
  EXPECT_GT(as_tv, as_chair);
  // Off by default; the same seed confuses the same objects, another seed others.
  auto plain = make(noise_free());
  ASSERT_TRUE(plain->set_ground_truth(gt).ok());
  EXPECT_EQ(plain->confused_category(1), "");
  EXPECT_NEAR(sim(chair, plain->image_prototype(1)), 0.30, 1e-5);
  std::vector<OracleObject> many;
  const char* cats[] = {"Chair", "Sofa", "TV", "Bed", "Toilet"};
  for (int i = 1; i <= 400; ++i) many.push_back({i, cats[i % 5], {1.0 * i, 0, 0}, {0.5, 0.5, 0.5}});
  OracleConfig p20 = noise_free();
  p20.confusion_probability = 0.2;
  auto a = make(p20), b = make(p20);
  p20.seed = 7;
  auto c = make(p20);
  ASSERT_TRUE(a->set_ground_truth(many).ok());
  ASSERT_TRUE(b->set_ground_truth(many).ok());
  ASSERT_TRUE(c->set_ground_truth(many).ok());
  int confused = 0, same = 0, differ = 0;
  for (int i = 1; i <= 400; ++i) {
    const std::string ca = a->confused_category(i);
    confused += !ca.empty();
    same += ca == b->confused_category(i);
    differ += ca != c->confused_category(i);
    EXPECT_NE(ca, cats[i % 5]);
  }
  EXPECT_EQ(same, 400);
  EXPECT_GT(confused, 50);  // 20 % of 400 = 80, binomial sd 8
  EXPECT_LT(confused, 110);
  EXPECT_GT(differ, 20);
}

TEST(OracleEncoder, ProfilesAreValidAndThePessimisticOneHasLessContrast) {
  auto d = oracle_profile("default");
  auto p = oracle_profile("pessimistic");
  ASSERT_TRUE(d.ok());
  ASSERT_TRUE(p.ok());
  EXPECT_FALSE(oracle_profile("optimistic").ok());
  EXPECT_TRUE(OracleEncoder::create(*p, table()).ok());  // the levels can be realised
  EXPECT_LT(p->same_category_similarity - p->related_similarity,
            d->same_category_similarity - d->related_similarity);
  EXPECT_LT(p->same_category_similarity - p->structure_similarity,
            d->same_category_similarity - d->structure_similarity);
  EXPECT_GT(p->noise_sigma, d->noise_sigma);
  EXPECT_GT(p->confusion_probability, 0.0);
  EXPECT_NE(p->model_id, d->model_id);
}

}  // namespace
}  // namespace sage::sim::oracle