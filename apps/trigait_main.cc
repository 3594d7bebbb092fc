// trigait: run a scenario in simulation, or run the rig's server and clients as real processes.
// Exit status: 0 all checks pass, 1 a check failed (or a metric regressed against --baseline;
// for compare: a regression), 2 bad input (file, key, option), 3 an
// internal error, 130 a run stopped by Ctrl-C or SIGTERM (its results cover what it simulated).
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <functional>
#include <iostream>

#include "harness/calibration_run.h"
#include "harness/checks.h"
#include "harness/compare.h"
#include "harness/geometry_preview.h"
#include "harness/junit.h"
#include "harness/live_run.h"
#include "harness/ntp_query.h"
#include "harness/relay.h"
#include "harness/report.h"
#include "harness/results.h"
#include "harness/scenario.h"
#include "harness/simulation_run.h"
#include "harness/summary.h"
#include "harness/sweep.h"
#include "rig/datagram_auth.h"

namespace {

using trigait::harness::Scenario;

constexpr int kExitPass = 0;
constexpr int kExitCheckFailed = 1;
constexpr int kExitBadInput = 2;
constexpr int kExitInternal = 3;
constexpr int kExitInterrupted = 130;  // 128 + SIGINT, as shells report it

// Set by SIGINT or SIGTERM during `trigait run`; the run then ends and writes what it has.
std::atomic<bool> g_stop_requested{false};
// When the first stop signal came (CLOCK_MONOTONIC, ns; 0: none yet).
std::atomic<std::int64_t> g_first_stop_ns{0};
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");
static_assert(std::atomic<std::int64_t>::is_always_lock_free, "set from a signal handler");

// The first signal asks the run to stop. Another one more than half a second later (the user
// pressing Ctrl-C again) ends the process at once; one at the same moment is the same request
// sent twice (`timeout` signals the command and then its process group).
void RequestStop(int signal_number) {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);  // async-signal-safe (POSIX)
  const std::int64_t now_ns = static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
  std::int64_t first_ns = 0;
  if (g_first_stop_ns.compare_exchange_strong(first_ns, now_ns)) {
    g_stop_requested.store(true);
    return;
  }
  if (now_ns - first_ns > 500'000'000) {
    signal(signal_number, SIG_DFL);
    raise(signal_number);
  }
}

void StopRunOnSignals() {
  struct sigaction action {};
  action.sa_handler = RequestStop;
  sigemptyset(&action.sa_mask);
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

// Parses "host:port" for an option, or exits 2 naming the option.
std::optional<trigait::core::Endpoint> EndpointOption(const std::string& option,
                                                      const std::string& text,
                                                      bool allow_any_port = false) {
  if (text.empty()) return std::nullopt;
  auto endpoint = trigait::core::Endpoint::Parse(text, allow_any_port);
  if (!endpoint) {
    throw CLI::ValidationError(option, "expected address:port, got '" + text + "'");
  }
  return endpoint;
}

// Creates the output folder before any work, so a bad --out fails at once (exit 2) instead
// of after a long run.
void PrepareOutputDir(const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error || !std::filesystem::is_directory(dir)) {
    throw CLI::ValidationError(
        "--out", "cannot create the folder '" + dir + "'" + (error ? ": " + error.message() : ""));
  }
}

// On a terminal, a run's progress on one line (nothing otherwise).
std::function<void(double, double)> ProgressOnTerminal() {
  if (isatty(STDERR_FILENO) == 0) return {};
  return [](double simulated_s, double total_s) {
    std::fprintf(stderr, "\rsimulated %.0f of %.0f s", simulated_s, total_s);
    if (simulated_s >= total_s) std::fprintf(stderr, "\n");
  };
}

// A results file named by itself or by its run's folder.
std::string ResultsPath(const std::string& path) {
  return std::filesystem::is_directory(path) ? path + "/results.json" : path;
}

// What `run` and `compare` write besides the table: --json and --junit.
struct ReportFiles {
  std::string baseline;                 // run: the results file to compare against ("" none)
  std::string tolerances;               // the rules ahead of the built-in ones ("" none)
  std::string json;                     // compare: the comparison as JSON
  std::string junit;                    // the checks and compared metrics as JUnit XML
  bool report = false;                  // run: DIR/report.html at the end
  std::string trc_method = "filtered";  // run: the method trajectories.trc holds
};

