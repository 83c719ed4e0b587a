#!/usr/bin/env python3
"""One line per finished run: wall time, steps, Newton iterations per step, mass drift, J range.

Usage: scripts/scene_report.py OUT_DIR [OUT_DIR ...]   (the --out directories of runs)
Reads only diagnostics.csv and summary.json (standard library only).
"""
import csv
import json
import sys
from pathlib import Path


def report(out: Path) -> str:
    summary = json.loads((out / "summary.json").read_text())
    rows = list(csv.DictReader((out / "diagnostics.csv").open()))
    steps = len(rows) - 1
    newton = sum(int(float(r["snes_its"])) for r in rows[1:])
    col = lambda name: [float(r[name]) for r in rows if r.get(name) not in (None, "")]
    parts = [
        f"{summary['case']['name']}:",
        f"complete={summary['complete']}",
        f"ranks={summary['ranks']}",
        f"cells={summary['cells']}",
        f"wall={summary['timings']['total_s']:.1f}s",
        f"steps={steps}",
        f"rejected={summary.get('rejected_steps')}",
        f"newton/step={newton / max(steps, 1):.2f}",
    ]
    if "mass_drift" in rows[0]:
        parts += [
            f"max mass_drift={max(col('mass_drift')):.2e}",
            f"J=[{min(col('J_min')):.4f}, {max(col('J_max')):.4f}]",
            f"max J_dev={max(col('J_dev_max')):.2e}",
        ]
    parts.append(f"phi=[{min(col('phi_min')):.3f}, {max(col('phi_max')):.3f}]")
    return " ".join(parts)


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    for d in sys.argv[1:]:
        try:
            print(report(Path(d)))
        except (OSError, KeyError, ValueError) as e:
            print(f"{d}: cannot read ({e})", file=sys.stderr)
            sys.exit(1)
