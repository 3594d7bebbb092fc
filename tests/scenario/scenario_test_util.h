// What the end-to-end tests share: running the trigait binary and reading what it wrote.
#pragma once

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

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

// The names (stems) of the .yaml files in scenarios/`folder` ("" : scenarios/ itself), sorted:
// a new scenario is run without an edit to the tests.
inline std::vector<std::string> ScenarioNamesIn(const std::string& folder) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(Scenario(folder))) {
    if (entry.path().extension() == ".yaml") names.push_back(entry.path().stem().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// ideal.yaml with small images (64 x 53 px, the Kinect's field of view), as the live tests run
// it: they test processes and sockets, not the rendering, and a client renders in real time.
inline std::string SmallImageIdealScenario() {
  std::string scenario = Scenario("ideal.yaml");
  for (int k = 0; k < 3; ++k) {
    scenario += " --set 'rig.sensors[" + std::to_string(k) +
                "].intrinsics={width_px: 64, height_px: 53, fx_px: 45.68, fy_px: 45.68, "
                "cx_px: 31.86, cy_px: 25.67}'";
  }
  return scenario;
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

// A UDP port on 127.0.0.1 that no socket holds: the kernel's choice for port 0, released for the
// server (its --listen takes no port 0). Another program could take it in between, but would
// have to bind that one port within microseconds; a fixed port collides with any other copy of
// this test. Returns 0 on failure.
inline int FreeLoopbackPort() {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return 0;
  sockaddr_in address;
  std::memset(&address, 0, sizeof(address));
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  address.sin_port = 0;
  socklen_t length = sizeof(address);
  int port = 0;
  if (bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0 &&
      getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    port = ntohs(address.sin_port);
  }
  close(fd);
  return port;
}

// The rows of a CSV file with a header line, each as column name -> text.
inline std::vector<std::map<std::string, std::string>> ReadCsv(const std::string& path) {
  std::vector<std::map<std::string, std::string>> rows;
  std::ifstream file(path);
  EXPECT_TRUE(file.good()) << "missing " << path;
  auto split = [](const std::string& line) {
    std::vector<std::string> fields;
    std::stringstream stream(line);
    std::string field;
    while (std::getline(stream, field, ',')) fields.push_back(field);
    return fields;
  };
  std::string line;
  if (!std::getline(file, line)) return rows;
  const std::vector<std::string> header = split(line);
  while (std::getline(file, line)) {
    const std::vector<std::string> fields = split(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < header.size() && i < fields.size(); ++i) row[header[i]] = fields[i];
    rows.push_back(std::move(row));
  }
  return rows;
}

}  // namespace trigait_test
