// sage-eval: batch evaluation. Runs scenes x queries x planners x trials as
// lockstep missions through the real processes (sage-sim + the planner), each on a
// private DDS domain + tag, and writes the runs + summary JSON, the paper's table
// (Markdown) and a top-down picture per run.
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "components/common/args.h"
#include "components/common/log.h"
#include "sim/eval/results.h"
#include "sim/scene/scene.h"
#include "tests/harness/process_group.h"

namespace {

constexpr const char* kHelp = R"(usage: sage-eval --scene S --query Q --planner P [options]
Runs N lockstep missions per (scene, query, planner) from seeded start poses and
headings, through the real processes over DDS, and scores them as the paper does.
  --scene S        scene spec (repeatable): builtin:<name> | gen:<seed> | procthor:<file>[,assets=<db>]
  --query Q        text query (repeatable), e.g. chair
  --targets A,B    explicit target categories for every query (default: from the query)
  --planner P      falcon | scripted (repeatable); sage | semantics arrive with issue 6/7.
                   falcon = sage-explorer (the FALCON planner); scripted = a seeded room tour
                   that reads the scene (the evaluator's test driver, not an explorer)
  --trials N       trials per combination (1); trial k uses seed K + k
  --seed K         base seed (0)
  --max-mission-s  time limit per mission (600)
  --out FILE.json  results (runs + summary); the table goes to FILE.md, pictures to FILE_pictures/
Determinism: the same arguments give the same JSON except wall-clock fields (wall_s, replan_ms).
)";

struct PlannerProcess {
  std::string binary, node;
};

std::optional<PlannerProcess> planner_process(const std::string& p) {
  if (p == "scripted") return PlannerProcess{"sage-scripted-planner", "sage-scripted-planner"};
  if (p == "falcon") return PlannerProcess{"sage-explorer", "sage-explorer"};
  return std::nullopt;
}

// Arguments of the planner process for one mission. The explorer gets what an operator gives
// it (the task box, planner, query), never the scene.
std::vector<std::string> planner_args(const std::string& planner, const std::string& scene,
                                      const std::string& query, const std::string& name,
                                      uint64_t seed) {
  if (planner == "scripted") return {"--scene", scene, "--seed", std::to_string(seed), "--lockstep"};
  auto loaded = sage::sim::load_scene(scene);
  if (!loaded.ok()) throw std::invalid_argument(loaded.error().message);
  const auto& b = loaded->task_box;
  char box[256];
  std::snprintf(box, sizeof(box), "%.3f,%.3f,%.3f,%.3f,%.3f,%.3f", b.min.x(), b.min.y(), b.min.z(),
                b.max.x(), b.max.y(), b.max.z());
  return {"--start",  "--box", box,   "--planner",   planner,         "--query",
          query,      "--id",  name,  "--lockstep",  "--exit-when-done"};
}

std::string sanitize(std::string s) {
  for (char& c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return s;
}

std::string self_bin_dir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  buf[n] = 0;
  return std::filesystem::path(buf).parent_path().string();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  std::vector<std::string> args(argv + 1, argv + argc);
  auto log = common::logger("sage-eval");
  std::vector<std::string> scenes, queries, planners;
  std::string targets, out = "eval/run.json", max_mission_s = "600";
  int trials = 1;
  uint64_t seed = 0;
  try {
    for (common::ArgCursor a(args); a.next();) {
      if (a.is_help()) {
        std::cout << kHelp;
        return 0;
      } else if (a.is("--scene")) {
        scenes.push_back(a.value());
      } else if (a.is("--query")) {
        queries.push_back(a.value());
      } else if (a.is("--planner")) {
        planners.push_back(a.value());
      } else if (a.is("--targets")) {
        targets = a.value();
      } else if (a.is("--trials")) {
        trials = std::stoi(a.value());
      } else if (a.is("--seed")) {
        seed = std::stoull(a.value());
      } else if (a.is("--max-mission-s")) {
        max_mission_s = a.value();
      } else if (a.is("--out")) {
        out = a.value();
      } else {
        a.unknown();
      }
    }
    if (scenes.empty()) scenes.push_back("builtin:apartment");
    if (queries.empty()) queries.push_back("chair");
    if (planners.empty()) planners.push_back("falcon");
    if (trials < 1) throw std::invalid_argument("--trials must be >= 1");
    for (const auto& p : planners) {
      if (!planner_process(p)) {
        throw std::invalid_argument("planner '" + p +
                                    "' is not built yet (sage, semantics: "
                                    "issue 6/7); available: falcon, scripted");
      }
    }
    const std::string bin = self_bin_dir();
    const std::filesystem::path out_path(out);
    const std::filesystem::path pictures =
        out_path.parent_path() / (out_path.stem().string() + "_pictures");
    std::filesystem::create_directories(pictures);
    const auto work = std::filesystem::temp_directory_path() /
                      ("sage-eval-" + std::to_string(getpid()));
    std::filesystem::create_directories(work);

    std::vector<sim::eval::RunResult> runs;
    const int total = static_cast<int>(scenes.size() * queries.size() * planners.size()) * trials;
    int done = 0;
    const auto t_all = std::chrono::steady_clock::now();
    for (const auto& scene : scenes) {
      for (const auto& query : queries) {
        for (const auto& planner : planners) {
          for (int trial = 0; trial < trials; ++trial) {
            const uint64_t s = seed + static_cast<uint64_t>(trial);
            const std::string name = sanitize(scene + "_" + query + "_" + planner + "_" +
                                              std::to_string(trial));
            const auto result_file = work / (name + ".json");
            const auto picture = pictures / (name + ".png");
            const auto pp = *planner_process(planner);
            testing::ProcessGroup group(testing::DdsTestEnv::make_private("eval_" + name));
            std::vector<std::string> sim_args{
                "--scene", scene, "--query", query, "--planner", planner,
                "--trial", std::to_string(trial), "--seed", std::to_string(s),
                "--lockstep", "--require", pp.node, "--max-mission-s", max_mission_s,
                "--result-out", result_file.string(), "--picture", picture.string()};
            if (!targets.empty()) {
              sim_args.push_back("--targets");
              sim_args.push_back(targets);
            }
            auto& simp = group.start(bin + "/sage-sim", sim_args);
            auto& plan = group.start(bin + "/" + pp.binary,
                                     planner_args(planner, scene, query, name, s));
            const auto t0 = std::chrono::steady_clock::now();
            auto r = simp.wait(std::chrono::seconds(static_cast<int>(std::stod(max_mission_s)) * 3 + 120));
            plan.terminate();
            if (!r || r->exit_code != 0) {
              log->error("{}: sage-sim failed (exit {}):\n{}", name, r ? r->exit_code : -1,
                         simp.stderr_text());
              return 1;
            }
            std::ifstream f(result_file);
            std::stringstream ss;
            ss << f.rdbuf();
            auto parsed = sim::eval::parse_runs_json(ss.str());
            if (!parsed.ok() || parsed->size() != 1) {
              log->error("{}: cannot read the run result: {}", name,
                         parsed.ok() ? "not one run" : parsed.error().message);
              return 1;
            }
            const auto& run = parsed->front();
            runs.push_back(run);
            ++done;
            const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            std::string reach;
            for (const auto& t : run.thresholds) {
              reach += " " + sim::eval::threshold_key(t.threshold_m) + " m: " +
                       std::to_string(t.reached) + "/" + std::to_string(run.total) + ";";
            }
            log->info("[{}/{}] {} '{}' {} trial {}: {}, {:.1f} s, {:.1f} m, {} collisions,{} "
                      "wall {:.1f} s ({:.1f}x real time)",
                      done, total, scene, query, planner, trial,
                      run.completed ? "completed" : "NOT completed", run.duration_s, run.path_m,
                      run.collisions, reach, wall, wall > 0 ? run.duration_s / wall : 0.0);
          }
        }
      }
    }
    if (auto st = sim::eval::write_results_json(out, runs); !st.ok()) {
      log->error("{}", st.error().message);
      return 1;
    }
    const auto summary = sim::eval::summarize(runs);
    const std::string table =
        sim::eval::markdown_table(summary) + "\n" + sim::eval::coverage_table(summary);
    const auto md = out_path.parent_path() / (out_path.stem().string() + ".md");
    std::ofstream(md) << table;
    std::filesystem::remove_all(work);
    std::cout << table << "\n";
    log->info("{} runs in {:.1f} s; wrote {}, {} and {}/", runs.size(),
              std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count(), out,
              md.string(), pictures.string());
    return 0;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 2;
  }
}
