"""The room study's table and figure, from bench/room_study.sh's CSV (mean over seeds).

Usage: room_plot.py ROOM.csv ROOM.md ROOM.png
"""
import csv
import sys
from collections import OrderedDict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

rows = list(csv.DictReader(open(sys.argv[1])))
groups = OrderedDict()
for r in rows:
    group, value = r["label"].split("=", 1)
    groups.setdefault(group, OrderedDict()).setdefault(value, []).append(r)

columns = [("reflex_x_pct", "reflex X"), ("reflex_z_pct", "reflex Z"), ("oracle_x_pct", "oracle X"),
           ("oracle_z_pct", "oracle Z"), ("onset_x_pct", "onset oracle X"), ("onset_z_pct", "onset oracle Z")]


def mean(rs, key):
    return sum(float(r[key]) for r in rs) / len(rs)


with open(sys.argv[2], "w") as md:
    md.write("| varied | value | " + " | ".join(name for _, name in columns) + " | certified |\n")
    md.write("|---|---|" + "---|" * len(columns) + "---|\n")
    for group, values in groups.items():
        for value, rs in values.items():
            cert = all(r["reflex_certified"] == "1" and r["oracle_certified"] == "1" for r in rs)
            cells = " | ".join(f"{mean(rs, key):.1f} %" for key, _ in columns)
            md.write(f"| {group} | {value} | {cells} | {'yes' if cert else 'NO'} |\n")

varied = [g for g in groups if g != "default"]
fig, axes = plt.subplots(2, (len(varied) + 1) // 2, figsize=(4 * ((len(varied) + 1) // 2), 7), squeeze=False)
for ax, group in zip(axes.flat, varied):
    values = list(groups[group].keys())
    xs = range(len(values))
    for key, name in columns:
        style = "-" if "reflex" in key else ("--" if "oracle_" in key else ":")
        color = "tab:blue" if key.endswith("x_pct") else "tab:orange"
        marker = "o" if "reflex" in key else ("s" if "oracle_" in key else "^")
        ax.plot(xs, [mean(groups[group][v], key) for v in values], style, color=color, marker=marker, label=name)
    ax.set_xticks(list(xs))
    ax.set_xticklabels(values, rotation=20)
    ax.set_title(group)
    ax.set_ylim(-40, 80)
    ax.grid(alpha=0.3)
    ax.axhline(40, color="grey", lw=0.8)
for ax in list(axes.flat)[len(varied):]:
    ax.axis("off")
axes.flat[0].set_ylabel("RMS force removed (%)")
axes.flat[0].legend(fontsize=7, loc="upper left")
fig.suptitle("Room on X and Z around the default scenario (reflex: solid; oracle: dashed; onset oracle: dotted)")
fig.tight_layout()
fig.savefig(sys.argv[3], dpi=90)
