// sage-eval: batch evaluation. Runs scenes x queries x planners x trials as
// lockstep missions through the real processes (sage-sim + the planner), each on a
// private DDS domain + tag, and writes the runs + summary JSON, the paper's table
// (Markdown), a top-down picture per run and, for sage / semantics, the object instances
// the explorer found matched to the ground truth (<name>_objects.md).
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "components/common/args.h"
#include "components/common/log.h"
#include "components/common/tool_main.h"
#include "components/ftu/planner.h"
#include "components/mission/mission.h"
#include "components/mission/mission_flags.h"
#include "components/process/process_group.h"
#include "sim/eval/goal_trace.h"
#include "sim/eval/multi_query.h"
#include "sim/eval/paired.h"
#include "sim/eval/results.h"
#include "sim/scene/scene.h"

namespace {

constexpr const char* kHelp = R"(usage: sage-eval --scene S --query Q --planner P [options]
Runs N lockstep missions per (scene, query, planner) from seeded start poses and
headings, through the real processes over DDS, and scores them as the paper does.
  --scene S        scene spec (repeatable): builtin:<name> | gen:<seed> | procthor:<file>[,assets=<db>]
  --query Q        text query (repeatable), e.g. chair
  --targets A,B    explicit target categories for every query (default: from the query)
  --planner P      sage | sage-paper | falcon | semantics | ftu | scripted (repeatable; default
                   falcon). sage-paper = SAGE exactly as the paper describes it (docs/sage.md).
                   P@FILE.yaml: planner P with that explorer config, in a row of its own
                   labelled P@<file stem> (ablations; overrides --explorer-config).
                   sage / sage-paper / semantics = sage-explorer with sage-clip-server --backend oracle
                   (SIMULATED perception, docs/clip.md) in lockstep; ftu = sage-explorer's FTU-style
                   baseline with sage-detector --backend oracle (SIMULATED, docs/ftu.md; a query
                   outside its closed class set is not flown); falcon = sage-explorer's
                   FALCON planner; scripted = a seeded room tour that reads the scene (the
                   evaluator's test driver, not an explorer). falcon and scripted ignore the
                   query: they fly once per scene and trial, scored for every query.
  --trials N       trials per combination (1); trial k uses seed K + k
  --jobs N         missions run at once (1); each is its own set of processes on a private
                   DDS domain + tag, so results do not depend on N
  --seed K         base seed (0)
  --max-mission-s  time limit per mission (600)
  --color-every-n N  colour + instance images on every Nth camera frame (3: 5 Hz, of which
                   the CLIP server's 2 Hz selection takes two in five, as from 15 Hz;
                   depth stays at 15 Hz); 1 = every frame
  --explorer-config FILE  sage-explorer YAML (ExplorerConfig) for every explorer mission
                   (default: its built-in values), e.g. for ablations
  --out FILE.json  results (runs + summary); the table goes to FILE.md, pictures to FILE_pictures/,
                   each mission's result to FILE_runs/<mission>.json as it finishes
  --oracle-profile P  the CLIP oracle's profile for sage / semantics: default | pessimistic
                   (docs/clip.md, "Oracle profiles"); FALCON's runs do not depend on it
  --realtime       fly in real time (simulator paced 1:1 to the wall clock, no lockstep) instead:
                   what a vehicle sees (patches late, dropped frames); not repeatable; run
                   one at a time (--jobs 1) or the machine's load is in the figures
  --mode M, --count N, --keep-out BOX (repeatable), --budget-s S
                   mission options for every explorer mission, as `sage-mission start` takes
                   them (docs/missions.md; search mode: sage, sage-paper, semantics only); the
                   runs' names do not say so: give such a run its own --out
  --compare P      the planner the pairwise and paired tables compare with every other one
                   (sage)
  --multi-query    every CLIP planner P (sage, sage-paper, semantics) also flies each scene and
                   trial once with all the --query at once (weights 1; 2 to 8 queries), scored
                   per query in rows labelled P+multi, and a table compares that one mission
                   with P's single-query missions: duration vs their sum, and T_all (until
                   every query has a target reached) vs the sum of their T_1st
  --resume         reuse the results in FILE_runs/ from an earlier (interrupted) run with the
                   same arguments; only the missing missions fly
  --report-only    with --resume: fly nothing, tabulate the results there are (and say how
                   many missions are missing)
  --view-port P    start sage-view (the live console, docs/viewer.md) beside each mission on
                   port P of localhost, print its URL, wait 5 s before the mission starts and
                   keep it up 120 s after it ends (use with --jobs 1)
Determinism: the same arguments give the same JSON except wall-clock fields (wall_s, replan_ms),
unless --realtime.
)";

