#include "sim/data_paths.h"

#include <cstdlib>

namespace trigait::sim {

std::string DataDir() {
  const char* from_environment = std::getenv("TRIGAIT_DATA_DIR");
  if (from_environment != nullptr && from_environment[0] != '\0') return from_environment;
  return TRIGAIT_SOURCE_DATA_DIR;
}

std::string DataPath(const std::string& relative_path) {
  if (!relative_path.empty() && relative_path.front() == '/') return relative_path;
  return DataDir() + "/" + relative_path;
}

}  // namespace trigait::sim
