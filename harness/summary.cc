#include "harness/summary.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include "core/config_check.h"
#include "harness/results.h"

namespace trigait::harness {
namespace {

using nlohmann::json;

double Round(double value, int decimals) { return RoundForOutput(value, decimals); }
std::string Format(double value) { return core::FormatNumber(value); }

}  // namespace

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

  // The motion: the gait cycle cut from the clip (and what a marker recording gave).
  if (results.contains("motion")) {
    const json& motion = results["motion"];
    out << "motion: " << motion["clip"].get<std::string>() << ", a "
        << Format(motion["cycle_s"].get<double>()) << " s gait cycle at "
        << Format(motion["clip_speed_m_s"].get<double>()) << " m/s, steps of "
        << Format(motion["path_step_length_m"].get<double>()) << " m on the line\n";
    if (motion.contains("markers")) {
      const json& m = motion["markers"];
      out << "  markers: " << m["frames"].get<int>() << " frames ("
          << m["filled_samples"].get<int>() << " samples filled, "
          << m["dropped_end_frames"].get<int>() << " end frames dropped), up "
          << m["up_axis"].get<std::string>() << ", treadmill belt "
          << Format(m["belt_speed_m_s"].get<double>())
          << " m/s taken out; knees and ankles from the "
          << m["knee_ankle_source"]["left"].get<std::string>() << "\n";
    }
  }

  // Gait parameters: the fused tracks' beside the ground truth's.
  if (results.contains("gait") && results["gait"].contains("method")) {
    const json& gait = results["gait"];
    const json& events = gait["events"]["fused"];
    out << "\ngait (" << gait["method"].get<std::string>() << " tracks; "
        << events.value("passes", 0) << " passes, " << events.value("turns_excluded", 0)
        << " turns excluded, " << events.value("steps", 0) << " steps)\n";
    out << "  parameter                   fused      truth      error\n";
    for (const char* parameter : {"cadence_steps_per_min", "step_length_m", "stride_length_m",
                                  "step_width_m", "speed_m_s", "stance_pct"}) {
      const json& entry = gait[parameter];
      // A value the run could not give is "-".
      const auto cell = [&](const char* key) {
        char text[32] = "         -";
        if (entry.contains(key) && entry[key].is_number()) {
          std::snprintf(text, sizeof text, "%10.4g", entry[key].get<double>());
        }
        return std::string(text);
      };
      std::snprintf(line, sizeof line, "  %-22s %s %s %s\n", parameter, cell("fused").c_str(),
                    cell("truth").c_str(), cell("error").c_str());
      out << line;
    }
  }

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
  // The faults injected, and how the rig came back from each.
  if (results.contains("faults")) {
    out << "faults (recovered: cycles from the fault's end to full fusion)\n";
    for (const auto& fault : results["faults"]) {
      const int recovered = fault.value("recovered_after_cycles", -1);
      const std::string status = !fault.value("reached", false) ? "not reached"
                                 : recovered < 0                ? "NOT RECOVERED"
                                                 : "recovered " + std::to_string(recovered);
      const std::string host = fault.value("host", "");
      std::snprintf(line, sizeof line,
                    "  %-15s %-7s %7.2f-%-7.2f s  %s, %llu cycles incomplete, %llu missing",
                    fault.value("kind", "").c_str(), host.empty() ? "all" : host.c_str(),
                    fault.value("start_s", 0.0), fault.value("end_s", 0.0), status.c_str(),
                    static_cast<unsigned long long>(fault.value("cycles_incomplete", 0ULL)),
                    static_cast<unsigned long long>(fault.value("measurements_missing", 0ULL)));
      out << line;
      if (fault.contains("datagrams")) {
        out << ", datagrams dropped " << fault["datagrams"].value("dropped", 0ULL) << " duplicated "
            << fault["datagrams"].value("duplicated", 0ULL) << " delayed "
            << fault["datagrams"].value("delayed", 0ULL);
      }
      out << "\n";
    }
  }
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

  // Rows that could not be written (they are in no file): the run fails.
  if (results.value("lost_rows", 0) > 0) {
    out << "LOST ROWS: " << results.value("lost_rows", 0) << " rows are missing from the files:";
    for (const auto& [file, figures] : results["files"].items()) {
      if (figures.value("lost", 0) > 0) {
        out << " " << file << " " << figures.value("lost", 0) << " ("
            << figures.value("error", std::string()) << ")";
      }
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