// `trigait report RUN_DIR` (and `run --report`): 0 written, 2 bad input, 3 it could not be made.
int Report(const std::string& run_dir) {
  const trigait::harness::ReportOutcome outcome = trigait::harness::MakeReport(run_dir);
  if (outcome.ok()) return kExitPass;
  std::cerr << "error: no report for " << run_dir << ": " << outcome.error << std::endl;
  return outcome.exit_status == 2 ? kExitBadInput : kExitInternal;
}

// The tolerance rules: the file's, then the built-in ones.
std::vector<trigait::harness::ToleranceRule> ToleranceRules(const ReportFiles& files) {
  return files.tolerances.empty() ? trigait::harness::DefaultToleranceRules()
                                  : trigait::harness::LoadToleranceRules(files.tolerances);
}

// `trigait compare BASELINE RESULTS`: 0 no regression, 1 a regression (named), 2 bad input.
int Compare(const std::string& baseline_path, const std::string& results_path,
            const ReportFiles& files) {
  const auto rules = ToleranceRules(files);
  const nlohmann::json baseline = trigait::harness::ReadResultsFile(ResultsPath(baseline_path));
  const nlohmann::json results = trigait::harness::ReadResultsFile(ResultsPath(results_path));
  trigait::harness::Comparison comparison =
      trigait::harness::CompareResults(baseline, results, rules);
  comparison.baseline_name = ResultsPath(baseline_path);
  comparison.results_name = ResultsPath(results_path);
  std::cout << trigait::harness::ComparisonTable(comparison);
  if (!files.json.empty()) {
    trigait::harness::WriteFileAtomically(
        files.json, trigait::harness::ComparisonJson(comparison).dump(2) + "\n");
  }
  if (!files.junit.empty()) {
    trigait::harness::WriteFileAtomically(
        files.junit, trigait::harness::JUnitXml("trigait compare " + comparison.scenario,
                                                {trigait::harness::ComparisonSuite(comparison)},
                                                trigait::harness::JUnitTimestampNow()));
  }
  for (const std::string& line : trigait::harness::RegressionLines(comparison)) {
    std::cerr << "regression: " << line << std::endl;
  }
  return comparison.regressed() ? kExitCheckFailed : kExitPass;
}

