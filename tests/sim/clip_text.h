// What the BVH and world tests share: the shipped clip's text with its joints renamed.
#pragma once

#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "sim/data_paths.h"

namespace trigait::sim {

/// 07_04's text with its joints renamed (each "JOINT <name>" / "ROOT <name>" line's name).
inline std::string ClipRenamed(const std::vector<std::pair<std::string, std::string>>& renames) {
  std::ifstream file(DataPath("motion/cmu/07_04.bvh"));
  std::stringstream buffer;
  buffer << file.rdbuf();
  std::string text = buffer.str();
  for (const auto& [from, to] : renames) {
    for (const std::string keyword : {"JOINT ", "ROOT "}) {
      for (const char end : {'\n', '\r'}) {
        const std::string pattern = keyword + from + end;
        for (auto at = text.find(pattern); at != std::string::npos; at = text.find(pattern, at)) {
          text.replace(at, keyword.size() + from.size(), keyword + to);
          at += keyword.size() + to.size();
        }
      }
    }
  }
  return text;
}

}  // namespace trigait::sim
