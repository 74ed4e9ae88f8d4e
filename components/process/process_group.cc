#include "components/process/process_group.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <functional>
#include <memory>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace sage::process {
namespace {

// Every live child, so a fatal signal to the test process still cleans up.
std::mutex g_mu;
std::vector<pid_t> g_children;

void kill_all_children(int sig) {
  for (pid_t p : g_children) kill(-p, SIGKILL);
  signal(sig, SIG_DFL);
  raise(sig);
}

void install_handlers_once() {
  static bool done = false;
  if (done) return;
  done = true;
  for (int s : {SIGINT, SIGTERM, SIGABRT, SIGSEGV}) signal(s, kill_all_children);
}

std::string read_file(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

}  // namespace

PrivateDdsEnv PrivateDdsEnv::make_private(const std::string& test_name) {
  const pid_t pid = getpid();
  const size_t h = std::hash<std::string>{}(test_name) ^ (static_cast<size_t>(pid) * 2654435761u);
  PrivateDdsEnv e;
  e.domain_id = 1 + static_cast<uint32_t>(h % 230);
  std::string clean;
  for (char c : test_name) clean += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  // The full name's hash in the tag: names that share their first characters (every ProcTHOR
  // mission of an evaluation starts with the same path) must not share a tag, or two missions
  // that also drew the same domain id see each other (a lockstep mission then hangs).
  char digest[17];
  std::snprintf(digest, sizeof(digest), "%016zx", std::hash<std::string>{}(test_name));
  e.tag = "t" + std::to_string(pid) + "_" + clean.substr(0, 24) + "_" + digest;
  e.config_uri = std::string("file://") + SAGE_SOURCE_DIR + "/deploy/dds/localhost.xml";
  return e;
}

std::map<std::string, std::string> PrivateDdsEnv::env() const {
  return {{"SAGE_DDS_DOMAIN", std::to_string(domain_id)},
          {"SAGE_DDS_TAG", tag},
          {"SAGE_DDS_CONFIG", config_uri},
          {"CYCLONEDDS_URI", config_uri}};
}

void PrivateDdsEnv::apply_to_this_process() const {
  for (const auto& [k, v] : env()) setenv(k.c_str(), v.c_str(), 1);
}

Process::Process(std::string name, pid_t pid, std::string out_path, std::string err_path)
    : name_(std::move(name)), pid_(pid), out_path_(std::move(out_path)),
      err_path_(std::move(err_path)) {}

Process::~Process() {
  if (!result_) terminate(std::chrono::milliseconds(1000));
}

bool Process::running() {
  if (result_) return false;
  return !wait(std::chrono::milliseconds(0)).has_value();
}

std::optional<ProcessResult> Process::wait(std::chrono::milliseconds timeout) {
  if (result_) return result_;
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    int status = 0;
    pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      ProcessResult res;
      if (WIFEXITED(status)) res.exit_code = WEXITSTATUS(status);
      if (WIFSIGNALED(status)) res.term_signal = WTERMSIG(status);
      result_ = res;
      kill(-pid_, SIGKILL);  // anything the child left in its process group
      std::lock_guard<std::mutex> lock(g_mu);
      std::erase(g_children, pid_);
      return result_;
    }
    if (r < 0) throw std::runtime_error("waitpid(" + name_ + "): " + std::strerror(errno));
    if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

ProcessResult Process::terminate(std::chrono::milliseconds grace) {
  if (result_) return *result_;
  kill(-pid_, SIGTERM);
  if (auto r = wait(grace)) return *r;
  kill(-pid_, SIGKILL);
  return *wait(std::chrono::milliseconds(5000));
}

std::string Process::stdout_text() const { return read_file(out_path_); }
std::string Process::stderr_text() const { return read_file(err_path_); }

bool Process::wait_for_output(const std::string& needle, std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    if (stdout_text().find(needle) != std::string::npos ||
        stderr_text().find(needle) != std::string::npos) {
      return true;
    }
    if (!running()) {
      return stdout_text().find(needle) != std::string::npos ||
             stderr_text().find(needle) != std::string::npos;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

ProcessGroup::ProcessGroup(PrivateDdsEnv env) : env_(std::move(env)) {
  install_handlers_once();
  char tmpl[] = "/tmp/sage-test-XXXXXX";
  if (!mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
  work_dir_ = tmpl;
}

ProcessGroup::~ProcessGroup() {
  for (auto& p : procs_) p->terminate(std::chrono::milliseconds(1000));
  procs_.clear();
  // Keep logs of failed runs only when asked.
  if (!std::getenv("SAGE_KEEP_TEST_LOGS")) {
    std::string cmd = "rm -rf '" + work_dir_ + "'";
    if (std::system(cmd.c_str()) != 0) {
      // best effort
    }
  }
}

std::string ProcessGroup::bin_path(const std::string& name) {
  return std::string(SAGE_BINARY_DIR) + "/bin/" + name;
}

Process& ProcessGroup::start(const std::string& binary, const std::vector<std::string>& args,
                             const std::map<std::string, std::string>& extra_env) {
  const std::string path = binary.find('/') == std::string::npos ? bin_path(binary) : binary;
  if (access(path.c_str(), X_OK) != 0) throw std::runtime_error("not executable: " + path);
  const std::string base = path.substr(path.rfind('/') + 1);
  const std::string stem = work_dir_ + "/" + std::to_string(procs_.size()) + "_" + base;
  const std::string out = stem + ".out", err = stem + ".err";

  // Environment: ours, overridden by the DDS env and extras.
  std::map<std::string, std::string> env_map;
  for (char** e = environ; *e; ++e) {
    std::string kv(*e);
    auto eq = kv.find('=');
    if (eq != std::string::npos) env_map[kv.substr(0, eq)] = kv.substr(eq + 1);
  }
  for (const auto& [k, v] : env_.env()) env_map[k] = v;
  for (const auto& [k, v] : extra_env) env_map[k] = v;
  std::vector<std::string> env_strs;
  for (const auto& [k, v] : env_map) env_strs.push_back(k + "=" + v);
  std::vector<char*> envp;
  for (auto& s : env_strs) envp.push_back(s.data());
  envp.push_back(nullptr);

  std::vector<std::string> argv_strs{path};
  argv_strs.insert(argv_strs.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : argv_strs) argv.push_back(s.data());
  argv.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attr, 0);  // own process group: terminate() kills it whole
  pid_t pid = 0;
  int rc = posix_spawn(&pid, path.c_str(), &fa, &attr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw std::runtime_error("posix_spawn(" + path + "): " + std::strerror(rc));
  {
    std::lock_guard<std::mutex> lock(g_mu);
    g_children.push_back(pid);
  }
  procs_.push_back(std::make_unique<Process>(base, pid, out, err));
  return *procs_.back();
}

}  // namespace sage::process
