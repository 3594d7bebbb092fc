#!/usr/bin/env python3
"""trigait's run report: RUN_DIR/report.html, one self-contained page (the figures embedded as
PNG) with the paper's figures for that run, drawn by matplotlib:

- the checks, the accuracy per method and joint (the paper's Table III) and every reference
  figure beside the run's value (Table II / the timing table), the gait parameters;
- a plan of the rig: the sensors with their fields of view, the walking line, the joints' paths;
- each joint's trajectory against the ground truth, per axis (the paper's Fig. 5);
- the error over time per method, and per-axis error histograms;
- the timing: each client's interval and time error over time, their histogram;
- each client's sync error over time.

Usage: tools/report.py RUN_DIR   (`trigait report RUN_DIR` and `trigait run --report` run it)
Reads RUN_DIR/results.json and, when the run wrote rows, trajectories.csv, timing.csv and
sync.csv (a --figures-only run's report has the tables and the plan alone).
Exit status: 0 written, 2 bad input (a missing or malformed file, named with its line), 3
matplotlib missing.
"""
import base64
import csv
import html
import io
import json
import math
import os
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
except ImportError:
    print("error: python3-matplotlib is missing (scripts/setup installs it)", file=sys.stderr)
    sys.exit(3)

# The fused methods in the order the report draws them (the paper's first).
FUSED_METHODS = ["trilateration", "least_squares", "multiview", "filtered"]
JOINTS = ["hip_left", "hip_right", "knee_left", "knee_right", "ankle_left", "ankle_right", "target"]
DPI = 90


class BadInput(Exception):
    """A file that is missing or malformed (the message names it and the line)."""


def read_csv(path, columns):
    """The rows of `path` as dicts of the named columns (numbers where they parse), or None if
    the file is absent. A header without a column, or a row of the wrong width, is BadInput."""
    if not os.path.exists(path):
        return None
    with open(path, newline="") as file:
        reader = csv.reader(file)
        header = next(reader, None)
        if header is None:
            raise BadInput(f"{path}: empty (no header)")
        missing = [c for c in columns if c not in header]
        if missing:
            raise BadInput(f"{path}:1: no column {', '.join(missing)}")
        index = {c: header.index(c) for c in columns}
        rows = []
        for line_number, row in enumerate(reader, start=2):
            if len(row) != len(header):
                raise BadInput(f"{path}:{line_number}: {len(row)} fields, the header has {len(header)}")
            entry = {}
            for column, i in index.items():
                text = row[i]
                try:
                    entry[column] = float(text) if text != "" else None
                except ValueError:
                    entry[column] = text
            rows.append(entry)
        return rows


def write_page(folder, title, summary, sections):
    """FOLDER/report.html: the page with its sections, written whole or not at all."""
    page = PAGE.format(title=html.escape(title), summary=html.escape(summary),
                       sections="\n".join(s for s in sections if s))
    out_path = os.path.join(folder, "report.html")
    with open(out_path + ".partial", "w") as file:
        file.write(page)
    os.replace(out_path + ".partial", out_path)
    print(f"report: {out_path}")


def read_json(path, key, folder_kind, file_kind):
    """A JSON object file that must have `key`; BadInput naming the file (and line) if not."""
    try:
        with open(path) as file:
            data = json.load(file)
    except FileNotFoundError:
        raise BadInput(f"{path}: missing (not {folder_kind}?)")
    except json.JSONDecodeError as e:
        raise BadInput(f"{path}:{e.lineno}: not valid JSON ({e.msg})")
    if not isinstance(data, dict) or key not in data:
        raise BadInput(f"{path}: not a trigait {file_kind} (no \"{key}\")")
    return data