// `trigait run`: the whole rig against the simulated world and network.
int Run(const std::string& scenario_path, const std::vector<std::string>& overrides,
        std::string out_dir, const trigait::harness::RunOptions& options,
        const ReportFiles& files) {
  const Scenario scenario = trigait::harness::WithOptions(
      trigait::harness::LoadScenario(scenario_path, overrides), options);
  // The baseline and its rules read before the run: a bad one fails at once (exit 2).
  std::optional<nlohmann::json> baseline;
  std::vector<trigait::harness::ToleranceRule> rules;
  if (!files.baseline.empty()) {
    baseline = trigait::harness::ReadResultsFile(ResultsPath(files.baseline));
    rules = ToleranceRules(files);
    if (baseline->value("scenario", "") != scenario.name) {
      throw std::invalid_argument(ResultsPath(files.baseline) + ": the baseline is of scenario '" +
                                  baseline->value("scenario", "") + "', this run is of '" +
                                  scenario.name + "'");
    }
  } else if (!files.tolerances.empty()) {
    throw CLI::ValidationError("--tolerances", "needs --baseline FILE to compare against");
  }
  const auto methods = trigait::harness::MethodNames(scenario);
  if (std::find(methods.begin(), methods.end(), files.trc_method) == methods.end()) {
    std::string known;
    for (const std::string& method : methods) known += (known.empty() ? "" : ", ") + method;
    throw CLI::ValidationError("--trc-method",
                               "unknown method '" + files.trc_method + "' (one of " + known + ")");
  }
  if (out_dir.empty()) out_dir = "out/" + scenario.name;
  PrepareOutputDir(out_dir);
  // No rows: an earlier run's CSV files in the folder would pass for this run's.
  if (options.figures_only) {
    for (const trigait::harness::RunFile file : trigait::harness::kAllRunFiles) {
      std::error_code ignored;
      std::filesystem::remove(out_dir + "/" + trigait::harness::RunFileName(file), ignored);
    }
  }

  // Ctrl-C ends the run with what it has; on a terminal, the progress on one line.
  StopRunOnSignals();
  trigait::harness::RunControl control;
  control.stop_requested = &g_stop_requested;
  control.out_dir = out_dir;
  control.save_frames = options.save_frames;
  control.write_rows = !options.figures_only;
  control.threads = options.threads;
  control.trc_method = files.trc_method;
  control.on_progress = ProgressOnTerminal();
  const trigait::harness::RunOutput output = trigait::harness::RunSimulation(scenario, control);
  if (control.on_progress && output.interrupted) std::fprintf(stderr, "\n");
  nlohmann::json results = trigait::harness::BuildResults(output);
  trigait::harness::AddReference(scenario.reference, results);
  const auto outcomes = trigait::harness::EvaluateChecks(scenario.checks, results);

  // The tables were streamed during the run; results.json, the contract, says what they hold.
  trigait::harness::WriteFileAtomically(out_dir + "/results.json", results.dump(2) + "\n");
  std::cout << trigait::harness::GeometryPreviewWarnings(output.geometry_preview);
  std::cout << trigait::harness::SummaryTable(results, outcomes);

  // Against the baseline: the table, comparison.json beside results.json.
  std::optional<trigait::harness::Comparison> comparison;
  if (baseline) {
    comparison = trigait::harness::CompareResults(*baseline, results, rules);
    comparison->baseline_name = ResultsPath(files.baseline);
    comparison->results_name = out_dir + "/results.json";
    std::cout << "\n" << trigait::harness::ComparisonTable(*comparison);
    trigait::harness::WriteFileAtomically(
        out_dir + "/comparison.json", trigait::harness::ComparisonJson(*comparison).dump(2) + "\n");
  }
  if (!files.junit.empty()) {
    std::vector<trigait::harness::JUnitSuite> suites = {
        trigait::harness::ChecksSuite(scenario.name, outcomes)};
    suites.front().time_s = output.wall_s;
    if (comparison) suites.push_back(trigait::harness::ComparisonSuite(*comparison));
    trigait::harness::WriteFileAtomically(
        files.junit, trigait::harness::JUnitXml("trigait run " + scenario.name, suites,
                                                trigait::harness::JUnitTimestampNow()));
  }
  std::cout << "\nresults: " << out_dir
            << (options.figures_only ? "/results.json (--figures-only: no CSV files)\n"
                                     : "/results.json, trajectories.csv, timing.csv, sync.csv\n");
  if (output.saved_frames) {
    std::cout << "frames: " << out_dir << "/frames/<sensor>/ (" << output.frames_saved
              << " frames)\n";
  }

  // The report, from what the run wrote (an interrupted run's too; its failure fails the run
  // with 3).
  const bool report_failed = files.report && Report(out_dir) != kExitPass;

  if (output.interrupted) {
    std::cerr << "interrupted: the results cover " << output.simulated_s << " of "
              << scenario.duration_s << " simulated s" << std::endl;
    return kExitInterrupted;
  }
  // A failed check is 1; so is one whose metric this run did not measure (the loader has made
  // sure the scenario can have it: e.g. the RMSE of a joint that was never fused).
  int status = kExitPass;
  if (output.frames_not_saved > 0) {
    std::cerr << "error: " << output.frames_not_saved
              << " frames could not be saved: " << output.frame_error << std::endl;
    status = kExitCheckFailed;
  }
  if (output.metrics.lost_row_total() > 0) {
    std::cerr << "error: " << output.metrics.lost_row_total()
              << " rows could not be written (see results.json: files)" << std::endl;
    status = kExitCheckFailed;
  }
  for (const auto& outcome : outcomes) {
    if (outcome.pass) continue;
    if (outcome.found) {
      std::cerr << "check failed: " << outcome.check.name << " = " << outcome.value << std::endl;
    } else {
      std::cerr << "check failed: " << outcome.check.name << ": this run did not measure "
                << outcome.check.metric << std::endl;
    }
    status = kExitCheckFailed;
  }
  if (comparison) {
    for (const std::string& line : trigait::harness::RegressionLines(*comparison)) {
      std::cerr << "regression: " << line << std::endl;
      status = kExitCheckFailed;
    }
  }
  if (report_failed) status = kExitInternal;
  return status;
}

