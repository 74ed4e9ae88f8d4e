// Process groups (no DDS): start the project's binaries on a private DDS domain and discovery
// tag (so missions and tests run in parallel without cross-talk), capture their output, and
// always clean up - on success, failure, exception or a signal to the parent. Used by
// sage-eval (one group per mission), the transport bench and the multi-process tests
// (tests/harness/process_group.h names them for the tests).
#pragma once

#include <sys/types.h>

#include <chrono>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace sage::process {

// A private DDS environment for one run (a test, a mission): domain id in 1..230 and a unique
// tag. Applies itself to this process (setenv) so in-process participants join it.
struct PrivateDdsEnv {
  uint32_t domain_id;
  std::string tag;
  std::string config_uri;  // file://<repo>/deploy/dds/localhost.xml

  // Derived from the test name and the pid; call before creating participants.
  static PrivateDdsEnv make_private(const std::string& test_name);
  void apply_to_this_process() const;
  std::map<std::string, std::string> env() const;
};

struct ProcessResult {
  int exit_code = -1;   // valid when exited
  int term_signal = 0;  // non-zero when killed by a signal
  bool exited() const { return term_signal == 0 && exit_code >= 0; }
};

class Process {
 public:
  Process(std::string name, pid_t pid, std::string out_path, std::string err_path);
  ~Process();  // terminates if still running
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  const std::string& name() const { return name_; }
  pid_t pid() const { return pid_; }
  bool running();
  // Waits for exit; nullopt on timeout (the process keeps running).
  std::optional<ProcessResult> wait(std::chrono::milliseconds timeout);
  // SIGTERM, then SIGKILL after grace; returns the result.
  ProcessResult terminate(std::chrono::milliseconds grace = std::chrono::milliseconds(2000));
  std::string stdout_text() const;
  std::string stderr_text() const;
  // Polls stdout+stderr until `needle` appears; false on timeout or exit.
  bool wait_for_output(const std::string& needle, std::chrono::milliseconds timeout);

 private:
  std::string name_;
  pid_t pid_;
  std::string out_path_, err_path_;
  std::optional<ProcessResult> result_;
};

class ProcessGroup {
 public:
  explicit ProcessGroup(PrivateDdsEnv env);
  ~ProcessGroup();  // terminates every process still running

  // Starts `binary` (absolute path or name under build/bin) with args and the
  // group's DDS environment plus `extra_env`.
  Process& start(const std::string& binary, const std::vector<std::string>& args,
                 const std::map<std::string, std::string>& extra_env = {});
  const PrivateDdsEnv& env() const { return env_; }
  static std::string bin_path(const std::string& name);  // build/bin/<name>

 private:
  PrivateDdsEnv env_;
  std::string work_dir_;
  std::vector<std::unique_ptr<Process>> procs_;
};

}  // namespace sage::process
