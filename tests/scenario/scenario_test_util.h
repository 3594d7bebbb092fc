// What the end-to-end tests share: running the trigait binary and reading what it wrote.
#pragma once

#include <gtest/gtest.h>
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