def png(figure):
    """The figure as an <img> with its PNG embedded."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(figure)
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="figure">'


def table(header, rows):
    """An HTML table; cells are escaped."""
    out = ["<table><tr>" + "".join(f"<th>{html.escape(str(h))}</th>" for h in header) + "</tr>"]
    for row in rows:
        cells = []
        for c in row:
            text = str(c)
            numeric = text.lstrip("+-<=>= ").replace(".", "", 1).replace("e-", "", 1).isdigit()
            cells.append(f'<td class="{"n" if numeric else "t"}">{html.escape(text)}</td>')
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


def number(value, digits=4):
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def moving_mean(times, values, window_s):
    """The mean of `values` over the window_s before each time (times ascending)."""
    out, start, total = [], 0, 0.0
    for i, v in enumerate(values):
        total += v
        while times[i] - times[start] > window_s:
            total -= values[start]
            start += 1
        out.append(total / (i - start + 1))
    return out


def best_fused_method(results):
    accuracy = results.get("accuracy", {})
    present = [m for m in FUSED_METHODS if m in accuracy]
    return min(present, key=lambda m: accuracy[m]["rmse_mm"]) if present else None


# --- sections ---------------------------------------------------------------------------------

def checks_section(results):
    rows = []
    for check in results.get("checks", []):
        bounds = []
        if "min" in check:
            bounds.append(f">= {check['min']}")
        if "max" in check:
            bounds.append(f"<= {check['max']}")
        rows.append(["pass" if check["pass"] else "FAIL", check["name"], check["metric"],
                     number(check.get("value")), ", ".join(bounds)])
    if not rows:
        return ""
    failed = sum(1 for c in results["checks"] if not c["pass"])
    return (f"<h2>Checks ({len(rows) - failed} of {len(rows)} pass)</h2>"
            + table(["", "check", "metric", "value", "bounds"], rows))


def accuracy_section(results):
    accuracy = results.get("accuracy")
    if not accuracy:
        return ""
    # The points this run has (the joints of a walk, the board's target).
    joints = [j for j in JOINTS if any(j in f.get("per_joint", {}) for f in accuracy.values())]
    rows = []
    for method, figures in accuracy.items():
        per_joint = figures.get("per_joint", {})
        rows.append([method, number(figures["rmse_mm"]), figures["n"]]
                    + [number(per_joint[j]["rmse_mm"]) if j in per_joint else "-" for j in joints])
    return ("<h2>Accuracy against ground truth (RMSE, mm; the paper's Table III)</h2>"
            + table(["method", "all", "n"] + joints, rows))


def reference_section(results):
    reference = results.get("reference", [])
    if not reference:
        return ""
    rows = [[r["metric"], number(r.get("measured")), number(r.get("reference"))] for r in reference]
    return ("<h2>Beside the paper (Table II, the timing table)</h2>"
            + table(["metric", "this run", "the paper"], rows))


def gait_section(results):
    gait = results.get("gait")
    if not gait or "method" not in gait:
        return ""
    names = ["cadence_steps_per_min", "step_length_m", "stride_length_m", "step_width_m",
             "speed_m_s", "stance_pct", "swing_pct"]
    rows = [[n, number(gait[n].get("fused")), number(gait[n].get("truth")),
             number(gait[n].get("error")), number(gait[n].get("error_pct"))] for n in names]
    events = gait["events"]["fused"]
    return (f"<h2>Gait ({html.escape(gait['method'])} tracks against the ground truth)</h2>"
            f"<p>{events['passes']} passes, {events['turns_excluded']} turns excluded "
            f"({events['excluded_s']} s), {events['steps']} steps, {events['strides']} strides.</p>"
            + table(["parameter", "fused", "truth", "error", "error %"], rows))


def motion_section(results):
    """The walk's motion: the gait cycle cut from the clip, and a marker recording's conversion."""
    motion = results.get("motion")
    if not motion:
        return ""
    rows = [["clip", str(motion.get("clip"))],
            ["gait cycle (s)", number(motion.get("cycle_s"))],
            ["cycle start/end mismatch (deg RMS)", number(motion.get("cycle_match_deg"))],
            ["the clip's speed (m/s)", number(motion.get("clip_speed_m_s"))],
            ["the clip's step (m)", number(motion.get("clip_step_length_m"))],
            ["step on the walking line (m)", number(motion.get("path_step_length_m"))]]
    markers = motion.get("markers")
    if markers:
        sides = lambda key: f"{number(markers[key]['left'])} / {number(markers[key]['right'])}"
        rows += [["marker frames (filled samples, dropped end frames)",
                  f"{markers['frames']} ({markers['filled_samples']}, {markers['dropped_end_frames']})"],
                 ["the file's up axis", markers["up_axis"]],
                 ["treadmill belt taken out (m/s)", number(markers["belt_speed_m_s"])],
                 ["pelvis width / depth (m)",
                  f"{number(markers['pelvis_width_m'])} / {number(markers['pelvis_depth_m'])}"],
                 ["thigh length left / right (m)", sides("thigh_length_m")],
                 ["shank length left / right (m)", sides("shank_length_m")],
                 ["knees and ankles from", markers["knee_ankle_source"]["left"]],
                 ["trunk and arms from markers", "yes" if markers["trunk_from_markers"] else "no"]]
    return "<h2>Motion</h2>" + table(["", "value"], rows)


def plan_figure(results, trajectories):
    """The rig seen from above: sensors with their horizontal field of view out to 4.5 m, the
    walking line (or board) and the joints' true paths."""
    rig = results.get("rig")
    if not rig:
        return ""
    figure, axes = plt.subplots(figsize=(7, 7))
    for name, sensor in rig["sensors"].items():
        x, y, z = sensor["position_m"]
        yaw = math.radians(sensor["yaw_deg"])
        half = math.radians(sensor["horizontal_fov_deg"]) / 2
        reach = 4.5 * math.cos(math.radians(sensor["pitch_deg"]))
        wedge = [(x, y)] + [(x + reach * math.cos(yaw + a), y + reach * math.sin(yaw + a))
                            for a in [-half + k * half / 10 for k in range(21)]]
        axes.fill(*zip(*wedge), alpha=0.08)
        axes.plot(x, y, "s", markersize=9)
        axes.annotate(f"{name} ({z:.2f} m, {sensor['pitch_deg']:.0f} deg)", (x, y),
                      textcoords="offset points", xytext=(6, 6))
    if "walking_line_m" in rig:
        (x0, y0, _), (x1, y1, _) = rig["walking_line_m"]
        axes.plot([x0, x1], [y0, y1], "k-", linewidth=3, label="walking line")
    if "board_m" in rig:
        axes.plot(rig["board_m"][0], rig["board_m"][1], "k*", markersize=12, label="board")
    if trajectories:
        method = best_fused_method(results)
        for joint in ("ankle_left", "ankle_right", "hip_left"):
            rows = [r for r in trajectories if r["joint"] == joint and r["method"] == method
                    and r["truth_x_mm"] is not None]
            if rows:
                axes.plot([r["truth_x_mm"] / 1000 for r in rows],
                          [r["truth_y_mm"] / 1000 for r in rows], linewidth=0.6,
                          label=f"{joint} (truth)")
    axes.set_aspect("equal")
    axes.set_xlabel("x (m)")
    axes.set_ylabel("y (m)")
    axes.grid(True, alpha=0.3)
    axes.legend(loc="best", fontsize=8)
    axes.set_title("The rig from above: fields of view to 4.5 m")
    return "<h2>Plan of the rig</h2>" + png(figure)


