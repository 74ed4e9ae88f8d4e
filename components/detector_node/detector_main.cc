// sage-detector: closed-set instance detections of the colour frames (see detector_node.h).
#include <optional>
#include <string>

#include "components/common/config.h"
#include "components/detector_node/detector_node.h"
#include "components/transport/node_main.h"

namespace {
constexpr const char* kHelp = R"(usage: sage-detector [options]
Detects the instances of a closed class set in every selected colour frame and publishes
them (label, confidence, box, mask) on rt/sage/detections, stamped with the source frame;
health on rt/sage/detector/health. What FTU's object-centric planner consumes
(sage-explorer --planner ftu; docs/ftu.md).
  --config FILE        DetectorServerConfig YAML (unknown keys are errors); see --print-config
  --section S          YAML section holding the config (default: the whole file)
  --print-config       print the configuration with units and exit
  --backend B          oracle: SIMULATED perception from the simulator's instance images and
                       ground truth (the only backend built; a real model, e.g. Mask R-CNN,
                       serves the same detection::Detector interface; none is downloaded)
  --classes A,B,...    the closed class set (default: COCO's indoor classes the category
                       table knows: chair, sofa, bed, toilet, dining table, tv, laptop,
                       microwave, oven, toaster, sink, refrigerator, book, vase, potted plant)
  --seed N             the oracle's miss and confidence-noise seed (default 0)
  --rate-hz R          target detection rate from frame stamps (default 0: every frame)
  --lockstep           take part in the simulator's lockstep protocol
  --domain/--tag/--dds-config   DDS settings (else SAGE_DDS_* environment)
An unknown backend or class is an error at start-up (exit code 2).
)";

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  size_t i = 0;
  while (i <= s.size()) {
    const size_t j = std::min(s.find(',', i), s.size());
    if (j > i) out.push_back(s.substr(i, j - i));
    i = j + 1;
  }
  return out;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  detection::DetectorNodeOptions o;
  transport::ConfigFlags<detection::DetectorServerConfig> config;
  std::optional<std::string> backend, classes;
  std::optional<uint64_t> seed;
  std::optional<double> rate_hz;
  return transport::node_main(
      argc, argv, {"sage-detector", kHelp},
      [&](common::ArgCursor& a) {
        if (a.is("--backend")) {
          backend = a.value();
        } else if (a.is("--classes")) {
          classes = a.value();
        } else if (a.is("--seed")) {
          seed = std::stoull(a.value());
        } else if (a.is("--rate-hz")) {
          rate_hz = std::stod(a.value());
        } else if (a.is("--lockstep")) {
          o.lockstep = true;
        } else {
          return config.parse(a);
        }
        return true;
      },
      [&](const transport::DomainOptions& dds) {
        o.config = config.load(o.config);
        if (backend) o.config.backend = *backend;
        if (classes) o.config.oracle.classes = split(*classes);
        if (seed) o.config.oracle.seed = *seed;
        if (rate_hz) o.config.frames.rate_hz = *rate_hz;
        if (auto s = common::validate(o.config); !s.ok()) {
          throw std::invalid_argument(s.error().message);
        }
        if (config.print(o.config)) return transport::kExitOk;
        return detection::run_detector_node(o, dds);
      });
}
