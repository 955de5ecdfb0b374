#!/usr/bin/python3
"""The figures of a sweep (docs/sweeps.md), drawn by `robian sweep collect DIR` into DIR/figures/:

- heatmap_<mode>.png: per error mode, the mean RMS force reduction in the steering stage over
  eta x W_T (mean over every other axis: the seeds, and whatever else the grid varies), X, Y, Z;
- learning_curves.png: per setting (every axis but the seed), the median RMS force of the learning
  stage's windows over the seeds, with their range, X, Y, Z.

Reads DIR/results.csv and DIR/sweep.json, and each point's report.json for its learning curve.
Only the standard library and matplotlib (Debian's python3-matplotlib)."""
import csv
import json
import math
import os
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

AXES = ("x", "y", "z")
MAX_CURVES = 10


def number(text):
    try:
        v = float(text)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def heatmaps(rows, out):
    modes = sorted({c[: -len("_reduction_x")] for c in rows[0] if c.endswith("_reduction_x")} - {"learned", "reflex", "oracle"})
    drawn = []
    for mode in modes:
        cells = {}
        for r in rows:
            eta, window = number(r["eta"]), number(r["window"])
            if eta is None or window is None:
                continue
            for a in AXES:
                v = number(r.get(f"{mode}_reduction_{a}"))
                if v is not None:
                    cells.setdefault((a, eta, window), []).append(v)
        if not cells:
            continue
        etas = sorted({k[1] for k in cells})
        windows = sorted({k[2] for k in cells})
        fig, plots = plt.subplots(1, 3, figsize=(4.2 * 3, 0.6 * len(windows) + 2.6), squeeze=False)
        for col, a in enumerate(AXES):
            ax = plots[0][col]
            grid = [[statistics.fmean(cells[(a, e, w)]) if (a, e, w) in cells else math.nan for e in etas] for w in windows]
            finite = [v for row in grid for v in row if not math.isnan(v)]
            span = max([abs(v) for v in finite] + [1.0])
            image = ax.imshow(grid, cmap="RdBu", vmin=-span, vmax=span, aspect="auto", origin="lower")
            ax.set_xticks(range(len(etas)), [f"{e:g}" for e in etas], rotation=45)
            ax.set_yticks(range(len(windows)), [f"{w:g}" for w in windows])
            ax.set_xlabel("eta")
            ax.set_ylabel("W_T (stored states)")
            ax.set_title(f"{a.upper()}: mean reduction, %")
            for i, row in enumerate(grid):
                for j, v in enumerate(row):
                    if not math.isnan(v):
                        ax.text(j, i, f"{v:.1f}", ha="center", va="center", fontsize=8)
            fig.colorbar(image, ax=ax, shrink=0.8)
        fig.suptitle(f"RMS force removed against no control, steering stage, error mode {mode}")
        fig.tight_layout()
        name = f"heatmap_{mode}.png"
        fig.savefig(os.path.join(out, name), dpi=110)
        plt.close(fig)
        drawn.append(name)
    return drawn


def learning_curves(sweep_dir, record, rows, out):
    status = {r["point"]: r["status"] for r in rows}
    names = [a["name"] for a in record["axes"] if a["name"] != "seed" and len(a["values"]) > 1]
    groups = {}
    for p in record["points"]:
        if status.get(p["id"]) != "ok":
            continue
        with open(os.path.join(sweep_dir, "runs", p["id"], "report.json")) as f:
            report = json.load(f)
        mode = report["settings"]["error_mode"]
        curve = report["modes"][mode]["learning_curve"]
        key = ", ".join(f"{n} {p['settings'][n]}" for n in names) or "all points"
        groups.setdefault(key, []).append(curve)
    if not groups:
        return []
    fig, plots = plt.subplots(1, 3, figsize=(13, 4), squeeze=False)
    shown = list(groups)[:MAX_CURVES]
    for col, a in enumerate(AXES):
        ax = plots[0][col]
        for key in shown:
            curves = groups[key]
            n = min(len(c["t_s"]) for c in curves)
            if n == 0:
                continue
            t = curves[0]["t_s"][:n]
            values = [[c["rms_force_N"][a][i] for c in curves] for i in range(n)]
            line = ax.plot(t, [statistics.median(v) for v in values], label=f"{key} ({len(curves)})")[0]
            if len(curves) > 1:
                ax.fill_between(t, [min(v) for v in values], [max(v) for v in values], alpha=0.2, color=line.get_color())
        ax.set_xlabel("time in the learning stage, s")
        ax.set_ylabel(f"RMS force {a.upper()} per window, N")
        ax.grid(alpha=0.3)
    more = f" (first {MAX_CURVES} of {len(groups)} settings)" if len(groups) > MAX_CURVES else ""
    fig.suptitle(f"Learning curves: median over seeds, shaded min to max{more}")
    plots[0][0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(os.path.join(out, "learning_curves.png"), dpi=110)
    plt.close(fig)
    return ["learning_curves.png"]


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: sweep_figures.py SWEEP_DIR")
    sweep_dir = sys.argv[1]
    with open(os.path.join(sweep_dir, "results.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    with open(os.path.join(sweep_dir, "sweep.json")) as f:
        record = json.load(f)
    out = os.path.join(sweep_dir, "figures")
    os.makedirs(out, exist_ok=True)
    ok = [r for r in rows if r["status"] == "ok"]
    if not ok:
        print("no point has a result yet: no figures")
        return
    drawn = heatmaps(ok, out) + learning_curves(sweep_dir, record, rows, out)
    print("drew " + ", ".join(drawn))


if __name__ == "__main__":
    main()