def trajectory_figures(results, trajectories):
    """Each joint's x, y, z against time: the truth, the best fused method, trilateration."""
    if not trajectories:
        return ""
    best = best_fused_method(results)
    methods = [m for m in dict.fromkeys(["trilateration", best]) if m]
    out = ["<h2>Trajectories against the ground truth (the paper's Fig. 5)</h2>"]
    for joint in JOINTS:
        rows = [r for r in trajectories if r["joint"] == joint]
        if not rows:
            continue
        figure, axes = plt.subplots(3, 1, figsize=(11, 6), sharex=True)
        truth_rows = [r for r in rows if r["method"] == (best or methods[0]) and r["truth_x_mm"] is not None]
        for k, axis in enumerate("xyz"):
            for method in methods:
                picked = [r for r in rows if r["method"] == method]
                axes[k].plot([r["time_s"] for r in picked], [r[f"{axis}_mm"] / 1000 for r in picked],
                             ".", markersize=1.5, label=method)
            axes[k].plot([r["time_s"] for r in truth_rows],
                         [r[f"truth_{axis}_mm"] / 1000 for r in truth_rows], "k-", linewidth=0.8,
                         label="truth")
            axes[k].set_ylabel(f"{axis} (m)")
            axes[k].grid(True, alpha=0.3)
        axes[0].legend(loc="upper right", fontsize=8, markerscale=6)
        axes[0].set_title(joint)
        axes[2].set_xlabel("time (s)")
        out.append(png(figure))
    return "\n".join(out)


