#!/usr/bin/env python3
"""Writes tests/reference/convergence.json from the outputs of a run of tests/convergence.rs.

    cargo test --release --test convergence      # runs keep their outputs in target/tmp/rmt-tests/
    python3 scripts/mms_reference.py             # measured orders and finest errors -> reference
    python3 scripts/mms_reference.py space_tree  # only the named studies (the others are kept)

Each study's order is log2(e_k / e_{k+1}) of its two finest runs (each halves h or dt), and its
error is the finest run's. Review the diff before committing: the references must stay within
the tolerance of the theoretical orders (the test checks that as well).
"""
import json
import math
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUNS = os.path.join(ROOT, "target", "tmp", "rmt-tests")
OUT = os.path.join(ROOT, "tests", "reference", "convergence.json")
STUDIES = {
    "space_pointwise": ("mms-space-pointwise", ["phi", "v", "xi"]),
    "space_field": ("mms-space-field", ["phi", "v", "xi", "rho"]),
    "time_bdf2": ("mms-time-bdf2", ["phi", "v", "xi"]),
    "space_tree": ("mms-space-tree", ["phi", "v", "xi"]),
}


def main():
    only = sys.argv[1:]
    unknown = [s for s in only if s not in STUDIES]
    if unknown:
        sys.exit("unknown studies %s; known: %s" % (unknown, list(STUDIES)))
    old = json.load(open(OUT)) if only and os.path.exists(OUT) else {}
    ref = {
        "note": "Observed orders (finest pair) and finest errors of tests/convergence.rs, measured "
                "with scripts/mms_reference.py from its outputs; tolerance: allowed |order - reference|; "
                "error_rtol: allowed relative deviation of the finest error.",
        "tolerance": 0.2,
        "error_rtol": 0.05,
    }
    for study, (name, fields) in STUDIES.items():
        if only and study not in only:
            if study in old:
                ref[study] = old[study]
            continue
        ms = [json.load(open(os.path.join(RUNS, "%s-%d" % (name, i), "out", "summary.json")))["mms"] for i in range(3)]
        ref[study] = {}
        for f in fields:
            ref[study][f] = {}
            for n in ["l2", "h1"]:
                e = [m[f][n] for m in ms]
                ref[study][f][n] = {"order": round(math.log2(e[1] / e[2]), 3), "error": float("%.4e" % e[2])}
    os.makedirs(os.path.dirname(OUT), exist_ok=True)
    with open(OUT, "w") as fh:
        json.dump(ref, fh, indent=2)
        fh.write("\n")
    print("wrote", OUT)


if __name__ == "__main__":
    main()
