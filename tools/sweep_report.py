#!/usr/bin/env python3
"""trigait's sweep report: DIR/report.html, one self-contained page (figures embedded as PNG)
with the maps of a sweep (`trigait sweep` writes it at the end), drawn by matplotlib:

- a summary: points, done, refused (with their errors);
- for every metric of the sweep: a curve over the one varied parameter, or a heatmap over the
  first two varied parameters, each cell the mean over the other parameters and the seeds (the
  points behind a cell are counted in its label when there are several);
- the best points per metric: the five lowest for a metric whose name says it is an error
  (rmse, error, std, bias), the five highest for the others (fused counts, shares in view).

Usage: tools/sweep_report.py DIR   (reads DIR/sweep.json). Exit status: 0 written, 2 bad input,
3 matplotlib missing.
"""
import html
import math
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from report import BadInput, number, plt, png, read_json, table, write_page  # noqa: E402


def lower_is_better(metric):
    return any(word in metric for word in ("rmse", "error", "std", "bias"))


def mean(values):
    values = [v for v in values if v is not None]
    return sum(values) / len(values) if values else None


def varied(points, names):
    """The parameters that take more than one value, in the sweep's order."""
    return [n for n in names if len({p["values"][n] for p in points}) > 1]


def metric_map(points, metric, names):
    """A curve or a heatmap of `metric` over the first one or two varied parameters."""
    axes = varied(points, names)[:2]
    done = [p for p in points if p["status"] == "done" and p["metrics"].get(metric) is not None]
    if not axes or not done:
        return ""
    if len(axes) == 1:
        x = axes[0]
        xs = sorted({p["values"][x] for p in done})
        ys = [mean([p["metrics"][metric] for p in done if p["values"][x] == v]) for v in xs]
        figure, axis = plt.subplots(figsize=(6, 3.5))
        axis.plot(xs, ys, "o-")
        axis.set_xlabel(x)
        axis.set_ylabel(metric)
        axis.grid(True, alpha=0.3)
        return png(figure)
    x, y = axes
    xs = sorted({p["values"][x] for p in points})
    ys = sorted({p["values"][y] for p in points})
    grid = [[mean([p["metrics"][metric] for p in done
                   if p["values"][x] == xv and p["values"][y] == yv]) for xv in xs] for yv in ys]
    figure, axis = plt.subplots(figsize=(7, 4.5))
    masked = [[math.nan if v is None else v for v in row] for row in grid]
    image = axis.imshow(masked, origin="lower", aspect="auto", cmap="viridis_r"
                        if lower_is_better(metric) else "viridis")
    axis.set_xticks(range(len(xs)))
    axis.set_xticklabels([f"{v:.4g}" for v in xs], rotation=45)
    axis.set_yticks(range(len(ys)))
    axis.set_yticklabels([f"{v:.4g}" for v in ys])
    axis.set_xlabel(x)
    axis.set_ylabel(y)
    # Each cell's value (blank where no point was done: refused or pending).
    if len(xs) * len(ys) <= 200:
        for j, row in enumerate(grid):
            for i, v in enumerate(row):
                if v is not None:
                    axis.text(i, j, f"{v:.3g}", ha="center", va="center", fontsize=7, color="k",
                              bbox={"facecolor": "white", "alpha": 0.6, "linewidth": 0, "pad": 1})
    figure.colorbar(image, ax=axis, label=metric)
    return png(figure)


def main(argv):
    if len(argv) != 2:
        print("usage: tools/sweep_report.py DIR", file=sys.stderr)
        return 2
    path = os.path.join(argv[1], "sweep.json")
    try:
        sweep = read_json(path, "points", "a sweep folder", "sweep's results")
    except BadInput as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    points = sweep["points"]
    # The sweep file's order (the points' objects are sorted by name).
    names = sweep.get("parameters") or (list(points[0]["values"].keys()) if points else [])
    metrics = sweep.get("metrics") or (list(points[0]["metrics"].keys()) if points else [])
    sections = []
    errors = [p for p in points if p["status"] == "error"]
    pending = [p for p in points if p["status"] == "pending"]
    summary = (f"{len(points)} points: {sweep.get('done', 0)} done, {len(errors)} refused or failed,"
               f" {len(pending)} not run; base {sweep.get('base')}")
    for metric in metrics:
        sections.append(f"<h2>{html.escape(metric)}</h2>")
        sections.append(metric_map(points, metric, names))
        done = [p for p in points if p["status"] == "done" and p["metrics"].get(metric) is not None]
        best = sorted(done, key=lambda p: p["metrics"][metric],
                      reverse=not lower_is_better(metric))[:5]
        rows = [[p["id"]] + [number(p["values"][n]) for n in names] + [p["seed"],
                number(p["metrics"][metric])] for p in best]
        sections.append(f"<p>Best points ({'lowest' if lower_is_better(metric) else 'highest'}"
                        " first):</p>" + table(["id"] + names + ["seed", metric], rows))
    if errors:
        sections.append("<h2>Points with an error</h2>")
        sections.append(table(["id"] + names + ["error"],
                              [[p["id"]] + [number(p["values"][n]) for n in names] + [p["error"]]
                               for p in errors]))
    write_page(argv[1], f"trigait sweep: {sweep.get('sweep')}", summary, sections)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
