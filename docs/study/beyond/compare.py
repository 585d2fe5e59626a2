#!/usr/bin/env python3
"""Side-by-side figures of the variants of docs/study/beyond/ (an interim
script until `servogp` has a comparison report): for every run's champion,
J on the learning trajectory under its preset's own (the paper's) fitness,
J at the slopes 0.05 and 0.2, J on the composite trajectories, its direction
changes D (band 0.1) on the learning trajectory, its node count and the
run's wall time, each by `servogp eval --json`; the median over the
repetitions per variant and configuration.

    python3 docs/study/beyond/compare.py [SERVOGP]   # writes compare.csv and compare.md here
"""
import csv, json, os, statistics, subprocess, sys

HERE = os.path.dirname(os.path.abspath(__file__))
SERVOGP = sys.argv[1] if len(sys.argv) > 1 else "servogp"
VARIANTS = ["default", "parsimony", "symmetry", "direction-changes", "slopes"]
CASES = [
    ("j_learning", []),
    ("j_slope_0.05", ["--set", "servo.trajectory.slope=0.05"]),
    ("j_slope_0.2", ["--set", "servo.trajectory.slope=0.2"]),
    ("j_composite_a", ["--trajectory", "composite-a"]),
    ("j_composite_b", ["--trajectory", "composite-b"]),
]


def evaluate(config, sexp, extra):
    out = subprocess.run(
        [SERVOGP, "eval", "--config", config, "--expr-file", sexp, "--json", *extra],
        check=True, capture_output=True, text=True,
    ).stdout
    return json.loads(out)


rows = []
for variant in VARIANTS:
    runs = os.path.join(HERE, variant, "runs")
    for name in sorted(os.listdir(runs)):
        run = json.load(open(os.path.join(runs, name, "run.json")))
        config = run["config"]["name"]
        sexp = os.path.join(runs, name, "best.sexp")
        row = {"variant": variant, "config": config, "run": name}
        for key, extra in CASES:
            result = evaluate(config, sexp, extra)
            row[key] = result["j"] if result["j"] is not None else float("inf")
            if key == "j_learning":
                row["direction_changes"] = result["direction_changes"]
                row["nodes"] = result["nodes"]
        row["wall_s"] = run["timing"]["wall_s"]
        rows.append(row)

fields = list(rows[0].keys())
with open(os.path.join(HERE, "compare.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=fields)
    w.writeheader()
    w.writerows(rows)

metrics = [k for k in fields if k not in ("variant", "config", "run")]
lines = []
for config in sorted({r["config"] for r in rows}):
    lines.append(f"### {config}: medians of {len([r for r in rows if r['config'] == config and r['variant'] == 'default'])} runs\n")
    lines.append("| variant | " + " | ".join(metrics) + " |")
    lines.append("|---|" + "---:|" * len(metrics))
    for variant in VARIANTS:
        sel = [r for r in rows if r["config"] == config and r["variant"] == variant]
        cells = []
        for m in metrics:
            v = statistics.median(r[m] for r in sel)
            cells.append(f"{v:.3g}" if m.startswith("j_") else (f"{v:.1f}" if m == "wall_s" else f"{v:g}"))
        lines.append(f"| {variant} | " + " | ".join(cells) + " |")
    lines.append("")
open(os.path.join(HERE, "compare.md"), "w").write("\n".join(lines))
print("\n".join(lines))
