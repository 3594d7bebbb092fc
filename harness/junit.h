#pragma once
// JUnit XML, the test report format CI systems read (GitLab's test reports, GitHub actions'
// test reporters, Jenkins' junit step): a run's checks and a comparison's metrics as test
// cases, a failure carrying the measured value and the limit. The structure follows the schema
// those tools accept (testsuites > testsuite > testcase > failure | skipped | system-out); the
// tests validate it against tests/data/junit.xsd.
#include <optional>
#include <string>
#include <vector>

#include "harness/checks.h"
#include "harness/compare.h"

namespace trigait::harness {

struct JUnitCase {
  std::string name;
  std::string classname;
  std::optional<std::string> failure;  ///< the failure's message (none: the case passed)
  std::string failure_type;            ///< e.g. "check_failed", "regression"
  std::string details;                 ///< the failure's text, or the passing case's output
};

struct JUnitSuite {
  std::string name;
  double time_s = 0.0;
  std::vector<JUnitCase> cases;
};

/// A run's checks as test cases of the suite "<scenario>.checks".
JUnitSuite ChecksSuite(const std::string& scenario, const std::vector<CheckOutcome>& outcomes);

/// A comparison's metrics as test cases of the suite "<scenario>.baseline": a regressed or
/// missing metric fails; every other passes, its change in the output.
JUnitSuite ComparisonSuite(const Comparison& comparison);

/// The XML document of `suites` (named `name` at the top, dated `timestamp`, ISO 8601).
std::string JUnitXml(const std::string& name, const std::vector<JUnitSuite>& suites,
                     const std::string& timestamp);

/// Now, UTC, as JUnit's timestamp ("2026-12-23T21:04:05").
std::string JUnitTimestampNow();

}  // namespace trigait::harness
