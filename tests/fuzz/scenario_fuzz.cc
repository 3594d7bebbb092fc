// libFuzzer target: the strict scenario loader, harness::ParseScenario (harness/scenario.h), on
// arbitrary text. The input up to its first NUL byte is the scenario's YAML; every further
// NUL-separated piece is one `--set PATH=VALUE` override (harness/scenario_override.h).
// The loader documents one way to refuse a scenario, a harness::ScenarioError (naming the file,
// line and key); so that is the only exception taken as an answer. Anything else is a bug it
// reports: another exception (a yaml-cpp or nlohmann exception, std::out_of_range, ...), a crash,
// a sanitizer report, std::terminate.
// The loader reads the files a scenario names (rig.calibration's JSON); it never writes one, and
// this makes sure of it: LLVMFuzzerInitialize restricts the process with Landlock (Linux 5.13+)
// so that no file can be created, written, truncated, removed or renamed anywhere but in the
// folders libFuzzer itself writes to (its corpus folders and its artifact prefix's folder). A
// kernel without Landlock is refused unless TRIGAIT_FUZZ_NO_SANDBOX=1 says to run unconfined.
#include <fcntl.h>
#include <linux/landlock.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "harness/scenario.h"

// Landlock rights newer than Debian 12's kernel headers (ABI 3: truncate(2)).
#ifndef LANDLOCK_ACCESS_FS_TRUNCATE
#define LANDLOCK_ACCESS_FS_TRUNCATE (1ULL << 14)
#endif

namespace {

// Every right that changes the file system (the ABI 1 and 2 ones), and truncate from ABI 3.
constexpr std::uint64_t kWriteRights =
    LANDLOCK_ACCESS_FS_WRITE_FILE | LANDLOCK_ACCESS_FS_REMOVE_DIR | LANDLOCK_ACCESS_FS_REMOVE_FILE |
    LANDLOCK_ACCESS_FS_MAKE_CHAR | LANDLOCK_ACCESS_FS_MAKE_DIR | LANDLOCK_ACCESS_FS_MAKE_REG |
    LANDLOCK_ACCESS_FS_MAKE_SOCK | LANDLOCK_ACCESS_FS_MAKE_FIFO | LANDLOCK_ACCESS_FS_MAKE_BLOCK |
    LANDLOCK_ACCESS_FS_MAKE_SYM;
constexpr std::uint64_t kReferRight = LANDLOCK_ACCESS_FS_REFER;

[[noreturn]] void Die(const std::string& message) {
  std::fprintf(stderr, "scenario_fuzz: %s\n", message.c_str());
  std::abort();
}

// The folders libFuzzer writes to, from its command line: every folder given as a corpus, and
// the folder of -artifact_prefix (the working directory without one) and -exact_artifact_path.
std::vector<std::string> FolderslibFuzzerWrites(int argc, char** argv) {
  std::vector<std::string> folders;
  bool has_artifact_prefix = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view argument = argv[i];
    const auto folder_of = [](std::string_view path) {
      const std::size_t slash = path.rfind('/');
      return slash == std::string_view::npos ? std::string(".")
                                             : std::string(path.substr(0, slash + 1));
    };
    if (argument.rfind("-artifact_prefix=", 0) == 0) {
      has_artifact_prefix = true;
      folders.push_back(folder_of(argument.substr(std::strlen("-artifact_prefix="))));
    } else if (argument.rfind("-exact_artifact_path=", 0) == 0) {
      folders.push_back(folder_of(argument.substr(std::strlen("-exact_artifact_path="))));
    } else if (!argument.empty() && argument[0] != '-' &&
               std::filesystem::is_directory(std::string(argument))) {
      folders.emplace_back(argument);
    }
  }
  if (!has_artifact_prefix) folders.emplace_back(".");
  return folders;
}

