#include "harness/sweep.h"

#include <fcntl.h>
#include <spawn.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "core/config_check.h"
#include "core/random.h"
#include "harness/checks.h"
#include "harness/results.h"
#include "harness/yaml_map.h"

extern char** environ;

namespace trigait::harness {
namespace {

std::string Replaced(std::string text, const std::string& value) {
  for (std::size_t at = text.find("{}"); at != std::string::npos; at = text.find("{}", at)) {
    text.replace(at, 2, value);
    at += value.size();
  }
  return text;
}

// Quotes a word for /bin/sh.
std::string ShellQuoted(const std::string& word) {
  std::string quoted = "'";
  for (const char c : word) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

// The SQLite store: one row per finished point.
class Store {
 public:
  explicit Store(const std::string& path) {
    if (sqlite3_open(path.c_str(), &db_) != SQLITE_OK) {
      const std::string message = db_ != nullptr ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw std::runtime_error(path + ": cannot open the sweep store: " + message);
    }
    Exec("PRAGMA journal_mode=WAL");
    Exec(
        "CREATE TABLE IF NOT EXISTS points (key TEXT PRIMARY KEY, status TEXT NOT NULL, "
        "exit_status INTEGER, error TEXT, results TEXT)");
  }
  ~Store() { sqlite3_close(db_); }
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  struct Row {
    std::string status;
    int exit_status = 0;
    std::string error;
    std::string results;
  };
  std::map<std::string, Row> All() {
    std::map<std::string, Row> rows;
    sqlite3_stmt* statement = nullptr;
    sqlite3_prepare_v2(db_, "SELECT key, status, exit_status, error, results FROM points", -1,
                       &statement, nullptr);
    while (statement != nullptr && sqlite3_step(statement) == SQLITE_ROW) {
      Row row;
      row.status = Text(statement, 1);
      row.exit_status = sqlite3_column_int(statement, 2);
      row.error = Text(statement, 3);
      row.results = Text(statement, 4);
      rows[Text(statement, 0)] = row;
    }
    sqlite3_finalize(statement);
    return rows;
  }
  // One point's outcome, committed at once (a crash after it loses nothing).
  void Put(const std::string& key, const Row& row) {
    sqlite3_stmt* statement = nullptr;
    sqlite3_prepare_v2(db_,
                       "INSERT OR REPLACE INTO points (key, status, exit_status, error, results) "
                       "VALUES (?, ?, ?, ?, ?)",
                       -1, &statement, nullptr);
    sqlite3_bind_text(statement, 1, key.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(statement, 2, row.status.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int(statement, 3, row.exit_status);
    sqlite3_bind_text(statement, 4, row.error.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_text(statement, 5, row.results.c_str(), -1, SQLITE_TRANSIENT);
    const int status = sqlite3_step(statement);
    sqlite3_finalize(statement);
    if (status != SQLITE_DONE) {
      throw std::runtime_error(std::string("sweep store: cannot record a point: ") +
                               sqlite3_errmsg(db_));
    }
  }

 private:
  static std::string Text(sqlite3_stmt* statement, int column) {
    const unsigned char* text = sqlite3_column_text(statement, column);
    return text != nullptr ? reinterpret_cast<const char*>(text) : "";
  }
  void Exec(const char* sql) {
    char* error = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
      const std::string message = error != nullptr ? error : "?";
      sqlite3_free(error);
      throw std::runtime_error(std::string("sweep store: ") + message);
    }
  }
  sqlite3* db_ = nullptr;
};

std::string FileText(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

// Ctrl-C: the children get it too (the same process group); the sweep stops starting points.
volatile std::sig_atomic_t g_interrupted = 0;
void OnInterrupt(int) { g_interrupted = 1; }

}  // namespace

SweepSpec LoadSweep(const std::string& path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ScenarioError(path, 0, "", "cannot read the sweep file");
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(path, e.mark.line + 1, "", e.msg);
  }
  YamlMap top(root, "", path);
  SweepSpec spec;
  spec.source_path = path;
  std::string base;
  top.Read("base", base);
  if (base.empty()) top.Fail("base", root, "a sweep needs its base scenario (base: FILE)");
  const std::filesystem::path base_path(base);
  spec.base_path = base_path.is_absolute()
                       ? base
                       : (std::filesystem::path(path).parent_path() / base_path).string();
  spec.check_mode = top.ReadChoice("mode", {"run", "check"}) == 1;
  top.ReadNumber("duration_s", spec.duration_s, 0.0, 86400.0);
  top.Read("figures_only", spec.figures_only);
  if (const YAML::Node metrics = top.Take("metrics")) {
    if (!metrics.IsSequence()) top.Fail("metrics", metrics, "expected a list of metric paths");
    for (const YAML::Node& metric : metrics) spec.metrics.push_back(metric.as<std::string>());
  }
  if (const YAML::Node seeds = top.Take("seeds")) {
    if (!seeds.IsSequence() || seeds.size() == 0) {
      top.Fail("seeds", seeds, "expected a list of seeds, e.g. [1, 2, 3]");
    }
    for (const YAML::Node& seed : seeds) spec.seeds.push_back(seed.as<std::uint64_t>());
  }
  double samples = spec.samples;
  top.ReadNumber("samples", samples, 1, 1e6);
  spec.samples = static_cast<int>(samples);
  top.Read("random_seed", spec.random_seed);
  const YAML::Node parameters = top.Take("parameters");
  if (!parameters || !parameters.IsSequence() || parameters.size() == 0) {
    top.Fail("parameters", parameters ? parameters : root,
             "expected a list of parameters to vary ({name, values | grid | random, set})");
  }
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    YamlMap p(parameters[i], "parameters[" + std::to_string(i) + "]", path);
    SweepParameter parameter;
    p.Read("name", parameter.name);
    if (parameter.name.empty()) p.Fail(p.KeyPath("name"), parameters[i], "needs a name");
    int kinds = 0;
    if (const YAML::Node values = p.Take("values")) {
      ++kinds;
      if (!values.IsSequence() || values.size() == 0) {
        p.Fail(p.KeyPath("values"), values, "expected a list of numbers");
      }
      for (const YAML::Node& v : values) parameter.values.push_back(v.as<double>());
    }
    if (auto grid = p.Child("grid")) {
      ++kinds;
      double from = 0.0, to = 0.0, steps = 2.0;
      grid->ReadNumber("from", from, -1e9, 1e9);
      grid->ReadNumber("to", to, -1e9, 1e9);
      grid->ReadNumber("steps", steps, 1, 100000);
      grid->RejectUnknown();
      const int n = static_cast<int>(steps);
      for (int k = 0; k < n; ++k) {
        parameter.values.push_back(n == 1 ? from : from + (to - from) * k / (n - 1));
      }
    }
    if (const YAML::Node choices = p.Take("choices")) {
      ++kinds;
      if (!choices.IsSequence() || choices.size() == 0) {
        p.Fail(p.KeyPath("choices"), choices, "expected a list of {value, set}");
      }
      for (std::size_t c = 0; c < choices.size(); ++c) {
        YamlMap choice(choices[c], p.KeyPath("choices[" + std::to_string(c) + "]"), path);
        double value = 0.0;
        choice.ReadNumber("value", value, -1e12, 1e12);
        std::vector<std::string> sets;
        if (const YAML::Node set = choice.Take("set")) {
          if (!set.IsSequence()) choice.Fail(choice.KeyPath("set"), set, "expected a list");
          for (const YAML::Node& item : set) sets.push_back(item.as<std::string>());
        }
        choice.RejectUnknown();
        parameter.values.push_back(value);
        parameter.choice_sets.push_back(sets);
      }
    }
    if (auto random = p.Child("random")) {
      ++kinds;
      parameter.random = true;
      random->ReadNumber("min", parameter.random_min, -1e9, 1e9);
      random->ReadNumber("max", parameter.random_max, -1e9, 1e9);
      random->RejectUnknown();
      if (parameter.random_max < parameter.random_min) {
        p.Fail(p.KeyPath("random.max"), parameters[i], "must be at least min");
      }
    }
    if (kinds != 1) {
      p.Fail(p.KeyPath("values"), parameters[i],
             "give exactly one of values, grid, random and choices");
    }
    if (!parameter.choice_sets.empty()) {
      if (p.Has("set")) p.Fail(p.KeyPath("set"), parameters[i], "choices carry their own set");
    } else if (const YAML::Node set = p.Take("set")) {
      if (!set.IsSequence() || set.size() == 0) {
        p.Fail(p.KeyPath("set"), set, "expected a list of PATH=VALUE, {} for the value");
      }
      for (const YAML::Node& s : set) {
        const std::string text = s.as<std::string>();
        if (text.find('=') == std::string::npos || text.find("{}") == std::string::npos) {
          p.Fail(p.KeyPath("set"), s, "'" + text + "' is not PATH=VALUE with {} for the value");
        }
        parameter.set.push_back(text);
      }
    } else {
      parameter.set.push_back(parameter.name + "={}");
    }
    p.RejectUnknown();
    spec.parameters.push_back(parameter);
  }
  top.RejectUnknown();
  if (!std::filesystem::exists(spec.base_path)) {
    top.Fail("base", root["base"], "no scenario file " + spec.base_path);
  }
  return spec;
}

std::vector<SweepPoint> SweepPoints(const SweepSpec& spec) {
  // The product of the list and grid parameters (the last one fastest).
  std::vector<std::vector<double>> combinations = {{}};
  for (const SweepParameter& p : spec.parameters) {
    std::vector<std::vector<double>> next;
    for (const auto& partial : combinations) {
      if (p.random) {
        auto extended = partial;
        extended.push_back(NAN);  // drawn below
        next.push_back(extended);
        continue;
      }
      for (const double v : p.values) {
        auto extended = partial;
        extended.push_back(v);
        next.push_back(extended);
      }
    }
    combinations = std::move(next);
  }
  // Random parameters: `samples` draws per combination, from the sweep's own stream.
  bool any_random = false;
  for (const SweepParameter& p : spec.parameters) any_random = any_random || p.random;
  core::Rng rng = core::Rng::Derive(spec.random_seed, "sweep");
  std::vector<std::vector<double>> drawn;
  for (const auto& combination : combinations) {
    for (int s = 0; s < (any_random ? spec.samples : 1); ++s) {
      auto values = combination;
      for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
        if (spec.parameters[i].random) {
          values[i] = rng.Uniform(spec.parameters[i].random_min, spec.parameters[i].random_max);
        }
      }
      drawn.push_back(values);
    }
  }
  // Seeds last.
  const std::vector<std::uint64_t> seeds =
      spec.seeds.empty() ? std::vector<std::uint64_t>{0} : spec.seeds;
  std::vector<SweepPoint> points;
  for (const auto& values : drawn) {
    for (const std::uint64_t seed : seeds) {
      SweepPoint point;
      point.id = static_cast<int>(points.size());
      point.values = values;
      point.seed = seed;
      for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
        const SweepParameter& p = spec.parameters[i];
        std::vector<std::string> sets = p.set;
        // A choice's own --set values (the value's index among the choices).
        for (std::size_t c = 0; c < p.choice_sets.size(); ++c) {
          if (p.values[c] == values[i]) sets = p.choice_sets[c];
        }
        for (const std::string& set : sets)
          point.sets.push_back(Replaced(set, core::FormatNumber(values[i])));
      }
      for (const std::string& set : point.sets) point.key += set + "\n";
      point.key += "seed=" + std::to_string(seed);
      points.push_back(std::move(point));
    }
  }
  return points;
}

SweepSummary RunSweep(const SweepSpec& spec, const SweepOptions& options) {
  std::filesystem::create_directories(options.out_dir + "/points");
  Store store(options.out_dir + "/sweep.db");
  const std::vector<SweepPoint> points = SweepPoints(spec);
  std::map<std::string, Store::Row> finished = store.All();
  SweepSummary summary;
  summary.points = static_cast<int>(points.size());

  // What is left to run (a point finished before, by its key, is not run again).
  std::vector<const SweepPoint*> todo;
  for (const SweepPoint& point : points) {
    if (finished.count(point.key) != 0) {
      ++summary.resumed;
    } else if (options.run_points && point.id % options.slice_count == options.slice_index) {
      todo.push_back(&point);
    }
  }

  // Each point a child process, up to `jobs` at once: the trigait binary on the base scenario
  // with the point's --set values, its output in DIR/points/<id>/.
  g_interrupted = 0;
  struct sigaction action {};
  action.sa_handler = OnInterrupt;
  struct sigaction previous_int {
  }, previous_term{};
  sigaction(SIGINT, &action, &previous_int);
  sigaction(SIGTERM, &action, &previous_term);
  std::map<pid_t, const SweepPoint*> running;
  std::size_t next = 0;
  int completed_now = 0;
  const auto start = std::chrono::steady_clock::now();
  auto start_point = [&](const SweepPoint& point) {
    const std::string dir = options.out_dir + "/points/" + std::to_string(point.id);
    std::filesystem::remove_all(dir);
    std::filesystem::create_directories(dir);
    std::string command = "exec " + ShellQuoted(options.trigait_binary) +
                          (spec.check_mode ? " check --json " : " run ") +
                          ShellQuoted(spec.base_path);
    for (const std::string& set : point.sets) command += " --set " + ShellQuoted(set);
    if (!spec.check_mode) {
      command += " --out " + ShellQuoted(dir);
      if (point.seed != 0) command += " --seed " + std::to_string(point.seed);
      if (spec.duration_s > 0) command += " --duration " + core::FormatNumber(spec.duration_s);
      if (spec.figures_only) command += " --figures-only";
      command += " --threads 1";
    }
    command += " > " + ShellQuoted(dir + "/output.txt") + " 2> " + ShellQuoted(dir + "/error.txt");
    const char* argv[] = {"/bin/sh", "-c", command.c_str(), nullptr};
    pid_t pid = 0;
    if (posix_spawn(&pid, "/bin/sh", nullptr, nullptr, const_cast<char**>(argv), environ) != 0) {
      throw std::runtime_error("sweep: cannot start a point's run");
    }
    running[pid] = &point;
  };
  auto finish_point = [&](const SweepPoint& point, int status) {
    const std::string dir = options.out_dir + "/points/" + std::to_string(point.id);
    const bool exited = WIFEXITED(status);
    const int code = exited ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    // Stopped by Ctrl-C (130, 143, a signal): not finished, run again on resume.
    if (!exited || code == 130 || code == 143 || g_interrupted) return;
    Store::Row row;
    row.exit_status = code;
    if (spec.check_mode) {
      row.results = FileText(dir + "/output.txt");
    } else {
      row.results = FileText(dir + "/results.json");
    }
    // 0 and 1 (a check failed) are results; 2 is bad input (the point's error), others failures.
    if (code == 0 || code == 1) {
      row.status = "done";
    } else {
      row.status = "error";
      std::string error = FileText(dir + "/error.txt");
      while (!error.empty() && (error.back() == '\n' || error.back() == '\r')) error.pop_back();
      row.error = error.empty() ? "exit status " + std::to_string(code) : error;
      row.results.clear();
    }
    store.Put(point.key, row);
    finished[point.key] = row;
    ++completed_now;
  };
  while ((next < todo.size() && !g_interrupted) || !running.empty()) {
    while (!g_interrupted && next < todo.size() &&
           running.size() < static_cast<std::size_t>(std::max(1, options.jobs))) {
      start_point(*todo[next++]);
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    finish_point(*it->second, status);
    running.erase(it);
    // Progress and the time left, on a terminal.
    if (options.progress) {
      const double elapsed_s =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const int left = static_cast<int>(todo.size()) - completed_now;
      const double eta_s = completed_now > 0 ? elapsed_s / completed_now * left : 0.0;
      std::fprintf(stderr, "\rsweep: %d of %zu points done, %d left, about %.0f s to go   ",
                   summary.resumed + completed_now, points.size(), left, eta_s);
    }
  }
  if (options.progress) std::fprintf(stderr, "\n");
  sigaction(SIGINT, &previous_int, nullptr);
  sigaction(SIGTERM, &previous_term, nullptr);
  summary.interrupted = g_interrupted != 0;

  // sweep.csv and sweep.json: every point, in order.
  std::ostringstream csv;
  csv << "id";
  for (const SweepParameter& p : spec.parameters) csv << "," << p.name;
  csv << ",seed,status";
  for (const std::string& metric : spec.metrics) csv << "," << metric;
  csv << ",error\n";
  nlohmann::json json_points = nlohmann::json::array();
  for (const SweepPoint& point : points) {
    csv << point.id;
    nlohmann::json values = nlohmann::json::object();
    for (std::size_t i = 0; i < spec.parameters.size(); ++i) {
      csv << "," << core::FormatNumber(point.values[i]);
      values[spec.parameters[i].name] = point.values[i];
    }
    csv << "," << point.seed;
    const auto row = finished.find(point.key);
    const std::string status = row == finished.end() ? "pending" : row->second.status;
    csv << "," << status;
    nlohmann::json metrics = nlohmann::json::object();
    nlohmann::json results;
    if (row != finished.end() && !row->second.results.empty()) {
      results = nlohmann::json::parse(row->second.results, nullptr, false);
    }
    for (const std::string& metric : spec.metrics) {
      double value = 0.0;
      const bool found =
          !results.is_discarded() && results.is_object() && LookUpMetric(results, metric, value);
      csv << "," << (found ? core::FormatNumber(value) : "");
      metrics[metric] = found ? nlohmann::json(value) : nlohmann::json(nullptr);
    }
    std::string error = row == finished.end() ? "" : row->second.error;
    // (One line, quoted, in the CSV.)
    for (char& c : error) c = c == '\n' ? ' ' : (c == '"' ? '\'' : c);
    csv << ",\"" << error << "\"\n";
    json_points.push_back({{"id", point.id},
                           {"values", values},
                           {"seed", point.seed},
                           {"status", status},
                           {"metrics", metrics},
                           {"error", error}});
    if (status == "done" || status == "error") ++summary.done;
    if (status == "error") ++summary.errors;
  }
  WriteFileAtomically(options.out_dir + "/sweep.csv", csv.str());
  nlohmann::json parameter_names = nlohmann::json::array();
  for (const SweepParameter& p : spec.parameters) parameter_names.push_back(p.name);
  const nlohmann::json sweep = {{"sweep", spec.source_path},
                                {"base", spec.base_path},
                                {"mode", spec.check_mode ? "check" : "run"},
                                {"parameters", parameter_names},
                                {"metrics", spec.metrics},
                                {"points", json_points},
                                {"done", summary.done},
                                {"errors", summary.errors},
                                {"interrupted", summary.interrupted}};
  WriteFileAtomically(options.out_dir + "/sweep.json", sweep.dump(2) + "\n");
  return summary;
}

std::string WriteSlurmJob(const SweepSpec& spec, const std::string& out_dir, int task_count,
                          const std::string& partition, const std::string& trigait_binary) {
  const std::string slurm_dir = std::filesystem::absolute(out_dir + "/slurm").string();
  std::filesystem::create_directories(slurm_dir);
  const std::string sweep_file = std::filesystem::absolute(spec.source_path).string();
  WriteFileAtomically(slurm_dir + "/sweep_file", sweep_file + "\n");
  // One array task per slice; each runs its share into its own folder and store, on the
  // cores Slurm gives it.
  std::ostringstream script;
  script << "#!/bin/bash\n"
         << "# trigait sweep " << sweep_file << ": " << task_count
         << " array tasks, each a slice of\n"
         << "# the points into its own store; then: trigait sweep collect "
         << std::filesystem::absolute(out_dir).string() << "\n"
         << "#SBATCH --job-name=trigait-sweep\n"
         << "#SBATCH --array=0-" << task_count - 1 << "\n"
         << "#SBATCH --output=" << slurm_dir << "/task_%a.log\n";
  if (!partition.empty()) script << "#SBATCH --partition=" << partition << "\n";
  script << "set -euo pipefail\n"
         << ShellQuoted(trigait_binary) << " sweep " << ShellQuoted(sweep_file) << " --out "
         << ShellQuoted(slurm_dir) << "/task_${SLURM_ARRAY_TASK_ID} --slice "
         << "${SLURM_ARRAY_TASK_ID}/" << task_count << " --jobs ${SLURM_CPUS_ON_NODE:-1}\n";
  const std::string path = slurm_dir + "/job.sh";
  WriteFileAtomically(path, script.str());
  std::filesystem::permissions(path, std::filesystem::perms::owner_exec,
                               std::filesystem::perm_options::add);
  return path;
}

SweepSummary CollectSweep(const std::string& out_dir, SweepSpec* spec) {
  const std::string slurm_dir = out_dir + "/slurm";
  std::string sweep_file = FileText(slurm_dir + "/sweep_file");
  while (!sweep_file.empty() && (sweep_file.back() == '\n' || sweep_file.back() == '\r')) {
    sweep_file.pop_back();
  }
  if (sweep_file.empty()) {
    throw std::runtime_error(slurm_dir + "/sweep_file: missing (not a Slurm sweep's folder?)");
  }
  *spec = LoadSweep(sweep_file);
  // Every task's rows into the sweep's own store.
  {
    Store merged(out_dir + "/sweep.db");
    for (const auto& entry : std::filesystem::directory_iterator(slurm_dir)) {
      const std::string task_store = entry.path().string() + "/sweep.db";
      if (!entry.is_directory() || !std::filesystem::exists(task_store)) continue;
      Store task(task_store);
      for (const auto& [key, row] : task.All()) merged.Put(key, row);
    }
  }
  SweepOptions options;
  options.out_dir = out_dir;
  options.run_points = false;
  return RunSweep(*spec, options);
}

}  // namespace trigait::harness
