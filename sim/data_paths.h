#pragma once
#include <string>

namespace trigait::sim {

/// The folder of trigait's data files (motion capture clips): $TRIGAIT_DATA_DIR if set, else
/// the source tree's data/ folder the binary was built from.
std::string DataDir();

/// `relative_path` under DataDir(), unless it is absolute.
std::string DataPath(const std::string& relative_path);

}  // namespace trigait::sim
