#!/usr/bin/env python3
"""The table of a refinement sweep (tools/validation_sweep.sh): per setting, from OUT/LABEL.csv
(`meshret eval --csv`), each metric's mean over the triples divided by Copy's mean on the same
triples; then per target character the same ratios, their mean over the targets (each body
counts once) and the worst target's.

    sweep_table.py OUT_DIR LABEL [LABEL ...]
"""
import csv
import os
import sys
from collections import defaultdict

METRICS = ["contact", "contact_2r", "penetration", "foot_skating"]


def ratios(rows, method):
    """Per target and overall: metric mean of `method` over Copy's, and the mean shift."""
    sums = defaultdict(lambda: defaultdict(float))
    counts = defaultdict(lambda: defaultdict(int))
    for r in rows:
        for key in (r["target"], "all"):
            for m in METRICS + ["shift_local"]:
                sums[(key, r["method"])][m] += float(r[m])
                counts[(key, r["method"])][m] += 1
    out = {}
    for (key, m_name) in list(sums):
        if m_name != method:
            continue
        copy = sums[(key, "Copy")]
        entry = {}
        for m in METRICS:
            entry[m] = sums[(key, method)][m] / copy[m] if copy[m] > 0 else float("nan")
        entry["shift_local"] = sums[(key, method)]["shift_local"] / counts[(key, method)]["shift_local"]
        out[key] = entry
    return out


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out_dir, labels = sys.argv[1], sys.argv[2:]
    print("| setting | contact | contact 2R | pen | skate | shift | per target: contact | pen | worst contact (target) "
          "| worst pen (target) |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | --- | --- |")
    for label in labels:
        path = os.path.join(out_dir, label + ".csv")
        if not os.path.exists(path):
            print(f"| {label} | (not run) | | | | | | |")
            continue
        with open(path) as f:
            rows = [r for r in csv.DictReader(f) if r["method"] in ("Copy", "Copy+refine")]
        r = ratios(rows, "Copy+refine")
        if "all" not in r:
            print(f"| {label} | (no Copy+refine rows) | | | | | | |")
            continue
        per_target = {k: v for k, v in r.items() if k != "all"}
        worst_c = max(per_target.items(), key=lambda kv: kv[1]["contact"])
        worst_p = max(per_target.items(), key=lambda kv: kv[1]["penetration"])
        a = r["all"]
        # The mean over targets of each target's ratio: every body counts once, whatever its Copy's size.
        mean_c = sum(v["contact"] for v in per_target.values()) / len(per_target)
        mean_p = sum(v["penetration"] for v in per_target.values()) / len(per_target)
        print(f"| {label} | {a['contact']:.2f}x | {a['contact_2r']:.2f}x | {a['penetration']:.2f}x | "
              f"{a['foot_skating']:.2f}x | {a['shift_local']:.5f} | {mean_c:.2f}x | {mean_p:.2f}x | "
              f"{worst_c[1]['contact']:.2f}x ({worst_c[0]}) | {worst_p[1]['penetration']:.2f}x ({worst_p[0]}) |")


if __name__ == "__main__":
    main()
