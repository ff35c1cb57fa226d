#!/usr/bin/env python3
"""Markdown tables of `saccade-bench sweep --out DIR` (DIR/sweep.json), as in docs/results.md.

Usage: tools/saccade-bench/sweep_table.py DIR/sweep.json
Inliers, then Y (target) or n; "-" where the method did not run.
"""
import json
import sys


def yn(v):
    return f"{v['inliers']} {'Y' if v['target'] else 'n'}"


def main():
    d = json.load(open(sys.argv[1]))
    combos = []
    for r in d["rows"]:
        k = (r["scale"], r["gain"])
        if k not in combos:
            combos.append(k)
    by = {(r["scale"], r["gain"], r["yaw_deg"]): r for r in d["rows"]}
    yaws = sorted({r["yaw_deg"] for r in d["rows"]})
    head = "| yaw | " + " | ".join(f"scale {s:g}, gain {g:g}" for s, g in combos) + " |"
    rule = "|---" * (len(combos) + 1) + "|"

    print("Fast verifier, then its second look on a near miss (fast -> second); **bold**: found\n")
    print(head)
    print(rule)
    for y in yaws:
        cells = []
        for s, g in combos:
            r = by.get((s, g, y))
            if r is None:
                cells.append("")
                continue
            c = yn(r["fast"])
            if "second_look" in r:
                c += " -> " + yn(r["second_look"])
            cells.append(f"**{c}**" if r["found"] else c)
        print(f"| {y} | " + " | ".join(cells) + " |")

    print("\nOpenCV default / cv::AffineFeature (every 15 deg) / the affine look alone on the hint\n")
    print(head)
    print(rule)
    for y in yaws:
        cells = []
        for s, g in combos:
            r = by.get((s, g, y))
            if r is None:
                cells.append("")
                continue
            af = yn(r["affine_feature"]) if "affine_feature" in r else "-"
            cells.append(f"{yn(r['opencv_default'])} / {af} / {yn(r['affine_look'])}")
        print(f"| {y} | " + " | ".join(cells) + " |")

    neg = d["negatives"]
    print(f"\nNegatives: {len(neg)} frames, {d['negative_false_positives']} false positives, "
          f"{d['negative_near_misses']} near misses; highest inliers {json.dumps(d['negative_highest_inliers'])}; "
          f"highest fast inliers with a sane outline "
          f"{d.get('negative_highest_fast_inliers_with_a_sane_outline', '?')}.")
    for m in ("fast", "affine_look", "opencv_default"):
        hist = {}
        for r in neg:
            i = r[m]["inliers"]
            hist[i] = hist.get(i, 0) + 1
        print(f"{m} inliers on the negatives (inliers: frames): " + ", ".join(f"{k}: {hist[k]}" for k in sorted(hist)))
    fp = [f"{r['sample']} in {r['frame']} ({r['variant']}): {m} {r[m]['inliers']}"
          for r in neg for m in ("fast", "second_look", "affine_look", "opencv_default")
          if m in r and r[m]["target"]]
    print("False positives: " + ("; ".join(fp) if fp else "none"))


if __name__ == "__main__":
    main()
