#pragma once
// `trigait report RUN_DIR`: the run's report, RUN_DIR/report.html, drawn by tools/report.py
// (matplotlib; DESIGN.md: a report's plotting is a script under tools/ that the harness runs).
#include <string>

namespace trigait::harness {

/// What making a report came to: the script's exit status (0 written, 2 bad input, 3
/// matplotlib missing; -1 it could not be started) and, if it failed, why.
struct ReportOutcome {
  int exit_status = -1;
  std::string error;
  bool ok() const { return exit_status == 0; }
};

/// Runs the report script on `run_dir` and waits for it. The script is
/// $TRIGAIT_TOOLS_DIR/<script> (report.py for a run, sweep_report.py for a sweep) (default: the
/// source tree's tools/ the binary was built from); the interpreter $TRIGAIT_PYTHON, else Debian's
/// /usr/bin/python3 (where python3-matplotlib is), else python3 on the PATH. Its messages go to
/// this process's stdout and stderr.
ReportOutcome MakeReport(const std::string& run_dir, const std::string& script = "report.py");

}  // namespace trigait::harness
