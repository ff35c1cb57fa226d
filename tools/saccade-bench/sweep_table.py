#!/usr/bin/env python3
"""Markdown tables of `saccade-bench sweep --out DIR` (DIR/sweep.json), as in docs/results.md.

Usage: tools/saccade-bench/sweep_table.py DIR/sweep.json
Each cell: inliers, then Y (target) or n; "-" where the method did not run.
"""
import json
import sys


def cell(row, method):
    if method not in row:
        return "-"
    v = row[method]
    return f"{v['inliers']} {'Y' if v['target'] else 'n'}"


def main():
    d = json.load(open(sys.argv[1]))
    combos = []
    for r in d["rows"]:
        k = (r["scale"], r["gain"])
        if k not in combos:
            combos.append(k)
    for scale, gain in combos:
        print(f"\nScale {scale:g}, gain {gain:g}:\n")
        print("| yaw | fast | near miss | second look | ms | affine look alone | OpenCV default | cv::AffineFeature | found |")
        print("|---|---|---|---|---|---|---|---|---|")
        for r in d["rows"]:
            if (r["scale"], r["gain"]) != (scale, gain):
                continue
            sl = r.get("second_look")
            print(f"| {r['yaw_deg']} | {cell(r, 'fast')} | {'yes' if r['fast']['near_miss'] else 'no'} | "
                  f"{cell(r, 'second_look')} | {sl['ms']:.0f} | " if sl else
                  f"| {r['yaw_deg']} | {cell(r, 'fast')} | {'yes' if r['fast']['near_miss'] else 'no'} | - | - | ",
                  end="")
            print(f"{cell(r, 'affine_look')} | {cell(r, 'opencv_default')} | {cell(r, 'affine_feature')} | "
                  f"{'**yes**' if r['found'] else 'no'} |")
    neg = d["negatives"]
    print(f"\nNegatives: {len(neg)} frames, {d['negative_false_positives']} false positives, "
          f"{d['negative_near_misses']} near misses; highest inliers {d['negative_highest_inliers']}; "
          f"highest fast inliers with a sane outline "
          f"{d.get('negative_highest_fast_inliers_with_a_sane_outline', '?')}.")
    hist = {}
    for r in neg:
        i = r["affine_look"]["inliers"]
        hist[i] = hist.get(i, 0) + 1
    print("Affine look inliers on the negatives (inliers: frames): " +
          ", ".join(f"{k}: {hist[k]}" for k in sorted(hist)))


if __name__ == "__main__":
    main()
