#include "sim/trc.h"

#include <charconv>
#include <fstream>
#include <stdexcept>

namespace trigait::sim {
namespace {

// The tab-separated fields of a line (a trailing '\r' dropped).
std::vector<std::string> Fields(std::string line) {
  if (!line.empty() && line.back() == '\r') line.pop_back();
  std::vector<std::string> fields;
  std::string::size_type start = 0;
  while (true) {
    const auto tab = line.find('\t', start);
    fields.push_back(line.substr(start, tab - start));
    if (tab == std::string::npos) return fields;
    start = tab + 1;
  }
}

// Surrounding spaces off.
std::string Trimmed(const std::string& text) {
  const auto first = text.find_first_not_of(' ');
  if (first == std::string::npos) return "";
  return text.substr(first, text.find_last_not_of(' ') - first + 1);
}

}  // namespace

int TrcFile::MarkerIndex(const std::string& name) const {
  for (std::size_t i = 0; i < marker_names.size(); ++i) {
    if (marker_names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

double TrcFile::metres_per_unit() const {
  if (units == "mm") return 0.001;
  if (units == "cm") return 0.01;
  return 1.0;
}

TrcFile ReadTrc(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open the TRC file");
  int line_number = 0;
  const auto fail = [&](const std::string& message) -> std::runtime_error {
    return std::runtime_error(path + ":" + std::to_string(line_number) + ": " + message);
  };
  const auto number = [&](const std::string& text, const char* what) {
    const std::string trimmed = Trimmed(text);
    double value = 0.0;
    const auto result = std::from_chars(trimmed.data(), trimmed.data() + trimmed.size(), value);
    if (result.ec != std::errc() || result.ptr != trimmed.data() + trimmed.size()) {
      throw fail(std::string(what) + " '" + text + "' is not a number");
    }
    return value;
  };
  std::string line;
  const auto next = [&]() {
    if (!std::getline(in, line)) throw fail("the file ends in its header");
    ++line_number;
    return Fields(line);
  };

  // Line 1: PathFileType; 2: the keys; 3: their values; 4: Frame#, Time, the marker names;
  // 5: X1 Y1 Z1 ...; then rows (blank lines skipped).
  if (next().at(0) != "PathFileType") throw fail("not a TRC file (no PathFileType)");
  const std::vector<std::string> keys = next();
  const std::vector<std::string> values = next();
  TrcFile trc;
  int frames_expected = -1;
  int markers_expected = -1;
  for (std::size_t i = 0; i < keys.size() && i < values.size(); ++i) {
    const std::string key = Trimmed(keys[i]);
    if (key == "DataRate") trc.data_rate_hz = number(values[i], "DataRate");
    if (key == "NumFrames") frames_expected = static_cast<int>(number(values[i], "NumFrames"));
    if (key == "NumMarkers") markers_expected = static_cast<int>(number(values[i], "NumMarkers"));
    if (key == "Units") trc.units = Trimmed(values[i]);
  }
  if (!(trc.data_rate_hz > 0.0)) throw fail("DataRate must be a positive number");
  if (trc.units != "m" && trc.units != "mm" && trc.units != "cm") {
    throw fail("Units '" + trc.units + "': expected m, cm or mm");
  }
  const std::vector<std::string> names = next();
  if (names.size() < 2 || Trimmed(names[0]) != "Frame#") throw fail("expected Frame# and Time");
  for (std::size_t i = 2; i < names.size(); ++i) {
    const std::string name = Trimmed(names[i]);
    if (!name.empty()) trc.marker_names.push_back(name);
  }
  if (markers_expected >= 0 && markers_expected != static_cast<int>(trc.marker_names.size())) {
    throw fail("NumMarkers says " + std::to_string(markers_expected) + ", the names are " +
               std::to_string(trc.marker_names.size()));
  }
  static_cast<void>(next());  // X1 Y1 Z1 ...

  while (std::getline(in, line)) {
    ++line_number;
    std::vector<std::string> fields = Fields(line);
    if (fields.size() == 1 && Trimmed(fields[0]).empty()) continue;
    // (A trailing tab, as OpenSim writes, is no field.)
    if (fields.size() > 2 + 3 * trc.marker_names.size() && Trimmed(fields.back()).empty()) {
      fields.pop_back();
    }
    if (fields.size() != 2 + 3 * trc.marker_names.size()) {
      throw fail(std::to_string(fields.size()) + " fields, expected " +
                 std::to_string(2 + 3 * trc.marker_names.size()) +
                 " (Frame#, Time, X Y Z per marker)");
    }
    TrcFrame frame;
    frame.frame = static_cast<int>(number(fields[0], "Frame#"));
    frame.time_s = number(fields[1], "Time");
    for (std::size_t m = 0; m < trc.marker_names.size(); ++m) {
      const std::string& x = fields[2 + 3 * m];
      if (Trimmed(x).empty() || Trimmed(x) == "nan" || Trimmed(x) == "NaN") {
        frame.markers.emplace_back();
        continue;
      }
      frame.markers.emplace_back(core::Vec3{number(x, "X"), number(fields[3 + 3 * m], "Y"),
                                            number(fields[4 + 3 * m], "Z")});
    }
    trc.frames.push_back(std::move(frame));
  }
  if (frames_expected >= 0 && frames_expected != static_cast<int>(trc.frames.size())) {
    throw fail("NumFrames says " + std::to_string(frames_expected) + ", the file has " +
               std::to_string(trc.frames.size()) + " rows");
  }
  return trc;
}

}  // namespace trigait::sim