def error_figures(trajectories):
    """The 3D error over time per fused method (1 s moving mean), and per-axis histograms."""
    if not trajectories:
        return ""
    errors = {}
    for r in trajectories:
        if r["method"] in FUSED_METHODS and r["truth_x_mm"] is not None:
            errors.setdefault(r["method"], []).append(
                (r["time_s"], [r[f"{a}_mm"] - r[f"truth_{a}_mm"] for a in "xyz"]))
    if not errors:
        return ""
    out = ["<h2>Error over time and per axis</h2>"]
    figure, axes = plt.subplots(figsize=(11, 4))
    for method in FUSED_METHODS:
        if method not in errors:
            continue
        samples = sorted(errors[method])
        times = [t for t, _ in samples]
        norms = [math.sqrt(sum(e * e for e in error)) for _, error in samples]
        axes.plot(times, moving_mean(times, norms, 1.0), label=method)
    axes.set_yscale("log")
    axes.set_xlabel("time (s)")
    axes.set_ylabel("3D error, 1 s mean (mm)")
    axes.grid(True, which="both", alpha=0.3)
    axes.legend(fontsize=8)
    out.append(png(figure))

    methods = [m for m in FUSED_METHODS if m in errors]
    figure, axes = plt.subplots(len(methods), 3, figsize=(11, 2.4 * len(methods)), squeeze=False)
    for row, method in enumerate(methods):
        for k, axis in enumerate("xyz"):
            values = [error[k] for _, error in errors[method]]
            axes[row][k].hist(values, bins=60)
            axes[row][k].set_title(f"{method}: {axis} error (mm)", fontsize=9)
            axes[row][k].grid(True, alpha=0.3)
    figure.tight_layout()
    out.append(png(figure))
    return "\n".join(out)


def timing_figures(results, timing):
    """Each client's interval and time error over time, their histogram, the figures beside."""
    if not timing:
        return ""
    rows = [r for r in timing if r["interval_ms"] is not None]
    if not rows:
        return ""
    sensors = list(dict.fromkeys(r["sensor"] for r in rows))
    figure, axes = plt.subplots(2, 1, figsize=(11, 5), sharex=True)
    for sensor in sensors:
        picked = [r for r in rows if r["sensor"] == sensor]
        t = [r["receive_time_s"] for r in picked]
        axes[0].plot(t, [r["interval_ms"] for r in picked], ".", markersize=2, label=sensor)
        axes[1].plot(t, [r["error_ms"] for r in picked], ".", markersize=2, label=sensor)
    axes[0].set_ylabel("interval (ms)")
    axes[1].set_ylabel("time error (ms)")
    axes[1].set_xlabel("receive time (s)")
    for axis in axes:
        axis.grid(True, alpha=0.3)
    axes[0].legend(fontsize=8, markerscale=4)
    out = ["<h2>Timing (the paper's timing figures)</h2>", png(figure)]
    figure, axis = plt.subplots(figsize=(11, 3))
    axis.hist([[r["error_ms"] for r in rows if r["sensor"] == s] for s in sensors], bins=80,
              label=sensors, stacked=True)
    axis.set_xlabel("time error (ms)")
    axis.set_yscale("log")
    axis.legend(fontsize=8)
    axis.grid(True, alpha=0.3)
    out.append(png(figure))
    summary = results.get("timing", {})
    table_rows = [[s, f.get("frames"), number(f.get("within_1ms_pct")), number(f.get("max_error_ms"))]
                  for s, f in summary.get("per_sensor", {}).items()]
    table_rows.append(["all", summary.get("frames"), number(summary.get("within_1ms_pct")),
                       number(summary.get("max_error_ms"))])
    out.append(table(["client", "frames", "within 1 ms (%)", "max error (ms)"], table_rows))
    return "\n".join(out)


