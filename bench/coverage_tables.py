#!/usr/bin/python3
# SPDX-License-Identifier: MIT
"""docs/results.md's "Calibrated covariances" tables from `csipos experiment` runs: per run, every
method with a covariance - its raw coverage, its calibrated Gaussian's and its calibrated
ellipses' at 50 / 90 / 95 %, the largest miss of the calibrated ellipses in points - and, for the
rows whose positions weigh the covariances, the errors with raw and calibrated covariances in.

  coverage_tables.py DIR [DIR ...]     (each DIR holds a results.json)"""
import json
import sys


def shares(c):
    return "-" if c is None else " / ".join(f"{100 * x:.1f}" for x in c["covered"])


def miss(c):
    return max(abs(x - p) for x, p in zip(c["covered"], c["nominal"])) * 100


def main():
    for d in sys.argv[1:]:
        r = json.load(open(f"{d}/results.json"))
        print(f"\n### {r['scenario']} ({r['n_train']:,} training rows, {r['n_held_back']:,} of them held back; "
              f"{r['n_test']:,} test rows)\n")
        print("| method | raw | calibrated Gaussian | calibrated ellipses | largest miss [points] |")
        print("|---|---:|---:|---:|---:|")
        for m in r["methods"]:
            if m["coverage"] is None:
                continue
            k = m["calibration"]
            print(f"| {m['name']}{' *' if m['extra'] else ''} | {shares(k['raw_coverage'])} | {shares(k['gaussian_coverage'] or m['coverage'])} "
                  f"| {shares(m['coverage'])} | {miss(m['coverage']):.1f} |")
        moved = [m for m in r["methods"] if m["calibration"].get("raw_input_mean_m") is not None]
        if moved:
            print("\n| method | raw covariances in: mean [cm] | calibrated: mean [cm] | difference [cm] |")
            print("|---|---:|---:|---:|")
            for m in moved:
                k = m["calibration"]
                print(f"| {m['name']}{' *' if m['extra'] else ''} | {100 * k['raw_input_mean_m']:.2f} | {100 * m['mean_m']:.2f} "
                      f"| {100 * (m['mean_m'] - k['raw_input_mean_m']):+.2f} ± {100 * k['difference_se_m']:.2f} |")


if __name__ == "__main__":
    main()
