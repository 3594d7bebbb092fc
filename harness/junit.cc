#include "harness/junit.h"

#include <cstdio>
#include <ctime>
#include <sstream>

#include "core/config_check.h"

namespace trigait::harness {
namespace {

// Text for an XML attribute or element: the five special characters escaped, and characters
// XML 1.0 cannot carry (control characters other than tab, newline, return) replaced by '?'.
std::string Escaped(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') {
          out += '?';
        } else {
          out += c;
        }
    }
  }
  return out;
}

int Failures(const JUnitSuite& suite) {
  int failures = 0;
  for (const JUnitCase& c : suite.cases) failures += c.failure ? 1 : 0;
  return failures;
}

}  // namespace

JUnitSuite ChecksSuite(const std::string& scenario, const std::vector<CheckOutcome>& outcomes) {
  JUnitSuite suite;
  suite.name = scenario + ".checks";
  for (const CheckOutcome& outcome : outcomes) {
    JUnitCase test;
    test.name = outcome.check.name;
    test.classname = suite.name;
    // The bounds as the scenario states them.
    std::string bounds;
    if (outcome.check.min > -1e300) bounds += "min " + core::FormatNumber(outcome.check.min);
    if (outcome.check.max < 1e300) {
      bounds += (bounds.empty() ? "" : ", ") + std::string("max ") +
                core::FormatNumber(outcome.check.max);
    }
    const std::string measured =
        outcome.found ? outcome.check.metric + " = " + core::FormatNumber(outcome.value)
                      : outcome.check.metric + " was not measured by this run";
    if (!outcome.pass) {
      test.failure = measured + " (" + bounds + ")";
      test.failure_type = "check_failed";
      test.details = "check '" + outcome.check.name + "' (scenario line " +
                     std::to_string(outcome.check.line) + "): " + measured + "; needs " + bounds;
    } else {
      test.details = measured + " (" + bounds + ")";
    }
    suite.cases.push_back(std::move(test));
  }
  return suite;
}

JUnitSuite ComparisonSuite(const Comparison& comparison) {
  JUnitSuite suite;
  suite.name = comparison.scenario + ".baseline";
  for (const MetricComparison& metric : comparison.metrics) {
    JUnitCase test;
    test.name = metric.path;
    // Grouped by the metric's first part (accuracy, timing, ...), as CI views list classes.
    test.classname = suite.name + "." + metric.path.substr(0, metric.path.find('.'));
    const std::string change = VerdictName(metric.verdict) + ": " + DescribeChange(metric);
    if (metric.verdict == Verdict::kRegressed || metric.verdict == Verdict::kMissing) {
      test.failure = change;
      test.failure_type = metric.verdict == Verdict::kRegressed ? "regression" : "missing";
      test.details =
          change + " (rule " + metric.rule + "; baseline " + comparison.baseline_name + ")";
    } else {
      test.details = change;
    }
    suite.cases.push_back(std::move(test));
  }
  return suite;
}

std::string JUnitXml(const std::string& name, const std::vector<JUnitSuite>& suites,
                     const std::string& timestamp) {
  int tests = 0;
  int failures = 0;
  double time_s = 0.0;
  for (const JUnitSuite& suite : suites) {
    tests += static_cast<int>(suite.cases.size());
    failures += Failures(suite);
    time_s += suite.time_s;
  }
  const auto seconds = [](double s) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3f", s);
    return std::string(text);
  };
  std::ostringstream xml;
  xml << "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
  xml << "<testsuites name=\"" << Escaped(name) << "\" tests=\"" << tests << "\" failures=\""
      << failures << "\" errors=\"0\" time=\"" << seconds(time_s) << "\">\n";
  for (std::size_t i = 0; i < suites.size(); ++i) {
    const JUnitSuite& suite = suites[i];
    xml << "  <testsuite name=\"" << Escaped(suite.name) << "\" id=\"" << i << "\" tests=\""
        << suite.cases.size() << "\" failures=\"" << Failures(suite)
        << "\" errors=\"0\" skipped=\"0\" time=\"" << seconds(suite.time_s) << "\" timestamp=\""
        << Escaped(timestamp) << "\">\n";
    for (const JUnitCase& test : suite.cases) {
      xml << "    <testcase name=\"" << Escaped(test.name) << "\" classname=\""
          << Escaped(test.classname) << "\" time=\"0.000\">\n";
      if (test.failure) {
        xml << "      <failure message=\"" << Escaped(*test.failure) << "\" type=\""
            << Escaped(test.failure_type) << "\">" << Escaped(test.details) << "</failure>\n";
      } else if (!test.details.empty()) {
        xml << "      <system-out>" << Escaped(test.details) << "</system-out>\n";
      }
      xml << "    </testcase>\n";
    }
    xml << "  </testsuite>\n";
  }
  xml << "</testsuites>\n";
  return xml.str();
}

std::string JUnitTimestampNow() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%S", &utc);
  return text;
}

}  // namespace trigait::harness
