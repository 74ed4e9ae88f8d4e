// One report format for every benchmark suite (`./sage bench <suite>`):
//   {"suite": "...", "machine": {...}, "results": [
//      {"name", "value", "unit", "baseline": {"name", "value"}, "ratio"}]}
// `ratio` > 1 means the project beats the baseline measured in the same run:
// value/baseline when higher is better (throughput), baseline/value when lower
// is better (latency, time).
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace sage::common {

enum class Better { kHigher, kLower };

struct BenchResult {
  std::string name;   // e.g. "depth_640x480_latency_p50"
  double value = 0;   // the project's figure
  std::string unit;   // e.g. "ms", "frames/s"
  Better better = Better::kLower;
  std::optional<std::string> baseline_name;  // e.g. "ddsperf", "octomap", "brute_force"
  std::optional<double> baseline_value;      // same unit as value
  std::string note;                          // free text shown in the table

  // nullopt when there is no baseline or it is zero/non-finite.
  std::optional<double> ratio() const;
};

class BenchReport {
 public:
  explicit BenchReport(std::string suite) : suite_(std::move(suite)) {}
  void add(BenchResult r) { results_.push_back(std::move(r)); }
  const std::vector<BenchResult>& results() const { return results_; }
  const std::string& suite() const { return suite_; }

  std::string to_json() const;               // the shape documented above
  void print_table(std::ostream& os) const;  // readable aligned table
  // Writes to_json() to `path` (creating parent directories); throws on I/O error.
  void write_json(const std::string& path) const;

 private:
  std::string suite_;
  std::vector<BenchResult> results_;
};

}  // namespace sage::common