// Forbids every change to the file system outside `writable` (Landlock). False if the kernel
// has no Landlock; dies if it has and the restriction fails.
bool ForbidWritesOutside(const std::vector<std::string>& writable) {
  const long abi =
      syscall(SYS_landlock_create_ruleset, nullptr, 0, LANDLOCK_CREATE_RULESET_VERSION);
  if (abi < 1) return false;
  std::uint64_t handled = kWriteRights;
  if (abi >= 2) handled |= kReferRight;
  if (abi >= 3) handled |= LANDLOCK_ACCESS_FS_TRUNCATE;
  landlock_ruleset_attr ruleset{};
  ruleset.handled_access_fs = handled;
  const long ruleset_fd = syscall(SYS_landlock_create_ruleset, &ruleset, sizeof ruleset, 0);
  if (ruleset_fd < 0) Die(std::string("landlock_create_ruleset: ") + std::strerror(errno));
  for (const std::string& folder : writable) {
    const int folder_fd = open(folder.c_str(), O_PATH | O_CLOEXEC | O_DIRECTORY);
    if (folder_fd < 0) continue;  // a folder that is not there yet: nothing can be under it
    landlock_path_beneath_attr rule{};
    rule.allowed_access = handled;
    rule.parent_fd = folder_fd;
    if (syscall(SYS_landlock_add_rule, ruleset_fd, LANDLOCK_RULE_PATH_BENEATH, &rule, 0) != 0) {
      Die("landlock_add_rule " + folder + ": " + std::strerror(errno));
    }
    close(folder_fd);
  }
  if (prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0) {
    Die(std::string("PR_SET_NO_NEW_PRIVS: ") + std::strerror(errno));
  }
  if (syscall(SYS_landlock_restrict_self, ruleset_fd, 0) != 0) {
    Die(std::string("landlock_restrict_self: ") + std::strerror(errno));
  }
  close(static_cast<int>(ruleset_fd));
  return true;
}

// Dies naming the first problem of a configuration an accepted scenario gave.
void ExpectValid(const char* what, const trigait::core::ConfigProblems& problems) {
  if (problems.empty()) return;
  Die(std::string("an accepted scenario gives ") + what +
      " an invalid configuration: " + problems.front().field + " " + problems.front().message);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv) {
  const std::vector<std::string> writable = FolderslibFuzzerWrites(*argc, *argv);
  if (!ForbidWritesOutside(writable)) {
    const char* unconfined = std::getenv("TRIGAIT_FUZZ_NO_SANDBOX");
    if (unconfined == nullptr || std::string(unconfined) != "1") {
      Die("this kernel has no Landlock, so the target cannot be kept from writing files; "
          "TRIGAIT_FUZZ_NO_SANDBOX=1 runs it unconfined");
    }
    std::fprintf(stderr, "scenario_fuzz: no Landlock: running unconfined\n");
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // The YAML text, then the overrides.
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  std::size_t end = input.find('\0');
  const std::string yaml_text(input.substr(0, end));
  std::vector<std::string> overrides;
  while (end != std::string_view::npos) {
    const std::size_t start = end + 1;
    end = input.find('\0', start);
    overrides.emplace_back(input.substr(start, end == std::string_view::npos ? end : end - start));
  }

  // What the input did, for whoever crafts seeds (TRIGAIT_FUZZ_VERBOSE=1).
  static const bool verbose = std::getenv("TRIGAIT_FUZZ_VERBOSE") != nullptr;
  try {
    const trigait::harness::Scenario scenario =
        trigait::harness::ParseScenario(yaml_text, "fuzz.yaml", overrides);
    // An accepted scenario: every configuration a run builds from it passes its component's
    // validation (else `trigait check` would accept what `trigait run` refuses).
    ExpectValid("the server", scenario.ServerConfig(scenario.server_address).Problems());
    for (std::size_t i = 0; i < scenario.sensors.size(); ++i) {
      const int index = static_cast<int>(i);
      ExpectValid("a client", scenario.ClientConfig(index, scenario.server_address).Problems());
      ExpectValid("a sensor's clock", scenario.sensors[i].host_clock.Problems());
      ExpectValid("a sensor's device", scenario.sensors[i].device.Problems());
    }
    ExpectValid("the server's clock", scenario.server_clock.Problems());
    ExpectValid("the link", scenario.link.Problems());
    ExpectValid("the scene", scenario.scene.Problems());
    if (verbose) std::fprintf(stderr, "accepted: %zu sensors\n", scenario.sensors.size());
  } catch (const trigait::harness::ScenarioError& e) {
    // The documented refusal.
    if (verbose) std::fprintf(stderr, "refused: %s\n", e.what());
  } catch (const std::exception& e) {
    Die(std::string("ParseScenario threw an exception it does not document: ") + e.what());
  }
  return 0;
}
