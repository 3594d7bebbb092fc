#include "harness/compare.h"

#include <fnmatch.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "harness/scenario.h"
#include "harness/yaml_map.h"

namespace trigait::harness {
namespace {

// A built-in rule.
ToleranceRule Rule(std::string pattern, Better better, double abs, double rel) {
  ToleranceRule rule;
  rule.pattern = std::move(pattern);
  rule.better = better;
  rule.abs = abs;
  rule.rel = rel;
  rule.source = "built-in";
  return rule;
}
ToleranceRule Ignored(std::string pattern) {
  ToleranceRule rule = Rule(std::move(pattern), Better::kNeither, 0.0, 0.0);
  rule.ignore = true;
  return rule;
}
ToleranceRule Tally(std::string pattern, Better better, double abs, double rel) {
  ToleranceRule rule = Rule(std::move(pattern), better, abs, rel);
  rule.absent_is_zero = true;
  return rule;
}

// A results file's leaves by path: numbers, or texts (strings, booleans, null as JSON).
struct Leaf {
  std::optional<double> number;
  std::string text;
};
void Flatten(const nlohmann::json& node, const std::string& path,
             std::map<std::string, Leaf>& leaves) {
  const auto child_path = [&](const std::string& part) {
    return path.empty() ? part : path + "." + part;
  };
  if (node.is_object()) {
    for (const auto& [key, value] : node.items()) Flatten(value, child_path(key), leaves);
  } else if (node.is_array()) {
    for (std::size_t i = 0; i < node.size(); ++i)
      Flatten(node[i], child_path(std::to_string(i)), leaves);
  } else if (node.is_number()) {
    leaves[path].number = node.get<double>();
  } else {
    leaves[path].text = node.is_string() ? node.get<std::string>() : node.dump();
  }
}

// The path's parts ("a.b.c" -> a, b, c).
std::vector<std::string> Parts(const std::string& path) {
  std::vector<std::string> parts;
  std::string::size_type start = 0;
  while (true) {
    const auto dot = path.find('.', start);
    parts.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

// Pattern parts [p, ...) against path parts [q, ...): "**" takes any number of parts.
bool PartsMatch(const std::vector<std::string>& pattern, std::size_t p,
                const std::vector<std::string>& path, std::size_t q) {
  if (p == pattern.size()) return q == path.size();
  if (pattern[p] == "**") {
    for (std::size_t skip = q; skip <= path.size(); ++skip) {
      if (PartsMatch(pattern, p + 1, path, skip)) return true;
    }
    return false;
  }
  if (q == path.size()) return false;
  return fnmatch(pattern[p].c_str(), path[q].c_str(), 0) == 0 &&
         PartsMatch(pattern, p + 1, path, q + 1);
}

// A number as the table prints it.
std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

std::string SignedNumber(double value) { return (value > 0 ? "+" : "") + Number(value); }

// The metric's value in one file, for a message.
std::string Value(const std::optional<double>& number, const std::string& text) {
  if (number) return Number(*number);
  return text.empty() ? "(absent)" : text;
}

}  // namespace

std::string BetterName(Better better) {
  switch (better) {
    case Better::kLower:
      return "lower";
    case Better::kHigher:
      return "higher";
    case Better::kSmallerMagnitude:
      return "smaller_magnitude";
    case Better::kNeither:
      return "neither";
  }
  return "neither";
}

std::string VerdictName(Verdict verdict) {
  switch (verdict) {
    case Verdict::kIdentical:
      return "identical";
    case Verdict::kWithinTolerance:
      return "within_tolerance";
    case Verdict::kImproved:
      return "improved";
    case Verdict::kRegressed:
      return "regressed";
    case Verdict::kChanged:
      return "changed";
    case Verdict::kMissing:
      return "missing";
    case Verdict::kNew:
      return "new";
  }
  return "changed";
}

std::vector<ToleranceRule> DefaultToleranceRules() {
  // First match wins: the specific before the general.
  return {
      // The machine's speed, and copies of metrics compared where they are.
      Ignored("wall_s"),
      Ignored("realtime_factor"),
      Ignored("checks.**"),
      Ignored("reference.**"),
      // Accuracy: errors in mm (2 %, or 0.0005 mm: below the printed 0.001), samples (1 %).
      Rule("accuracy.**.n", Better::kHigher, 0.0, 0.01),
      Rule("accuracy.**.bias_mm.*", Better::kSmallerMagnitude, 0.0005, 0.02),
      Rule("accuracy.**", Better::kLower, 0.0005, 0.02),
      // Timing: shares within 1 ms (0.5 percentage points), frames counted (1 %), the design
      // (exact), errors in ms (10 %, or 1 us).
      Rule("timing.**.within_1ms_pct", Better::kHigher, 0.5, 0.0),
      Rule("timing.**.frames", Better::kHigher, 0.0, 0.01),
      Rule("timing.**.samples", Better::kHigher, 0.0, 0.01),
      Rule("timing.designed_interval_ms", Better::kNeither, 0.0, 0.0),
      Rule("timing.**", Better::kLower, 0.001, 0.10),
      // Failure tallies (a tally absent is 0): 10 %, or 2.
      Tally("fusion_failures.**", Better::kLower, 2.0, 0.10),
      // Losses and rejections: 10 %, or 2.
      Rule("server.rejected_*", Better::kLower, 2.0, 0.10),
      Rule("server.fusion_failures", Better::kLower, 2.0, 0.10),
      Rule("network.lost", Better::kLower, 2.0, 0.10),
      Rule("network.overflow", Better::kLower, 2.0, 0.10),
      Rule("network.rejected", Better::kLower, 2.0, 0.10),
      Rule("network.undeliverable", Better::kLower, 2.0, 0.10),
      Rule("rejected_datagrams", Better::kLower, 2.0, 0.10),
      Rule("lost_rows", Better::kLower, 0.0, 0.0),
      Rule("files.*.lost", Better::kLower, 0.0, 0.0),
      Rule("clients.*.frames_missing", Better::kLower, 2.0, 0.10),
      Rule("clients.*.frames_repeated", Better::kLower, 2.0, 0.10),
      Rule("clients.*.late_skipped", Better::kLower, 2.0, 0.10),
      Rule("clients.*.rejected", Better::kLower, 2.0, 0.10),
      Rule("clients.*.send_failures", Better::kLower, 2.0, 0.10),
      Rule("clients.*.sync_samples_rejected", Better::kLower, 2.0, 0.10),
      Rule("clients.*.sync_unsynchronized", Better::kLower, 2.0, 0.10),
      Rule("clients.*.sync_kisses", Better::kLower, 2.0, 0.10),
      Rule("clients.*.sends_withheld", Better::kLower, 2.0, 0.10),
      Rule("clients.*.rejected_*", Better::kLower, 2.0, 0.10),
      Rule("server.sync_rate_limited", Better::kLower, 2.0, 0.10),
      Rule("server.measurements_missing", Better::kLower, 2.0, 0.10),
      Rule("server.measurements_accepted", Better::kHigher, 0.0, 0.01),
      Rule("clients.*.time_to_sync_ms", Better::kLower, 5.0, 0.10),
      // What was measured and fused: 1 %.
      Rule("fused.*", Better::kHigher, 0.0, 0.01),
      Rule("server.estimates", Better::kHigher, 0.0, 0.01),
      Rule("server.received", Better::kHigher, 0.0, 0.01),
      Rule("clients.*.sent", Better::kHigher, 0.0, 0.01),
      Rule("clients.*.sync_responses", Better::kHigher, 0.0, 0.01),
      Rule("network.delivered", Better::kHigher, 0.0, 0.01),
      // The rig's view of the walk (from the scenario alone): in view (0.5 points), the error
      // gain (2 %).
      Rule("geometry_preview.**.in_view*", Better::kHigher, 0.5, 0.0),
      Rule("geometry_preview.**.error_gain", Better::kLower, 0.0, 0.02),
      // The tracker's states per sensor and joint (a state absent is 0): tracked is better.
      Tally("tracking.**.tracked", Better::kHigher, 2.0, 0.02),
      Tally("tracking.**", Better::kNeither, 2.0, 0.02),
      // Everything else (the seed, events, frames rendered, the sensor model's draws): exact,
      // without a better direction.
      Rule("**", Better::kNeither, 0.0, 0.0),
  };
}

std::vector<ToleranceRule> LoadToleranceRules(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw ScenarioError(path, 0, "", "cannot open the tolerances file");
  std::stringstream text;
  text << file.rdbuf();
  YAML::Node root;
  try {
    root = YAML::Load(text.str());
  } catch (const YAML::ParserException& e) {
    throw ScenarioError(path, e.mark.line + 1, "", "not valid YAML: " + e.msg);
  }
  if (!root || root.IsNull()) throw ScenarioError(path, 0, "", "the file is empty");
  YamlMap top(root, "", path);
  const YAML::Node list = top.Take("rules");
  if (!list || !list.IsSequence()) {
    top.Fail("rules", list ? list : root, "expected `rules:`, a list of tolerance rules");
  }
  top.RejectUnknown();

  std::vector<ToleranceRule> rules;
  for (std::size_t i = 0; i < list.size(); ++i) {
    YamlMap item(list[i], "rules[" + std::to_string(i) + "]", path);
    ToleranceRule rule;
    rule.source = path + ":" + std::to_string(item.Line(list[i]));
    item.Read("metric", rule.pattern);
    if (rule.pattern.empty()) {
      item.Fail(item.KeyPath("metric"), list[i], "every rule needs a metric path pattern");
    }
    const int better =
        item.ReadChoice("better", {"lower", "higher", "smaller_magnitude", "neither"});
    if (better >= 0) rule.better = static_cast<Better>(better);
    item.ReadNumber("abs", rule.abs, 0.0, 1e300);
    item.ReadNumber("rel", rule.rel, 0.0, 1e6);
    item.Read("ignore", rule.ignore);
    item.Read("absent_is_zero", rule.absent_is_zero);
    item.RejectUnknown();
    rules.push_back(rule);
  }
  // The file's rules first: they override the built-in ones.
  for (ToleranceRule& rule : DefaultToleranceRules()) rules.push_back(std::move(rule));
  return rules;
}

bool MetricPathMatches(const std::string& pattern, const std::string& path) {
  return PartsMatch(Parts(pattern), 0, Parts(path), 0);
}

double MetricComparison::delta() const { return baseline && result ? *result - *baseline : 0.0; }

std::optional<double> MetricComparison::delta_pct() const {
  if (!baseline || !result || *baseline == 0.0) return std::nullopt;
  return 100.0 * (*result - *baseline) / std::abs(*baseline);
}

int Comparison::Count(Verdict verdict) const {
  return static_cast<int>(std::count_if(metrics.begin(), metrics.end(),
                                        [&](const auto& m) { return m.verdict == verdict; }));
}

bool Comparison::regressed() const {
  return Count(Verdict::kRegressed) > 0 || Count(Verdict::kMissing) > 0;
}

nlohmann::json ReadResultsFile(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw std::invalid_argument(path + ": cannot open the results file");
  nlohmann::json results;
  try {
    results = nlohmann::json::parse(file);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::invalid_argument(path + ": not valid JSON (at byte " + std::to_string(e.byte) + ")");
  }
  if (!results.is_object() || !results.contains("scenario") || !results["scenario"].is_string()) {
    throw std::invalid_argument(path + ": not a trigait results file (no \"scenario\")");
  }
  return results;
}

Comparison CompareResults(const nlohmann::json& baseline, const nlohmann::json& results,
                          const std::vector<ToleranceRule>& rules) {
  Comparison comparison;
  const auto scenario_of = [](const nlohmann::json& file) {
    return file.contains("scenario") && file["scenario"].is_string()
               ? file["scenario"].get<std::string>()
               : std::string();
  };
  const std::string baseline_scenario = scenario_of(baseline);
  const std::string results_scenario = scenario_of(results);
  if (baseline_scenario != results_scenario) {
    throw std::invalid_argument("the baseline is of scenario '" + baseline_scenario +
                                "', the results of '" + results_scenario +
                                "': compare runs of one scenario");
  }
  comparison.scenario = results_scenario;
  // (Read as JSON values: a hand-edited file may hold anything there.)
  const auto field = [](const nlohmann::json& file, const char* key) {
    return file.contains(key) ? file[key] : nlohmann::json();
  };
  if (field(baseline, "seed") != field(results, "seed")) {
    comparison.notes.push_back("the seeds differ (" + baseline["seed"].dump() + " and " +
                               results["seed"].dump() +
                               "): every figure the noise draws moves with it");
  }
  if (field(results, "interrupted") == true || field(baseline, "interrupted") == true) {
    comparison.notes.push_back("a run was cut short (interrupted): its counts cover less");
  }

  std::map<std::string, Leaf> before;
  std::map<std::string, Leaf> after;
  Flatten(baseline, "", before);
  Flatten(results, "", after);
  std::vector<std::string> paths;
  for (const auto& [path, leaf] : before) paths.push_back(path);
  for (const auto& [path, leaf] : after) {
    if (before.count(path) == 0) paths.push_back(path);
  }
  std::sort(paths.begin(), paths.end());

  // The rules' patterns split once.
  std::vector<std::vector<std::string>> patterns;
  for (const ToleranceRule& rule : rules) patterns.push_back(Parts(rule.pattern));
  for (const std::string& path : paths) {
    const std::vector<std::string> parts = Parts(path);
    auto rule = rules.begin();
    while (rule != rules.end() &&
           !PartsMatch(patterns[static_cast<std::size_t>(rule - rules.begin())], 0, parts, 0)) {
      ++rule;
    }
    if (rule == rules.end()) continue;  // (the built-in "**" matches everything)
    if (rule->ignore) {
      ++comparison.ignored;
      continue;
    }
    MetricComparison metric;
    metric.path = path;
    metric.better = rule->better;
    metric.rule = rule->pattern + " (" + rule->source + ")";
    const auto in_before = before.find(path);
    const auto in_after = after.find(path);
    const bool has_before = in_before != before.end();
    const bool has_after = in_after != after.end();
    if (has_before) {
      metric.baseline = in_before->second.number;
      metric.baseline_text = in_before->second.text;
    }
    if (has_after) {
      metric.result = in_after->second.number;
      metric.result_text = in_after->second.text;
    }
    // A tally absent from one file is 0 there.
    if (rule->absent_is_zero) {
      if (!has_before && metric.result) metric.baseline = 0.0;
      if (!has_after && metric.baseline) metric.result = 0.0;
    }

    if (metric.baseline && metric.result) {
      const double delta = *metric.result - *metric.baseline;
      metric.tolerance = std::max(rule->abs, rule->rel * std::abs(*metric.baseline));
      bool worse = delta > 0.0;
      if (rule->better == Better::kHigher) worse = delta < 0.0;
      if (rule->better == Better::kSmallerMagnitude) {
        worse = std::abs(*metric.result) > std::abs(*metric.baseline);
      }
      if (delta == 0.0) {
        metric.verdict = Verdict::kIdentical;
      } else if (std::abs(delta) <= metric.tolerance) {
        metric.verdict = Verdict::kWithinTolerance;
      } else if (rule->better == Better::kNeither) {
        metric.verdict = Verdict::kChanged;
      } else {
        metric.verdict = worse ? Verdict::kRegressed : Verdict::kImproved;
      }
    } else if (!has_after) {
      metric.verdict = Verdict::kMissing;
    } else if (!has_before) {
      metric.verdict = Verdict::kNew;
    } else {
      // Texts (or a number become a text).
      const bool same =
          !metric.baseline && !metric.result && metric.baseline_text == metric.result_text;
      metric.verdict = same ? Verdict::kIdentical : Verdict::kChanged;
    }
    comparison.metrics.push_back(std::move(metric));
  }
  return comparison;
}

std::string DescribeChange(const MetricComparison& metric) {
  std::string text = Value(metric.baseline, metric.baseline_text) + " -> " +
                     Value(metric.result, metric.result_text);
  if (metric.baseline && metric.result) {
    text += " (" + SignedNumber(metric.delta());
    if (const auto pct = metric.delta_pct()) {
      char percent[32];
      std::snprintf(percent, sizeof percent, ", %+.2f %%", *pct);
      text += percent;
    }
    text += "), tolerance " + Number(metric.tolerance);
  }
  if (metric.better != Better::kNeither) {
    text += metric.better == Better::kSmallerMagnitude
                ? ", nearer zero is better"
                : ", " + BetterName(metric.better) + " is better";
  }
  return text;
}

std::vector<std::string> RegressionLines(const Comparison& comparison) {
  std::vector<std::string> lines;
  for (const MetricComparison& metric : comparison.metrics) {
    if (metric.verdict == Verdict::kRegressed) {
      lines.push_back(metric.path + " regressed: " + DescribeChange(metric));
    } else if (metric.verdict == Verdict::kMissing) {
      lines.push_back(metric.path + " is missing (the baseline has " +
                      Value(metric.baseline, metric.baseline_text) + ")");
    }
  }
  return lines;
}

std::string ComparisonTable(const Comparison& comparison, int max_rows) {
  std::ostringstream out;
  out << "compare " << comparison.results_name << " against " << comparison.baseline_name << " ("
      << comparison.scenario << "): " << comparison.metrics.size() << " metrics, "
      << comparison.Count(Verdict::kRegressed) << " regressed, "
      << comparison.Count(Verdict::kMissing) << " missing, " << comparison.Count(Verdict::kImproved)
      << " improved, " << comparison.Count(Verdict::kChanged) << " changed, "
      << comparison.Count(Verdict::kWithinTolerance) << " within tolerance, "
      << comparison.Count(Verdict::kIdentical) << " identical, " << comparison.Count(Verdict::kNew)
      << " new (" << comparison.ignored << " ignored)\n";
  for (const std::string& note : comparison.notes) out << "note: " << note << "\n";

  // One section per verdict that needs reading, worst first.
  const std::pair<Verdict, const char*> sections[] = {
      {Verdict::kRegressed, "regressed"},
      {Verdict::kMissing, "missing (in the baseline, not in the results)"},
      {Verdict::kImproved, "improved"},
      {Verdict::kChanged, "changed (no better direction)"},
      {Verdict::kNew, "new (in the results, not in the baseline)"}};
  for (const auto& [verdict, title] : sections) {
    const int count = comparison.Count(verdict);
    if (count == 0) continue;
    out << "\n" << title << ":\n";
    char header[160];
    std::snprintf(header, sizeof header, "  %-52s %12s %12s %12s %9s %11s\n", "metric", "baseline",
                  "result", "delta", "delta %", "tolerance");
    out << header;
    int shown = 0;
    for (const MetricComparison& metric : comparison.metrics) {
      if (metric.verdict != verdict) continue;
      if (shown++ == max_rows) {
        out << "  ... and " << count - max_rows << " more (--json FILE lists every metric)\n";
        break;
      }
      const auto pct = metric.delta_pct();
      char percent[32] = "";
      if (pct) std::snprintf(percent, sizeof percent, "%+.2f", *pct);
      const bool both = metric.baseline && metric.result;
      char row[320];
      std::snprintf(row, sizeof row, "  %-52s %12s %12s %12s %9s %11s\n", metric.path.c_str(),
                    Value(metric.baseline, metric.baseline_text).c_str(),
                    Value(metric.result, metric.result_text).c_str(),
                    both ? SignedNumber(metric.delta()).c_str() : "", percent,
                    both ? Number(metric.tolerance).c_str() : "");
      out << row;
    }
  }
  out << "\n"
      << (comparison.regressed() ? "REGRESSION against the baseline\n"
                                 : "no regression against the baseline\n");
  return out.str();
}

nlohmann::json ComparisonJson(const Comparison& comparison) {
  nlohmann::json out;
  out["baseline"] = comparison.baseline_name;
  out["results"] = comparison.results_name;
  out["scenario"] = comparison.scenario;
  out["regressed"] = comparison.regressed();
  nlohmann::json counts;
  for (const Verdict verdict :
       {Verdict::kIdentical, Verdict::kWithinTolerance, Verdict::kImproved, Verdict::kRegressed,
        Verdict::kChanged, Verdict::kMissing, Verdict::kNew}) {
    counts[VerdictName(verdict)] = comparison.Count(verdict);
  }
  counts["ignored"] = comparison.ignored;
  out["counts"] = counts;
  out["notes"] = comparison.notes;
  nlohmann::json metrics = nlohmann::json::array();
  for (const MetricComparison& metric : comparison.metrics) {
    nlohmann::json m;
    m["metric"] = metric.path;
    m["verdict"] = VerdictName(metric.verdict);
    const auto value = [](const std::optional<double>& number, const std::string& text) {
      if (number) return nlohmann::json(*number);
      return text.empty() ? nlohmann::json(nullptr) : nlohmann::json(text);
    };
    m["baseline"] = value(metric.baseline, metric.baseline_text);
    m["result"] = value(metric.result, metric.result_text);
    if (metric.baseline && metric.result) {
      m["delta"] = metric.delta();
      if (const auto pct = metric.delta_pct()) m["delta_pct"] = *pct;
      m["tolerance"] = metric.tolerance;
    }
    m["better"] = BetterName(metric.better);
    m["rule"] = metric.rule;
    metrics.push_back(m);
  }
  out["metrics"] = metrics;
  return out;
}

}  // namespace trigait::harness