def sync_figure(sync):
    if not sync:
        return ""
    figure, axis = plt.subplots(figsize=(11, 3.5))
    for sensor in dict.fromkeys(r["sensor"] for r in sync):
        picked = [r for r in sync if r["sensor"] == sensor]
        axis.plot([r["true_time_s"] for r in picked], [r["sync_error_ms"] for r in picked],
                  linewidth=0.7, label=sensor)
    axis.set_xlabel("true time (s)")
    axis.set_ylabel("sync error (ms)")
    axis.grid(True, alpha=0.3)
    axis.legend(fontsize=8)
    return "<h2>Clock synchronization</h2>" + png(figure)


PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; max-width: 1100px; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }}
td, th {{ border: 1px solid #ccc; padding: 0.2em 0.6em; text-align: left; }}
td.n {{ text-align: right; }}
th {{ background: #f0f0f0; }}
img {{ max-width: 100%; display: block; margin: 0.5em 0; }}
</style></head>
<body>
<h1>{title}</h1>
<p>{summary}</p>
{sections}
<script>
// For headless checks: how many of the page's images loaded.
window.addEventListener("load", function () {{
  var images = document.images, loaded = 0;
  for (var i = 0; i < images.length; i++) {{
    if (images[i].complete && images[i].naturalWidth > 0) loaded++;
  }}
  document.body.setAttribute("data-images", images.length);
  document.body.setAttribute("data-images-loaded", loaded);
}});
</script>
</body></html>
"""


def main(argv):
    if len(argv) != 2:
        print("usage: tools/report.py RUN_DIR", file=sys.stderr)
        return 2
    run_dir = argv[1]
    results_path = os.path.join(run_dir, "results.json")
    try:
        if not os.path.isdir(run_dir):
            raise BadInput(f"{run_dir}: no such run folder")
        results = read_json(results_path, "scenario", "a trigait run folder", "results file")
        trajectories = read_csv(os.path.join(run_dir, "trajectories.csv"),
                                ["time_s", "joint", "method", "x_mm", "y_mm", "z_mm",
                                 "truth_x_mm", "truth_y_mm", "truth_z_mm"])
        timing = read_csv(os.path.join(run_dir, "timing.csv"),
                          ["sensor", "interval_ms", "error_ms", "receive_time_s"])
        sync = read_csv(os.path.join(run_dir, "sync.csv"), ["true_time_s", "sensor", "sync_error_ms"])
    except BadInput as e:
        print(f"error: {e}", file=sys.stderr)
        return 2

    title = f"trigait run: {results['scenario']} (seed {results.get('seed')})"
    summary = (f"{results.get('simulated_s')} s simulated"
               + (" (interrupted)" if results.get("interrupted") else "")
               + ("" if trajectories is not None else
                  "; no rows (a --figures-only run): tables and the plan only"))
    sections = [checks_section(results), accuracy_section(results), gait_section(results),
                reference_section(results), motion_section(results),
                plan_figure(results, trajectories),
                trajectory_figures(results, trajectories), error_figures(trajectories),
                timing_figures(results, timing), sync_figure(sync)]
    write_page(run_dir, title, summary, sections)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
