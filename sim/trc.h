#pragma once
// TRC marker files (the Motion Analysis format OpenSim reads and writes): a header of the rate,
// frame and marker counts and units, the marker names, then one tab-separated row per frame
// (frame number, time, then X, Y, Z per marker; empty where a marker is missing). Read here for
// marker motion (and to read back the trajectories.trc a run writes).
#include <optional>
#include <string>
#include <vector>

#include "core/vec3.h"

namespace trigait::sim {

struct TrcFrame {
  int frame = 0;
  double time_s = 0.0;
  std::vector<std::optional<core::Vec3>> markers;  ///< by marker, in the file's units
};

struct TrcFile {
  double data_rate_hz = 0.0;
  std::string units;  ///< "m" or "mm" (as the file says)
  std::vector<std::string> marker_names;
  std::vector<TrcFrame> frames;
  /// The index of `name` in marker_names, or -1.
  int MarkerIndex(const std::string& name) const;
  /// Metres per unit of the file (1 for "m", 0.001 for "mm").
  double metres_per_unit() const;
};

/// Reads a TRC file. Throws std::runtime_error naming the file and line for a missing file, a
/// header that is not TRC's, counts that disagree with the rows, units other than m, cm or mm,
/// or a field that is not a number.
TrcFile ReadTrc(const std::string& path);

}  // namespace trigait::sim
