#pragma once
// Regression against a baseline: every metric of two results.json files compared, with a
// tolerance per metric path (the first rule whose pattern matches; a tolerances file's rules
// before the built-in ones), and a verdict per metric: identical, within tolerance, improved,
// regressed, changed (a metric with no better direction), missing or new. `trigait compare`
// and `trigait run --baseline` print it, write it as JSON and JUnit (harness/junit.h).
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace trigait::harness {

/// Which way a metric is better.
enum class Better {
  kLower,             ///< errors, failures, losses
  kHigher,            ///< counts of what was measured, shares within bounds
  kSmallerMagnitude,  ///< signed errors (bias): nearer zero is better
  kNeither,           ///< a change is reported, never a regression (the seed, the sensor model)
};

/// "lower", "higher", "smaller_magnitude", "neither".
std::string BetterName(Better better);

/// Which metrics a rule applies to and how they are compared. A change is no change while
/// |result - baseline| <= max(abs, rel * |baseline|).
struct ToleranceRule {
  /// A metric path pattern: dot-separated parts ("accuracy.*.rmse_mm"); "*" and "?" match
  /// within a part, "**" any number of parts (none included). A list's items are parts "0", ...
  std::string pattern;
  Better better = Better::kNeither;
  double abs = 0.0;
  double rel = 0.0;
  bool ignore = false;          ///< not compared (wall-clock fields, copies of other metrics)
  bool absent_is_zero = false;  ///< a count missing from one file is 0 there (failure tallies)
  std::string source;           ///< where the rule comes from ("built-in", "file.yaml:12")
};

/// The built-in rules: wall-clock fields ignored; accuracy (2 %), timing (10 %), counts (1 %)
/// and failure tallies with their better direction; everything else exact, without direction.
std::vector<ToleranceRule> DefaultToleranceRules();

/// `path`'s rules (YAML: `rules:` a list of {metric, better, abs, rel, ignore, absent_is_zero})
/// ahead of the built-in ones. A bad file is a ScenarioError naming the file, line and key.
std::vector<ToleranceRule> LoadToleranceRules(const std::string& path);

/// True if `path` ("accuracy.filtered.rmse_mm") matches `pattern` (ToleranceRule::pattern).
bool MetricPathMatches(const std::string& pattern, const std::string& path);

enum class Verdict {
  kIdentical,
  kWithinTolerance,
  kImproved,
  kRegressed,
  kChanged,
  kMissing,
  kNew
};

/// "identical", "within_tolerance", "improved", "regressed", "changed", "missing", "new".
std::string VerdictName(Verdict verdict);

/// One metric of the two files (a number, or a text: strings, booleans, null).
struct MetricComparison {
  std::string path;
  std::optional<double> baseline;  ///< numbers
  std::optional<double> result;
  std::string baseline_text;  ///< texts (and "" for a number)
  std::string result_text;
  double tolerance = 0.0;  ///< max(abs, rel * |baseline|)
  Better better = Better::kNeither;
  Verdict verdict = Verdict::kIdentical;
  std::string rule;  ///< the pattern that applied and where it comes from
  bool numeric() const { return baseline.has_value() || result.has_value(); }
  /// result - baseline (numbers present in both; else 0).
  double delta() const;
  /// 100 * delta / |baseline|, if the baseline is a number other than 0.
  std::optional<double> delta_pct() const;
};

struct Comparison {
  std::string baseline_name;  ///< the files as named to the user
  std::string results_name;
  std::string scenario;
  std::vector<MetricComparison> metrics;  ///< every metric compared, in path order
  int ignored = 0;                        ///< metrics a rule ignores
  std::vector<std::string> notes;         ///< what differs beyond the metrics (seed, run cut short)
  int Count(Verdict verdict) const;
  /// True if a metric regressed or went missing.
  bool regressed() const;
};

/// Compares `results` against `baseline` (both results.json objects). Results of another
/// scenario are an error (std::invalid_argument naming both); another seed is a note.
Comparison CompareResults(const nlohmann::json& baseline, const nlohmann::json& results,
                          const std::vector<ToleranceRule>& rules);

/// Reads a results.json file for comparison; a missing or malformed file is a
/// std::invalid_argument naming the file (and the byte where the JSON breaks).
nlohmann::json ReadResultsFile(const std::string& path);

/// The comparison as a table: a headline with the counts, then the regressed, missing,
/// improved and changed metrics (at most `max_rows` each; the JSON has all).
std::string ComparisonTable(const Comparison& comparison, int max_rows = 30);

/// The comparison as JSON: the counts, the notes and every metric compared.
nlohmann::json ComparisonJson(const Comparison& comparison);

/// One line per regressed or missing metric ("accuracy.filtered.rmse_mm regressed: ...").
std::vector<std::string> RegressionLines(const Comparison& comparison);

/// A metric's comparison in words ("47.93 -> 50.33 (+5.0 %), tolerance 0.959, lower is better").
std::string DescribeChange(const MetricComparison& metric);

}  // namespace trigait::harness
