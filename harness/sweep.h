#pragma once
// `trigait sweep SWEEP.yaml`: a what-if study. A base scenario, parameters to vary (each sets one
// or more scenario values, as --set does), seeds as a dimension; every point is one run of the
// trigait binary (or one `check` preview for geometry-only sweeps), run on the local cores, its
// outcome kept in a SQLite store (DIR/sweep.db) so that a sweep stopped by Ctrl-C, a crash or a
// reboot resumes without redoing finished points. DIR/sweep.csv and DIR/sweep.json list every
// point: its values, its status (done, or error with the message: a rig the loader rejects is a
// point, not the end of the sweep) and the chosen metrics.
//
// The file:
//   base: ../paper_walk.yaml          # the scenario, relative to this file
//   mode: run                         # run (default) or check (the geometry preview only)
//   duration_s: 10                    # optional: every run's length
//   figures_only: true                # runs write results.json alone (default true)
//   metrics: [accuracy.multiview.rmse_mm, fused.min]   # columns of sweep.csv
//   seeds: [1, 2]                     # optional (default: the scenario's)
//   samples: 20                       # draws of the random parameters (default 10)
//   random_seed: 7                    # their stream (default 1)
//   parameters:
//     - name: pitch_deg               # a column; also the --set path when `set` is absent
//       values: [-20, -28, -36]       # a list, or
//       grid: {from: 1.8, to: 2.6, steps: 5},   # evenly spaced, ends included, or
//       random: {min: 0, max: 5},     # uniform draws (one per sample)
//       set: ["rig.sensors[0].pitch_deg={}", "rig.sensors[1].pitch_deg={}"]   # {} = the value
//     - name: sensors                 # or choices: each value with --set values of its own
//       choices:
//         - {value: 3, set: []}
//         - {value: 4, set: ["rig.sensors[3]={name: k4, position_m: [1.8, -1.0, 2.2]}"]}
// Points: the product of the list and grid parameters, times `samples` draws of the random ones
// (when there are any), times the seeds; numbered in that order.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace trigait::harness {

struct SweepParameter {
  std::string name;
  std::vector<std::string> set;  ///< PATH=VALUE templates, {} replaced by the value
  std::vector<double> values;    ///< list, grid or choices (empty for random)
  /// For choices: the --set values of each value (instead of `set`).
  std::vector<std::vector<std::string>> choice_sets;
  bool random = false;
  double random_min = 0.0;
  double random_max = 0.0;
};

struct SweepSpec {
  std::string source_path;
  std::string base_path;  ///< resolved against the sweep file's folder
  bool check_mode = false;
  double duration_s = 0.0;  ///< 0: the scenario's
  bool figures_only = true;
  std::vector<std::string> metrics;
  std::vector<std::uint64_t> seeds;  ///< empty: the scenario's
  int samples = 10;
  std::uint64_t random_seed = 1;
  std::vector<SweepParameter> parameters;
};

/// Reads a sweep file. Throws ScenarioError naming the file, line and key for anything wrong.
SweepSpec LoadSweep(const std::string& path);

/// One point: its values (by parameter, in order), its seed (0: the scenario's) and the --set
/// arguments they give.
struct SweepPoint {
  int id = 0;
  std::vector<double> values;
  std::uint64_t seed = 0;
  std::vector<std::string> sets;
  /// What identifies it in the store: the sets and the seed (a changed sweep file redoes only
  /// what changed).
  std::string key;
};
std::vector<SweepPoint> SweepPoints(const SweepSpec& spec);

struct SweepOptions {
  std::string out_dir;
  int jobs = 1;                ///< points run at once
  std::string trigait_binary;  ///< the program each point runs
  bool progress = false;       ///< a progress line with the ETA on stderr
  /// Only the points whose id % slice_count == slice_index (a Slurm array task's share).
  int slice_index = 0;
  int slice_count = 1;
  /// False: run nothing, list what the store has (sweep collect).
  bool run_points = true;
};

struct SweepSummary {
  int points = 0;
  int done = 0;     ///< finished (now or before)
  int errors = 0;   ///< of those, points the run refused (bad input) or that failed
  int resumed = 0;  ///< finished in an earlier session, not run again
  bool interrupted = false;
};

/// Runs (or resumes) the sweep, then writes sweep.csv and sweep.json. Throws std::runtime_error
/// for a store that cannot be opened.
SweepSummary RunSweep(const SweepSpec& spec, const SweepOptions& options);

/// Slurm (`trigait sweep ... --slurm`): writes DIR/slurm/job.sh, an sbatch job array of
/// `task_count` tasks, task i running `trigait sweep SWEEP --slice i/N` into DIR/slurm/task_i/
/// (its own store), and DIR/slurm/sweep_file (the sweep file's absolute path, for collect).
/// Returns the script's path.
std::string WriteSlurmJob(const SweepSpec& spec, const std::string& out_dir, int task_count,
                          const std::string& partition, const std::string& trigait_binary);

/// `trigait sweep collect DIR`: merges the array tasks' stores (DIR/slurm/task_*/sweep.db) into
/// DIR/sweep.db and writes sweep.csv and sweep.json as a local sweep does (points no task
/// finished stay pending). Returns the sweep file it read DIR/slurm/sweep_file from.
SweepSummary CollectSweep(const std::string& out_dir, SweepSpec* spec);

}  // namespace trigait::harness