struct PlannerProcess {
  std::string binary, node;
  bool semantic = false;  // steers by the query (so flies once per query)
  // Its perception process (SIMULATED, in lockstep): "" none, "sage-clip-server" (the CLIP
  // oracle) or "sage-detector" (the oracle detector, ftu).
  std::string perception;
};

// A planner spec: NAME or NAME@FILE.yaml (an explorer config for this row only, e.g. an
// ablation; the row is labelled NAME@<file stem>).
struct PlannerSpec {
  std::string label, name, config;  // config: absolute path or empty
  bool multi = false;               // --multi-query: every query in one mission (label P+multi)
};
PlannerSpec parse_planner_spec(const std::string& spec) {
  PlannerSpec ps;
  const size_t at = spec.find('@');
  ps.name = spec.substr(0, at);
  ps.label = ps.name;
  if (at != std::string::npos) {
    const std::string file = spec.substr(at + 1);
    if (file.empty() || !std::filesystem::exists(file)) {
      throw std::invalid_argument("--planner " + spec + ": no explorer config file '" + file + "'");
    }
    ps.config = std::filesystem::absolute(file).string();
    ps.label = ps.name + "@" + std::filesystem::path(file).stem().string();
  }
  return ps;
}

std::optional<PlannerProcess> planner_process(const std::string& p) {
  if (p == "scripted") {
    return PlannerProcess{"sage-scripted-planner", "sage-scripted-planner", false, ""};
  }
  if (p == "falcon") return PlannerProcess{"sage-explorer", "sage-explorer", false, ""};
  if (p == "ftu") return PlannerProcess{"sage-explorer", "sage-explorer", true, "sage-detector"};
  if (sage::mission::is_semantic_planner(p)) {
    return PlannerProcess{"sage-explorer", "sage-explorer", true, "sage-clip-server"};
  }
  return std::nullopt;
}

// A task box as --box takes it: "xmin,ymin,zmin,xmax,ymax,zmax" in metres.
std::string box_arg(const sage::sim::Scene& scene) {
  const auto& b = scene.task_box;
  char box[256];
  std::snprintf(box, sizeof(box), "%.3f,%.3f,%.3f,%.3f,%.3f,%.3f", b.min.x(), b.min.y(), b.min.z(),
                b.max.x(), b.max.y(), b.max.z());
  return box;
}

// Arguments of the planner process for one mission. The explorer gets what an operator gives
// it (the task box, planner, query), never the scene.
// `box`: the scene's task box as --box takes it (scene_box()).
std::vector<std::string> planner_args(const std::string& planner, const std::string& scene,
                                      const std::string& box,
                                      const std::vector<std::string>& queries,
                                      const std::string& name, uint64_t seed, bool lockstep) {
  if (planner == "scripted") {
    std::vector<std::string> a{"--scene", scene, "--seed", std::to_string(seed)};
    if (lockstep) a.push_back("--lockstep");
    return a;
  }
  std::vector<std::string> a{"--start", "--box", box, "--planner", planner};
  for (const auto& q : queries) a.insert(a.end(), {"--query", q});
  a.insert(a.end(), {"--id", name, "--exit-when-done"});
  if (lockstep) a.push_back("--lockstep");
  return a;
}

