#include "components/mission/found_report.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

#include "components/common/bytes.h"

namespace sage::mission {

namespace {

std::string safe(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

std::string fixed(double v, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

}  // namespace

std::string crop_file_name(const FoundRecord& r) {
  return "crops/" + safe(r.query) + "_" + std::to_string(r.instance_id) + "_" + safe(r.kind) +
         ".jpg";
}

std::vector<FoundSummary> summarize_found(const std::vector<FoundRecord>& records) {
  std::vector<std::string> query_order;
  std::map<std::pair<std::string, uint32_t>, FoundSummary> rows;
  for (const FoundRecord& r : records) {
    if (std::find(query_order.begin(), query_order.end(), r.query) == query_order.end()) {
      query_order.push_back(r.query);
    }
    auto [it, fresh] = rows.try_emplace({r.query, r.instance_id});
    FoundSummary& s = it->second;
    if (fresh) {
      s.query = r.query;
      s.instance_id = r.instance_id;
      s.sighted_s = r.elapsed_s;
    }
    if (r.kind == "sighted" || fresh) {
      s.sighted_s = std::min(s.sighted_s, r.elapsed_s);
      s.centroid_m = r.centroid_m;
      s.size_m = (r.box_max_m - r.box_min_m).cwiseMax(Eigen::Vector3d::Zero());
      s.similarity = r.similarity;
      s.normalized_similarity = r.normalized_similarity;
    }
    if (r.kind == "reached 1.5 m" && !s.reached_1_5m_s) s.reached_1_5m_s = r.elapsed_s;
    if (r.kind == "reached 1 m" && !s.reached_1m_s) s.reached_1m_s = r.elapsed_s;
    // The sighting's crop; a later one only when the sighting had none.
    if (!r.crop_jpeg.empty() && (s.crop_file.empty() || r.kind == "sighted")) {
      s.crop_file = crop_file_name(r);
    }
  }
  std::vector<FoundSummary> out;
  for (const std::string& q : query_order) {
    std::vector<FoundSummary> of_query;
    for (const auto& [key, s] : rows) {
      if (key.first == q) of_query.push_back(s);
    }
    std::sort(of_query.begin(), of_query.end(), [](const FoundSummary& a, const FoundSummary& b) {
      return a.sighted_s != b.sighted_s ? a.sighted_s < b.sighted_s : a.instance_id < b.instance_id;
    });
    out.insert(out.end(), of_query.begin(), of_query.end());
  }
  return out;
}

common::Result<TopDown> make_top_down(const Eigen::Vector2d& min_m, const Eigen::Vector2d& max_m,
                                      double cell_m) {
  if (!(cell_m > 0.0) || !min_m.allFinite() || !max_m.allFinite() ||
      !(min_m.array() < max_m.array()).all()) {
    return common::Error{"top-down: a finite box with min < max and a positive cell size"};
  }
  const Eigen::Vector2d n = ((max_m - min_m) / cell_m).array().ceil();
  if (n.maxCoeff() > 4096) return common::Error{"top-down: more than 4096 cells a side"};
  TopDown t;
  t.min_x_m = min_m.x();
  t.min_y_m = min_m.y();
  t.cell_m = cell_m;
  t.width = static_cast<uint32_t>(n.x());
  t.height = static_cast<uint32_t>(n.y());
  t.cells.assign(static_cast<size_t>(t.width) * t.height, 0);
  return t;
}

void add_box(TopDown& map, const Eigen::Vector3d& min_m, const Eigen::Vector3d& max_m,
             bool occupied) {
  if (occupied && !(max_m.z() > 0.15 && min_m.z() < 2.0)) return;  // floor / ceiling
  auto cell = [&](double v, double origin, uint32_t n) {
    return static_cast<int64_t>(
        std::clamp(std::floor((v - origin) / map.cell_m), -1.0, static_cast<double>(n)));
  };
  const int64_t x0 = std::max<int64_t>(cell(min_m.x(), map.min_x_m, map.width), 0);
  const int64_t x1 = std::min<int64_t>(cell(max_m.x() - 1e-9, map.min_x_m, map.width),
                                       static_cast<int64_t>(map.width) - 1);
  const int64_t y0 = std::max<int64_t>(cell(min_m.y(), map.min_y_m, map.height), 0);
  const int64_t y1 = std::min<int64_t>(cell(max_m.y() - 1e-9, map.min_y_m, map.height),
                                       static_cast<int64_t>(map.height) - 1);
  const uint8_t v = occupied ? 2 : 1;
  for (int64_t y = y0; y <= y1; ++y) {
    for (int64_t x = x0; x <= x1; ++x) {
      uint8_t& c = map.cells[static_cast<size_t>(y) * map.width + static_cast<size_t>(x)];
      c = std::max(c, v);
    }
  }
}

std::array<uint8_t, 3> query_colour(size_t query_index) {
  static const std::array<std::array<uint8_t, 3>, 8> kPalette = {{{230, 25, 75},
                                                                  {0, 130, 200},
                                                                  {245, 130, 48},
                                                                  {145, 30, 180},
                                                                  {60, 180, 75},
                                                                  {240, 50, 230},
                                                                  {0, 128, 128},
                                                                  {170, 110, 40}}};
  return kPalette[query_index % kPalette.size()];
}

common::Image render_top_down(const TopDown& map, const std::vector<FoundSummary>& rows,
                              const std::vector<std::string>& queries, uint32_t px_per_cell) {
  const uint32_t s = std::max<uint32_t>(px_per_cell, 1);
  common::Image img = common::Image::create(map.width * s, map.height * s, common::Encoding::kRgb8);
  auto put = [&](int64_t px, int64_t py, const std::array<uint8_t, 3>& rgb) {
    if (px < 0 || py < 0 || px >= img.width || py >= img.height) return;
    uint8_t* p = img.data.data() + static_cast<size_t>(py) * img.step + static_cast<size_t>(px) * 3;
    p[0] = rgb[0];
    p[1] = rgb[1];
    p[2] = rgb[2];
  };
  static const std::array<std::array<uint8_t, 3>, 3> kCells = {
      {{70, 70, 70}, {255, 255, 255}, {0, 0, 0}}};
  for (uint32_t y = 0; y < map.height; ++y) {
    for (uint32_t x = 0; x < map.width; ++x) {
      const auto& rgb =
          kCells[std::min<uint8_t>(map.cells[static_cast<size_t>(y) * map.width + x], 2)];
      for (uint32_t dy = 0; dy < s; ++dy) {
        for (uint32_t dx = 0; dx < s; ++dx) {
          put(x * s + dx, static_cast<int64_t>((map.height - 1 - y) * s + dy), rgb);  // +y up
        }
      }
    }
  }
  for (const FoundSummary& r : rows) {
    const auto qi =
        static_cast<size_t>(std::find(queries.begin(), queries.end(), r.query) - queries.begin());
    const auto rgb = query_colour(qi);
    const Eigen::Vector2d lo = r.centroid_m.head<2>() - r.size_m.head<2>() / 2;
    const Eigen::Vector2d hi = r.centroid_m.head<2>() + r.size_m.head<2>() / 2;
    auto px = [&](double v) {
      return static_cast<int64_t>(std::floor((v - map.min_x_m) / map.cell_m * s));
    };
    auto py = [&](double v) {
      return static_cast<int64_t>(map.height * s) - 1 -
             static_cast<int64_t>(std::floor((v - map.min_y_m) / map.cell_m * s));
    };
    const int64_t x0 = px(lo.x()) - 2, x1 = px(hi.x()) + 2, y0 = py(hi.y()) - 2,
                  y1 = py(lo.y()) + 2;
    for (int64_t y = y0; y <= y1; ++y) {
      for (int64_t x = x0; x <= x1; ++x) {
        const bool edge = x - x0 < 2 || x1 - x < 2 || y - y0 < 2 || y1 - y < 2;
        if (edge || r.reached_1m_s) put(x, y, rgb);
      }
    }
  }
  return img;
}

common::Status write_found_report(const std::string& dir, const std::string& mission_id,
                                  const std::vector<FoundRecord>& records,
                                  const std::vector<uint8_t>* topdown_png) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "crops", ec);
  if (ec) return common::Error{"cannot create " + dir + "/crops: " + ec.message()};
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const FoundRecord& r : records) {
    std::string crop;
    if (!r.crop_jpeg.empty()) {
      crop = crop_file_name(r);
      if (auto s = common::write_file_atomically(
              (fs::path(dir) / crop).string(), std::string(r.crop_jpeg.begin(), r.crop_jpeg.end()));
          !s.ok()) {
        return s;
      }
    }
    nlohmann::ordered_json e;
    e["kind"] = r.kind;
    e["query"] = r.query;
    e["instance_id"] = r.instance_id;
    e["elapsed_s"] = r.elapsed_s;
    e["centroid_m"] = {r.centroid_m.x(), r.centroid_m.y(), r.centroid_m.z()};
    e["box_min_m"] = {r.box_min_m.x(), r.box_min_m.y(), r.box_min_m.z()};
    e["box_max_m"] = {r.box_max_m.x(), r.box_max_m.y(), r.box_max_m.z()};
    e["similarity"] = r.similarity;
    e["similarity_normalized"] = r.normalized_similarity;
    e["crop"] = crop.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(crop);
    events.push_back(std::move(e));
  }
  nlohmann::ordered_json doc;
  doc["format"] = "sage-found-report";
  doc["version"] = 1;
  doc["mission_id"] = mission_id;
  doc["events"] = std::move(events);
  if (auto s = common::write_file_atomically((fs::path(dir) / "found.json").string(),
                                             doc.dump(2) + "\n");
      !s.ok()) {
    return s;
  }
  const auto rows = summarize_found(records);
  std::ostringstream md;
  md << "# Found objects: mission '" << mission_id << "'\n\n"
     << records.size() << " events, " << rows.size()
     << " instance-query pairs. Times are mission seconds; positions world ENU metres; "
        "similarity is the raw cosine to the query (normalised: by the query's running max). "
        "Every event: found.json.\n";
  if (topdown_png != nullptr && !topdown_png->empty()) {
    if (auto s =
            common::write_file_atomically((fs::path(dir) / "topdown.png").string(),
                                          std::string(topdown_png->begin(), topdown_png->end()));
        !s.ok()) {
      return s;
    }
    std::vector<std::string> queries;
    for (const auto& r : rows) {
      if (std::find(queries.begin(), queries.end(), r.query) == queries.end())
        queries.push_back(r.query);
    }
    md << "\n![the explorer's map from above](topdown.png)\n\nThe explorer's map from above "
          "(+y up; white free, black obstacles, grey unknown); each instance's box in its "
          "query's colour, filled when the vehicle came within 1 m:";
    for (size_t k = 0; k < queries.size(); ++k) {
      const auto c = query_colour(k);
      char hex[8];
      std::snprintf(hex, sizeof hex, "#%02x%02x%02x", c[0], c[1], c[2]);
      md << (k ? "," : "") << " '" << queries[k] << "' " << hex;
    }
    md << ".\n";
  }
  std::string current;
  for (const FoundSummary& s : rows) {
    if (s.query != current) {
      current = s.query;
      md << "\n## '" << s.query << "'\n\n"
         << "| instance | sighted (s) | within 1.5 m (s) | within 1 m (s) | centroid (m) | size "
            "(m) "
            "| similarity | normalised | picture |\n"
         << "|---|---|---|---|---|---|---|---|---|\n";
    }
    auto t = [](const std::optional<double>& v) { return v ? fixed(*v, 1) : std::string("-"); };
    md << "| " << s.instance_id << " | " << fixed(s.sighted_s, 1) << " | " << t(s.reached_1_5m_s)
       << " | " << t(s.reached_1m_s) << " | (" << fixed(s.centroid_m.x(), 2) << ", "
       << fixed(s.centroid_m.y(), 2) << ", " << fixed(s.centroid_m.z(), 2) << ") | "
       << fixed(s.size_m.x(), 1) << " x " << fixed(s.size_m.y(), 1) << " x "
       << fixed(s.size_m.z(), 1) << " | " << fixed(s.similarity, 3) << " | "
       << fixed(s.normalized_similarity, 2) << " | "
       << (s.crop_file.empty()
               ? std::string("-")
               : "![" + s.query + " " + std::to_string(s.instance_id) + "](" + s.crop_file + ")")
       << " |\n";
  }
  if (rows.empty()) md << "\nNothing was found.\n";
  return common::write_file_atomically((fs::path(dir) / "report.md").string(), md.str());
}

}  // namespace sage::mission