// `trigait calibrate`: every sensor's pose from a walk of the subject (rig/calibration.h).
int Calibrate(const std::string& scenario_path, const std::vector<std::string>& overrides,
              std::string out_dir, const trigait::harness::RunOptions& options,
              const std::string& reference) {
  const Scenario scenario = trigait::harness::WithOptions(
      trigait::harness::LoadScenario(scenario_path, overrides), options);
  if (out_dir.empty()) out_dir = "out/" + scenario.name + "_calibration";
  PrepareOutputDir(out_dir);
  StopRunOnSignals();
  trigait::harness::RunControl control;
  control.stop_requested = &g_stop_requested;
  control.on_progress = ProgressOnTerminal();
  control.threads = options.threads;
  trigait::harness::CalibrationOutput output;
  try {
    output = trigait::harness::RunCalibration(scenario, reference, control);
  } catch (const trigait::harness::ScenarioError&) {
    throw;
  } catch (const std::runtime_error& e) {
    // Not enough of the walk to estimate a pose: the data's fault, not the program's.
    std::cerr << "calibration failed: " << e.what() << std::endl;
    return kExitCheckFailed;
  }
  const std::string json_path = std::filesystem::absolute(out_dir + "/calibration.json").string();
  trigait::harness::WriteFileAtomically(json_path,
                                        trigait::harness::CalibrationJson(output).dump(2) + "\n");
  trigait::harness::WriteFileAtomically(out_dir + "/calibration.yaml",
                                        trigait::harness::CalibrationFragment(output, json_path));
  std::cout << trigait::harness::CalibrationTable(output);
  std::cout << "\ncalibration: " << json_path << "\nscenario fragment: " << out_dir
            << "/calibration.yaml (or --set rig.calibration=" << json_path << ")\n";
  return output.interrupted ? kExitInterrupted : kExitPass;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"trigait: a multi-Kinect gait tracking rig and its simulation harness"};
  app.require_subcommand(1);

  // Every subcommand takes --set PATH=VALUE (repeatable): a scenario value changed for this
  // invocation, checked like the file (what-if studies without editing it).
  std::vector<std::string> overrides;
  const auto add_set_option = [&overrides](CLI::App* command) {
    command->add_option("--set", overrides, "Change a scenario value: PATH=VALUE (repeatable)")
        ->expected(1)
        ->take_all();
  };

  // trigait run SCENARIO [--out DIR] [--seed N] [--duration S] [--save-frames]
  //   [--set PATH=VALUE]...
  std::string scenario_path;
  std::string out_dir;
  std::uint64_t seed = 0;
  double duration_s = 0.0;
  CLI::App* run = app.add_subcommand("run", "Run a scenario in simulation, faster than real time");
  run->add_option("scenario", scenario_path, "Scenario file (YAML)")->required();
  run->add_option("--out", out_dir, "Output folder (default out/<scenario name>)");
  CLI::Option* seed_option = run->add_option("--seed", seed, "Override the scenario's seed");
  CLI::Option* duration_option =
      run->add_option("--duration", duration_s, "Override the simulated duration, s")
          ->check(CLI::Range(0.1, 86400.0));
  bool save_frames = false;
  run->add_flag("--save-frames", save_frames,
                "Write every rendered frame to DIR/frames/<sensor>/<frame index>.png (16-bit "
                "depth, mm) and <frame index>_preview.png (colour-mapped)");
  bool figures_only = false;
  run->add_flag("--figures-only", figures_only,
                "Write results.json alone, without the rows of trajectories.csv, timing.csv and "
                "sync.csv (the same figures; for long runs and sweeps)");
  // Threads: the frames are made ahead on the others (results identical for every count).
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  int threads = cores;
  run->add_option("--threads", threads,
                  "Threads (default: the cores, " + std::to_string(cores) +
                      "); the results are the same for every count")
      ->check(CLI::Range(1, 64));
  ReportFiles report_files;
  run->add_option("--baseline", report_files.baseline,
                  "Compare the results with this results.json (or run folder) at the end; a "
                  "regression fails the run (exit 1)");
  run->add_option("--tolerances", report_files.tolerances,
                  "Tolerance rules (YAML) ahead of the built-in ones, for --baseline");
  run->add_option("--junit", report_files.junit,
                  "Write the checks (and with --baseline the compared metrics) as JUnit XML");
  run->add_option("--trc-method", report_files.trc_method,
                  "The fused method trajectories.trc holds, beside the truth (default filtered)");
  run->add_flag("--report", report_files.report,
                "Write DIR/report.html at the end (trigait report DIR)");
  add_set_option(run);

  // trigait report RUN_DIR
  std::string report_dir;
  CLI::App* report = app.add_subcommand(
      "report", "Write RUN_DIR/report.html: the run's figures (the paper's) and tables");
  report->add_option("run_dir", report_dir, "A trigait run's output folder")->required();

  // trigait compare BASELINE RESULTS [--tolerances FILE] [--json FILE] [--junit FILE]
  std::string baseline_path;
  std::string results_path;
  CLI::App* compare = app.add_subcommand(
      "compare",
      "Compare every metric of a results.json with a baseline's: exit 0 no regression, 1 a "
      "regression, 2 bad input");
  compare->add_option("baseline", baseline_path, "The baseline: results.json or a run folder")
      ->required();
  compare->add_option("results", results_path, "The results: results.json or a run folder")
      ->required();
  compare->add_option("--tolerances", report_files.tolerances,
                      "Tolerance rules (YAML) ahead of the built-in ones");
  compare->add_option("--json", report_files.json, "Write the comparison as JSON to this file");
  compare->add_option("--junit", report_files.junit,
                      "Write every compared metric as a JUnit XML test case");

  // trigait calibrate SCENARIO [--out DIR] [--seed N] [--duration S] [--reference NAME]
  //   [--set PATH=VALUE]...
  std::string reference;
  CLI::App* calibrate = app.add_subcommand(
      "calibrate", "Estimate every sensor's pose from a walk of the subject (in simulation)");
  calibrate->add_option("scenario", scenario_path, "Scenario file (YAML)")->required();
  calibrate->add_option("--out", out_dir, "Output folder (default out/<scenario>_calibration)");
  CLI::Option* calibrate_seed = calibrate->add_option("--seed", seed, "Override the seed");
  CLI::Option* calibrate_duration =
      calibrate->add_option("--duration", duration_s, "Override the simulated duration, s")
          ->check(CLI::Range(0.1, 86400.0));
  calibrate->add_option("--reference", reference,
                        "The sensor that keeps its given heading and position in the floor's "
                        "plane (default: the first)");
  calibrate->add_option("--threads", threads, "Threads (default: the cores)")
      ->check(CLI::Range(1, 64));
  add_set_option(calibrate);

  // trigait server --scenario F --out DIR --duration S [--listen A:P]
  std::string listen_text;
  CLI::App* server = app.add_subcommand("server", "Run the rig's server over real UDP");
  server->add_option("--scenario", scenario_path, "Scenario file (YAML)")->required();
  server->add_option("--out", out_dir, "Output folder")->required();
  server->add_option("--duration", duration_s, "How long to run, s")
      ->required()
      ->check(CLI::Range(0.1, 86400.0));
  server->add_option("--listen", listen_text, "Address:port to listen on (default: scenario)");
  double server_clock_offset_ms = 0.0;
  double server_clock_drift_ppm = 0.0;
  server->add_option("--clock-offset-ms", server_clock_offset_ms,
                     "Offset injected into the server's clock, ms (tests: what NTP clients see)");
  server
      ->add_option("--clock-drift-ppm", server_clock_drift_ppm,
                   "Rate error injected into the server's clock, ppm (tests)")
      ->check(CLI::Range(-1000.0, 1000.0));
  std::string key_file;
  server->add_option("--key-file", key_file,
                     "The rig's key (trigait keygen): authenticate every datagram (overrides the "
                     "scenario's security)");
  add_set_option(server);

  // trigait client --scenario F --sensor NAME [--server A:P] [--bind A:P] [--duration S]
  std::string sensor_name;
  std::string server_text;
  std::string bind_text;
  CLI::App* client = app.add_subcommand("client", "Run one sensor's client over real UDP");
  client->add_option("--scenario", scenario_path, "Scenario file (YAML)")->required();
  client->add_option("--sensor", sensor_name, "Sensor name from the scenario (k1, ...)")
      ->required();
  client->add_option("--server", server_text, "Server address:port (default: scenario)");
  client->add_option("--bind", bind_text, "Own address:port (default: scenario)");
  std::string sync_server_text;
  client->add_option("--sync-server", sync_server_text,
                     "The NTP server to sync the clock to, HOST:PORT (default: the rig's server)");
  CLI::Option* client_duration = client->add_option("--duration", duration_s, "Stop after S s")
                                     ->check(CLI::Range(0.1, 86400.0));
  client->add_option("--key-file", key_file,
                     "The rig's key (trigait keygen): authenticate every datagram (overrides the "
                     "scenario's security)");
  add_set_option(client);

  // trigait relay --scenario F --listen A:P --server B:Q --duration S [--out DIR]
  CLI::App* relay = app.add_subcommand(
      "relay", "Relay live UDP between clients and server through the scenario's link and faults");
  std::string relay_listen_text;
  std::string relay_server_text;
  std::string relay_out;
  relay->add_option("--scenario", scenario_path, "Scenario file (YAML): seed, link, faults")
      ->required();
  relay->add_option("--listen", relay_listen_text, "Where the clients send, A:P")->required();
  relay->add_option("--server", relay_server_text, "The real server, A:P")->required();
  relay->add_option("--duration", duration_s, "How long to run, s")
      ->required()
      ->check(CLI::Range(0.1, 86400.0));
  relay->add_option("--out", relay_out, "Write relay.json here");
  add_set_option(relay);

  // trigait keygen FILE
  CLI::App* keygen = app.add_subcommand(
      "keygen", "Write a new random rig key to FILE (readable by its owner only)");
  std::string keygen_path;
  keygen->add_option("file", keygen_path, "The key file to create (never overwritten)")->required();

  // trigait sweep SWEEP.yaml [--out DIR] [--jobs N]
  CLI::App* sweep = app.add_subcommand(
      "sweep", "Run a what-if study: a base scenario over varied parameters, resumable");
  std::string sweep_path;
  std::string sweep_out;
  int sweep_jobs = 0;
  sweep->add_option("sweep", sweep_path, "Sweep file (YAML)")->required();
  sweep->add_option("--out", sweep_out, "Output folder (default: out/sweep_<file name>)");
  sweep->add_option("--jobs", sweep_jobs, "Points run at once (default: the cores)")
      ->check(CLI::Range(1, 256));
  std::string sweep_slice;
  bool sweep_slurm = false;
  bool sweep_no_submit = false;
  std::string sweep_partition;
  int sweep_tasks = 0;
  sweep->add_option("--slice", sweep_slice, "Run only points id % N == I, as I/N (a Slurm task)");
  sweep->add_flag(
      "--slurm", sweep_slurm,
      "Write an sbatch job array into DIR/slurm/ and submit it (then: sweep collect DIR)");
  sweep->add_flag("--no-submit", sweep_no_submit, "With --slurm: write the job script only");
  sweep->add_option("--partition", sweep_partition, "With --slurm: the partition");
  sweep->add_option("--tasks", sweep_tasks, "With --slurm: array tasks (default: up to 16)")
      ->check(CLI::Range(1, 10000));
  // trigait sweep collect DIR: the array tasks' stores merged into DIR's.
  CLI::App* collect = sweep->add_subcommand("collect", "Merge a Slurm sweep's task stores");
  std::string collect_dir;
  collect->add_option("dir", collect_dir, "The sweep's output folder")->required();
  sweep->require_subcommand(0, 1);
  sweep->get_option("sweep")->required(false);

  // trigait ntp query HOST:PORT [--count N] [--interval S] [--timeout S] [--json]
  CLI::App* ntp =
      app.add_subcommand("ntp", "NTP tools: measure an NTP server as the rig's client does");
  ntp->require_subcommand(1);
  CLI::App* ntp_query = ntp->add_subcommand(
      "query", "Measure an NTP server's offset, delay and stratum (as ntpdate -q or chronyd -Q)");
  std::string ntp_server_text;
  trigait::harness::NtpQueryOptions ntp_options;
  bool ntp_json = false;
  ntp_query->add_option("server", ntp_server_text, "The NTP server, HOST:PORT (IPv4)")->required();
  ntp_query->add_option("--count", ntp_options.count, "Requests (default 4)")
      ->check(CLI::Range(1, 10000));
  ntp_query->add_option("--interval", ntp_options.interval_s, "Between requests, s (default 0.25)")
      ->check(CLI::Range(0.001, 60.0));
  ntp_query
      ->add_option("--timeout", ntp_options.timeout_s,
                   "Wait for answers after the last request, s (default 2)")
      ->check(CLI::Range(0.01, 60.0));
  ntp_query->add_option("--clock-offset-ms", ntp_options.clock_offset_ms,
                        "Offset injected into this side's clock, ms (tests)");
  ntp_query
      ->add_option("--clock-drift-ppm", ntp_options.clock_drift_ppm,
                   "Rate error injected into this side's clock, ppm (tests)")
      ->check(CLI::Range(-1000.0, 1000.0));
  ntp_query->add_flag("--json", ntp_json, "Print the result as JSON");

  // trigait check SCENARIO: load and validate only.
  bool check_json = false;
  CLI::App* check = app.add_subcommand(
      "check", "Validate a scenario file and preview what its rig can see, without running it");
  check->add_option("scenario", scenario_path, "Scenario file (YAML)")->required();
  check->add_flag("--json", check_json, "Print the geometry preview as JSON (for scripts)");
  add_set_option(check);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitPass : kExitBadInput;
  }

  try {
    if (*run) {
      trigait::harness::RunOptions options;
      if (*seed_option) options.seed = seed;
      if (*duration_option) options.duration_s = duration_s;
      options.save_frames = save_frames;
      options.figures_only = figures_only;
      options.threads = threads;
      return Run(scenario_path, overrides, out_dir, options, report_files);
    }
    if (*calibrate) {
      trigait::harness::RunOptions options;
      if (*calibrate_seed) options.seed = seed;
      if (*calibrate_duration) options.duration_s = duration_s;
      options.threads = threads;
      return Calibrate(scenario_path, overrides, out_dir, options, reference);
    }
    if (*compare) return Compare(baseline_path, results_path, report_files);
    if (*sweep && *collect) {
      trigait::harness::SweepSpec spec;
      const trigait::harness::SweepSummary summary =
          trigait::harness::CollectSweep(collect_dir, &spec);
      std::cout << "sweep collect " << collect_dir << ": " << summary.points << " points, "
                << summary.done << " done, " << summary.errors << " with an error, "
                << summary.points - summary.done << " pending\n"
                << "results: " << collect_dir << "/sweep.csv, sweep.json" << std::endl;
      const trigait::harness::ReportOutcome maps =
          trigait::harness::MakeReport(collect_dir, "sweep_report.py");
      if (!maps.ok()) std::cerr << "error: no sweep report: " << maps.error << std::endl;
      return maps.ok() ? kExitPass : kExitInternal;
    }
    if (*sweep) {
      if (sweep_path.empty()) throw CLI::ValidationError("sweep", "needs a sweep file");
      const trigait::harness::SweepSpec spec = trigait::harness::LoadSweep(sweep_path);
      trigait::harness::SweepOptions options;
      options.out_dir = sweep_out.empty()
                            ? "out/sweep_" + std::filesystem::path(sweep_path).stem().string()
                            : sweep_out;
      PrepareOutputDir(options.out_dir);
      options.jobs = sweep_jobs > 0
                         ? sweep_jobs
                         : static_cast<int>(std::max(1U, std::thread::hardware_concurrency()));
      options.trigait_binary = std::filesystem::read_symlink("/proc/self/exe").string();
      options.progress = isatty(STDERR_FILENO) != 0;
      if (!sweep_slice.empty()) {
        int index = -1, count = 0;
        if (std::sscanf(sweep_slice.c_str(), "%d/%d", &index, &count) != 2 || count < 1 ||
            index < 0 || index >= count) {
          throw CLI::ValidationError("--slice",
                                     "expected I/N with 0 <= I < N, got '" + sweep_slice + "'");
        }
        options.slice_index = index;
        options.slice_count = count;
      }
      if (sweep_slurm) {
        const int points = static_cast<int>(trigait::harness::SweepPoints(spec).size());
        const int tasks = sweep_tasks > 0 ? sweep_tasks : std::min(points, 16);
        const std::string script = trigait::harness::WriteSlurmJob(
            spec, options.out_dir, tasks, sweep_partition, options.trigait_binary);
        std::cout << "slurm job array: " << script << " (" << tasks << " tasks, " << points
                  << " points)" << std::endl;
        if (sweep_no_submit) return kExitPass;
        const int status = std::system(("sbatch " + script).c_str());
        if (status != 0) {
          std::cerr << "error: sbatch " << script << " failed (status " << status
                    << "); the script is written: submit it yourself, or use --no-submit"
                    << std::endl;
          return kExitInternal;
        }
        std::cout << "then: trigait sweep collect " << options.out_dir << std::endl;
        return kExitPass;
      }
      const trigait::harness::SweepSummary summary = trigait::harness::RunSweep(spec, options);
      std::cout << "sweep " << sweep_path << ": " << summary.points << " points, " << summary.done
                << " done (" << summary.resumed << " from an earlier run), " << summary.errors
                << " with an error" << (summary.interrupted ? "; interrupted" : "") << "\n"
                << "results: " << options.out_dir << "/sweep.csv, sweep.json" << std::endl;
      // The maps (tools/sweep_report.py): a report that cannot be made loses nothing else.
      const trigait::harness::ReportOutcome maps =
          trigait::harness::MakeReport(options.out_dir, "sweep_report.py");
      if (!maps.ok()) std::cerr << "error: no sweep report: " << maps.error << std::endl;
      return summary.interrupted ? kExitInterrupted : (maps.ok() ? kExitPass : kExitInternal);
    }
    if (*ntp) {
      ntp_options.server = EndpointOption("server", ntp_server_text).value();
      const trigait::harness::NtpQueryResult result = trigait::harness::QueryNtpServer(ntp_options);
      if (ntp_json) {
        std::cout << trigait::harness::NtpQueryJson(ntp_options, result).dump(2) << "\n";
      } else {
        std::cout << trigait::harness::NtpQueryText(ntp_options, result);
      }
      if (result.answered == 0) {
        std::ostringstream why;
        why << "error: no time from " << ntp_options.server.ToString() << ": " << result.sent
            << " requests, ";
        if (result.kisses + result.unsynchronized > 0) {
          why << "every answer without time (" << result.unsynchronized << " unsynchronized, "
              << result.kisses << " kisses of death)";
        } else {
          why << "no answer within " << ntp_options.timeout_s << " s of the last";
        }
        std::cerr << why.str() << std::endl;
        return kExitBadInput;
      }
      return kExitPass;
    }
    if (*report) return Report(report_dir);
    if (*keygen) {
      try {
        trigait::rig::WriteNewKeyFile(keygen_path);
      } catch (const std::runtime_error& e) {
        std::cerr << "error: " << e.what() << std::endl;
        return kExitBadInput;
      }
      std::cout << "wrote a new rig key to " << keygen_path
                << " (mode 600; give it to the server and to every client)\n";
      return kExitPass;
    }
    if (*check) {
      const Scenario scenario = trigait::harness::LoadScenario(scenario_path, overrides);
      // The scene too (clip, line, script), and what the rig can see of it.
      const auto world = trigait::harness::BuildWorld(scenario);
      const auto preview = trigait::harness::PreviewGeometry(scenario, *world);
      if (check_json) {
        const nlohmann::json out = {
            {"scenario", scenario.name},
            {"geometry_preview", trigait::harness::GeometryPreviewJson(preview)}};
        std::cout << out.dump(2) << "\n";
        return kExitPass;
      }
      std::cout << scenario_path << ": ok (" << scenario.name << ", " << scenario.sensors.size()
                << " sensors, " << scenario.checks.size() << " checks)\n\n";
      std::cout << trigait::harness::GeometryPreviewTable(preview);
      return kExitPass;
    }
    Scenario scenario = trigait::harness::LoadScenario(scenario_path, overrides);
    // --key-file: the rig's key from a file only its owner may read.
    if (!key_file.empty()) {
      try {
        scenario.key = trigait::rig::ReadKeyFile(key_file);
        scenario.key_file = key_file;
      } catch (const std::runtime_error& e) {
        std::cerr << "error: " << e.what() << std::endl;
        return kExitBadInput;
      }
    }
    if (*relay) {
      trigait::harness::RelayOptions options;
      options.listen = EndpointOption("--listen", relay_listen_text).value();
      options.server = EndpointOption("--server", relay_server_text).value();
      options.duration_s = duration_s;
      options.out_dir = relay_out;
      if (!relay_out.empty()) PrepareOutputDir(relay_out);
      return trigait::harness::RunRelay(scenario, options);
    }
    if (*server) {
      PrepareOutputDir(out_dir);
      trigait::harness::LiveServerOptions options;
      options.out_dir = out_dir;
      options.duration_s = duration_s;
      options.listen = EndpointOption("--listen", listen_text);
      options.clock_offset_ms = server_clock_offset_ms;
      options.clock_drift_ppm = server_clock_drift_ppm;
      return trigait::harness::RunLiveServer(scenario, options);
    }
    trigait::harness::LiveClientOptions options;
    options.sensor_name = sensor_name;
    options.server = EndpointOption("--server", server_text);
    options.bind = EndpointOption("--bind", bind_text, /*allow_any_port=*/true);
    options.sync_server = EndpointOption("--sync-server", sync_server_text);
    if (*client_duration) options.duration_s = duration_s;
    return trigait::harness::RunLiveClient(scenario, options);
  } catch (const trigait::harness::ScenarioError& e) {
    std::cerr << "error: " << e.what() << std::endl;
    return kExitBadInput;
  } catch (const CLI::Error& e) {
    std::cerr << "error: " << e.what() << std::endl;
    return kExitBadInput;
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << std::endl;
    return kExitBadInput;
  } catch (const std::exception& e) {
    // Missing data files and the like come here with their own message.
    std::cerr << "error: " << e.what() << std::endl;
    return kExitInternal;
  }
}