// The runs of one mission's result file (the simulator writes one run per scored query).
sage::common::Result<std::vector<sage::sim::eval::RunResult>> read_runs(
    const std::filesystem::path& path) {
  std::ifstream f(path);
  if (!f) return sage::common::Error{"cannot read " + path.string()};
  std::stringstream ss;
  ss << f.rdbuf();
  return sage::sim::eval::parse_runs_json(ss.str());
}

std::string self_bin_dir() {
  char buf[4096];
  const ssize_t n = readlink("/proc/self/exe", buf, sizeof(buf) - 1);
  if (n <= 0) return ".";
  buf[n] = 0;
  return std::filesystem::path(buf).parent_path().string();
}

// The flags, by their names.
struct Options {
  std::vector<std::string> scenes, queries, planners;
  std::string targets, out = "eval/run.json", max_mission_s = "600", explorer_config;
  std::string color_every_n = "3";
  std::string compare = "sage";
  std::string oracle_profile = "default";
  bool realtime = false;
  bool multi_query = false;
  int trials = 1;
  int jobs_n = 1;
  bool resume = false;
  bool report_only = false;
  uint64_t seed = 0;
  // Mission options for every explorer mission (--mode, --count, --keep-out, --budget-s),
  // validated up front, passed on as sage-explorer --start flags (mission_option_flags).
  sage::mission::MissionRequest mission;
  int view_port = -1;  // --view-port: a sage-view beside each mission (the demo's --view)
};

