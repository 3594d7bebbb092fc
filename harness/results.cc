#include "harness/results.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>

#include "fusion/error_stats.h"
#include "rig/rig_server.h"
#include "sim/world.h"

namespace trigait::harness {
namespace {

using nlohmann::json;

// Rounds for output: keeps files readable and free of noise digits.
double Round(double value, int decimals) {
  if (!std::isfinite(value)) return 0.0;
  const double scale = std::pow(10.0, decimals);
  return std::round(value * scale) / scale;
}

json VectorMm(const Eigen::Vector3d& v_m) {
  return json::array(
      {Round(v_m.x() * 1000.0, 3), Round(v_m.y() * 1000.0, 3), Round(v_m.z() * 1000.0, 3)});
}

std::string Format(double value) {
  std::ostringstream text;
  text << value;
  return text.str();
}

Eigen::Vector3d ToEigen(const core::Vec3& v) { return {v.x, v.y, v.z}; }

// Timing figures of a set of receptions (those with a previous datagram to measure from).
json TimingFigures(const std::vector<const rig::ReceptionRecord*>& records) {
  std::size_t frames = 0;
  std::size_t within_1ms = 0;
  double max_error_ms = 0.0;
  double sum_abs_error_ms = 0.0;
  for (const rig::ReceptionRecord* record : records) {
    if (!std::isfinite(record->error_ms)) continue;
    ++frames;
    const double abs_error_ms = std::abs(record->error_ms);
    if (abs_error_ms <= 1.0) ++within_1ms;
    max_error_ms = std::max(max_error_ms, abs_error_ms);
    sum_abs_error_ms += abs_error_ms;
  }
  json figures;
  figures["frames"] = frames;
  figures["within_1ms_pct"] =
      frames == 0 ? 0.0
                  : Round(100.0 * static_cast<double>(within_1ms) / static_cast<double>(frames), 3);
  figures["max_error_ms"] = Round(max_error_ms, 4);
  figures["mean_abs_error_ms"] =
      frames == 0 ? 0.0 : Round(sum_abs_error_ms / static_cast<double>(frames), 4);
  return figures;
}

}  // namespace

json BuildResults(const RunOutput& output) {
  json results;
  results["scenario"] = output.scenario_name;
  results["seed"] = output.seed;
  results["simulated_s"] = Round(output.simulated_s, 6);
  results["wall_s"] = Round(output.wall_s, 3);
  results["realtime_factor"] =
      output.wall_s > 0.0 ? Round(output.simulated_s / output.wall_s, 3) : 0.0;
  results["interrupted"] = output.interrupted;

  // Fused positions per joint (trilateration), in the fixed joint order.
  // Every joint of the world, and every joint some sensor reported, is listed, with 0 when the
  // trilateration never had an answer for it (so "fused.min" sees it).
  std::map<core::JointId, std::int64_t> fused_counts;
  for (const core::JointId joint : output.tracked_joints) fused_counts[joint] = 0;
  for (const rig::FusedEstimate& estimate : output.estimates) {
    fused_counts[estimate.joint] += estimate.method == "trilateration" ? 1 : 0;
  }
  for (const auto& [key, count] : output.failure_counts) fused_counts[std::get<1>(key)] += 0;
  json fused = json::object();
  for (const auto& [joint, count] : fused_counts)
    fused[std::string(core::JointName(joint))] = count;
  results["fused"] = fused;

  // Accuracy against ground truth, per method and joint.
  if (!output.truths_W_m.empty()) {
    std::map<std::string, std::map<core::JointId, fusion::ErrorStats>> stats;
    std::map<std::string, fusion::ErrorStats> method_stats;
    for (std::size_t i = 0; i < output.estimates.size(); ++i) {
      const rig::FusedEstimate& estimate = output.estimates[i];
      const Eigen::Vector3d p_est = ToEigen(estimate.p_W_m);
      const Eigen::Vector3d p_true = ToEigen(output.truths_W_m[i]);
      stats[estimate.method][estimate.joint].Add(p_est, p_true);
      method_stats[estimate.method].Add(p_est, p_true);
    }
    json accuracy = json::object();
    for (const auto& [method, per_joint] : stats) {
      json entry;
      entry["rmse_mm"] = Round(method_stats[method].rmse() * 1000.0, 4);
      entry["n"] = method_stats[method].count();
      json joints = json::object();
      for (const auto& [joint, joint_stats] : per_joint) {
        joints[std::string(core::JointName(joint))] = {
            {"rmse_mm", Round(joint_stats.rmse() * 1000.0, 4)},
            {"n", joint_stats.count()},
            {"bias_mm", VectorMm(joint_stats.bias())},
            {"std_mm", VectorMm(joint_stats.stddev())}};
      }
      entry["per_joint"] = joints;
      accuracy[method] = entry;
    }
    results["accuracy"] = accuracy;
  }

  // What the rig could see of the scene, from ground truth (simulated runs).
  if (!output.geometry_preview.points.empty()) {
    results["geometry_preview"] = GeometryPreviewJson(output.geometry_preview);
  }

  // Timing: the paper's per-frame time error, and the sync error.
  std::vector<const rig::ReceptionRecord*> all_records;
  std::map<std::string, std::vector<const rig::ReceptionRecord*>> by_sensor;
  for (const rig::ReceptionRecord& record : output.receptions) {
    if (!record.has_interval) continue;
    all_records.push_back(&record);
    by_sensor[record.sensor].push_back(&record);
  }
  json timing = TimingFigures(all_records);
  timing["designed_interval_ms"] = Round(output.designed_interval_ms, 6);
  json per_sensor = json::object();
  for (const std::string& name : output.sensor_names)
    per_sensor[name] = TimingFigures(by_sensor[name]);
  timing["per_sensor"] = per_sensor;
  std::vector<double> abs_sync_ms;
  json sync_per_sensor = json::object();
  for (std::size_t i = 0; i < output.sync_error_ms.size(); ++i) {
    std::vector<double> sensor_abs_ms;
    for (const double error_ms : output.sync_error_ms[i])
      sensor_abs_ms.push_back(std::abs(error_ms));
    abs_sync_ms.insert(abs_sync_ms.end(), sensor_abs_ms.begin(), sensor_abs_ms.end());
    if (i < output.sensor_names.size()) {
      sync_per_sensor[output.sensor_names[i]] = {
          {"p50", Round(fusion::Percentile(sensor_abs_ms, 50.0), 6)},
          {"max", Round(sensor_abs_ms.empty()
                            ? 0.0
                            : *std::max_element(sensor_abs_ms.begin(), sensor_abs_ms.end()),
                        6)},
          {"samples", sensor_abs_ms.size()}};
    }
  }
  timing["sync_error_ms"] = {
      {"p50", Round(fusion::Percentile(abs_sync_ms, 50.0), 6)},
      {"p99", Round(fusion::Percentile(abs_sync_ms, 99.0), 6)},
      {"max",
       Round(abs_sync_ms.empty() ? 0.0 : *std::max_element(abs_sync_ms.begin(), abs_sync_ms.end()),
             6)},
      {"samples", abs_sync_ms.size()},
      {"per_sensor", sync_per_sensor}};
  results["timing"] = timing;

  // What the server refused, and run bookkeeping.
  results["rejected_datagrams"] = output.rejected_datagrams;
  const rig::RigServer::Stats& s = output.server_stats;
  results["server"] = {{"received", s.received},
                       {"rejected_malformed", s.rejected_malformed},
                       {"rejected_unknown_sensor", s.rejected_unknown_sensor},
                       {"rejected_duplicate", s.rejected_duplicate},
                       {"rejected_stale", s.rejected_stale},
                       {"rejected_future", s.rejected_future},
                       {"fusion_failures", s.fusion_failures}};
  // What each sensor's tracker said of each joint.
  json tracking = json::object();
  for (const auto& [key, count] : output.state_counts) {
    const auto& [sensor, joint, state] = key;
    if (sensor < 0 || static_cast<std::size_t>(sensor) >= output.sensor_names.size()) continue;
    const char* state_name = state == core::TrackingState::kTracked    ? "tracked"
                             : state == core::TrackingState::kInferred ? "inferred"
                                                                       : "not_tracked";
    tracking[output.sensor_names[static_cast<std::size_t>(sensor)]]
            [std::string(core::JointName(joint))][state_name] = count;
  }
  results["tracking"] = tracking;

  // Each client's counters.
  json clients = json::object();
  for (std::size_t i = 0; i < output.client_stats.size() && i < output.sensor_names.size(); ++i) {
    const rig::RigClient::Stats& c = output.client_stats[i];
    clients[output.sensor_names[i]] = {{"sent", c.sent},
                                       {"frames_missing", c.frames_missing},
                                       {"late_skipped", c.late_skipped},
                                       {"send_failures", c.send_failures},
                                       {"sync_requests", c.sync_requests},
                                       {"sync_responses", c.sync_responses},
                                       {"sync_samples_rejected", c.sync_samples_rejected},
                                       {"rejected", c.rejected}};
  }
  results["clients"] = clients;

  // Why estimates were not made, per method, joint and reason.
  json failures = json::object();
  for (const auto& [key, count] : output.failure_counts) {
    const auto& [method, joint, reason] = key;
    failures[method][std::string(core::JointName(joint))][reason] = count;
  }
  results["fusion_failures"] = failures;
  results["frames_rendered"] = output.frames_rendered;
  results["events_run"] = output.events_run;
  char hash_text[32];
  std::snprintf(hash_text, sizeof hash_text, "%016llx",
                static_cast<unsigned long long>(output.trace_hash));
  results["trace_hash"] = hash_text;
  return results;
}

bool LookUpMetric(const json& results, const std::string& metric, double& value) {
  // Walk the dotted path.
  const json* node = &results;
  std::stringstream parts(metric);
  std::string part;
  std::vector<std::string> path;
  while (std::getline(parts, part, '.')) path.push_back(part);
  for (std::size_t i = 0; i < path.size(); ++i) {
    const std::string& key = path[i];
    const bool last = i + 1 == path.size();
    if (node->is_object() && node->contains(key)) {
      node = &(*node)[key];
      continue;
    }
    // An index into a list ("bias_mm.0" is the x component).
    if (node->is_array() && !key.empty() &&
        key.find_first_not_of("0123456789") == std::string::npos && key.size() < 6) {
      const std::size_t index = std::stoul(key);
      if (index >= node->size()) return false;
      node = &(*node)[index];
      continue;
    }
    // An aggregate over an object of numbers.
    if (last && node->is_object() && !node->empty() && (key == "min" || key == "max")) {
      bool first = true;
      for (const auto& [name, member] : node->items()) {
        if (!member.is_number()) return false;
        const double member_value = member.get<double>();
        if (first || (key == "min" ? member_value < value : member_value > value))
          value = member_value;
        first = false;
      }
      return true;
    }
    return false;
  }
  if (!node->is_number()) return false;
  value = node->get<double>();
  return true;
}

std::vector<CheckOutcome> EvaluateChecks(const std::vector<Check>& checks, json& results) {
  std::vector<CheckOutcome> outcomes;
  json list = json::array();
  for (const Check& check : checks) {
    CheckOutcome outcome;
    outcome.check = check;
    outcome.found = LookUpMetric(results, check.metric, outcome.value);
    outcome.pass = outcome.found && outcome.value >= check.min && outcome.value <= check.max;
    json entry = {{"name", check.name}, {"metric", check.metric}, {"pass", outcome.pass}};
    entry["value"] = outcome.found ? json(outcome.value) : json(nullptr);
    if (check.max < 1e300) entry["max"] = check.max;
    if (check.min > -1e300) entry["min"] = check.min;
    entry["limit"] = check.max < 1e300 ? check.max : check.min;
    list.push_back(entry);
    outcomes.push_back(outcome);
  }
  results["checks"] = list;
  return outcomes;
}

void AddReference(const std::vector<ReferenceFigure>& reference, json& results) {
  if (reference.empty()) return;
  json list = json::array();
  for (const ReferenceFigure& entry : reference) {
    double measured = 0.0;
    const bool found = LookUpMetric(results, entry.metric, measured);
    list.push_back({{"metric", entry.metric},
                    {"reference", entry.figure},
                    {"measured", found ? json(measured) : json(nullptr)}});
  }
  results["reference"] = list;
}

json ResultsSchema(const Scenario& scenario) {
  // One of everything a run can produce: every method's estimate of every point (with its
  // truth), two receptions and a sync sample per sensor, every failure reason, every state,
  // and a geometry preview.
  RunOutput output = StartOutput(scenario);
  output.tracked_joints = sim::World::TrackedPointsOf(scenario.scene);
  std::vector<std::string> methods = {"trilateration"};
  for (const std::string& sensor : output.sensor_names) methods.push_back("single_" + sensor);
  for (const std::string& method : methods) {
    for (const core::JointId joint : output.tracked_joints) {
      rig::FusedEstimate estimate;
      estimate.method = method;
      estimate.joint = joint;
      output.estimates.push_back(estimate);
      output.truths_W_m.push_back({});
      for (const std::string& reason : rig::RigServer::FailureReasons())
        output.failure_counts[{method, joint, reason}] = 1;
    }
  }
  for (std::size_t i = 0; i < output.sensor_names.size(); ++i) {
    for (int k = 0; k < 2; ++k) {
      rig::ReceptionRecord record;
      record.sensor = output.sensor_names[i];
      record.has_interval = true;
      output.receptions.push_back(record);
    }
    output.sync_error_ms.push_back({0.0});
    output.sync_sample_time_s.push_back({0.0});
    output.client_stats.emplace_back();
    for (const core::JointId joint : output.tracked_joints) {
      for (const core::TrackingState state :
           {core::TrackingState::kTracked, core::TrackingState::kInferred,
            core::TrackingState::kNotTracked}) {
        output.state_counts[{static_cast<int>(i), joint, state}] = 1;
      }
    }
  }
  output.geometry_preview.sensor_names = output.sensor_names;
  for (const core::JointId joint : output.tracked_joints) {
    PointPreview point;
    point.joint = joint;
    point.in_view_pct.assign(output.sensor_names.size(), 0.0);
    output.geometry_preview.points.push_back(point);
  }
  return BuildResults(output);
}

namespace {

// Every metric path of `node` below `prefix`: numbers, list members by index, and "min"/"max"
// of objects whose members are numbers (as LookUpMetric reads them).
void CollectMetricPaths(const json& node, const std::string& prefix,
                        std::vector<std::string>& paths) {
  const std::string dot = prefix.empty() ? "" : prefix + ".";
  if (node.is_number()) {
    paths.push_back(prefix);
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      CollectMetricPaths(node[i], dot + std::to_string(i), paths);
  } else if (node.is_object()) {
    bool all_numbers = !node.empty();
    for (const auto& [key, member] : node.items()) {
      CollectMetricPaths(member, dot + key, paths);
      all_numbers = all_numbers && member.is_number();
    }
    if (all_numbers) {
      paths.push_back(dot + "min");
      paths.push_back(dot + "max");
    }
  }
}

// The edit distance of two strings (insertions, deletions, substitutions).
std::size_t EditDistance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t above = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string UnknownMetricProblem(const json& schema, const std::string& metric) {
  double value = 0.0;
  if (LookUpMetric(schema, metric, value)) return "";
  // The closest metric the scenario can have, if it is close.
  std::vector<std::string> paths;
  CollectMetricPaths(schema, "", paths);
  const std::string* closest = nullptr;
  std::size_t closest_distance = 0;
  for (const std::string& path : paths) {
    const std::size_t distance = EditDistance(metric, path);
    if (closest == nullptr || distance < closest_distance) {
      closest = &path;
      closest_distance = distance;
    }
  }
  std::string problem = "unknown metric '" + metric + "': no run of this scenario has it";
  if (closest != nullptr && closest_distance <= std::max<std::size_t>(3, metric.size() / 4)) {
    problem += " (did you mean '" + *closest + "'?)";
  }
  return problem;
}

void WriteFileAtomically(const std::string& path, const std::string& text) {
  const std::string temporary = path + ".partial";
  {
    std::ofstream file(temporary, std::ios::binary | std::ios::trunc);
    if (!file) throw std::runtime_error("cannot write " + temporary);
    file << text;
    file.flush();
    if (!file) throw std::runtime_error("cannot write " + temporary + " (disk full?)");
  }
  if (std::rename(temporary.c_str(), path.c_str()) != 0) {
    throw std::runtime_error("cannot rename " + temporary + " to " + path);
  }
}

std::string TrajectoriesCsv(const RunOutput& output) {
  std::ostringstream csv;
  csv << "time_s,joint,method,x_mm,y_mm,z_mm,truth_x_mm,truth_y_mm,truth_z_mm\n";
  char line[256];
  for (std::size_t i = 0; i < output.estimates.size(); ++i) {
    const rig::FusedEstimate& e = output.estimates[i];
    std::snprintf(line, sizeof line, "%.6f,%s,%s,%.3f,%.3f,%.3f", core::NsToSeconds(e.time_ns),
                  std::string(core::JointName(e.joint)).c_str(), e.method.c_str(),
                  e.p_W_m.x * 1000.0, e.p_W_m.y * 1000.0, e.p_W_m.z * 1000.0);
    csv << line;
    if (i < output.truths_W_m.size()) {
      const core::Vec3& t = output.truths_W_m[i];
      std::snprintf(line, sizeof line, ",%.3f,%.3f,%.3f\n", t.x * 1000.0, t.y * 1000.0,
                    t.z * 1000.0);
      csv << line;
    } else {
      csv << ",,,\n";
    }
  }
  return csv.str();
}

std::string TimingCsv(const RunOutput& output) {
  std::ostringstream csv;
  // The columns first, in its order; the receive time (server clock) last.
  csv << "sensor,sequence,interval_ms,error_ms,receive_time_s\n";
  char line[256];
  for (const rig::ReceptionRecord& r : output.receptions) {
    if (r.has_interval) {
      std::snprintf(line, sizeof line, "%s,%llu,%.4f,%.4f,%.6f\n", r.sensor.c_str(),
                    static_cast<unsigned long long>(r.sequence), r.interval_ms, r.error_ms,
                    core::NsToSeconds(r.receive_time_ns));
    } else {
      // A client's first datagram has no interval to measure.
      std::snprintf(line, sizeof line, "%s,%llu,,,%.6f\n", r.sensor.c_str(),
                    static_cast<unsigned long long>(r.sequence),
                    core::NsToSeconds(r.receive_time_ns));
    }
    csv << line;
  }
  return csv.str();
}

std::string SyncCsv(const RunOutput& output) {
  std::ostringstream csv;
  csv << "true_time_s,sensor,sync_error_ms\n";
  char line[128];
  for (std::size_t i = 0; i < output.sync_error_ms.size() && i < output.sensor_names.size(); ++i) {
    for (std::size_t k = 0; k < output.sync_error_ms[i].size(); ++k) {
      const double time_s =
          k < output.sync_sample_time_s[i].size() ? output.sync_sample_time_s[i][k] : 0.0;
      std::snprintf(line, sizeof line, "%.6f,%s,%.6f\n", time_s, output.sensor_names[i].c_str(),
                    output.sync_error_ms[i][k]);
      csv << line;
    }
  }
  return csv.str();
}

std::string SummaryTable(const json& results, const std::vector<CheckOutcome>& checks) {
  std::ostringstream out;
  char line[512];
  out << "scenario " << results.value("scenario", "") << "  seed " << results.value("seed", 0)
      << "  simulated " << results.value("simulated_s", 0.0) << " s  wall "
      << results.value("wall_s", 0.0) << " s  real-time factor "
      << results.value("realtime_factor", 0.0) << "x\n";
  if (results.value("interrupted", false)) {
    out << "INTERRUPTED: every figure below covers only the simulated part\n";
  }
  out << "\n";

  // Accuracy: a row per method, a column per joint (RMSE in mm, and the count).
  const std::vector<std::string> joints = {"hip_left",   "hip_right",   "knee_left", "knee_right",
                                           "ankle_left", "ankle_right", "target"};
  if (results.contains("accuracy")) {
    std::vector<std::string> present;
    for (const std::string& joint : joints) {
      for (const auto& [method, entry] : results["accuracy"].items()) {
        if (entry["per_joint"].contains(joint)) {
          present.push_back(joint);
          break;
        }
      }
    }
    out << "RMSE (mm) vs ground truth\n";
    std::snprintf(line, sizeof line, "  %-15s", "method");
    out << line;
    for (const std::string& joint : present) {
      std::snprintf(line, sizeof line, " %11s", joint.c_str());
      out << line;
    }
    out << "         all       n\n";
    for (const auto& [method, entry] : results["accuracy"].items()) {
      std::snprintf(line, sizeof line, "  %-15s", method.c_str());
      out << line;
      for (const std::string& joint : present) {
        if (entry["per_joint"].contains(joint)) {
          std::snprintf(line, sizeof line, " %11.2f",
                        entry["per_joint"][joint]["rmse_mm"].get<double>());
        } else {
          std::snprintf(line, sizeof line, " %11s", "-");
        }
        out << line;
      }
      std::snprintf(line, sizeof line, " %11.2f %7lld\n", entry["rmse_mm"].get<double>(),
                    static_cast<long long>(entry["n"].get<std::int64_t>()));
      out << line;
    }
    out << "\n";
  }
  out << "fused positions:";
  for (const auto& [joint, count] : results["fused"].items()) out << " " << joint << " " << count;
  out << "\n";

  // Timing, next to the paper's figures.
  const json& timing = results["timing"];
  std::snprintf(
      line, sizeof line,
      "timing: %lld frames, %.2f %% within 1 ms of the %.0f ms design, max error %.3f ms\n",
      static_cast<long long>(timing["frames"].get<std::int64_t>()),
      timing["within_1ms_pct"].get<double>(), timing["designed_interval_ms"].get<double>(),
      timing["max_error_ms"].get<double>());
  out << line;
  for (const auto& [sensor, figures] : timing["per_sensor"].items()) {
    std::snprintf(line, sizeof line, "  %-6s %6lld frames  %7.2f %% within 1 ms  max %.3f ms\n",
                  sensor.c_str(), static_cast<long long>(figures["frames"].get<std::int64_t>()),
                  figures["within_1ms_pct"].get<double>(), figures["max_error_ms"].get<double>());
    out << line;
  }
  // The sync error needs the clients' synchronized clocks next to the server's: a simulation
  // has both, a live server only its own.
  if (timing["sync_error_ms"].value("samples", 1) == 0) {
    out << "sync error: not measured (no samples; a live server cannot read the clients' "
           "clocks)\n";
  } else {
    std::snprintf(
        line, sizeof line, "sync error |synced - server| ms: p50 %.4f  p99 %.4f  max %.4f\n",
        timing["sync_error_ms"]["p50"].get<double>(), timing["sync_error_ms"]["p99"].get<double>(),
        timing["sync_error_ms"]["max"].get<double>());
    out << line;
  }
  // What the server refused, by reason (only the reasons that occurred).
  out << "rejected datagrams: " << results.value("rejected_datagrams", 0);
  if (results.contains("server")) {
    for (const auto& [name, count] : results["server"].items()) {
      if (name.rfind("rejected_", 0) == 0 && count.get<std::int64_t>() > 0) {
        out << " " << name.substr(9) << " " << count.get<std::int64_t>();
      }
    }
  }
  out << "\n";
  // Why the trilateration made no position (the paper's method has no answer near the plane).
  if (results.contains("fusion_failures") && results["fusion_failures"].contains("trilateration")) {
    out << "trilateration without an answer:";
    for (const auto& [joint, reasons] : results["fusion_failures"]["trilateration"].items()) {
      out << " " << joint << " (";
      bool first = true;
      for (const auto& [reason, count] : reasons.items()) {
        out << (first ? "" : ", ") << reason << " " << count.get<std::int64_t>();
        first = false;
      }
      out << ")";
    }
    out << "\n";
  }

  // The reference figures (the paper's), next to what this run measured.
  if (results.contains("reference")) {
    out << "\ncompared with the reference (the paper):\n";
    std::snprintf(line, sizeof line, "  %-54s %10s %10s\n", "metric", "measured", "reference");
    out << line;
    for (const auto& entry : results["reference"]) {
      const std::string measured =
          entry["measured"].is_null() ? "-" : Format(Round(entry["measured"].get<double>(), 3));
      std::snprintf(line, sizeof line, "  %-54s %10s %10s\n",
                    entry["metric"].get<std::string>().c_str(), measured.c_str(),
                    Format(entry["reference"].get<double>()).c_str());
      out << line;
    }
  }

  // Checks.
  if (!checks.empty()) out << "\nchecks:\n";
  for (const CheckOutcome& outcome : checks) {
    if (!outcome.found) {
      std::snprintf(line, sizeof line,
                    "  FAIL  %-32s     no value  (this run did not measure %s)\n",
                    outcome.check.name.c_str(), outcome.check.metric.c_str());
    } else {
      std::string bounds;
      if (outcome.check.min > -1e300) bounds += ">= " + Format(outcome.check.min);
      if (outcome.check.max < 1e300)
        bounds += std::string(bounds.empty() ? "" : ", ") + "<= " + Format(outcome.check.max);
      std::snprintf(line, sizeof line, "  %-5s %-32s %12.4f  (%s)\n",
                    outcome.pass ? "pass" : "FAIL", outcome.check.name.c_str(), outcome.value,
                    bounds.c_str());
    }
    out << line;
  }
  return out.str();
}

}  // namespace trigait::harness
