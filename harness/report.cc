#include "harness/report.h"

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

extern char** environ;

namespace trigait::harness {
namespace {

std::string FromEnvironment(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return value != nullptr && *value != '\0' ? std::string(value) : fallback;
}

}  // namespace

ReportOutcome MakeReport(const std::string& run_dir, const std::string& script_name) {
  ReportOutcome outcome;
  const std::string script =
      FromEnvironment("TRIGAIT_TOOLS_DIR", TRIGAIT_SOURCE_TOOLS_DIR) + "/" + script_name;
  if (!std::filesystem::exists(script)) {
    outcome.error = "the report script " + script + " is missing (set TRIGAIT_TOOLS_DIR)";
    return outcome;
  }
  const std::string python =
      FromEnvironment("TRIGAIT_PYTHON",
                      std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3");
  // The script's own arguments, without a shell (a folder name is never interpreted).
  std::vector<std::string> arguments = {python, script, run_dir};
  std::vector<char*> argv;
  for (std::string& argument : arguments) argv.push_back(argument.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (spawned != 0) {
    outcome.error = "cannot start " + python + ": " + std::strerror(spawned);
    return outcome;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      outcome.error = std::string("waiting for the report script: ") + std::strerror(errno);
      return outcome;
    }
  }
  outcome.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (outcome.exit_status == 2) {
    outcome.error = "the report script refused its input (its message above)";
  } else if (outcome.exit_status != 0) {
    outcome.error = "the report script failed with status " + std::to_string(outcome.exit_status) +
                    " (its message above)";
  }
  return outcome;
}

}  // namespace trigait::harness