// Everything after the flags: the checks before anything flies, the missions, the report.
int run(Options& o) {
  using namespace sage;  // NOLINT: a short main
  auto log = common::logger("sage-eval");
  auto& [scenes, queries, planners, targets, out, max_mission_s, explorer_config, color_every_n,
         compare, oracle_profile, realtime, multi_query, trials, jobs_n, resume, report_only, seed,
         mission, view_port] = o;
  if (scenes.empty()) scenes.push_back("builtin:apartment");
  if (queries.empty()) queries.push_back("chair");
  if (planners.empty()) planners.push_back("falcon");
  if (trials < 1) throw std::invalid_argument("--trials must be >= 1");
  if (jobs_n < 1 || jobs_n > 64) throw std::invalid_argument("--jobs must be in 1..64");
  if (report_only && !resume) throw std::invalid_argument("--report-only needs --resume");
  std::map<std::string, PlannerSpec> specs;  // by label
  for (auto& p : planners) {
    PlannerSpec ps = parse_planner_spec(p);
    if (ps.name == "scripted" && !ps.config.empty()) {
      throw std::invalid_argument("--planner " + p + ": the scripted planner takes no config");
    }
    p = ps.label;
    specs[ps.label] = ps;
    if (!planner_process(ps.name)) {
      throw std::invalid_argument("unknown planner '" + p +
                                  "' (sage, sage-paper, falcon, semantics, ftu, scripted)");
    }
  }
  // --multi-query: every CLIP planner also flies each scene and trial once with all the
  // queries at once, in a row of its own (P+multi), compared with its single-query missions.
  std::vector<std::pair<std::string, std::string>> multi_pairs;
  if (multi_query) {
    if (queries.size() < 2 || queries.size() > sage::mission::kMaxQueries) {
      throw std::invalid_argument("--multi-query needs 2 to " +
                                  std::to_string(sage::mission::kMaxQueries) + " --query");
    }
    const std::vector<std::string> labels = planners;
    for (const auto& label : labels) {
      const PlannerSpec ps = specs.at(label);
      if (!sage::mission::is_semantic_planner(ps.name)) continue;
      PlannerSpec m = ps;
      m.label = ps.label + "+multi";
      m.multi = true;
      specs[m.label] = m;
      planners.push_back(m.label);
      multi_pairs.emplace_back(m.label, ps.label);
    }
    if (multi_pairs.empty()) {
      throw std::invalid_argument(
          "--multi-query needs a CLIP planner (sage, sage-paper, semantics)");
    }
  }
  // Everything is checked before anything flies: a scene that does not load, a query a
  // planner would refuse (the mission model's one rule, mission::validate).
  std::map<std::string, std::string> scene_boxes;  // each scene loaded once: its task box
  for (const auto& s : scenes) {
    auto l = sage::sim::load_scene(s);
    if (!l.ok()) throw std::invalid_argument("--scene " + s + ": " + l.error().message);
    scene_boxes[s] = box_arg(*l);
  }
  for (const auto& [label, ps] : specs) {
    if (ps.name == "scripted") continue;
    auto planner = sage::mission::parse_planner(ps.name);
    if (!planner.ok())
      throw std::invalid_argument("--planner " + label + ": " + planner.error().message);
    for (const auto& q : queries) {
      sage::mission::MissionRequest r = mission;
      r.planner = *planner;
      r.queries = {{q, 1.0}};
      if (auto s = sage::mission::validate(r); !s.ok()) {
        throw std::invalid_argument("--query '" + q + "' (planner " + label +
                                    "): " + s.error().message);
      }
    }
    if (ps.multi) {
      sage::mission::MissionRequest r = mission;
      r.planner = *planner;
      for (const auto& q : queries) r.queries.push_back({q, 1.0});
      if (auto s = sage::mission::validate(r); !s.ok()) {
        throw std::invalid_argument("--multi-query (planner " + label + "): " + s.error().message);
      }
    }
  }
  const std::string bin = self_bin_dir();
  const std::filesystem::path out_path(out);
  const std::filesystem::path pictures =
      out_path.parent_path() / (out_path.stem().string() + "_pictures");
  std::filesystem::create_directories(pictures);
  const std::filesystem::path run_dir =
      out_path.parent_path() / (out_path.stem().string() + "_runs");
  std::filesystem::create_directories(run_dir);
  {
    // The oracle profile and timing the stored runs were flown with: --resume never mixes
    // two.
    const auto marker = run_dir / "oracle_profile";
    const std::string mode = oracle_profile + (realtime ? " realtime" : "");
    std::string stored;
    if (std::ifstream in(marker); in) std::getline(in, stored);
    if (!stored.empty() && stored != mode) {
      throw std::invalid_argument(run_dir.string() + " holds runs flown with '" + stored +
                                  "', not '" + mode +
                                  "' (oracle profile, real time): use another --out");
    }
    std::ofstream(marker) << mode << "\n";
  }

  // One job per mission. Query-agnostic planners (falcon, scripted) fly once per scene and
  // trial; their trajectory is scored for every query (as the paper reuses FALCON's runs).
  struct Job {
    std::string scene, planner, query;
    std::vector<std::string> score_queries;
    int trial = 0;
    std::string name;
  };
  // ftu is closed-set: a query outside its detector's classes is not flown (the paper marks
  // such a row "-"); said once here.
  const sage::ftu::FtuConfig ftu_defaults;
  for (const auto& [label, ps] : specs) {
    if (ps.name != "ftu") continue;
    for (const auto& q : queries) {
      if (auto st = sage::ftu::check_query(ftu_defaults, q); !st.ok()) {
        log->warn("{}: not flown for '{}' ({})", label, q, st.error().message);
      }
    }
  }
  // Trial-major order: an interrupted run has every combination at its first trials.
  std::vector<Job> jobs;
  const auto scene_names = sage::sim::eval::scene_file_names(scenes);
  for (int trial = 0; trial < trials; ++trial) {
    for (const auto& scene : scenes) {
      for (const auto& planner : planners) {
        const bool multi = specs.at(planner).multi;
        // One mission scored for every query: query-agnostic planners, and multi-query rows.
        const bool agnostic = multi || !planner_process(specs.at(planner).name)->semantic;
        for (size_t qi = 0; qi < queries.size(); ++qi) {
          if (agnostic && qi > 0) continue;
          if (specs.at(planner).name == "ftu" &&
              !sage::ftu::check_query(ftu_defaults, queries[qi]).ok()) {
            continue;  // unsupported by the closed set: the paper's "-" row
          }
          Job j{scene, planner, queries[qi], {}, trial, ""};
          if (agnostic) j.score_queries.assign(queries.begin() + 1, queries.end());
          j.name = sage::sim::eval::file_name_safe(scene_names.at(scene) + "_" +
                                                   (multi      ? std::string("all")
                                                    : agnostic ? std::string("any")
                                                               : queries[qi]) +
                                                   "_" + planner + "_" + std::to_string(trial));
          jobs.push_back(std::move(j));
        }
      }
    }
  }
  const int total = static_cast<int>(jobs.size());
  log->info(
      "{} missions ({} scenes, {} queries, {} planners, {} trials; falcon / scripted "
      "reused across queries), {} at a time",
      total, scenes.size(), queries.size(), planners.size(), trials, jobs_n);
  std::vector<std::vector<sim::eval::RunResult>> job_runs(jobs.size());
  std::vector<std::string> job_errors(jobs.size());
  std::mutex mu;
  int done = 0;
  int missing = 0;
  std::atomic<size_t> next{0};
  const auto t_all = std::chrono::steady_clock::now();
  auto run_job = [&](size_t ji) {
    const Job& j = jobs[ji];
    const uint64_t s = seed + static_cast<uint64_t>(j.trial);
    const auto result_file = run_dir / (j.name + ".json");
    if (resume && std::filesystem::exists(result_file)) {
      auto parsed = read_runs(result_file);
      // The file name holds scene, query, planner and trial; the seed is checked too.
      if (parsed.ok() && parsed->size() == 1 + j.score_queries.size() &&
          parsed->front().seed == s) {
        std::lock_guard lk(mu);
        job_runs[ji] = *parsed;
        ++done;
        log->info("[{}/{}] {}: from {}", done, total, j.name, result_file.string());
        return;
      }
      log->warn("{}: unreadable or from another seed, flying it again", result_file.string());
    }
    if (report_only) {
      std::lock_guard lk(mu);
      ++missing;
      return;
    }
    const auto picture = pictures / (j.name + ".png");
    const PlannerSpec& spec = specs.at(j.planner);
    const auto pp = *planner_process(spec.name);
    process::ProcessGroup group(process::PrivateDdsEnv::make_private("eval_" + j.name));
    std::vector<std::string> sim_args{
        "--scene",         j.scene,
        "--query",         j.query,
        "--planner",       j.planner,
        "--trial",         std::to_string(j.trial),
        "--seed",          std::to_string(s),
        "--max-mission-s", max_mission_s,
        "--color-every-n", color_every_n,
        "--result-out",    result_file.string(),
        "--picture",       picture.string(),
        "--trace-out",     (pictures / (j.name + "_trace.json")).string()};
    if (realtime) {
      sim_args.insert(sim_args.end(), {"--realtime-factor", "1"});
    } else {
      sim_args.insert(sim_args.end(), {"--lockstep", "--require", pp.node});
    }
    for (const auto& q : j.score_queries) {
      sim_args.push_back("--score-query");
      sim_args.push_back(q);
    }
    if (!targets.empty()) {
      sim_args.push_back("--targets");
      sim_args.push_back(targets);
    }
    process::Process* clip_proc = nullptr;
    if (pp.perception == "sage-clip-server") {
      sim_args.push_back("--objects-out");
      sim_args.push_back((pictures / (j.name + "_objects.md")).string());
      // SIMULATED perception: the oracle encoder (docs/clip.md), in lockstep.
      std::vector<std::string> clip_args{"--backend", "oracle", "--oracle-profile", oracle_profile};
      if (!realtime) {
        sim_args.push_back("--require");
        sim_args.push_back("sage-clip-server");
        clip_args.push_back("--lockstep");
      }
      clip_proc = &group.start(bin + "/sage-clip-server", clip_args);
    } else if (pp.perception == "sage-detector") {
      // SIMULATED perception: the oracle detector (docs/ftu.md), in lockstep.
      std::vector<std::string> det_args{"--backend", "oracle"};
      if (!realtime) {
        sim_args.push_back("--require");
        sim_args.push_back("sage-detector");
        det_args.push_back("--lockstep");
      }
      clip_proc = &group.start(bin + "/sage-detector", det_args);
    }
    std::vector<std::string> mission_queries{j.query};
    if (spec.multi) mission_queries = queries;
    auto pargs = planner_args(spec.name, j.scene, scene_boxes.at(j.scene), mission_queries, j.name,
                              s, !realtime);
    const std::string& config = spec.config.empty() ? explorer_config : spec.config;
    if (pp.binary == "sage-explorer") {
      const auto flags = mission::mission_option_flags(mission);
      pargs.insert(pargs.end(), flags.begin(), flags.end());
    }
    if (!config.empty() && pp.binary == "sage-explorer") {
      pargs.push_back("--config");
      pargs.push_back(config);
    }
    // Real time: the planner (and the CLIP server) first, so that the simulator's clock
    // does not run while they start; lockstep waits for them anyway.
    process::Process* planp = nullptr;
    if (realtime) {
      planp = &group.start(bin + "/" + pp.binary, pargs);
      std::this_thread::sleep_for(std::chrono::seconds(3));
    }
    if (view_port >= 0) {
      auto& view = group.start(bin + "/sage-view", {"--port", std::to_string(view_port)});
      if (view.wait_for_output("console: http://", std::chrono::seconds(20))) {
        const std::string vlog = view.stderr_text();
        const auto at = vlog.find("console: ");
        std::cout << "sage-view: " << vlog.substr(at, vlog.find('\n', at) - at)
                  << "\n(the mission starts in 5 s)" << std::endl;
        std::this_thread::sleep_for(std::chrono::seconds(5));
      } else {
        log->warn("sage-view did not start: {}", view.stderr_text());
      }
    }
    auto& simp = group.start(bin + "/sage-sim", sim_args);
    if (!realtime) planp = &group.start(bin + "/" + pp.binary, pargs);
    auto& plan = *planp;
    const auto t0 = std::chrono::steady_clock::now();
    auto r = simp.wait(std::chrono::seconds(static_cast<int>(std::stod(max_mission_s)) * 3 + 120));
    if (view_port >= 0) {
      // The console keeps the final map, status and found objects: leave it up a while.
      std::cout << "sage-view: the mission has ended; the console stays up for 120 s (Ctrl-C "
                   "ends it)"
                << std::endl;
      std::this_thread::sleep_for(std::chrono::seconds(120));
    }
    plan.terminate();
    {
      // Every process's log beside the mission's pictures (what went wrong, afterwards).
      std::ofstream lf(pictures / (j.name + ".log"));
      lf << "== sage-sim\n"
         << simp.stderr_text() << "\n== " << pp.binary << "\n"
         << plan.stderr_text() << "\n";
      if (clip_proc != nullptr) {
        lf << "== " << pp.perception << "\n" << clip_proc->stderr_text() << "\n";
      }
    }
    if (!r || r->exit_code != 0) {
      job_errors[ji] = j.name + ": sage-sim failed (exit " + std::to_string(r ? r->exit_code : -1) +
                       "):\n" + simp.stderr_text() + "\n" + pp.binary + ":\n" + plan.stderr_text();
      return;
    }
    auto parsed = read_runs(result_file);
    if (!parsed.ok() || parsed->size() != 1 + j.score_queries.size()) {
      job_errors[ji] = j.name + ": cannot read the run result: " +
                       (parsed.ok() ? "wrong number of runs" : parsed.error().message);
      return;
    }
    const double wall =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::lock_guard lk(mu);
    job_runs[ji] = *parsed;
    ++done;
    for (const auto& run : *parsed) {
      std::string reach;
      for (const auto& t : run.thresholds) {
        reach += " " + sim::eval::threshold_key(t.threshold_m) +
                 " m: " + std::to_string(t.reached) + "/" + std::to_string(run.total) + ";";
      }
      log->info(
          "[{}/{}] {} '{}' {} trial {}: {}, {:.1f} s, {:.1f} m, {} collisions,{} "
          "wall {:.1f} s ({:.1f}x real time)",
          done, total, j.scene, run.query, j.planner, j.trial,
          run.completed ? "completed" : "NOT completed", run.duration_s, run.path_m, run.collisions,
          reach, wall, wall > 0 ? run.duration_s / wall : 0.0);
    }
  };
  std::vector<std::thread> workers;
  for (int w = 0; w < jobs_n; ++w) {
    workers.emplace_back([&] {
      for (size_t ji = next++; ji < jobs.size(); ji = next++) {
        bool failed = false;
        {
          std::lock_guard lk(mu);
          for (const auto& e : job_errors) failed = failed || !e.empty();
        }
        if (failed) return;  // stop early: the evaluation fails as a whole
        try {
          run_job(ji);
        } catch (const std::exception& e) {
          std::lock_guard lk(mu);
          job_errors[ji] = jobs[ji].name + ": " + e.what();
        }
      }
    });
  }
  for (auto& w : workers) w.join();
  for (const auto& e : job_errors) {
    if (!e.empty()) {
      log->error("{}", e);
      return 1;
    }
  }
  std::vector<sim::eval::RunResult> runs;
  for (auto& jr : job_runs) runs.insert(runs.end(), jr.begin(), jr.end());
  sim::eval::SummaryOptions summary_options;
  summary_options.paired_planner = compare;
  summary_options.multi_query = multi_pairs;
  if (auto st = sim::eval::write_results_json(out, runs, summary_options); !st.ok()) {
    log->error("{}", st.error().message);
    return 1;
  }
  const auto summary = sim::eval::summarize(runs);
  std::string table =
      sim::eval::markdown_table(summary) + "\n" + sim::eval::coverage_table(summary);
  if (const std::string pw = sim::eval::pairwise_table(summary, compare); !pw.empty()) {
    table += "\n" + pw;
  }
  const auto paired = sim::eval::paired_comparisons(runs, compare);
  if (const std::string pt = sim::eval::paired_pooled_table(paired); !pt.empty()) {
    table += "\nPaired differences " + compare +
             " - baseline (same seeds), pooled over the "
             "map-query pairs (two-stage bootstrap 95 % CI):\n\n" +
             pt + "\nPer map-query pair (bootstrap over trials):\n\n" +
             sim::eval::paired_pairs_table(paired);
  }
  for (const auto& [multi, single] : multi_pairs) {
    if (auto c = sim::eval::multi_query_comparison(runs, multi, single)) {
      table += "\nSeveral queries at once: " + multi + " (every query in one mission) vs " +
               single + " (one mission per query), " + std::to_string(c->stats[0].groups) +
               " scene-trial groups on " + std::to_string(c->scenes) +
               " scenes (difference multi - single, two-stage bootstrap 95 % CI):\n\n" +
               sim::eval::multi_query_table(*c);
    }
  }
  if (missing > 0) {
    table += "\n" + std::to_string(missing) + " of " + std::to_string(total) +
             " missions missing (--report-only): the table covers the others.\n";
  }
  const auto md = out_path.parent_path() / (out_path.stem().string() + ".md");
  std::ofstream(md) << table;
  // Goal traces: each mission explained (<name>_trace.md) and the T_1st breakdown of all.
  std::vector<sim::eval::GoalTrace> traces;
  int missing_traces = 0;
  for (const Job& j : jobs) {
    const auto trace_file = pictures / (j.name + "_trace.json");
    if (!std::filesystem::exists(trace_file)) {
      ++missing_traces;
      continue;
    }
    auto t = sim::eval::read_goal_traces(trace_file.string());
    if (!t.ok()) {
      log->warn("{}", t.error().message);
      ++missing_traces;
      continue;
    }
    std::ofstream em(pictures / (j.name + "_trace.md"));
    for (const auto& one : *t) em << sim::eval::explain(one);
    traces.insert(traces.end(), t->begin(), t->end());
  }
  if (!traces.empty()) {
    const auto t1 = out_path.parent_path() / (out_path.stem().string() + "_t1st.md");
    std::ofstream f(t1);
    f << "# What the vehicle did before its first reach (goal traces)\n\n"
      << "Per mission: censored T_1st, when a target was first visible / in memory / offered "
         "as an object viewpoint / chosen, and the seconds before T_1st by what the vehicle "
         "flew to (docs/benchmarks.md). Each mission in detail: "
      << pictures.string() << "/<mission>_trace.md.\n";
    for (double thr : {1.0, 1.5}) {
      f << "\n## " << sim::eval::threshold_key(thr) << " m\n\n"
        << sim::eval::breakdown_table(traces, thr);
    }
    log->info("wrote {} ({} missions without a goal trace)", t1.string(), missing_traces);
  }
  std::cout << table << "\n";
  log->info("{} runs in {:.1f} s; wrote {}, {} and {}/", runs.size(),
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t_all).count(), out,
            md.string(), pictures.string());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace sage;  // NOLINT: a short main
  Options o;
  auto& [scenes, queries, planners, targets, out, max_mission_s, explorer_config, color_every_n,
         compare, oracle_profile, realtime, multi_query, trials, jobs_n, resume, report_only, seed,
         mission, view_port] = o;
  return common::tool_main(
      argc, argv,
      {"sage-eval", kHelp, common::kExitUsage, common::kExitUsage,
       /*stop_handlers=*/false},
      [&](common::ArgCursor& a) {
        if (a.is("--scene")) {
          scenes.push_back(a.value());
        } else if (a.is("--query")) {
          queries.push_back(a.value());
        } else if (a.is("--planner")) {
          planners.push_back(a.value());
        } else if (a.is("--targets")) {
          targets = a.value();
        } else if (a.is("--trials")) {
          trials = std::stoi(a.value());
        } else if (a.is("--explorer-config")) {
          explorer_config = a.value();
          if (!std::filesystem::exists(explorer_config)) {
            throw std::invalid_argument("--explorer-config: no file " + explorer_config);
          }
          explorer_config = std::filesystem::absolute(explorer_config).string();
        } else if (a.is("--color-every-n")) {
          color_every_n = a.value();
          if (std::stoi(color_every_n) < 1)
            throw std::invalid_argument("--color-every-n must be >= 1");
        } else if (a.is("--oracle-profile")) {
          oracle_profile = a.value();
          if (oracle_profile != "default" && oracle_profile != "pessimistic") {
            throw std::invalid_argument("--oracle-profile: default or pessimistic, not '" +
                                        oracle_profile + "'");
          }
        } else if (a.is("--realtime")) {
          realtime = true;
        } else if (a.is("--multi-query")) {
          multi_query = true;
        } else if (a.is("--compare")) {
          compare = a.value();
        } else if (a.is("--resume")) {
          resume = true;
        } else if (a.is("--report-only")) {
          report_only = true;
        } else if (a.is("--view-port")) {
          view_port = std::stoi(a.value());
          if (view_port < 0 || view_port > 65535) {
            throw std::invalid_argument("--view-port must be in 0..65535");
          }
        } else if (a.is("--jobs")) {
          jobs_n = std::stoi(a.value());
        } else if (a.is("--seed")) {
          seed = std::stoull(a.value());
        } else if (a.is("--max-mission-s")) {
          max_mission_s = a.value();
        } else if (sage::mission::parse_mission_option(a, mission)) {
        } else if (a.is("--out")) {
          out = a.value();
        } else {
          return false;
        }
        return true;
      },
      [&] { return run(o); });
}
