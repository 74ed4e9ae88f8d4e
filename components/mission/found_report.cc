#include "components/mission/found_report.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <nlohmann/json.hpp>

namespace sage::mission {

namespace {

std::string safe(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

// Writes `bytes` to path through a temporary file and a rename.
common::Status write_atomically(const std::filesystem::path& path, const std::string& bytes) {
  const auto tmp = path.string() + ".tmp";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) return common::Error{"cannot write " + tmp};
    f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    if (!f) return common::Error{"cannot write " + tmp};
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    return common::Error{"cannot rename " + tmp + " to " + path.string() + ": " + ec.message()};
  return common::ok_status();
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

common::Status write_found_report(const std::string& dir, const std::string& mission_id,
                                  const std::vector<FoundRecord>& records) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(dir) / "crops", ec);
  if (ec) return common::Error{"cannot create " + dir + "/crops: " + ec.message()};
  nlohmann::ordered_json events = nlohmann::ordered_json::array();
  for (const FoundRecord& r : records) {
    std::string crop;
    if (!r.crop_jpeg.empty()) {
      crop = crop_file_name(r);
      if (auto s = write_atomically(fs::path(dir) / crop,
                                    std::string(r.crop_jpeg.begin(), r.crop_jpeg.end()));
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
  if (auto s = write_atomically(fs::path(dir) / "found.json", doc.dump(2) + "\n"); !s.ok()) {
    return s;
  }
  const auto rows = summarize_found(records);
  std::ostringstream md;
  md << "# Found objects: mission '" << mission_id << "'\n\n"
     << records.size() << " events, " << rows.size()
     << " instance-query pairs. Times are mission seconds; positions world ENU metres; "
        "similarity is the raw cosine to the query (normalised: by the query's running max). "
        "Every event: found.json.\n";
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
  return write_atomically(fs::path(dir) / "report.md", md.str());
}

}  // namespace sage::mission
