// What the end-to-end tests share: running the trigait binary and reading what it wrote.
#pragma once

#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

namespace trigait_test {

struct CommandResult {
  int exit_status = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command line and returns its exit status and output (stdout and stderr).
inline CommandResult RunShell(const std::string& command_line) {
  CommandResult result;
  FILE* pipe = popen((command_line + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return result;
  char buffer[4096];
  std::size_t read = 0;
  while ((read = std::fread(buffer, 1, sizeof buffer, pipe)) > 0)
    result.output.append(buffer, read);
  const int status = pclose(pipe);
  result.exit_status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// Runs `arguments` (a shell command line's words) with the trigait binary, its output
// discarded, and returns the process's peak resident memory in KB (wait4's ru_maxrss), or -1.
inline long PeakMemoryKb(const std::string& arguments) {
  const std::string command =
      "exec " + std::string(TRIGAIT_BINARY) + " " + arguments + " > /dev/null 2>&1";
  const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
  pid_t pid = 0;
  if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) {
    return -1;
  }
  int status = 0;
  rusage usage{};
  if (wait4(pid, &status, 0, &usage) != pid) return -1;
  return usage.ru_maxrss;
}

// Runs `arguments` with the trigait binary.
inline CommandResult RunTrigait(const std::string& arguments) {
  return RunShell(std::string(TRIGAIT_BINARY) + " " + arguments);
}

inline std::string Scenario(const std::string& name) {
  return std::string(TRIGAIT_SOURCE_DIR) + "/scenarios/" + name;
}

// A fresh output directory under the build tree.
inline std::string OutDir(const std::string& name) {
  const std::string dir = std::string(TRIGAIT_TEST_OUT) + "/" + name;
  std::filesystem::remove_all(dir);
  return dir;
}

inline nlohmann::json ReadJson(const std::string& path) {
  std::ifstream file(path);
  EXPECT_TRUE(file.good()) << "missing " << path;
  if (!file.good()) return nlohmann::json::object();
  return nlohmann::json::parse(file);
}

}  // namespace trigait_test
