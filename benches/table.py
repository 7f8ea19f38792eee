#!/usr/bin/env python3
"""Markdown table of the `kernels` criterion bench: ns per element for each kernel and N.

Reads target/criterion/<group>/<variant>/<N>/new/{benchmark,estimates}.json (criterion's
own output; the point estimate is in ns per iteration, one iteration is one batch of N
elements) and prints, per kernel and N: the dispatched handle (deterministic and fast), the
SSE2 backend forced, the reference path, glam, ultraviolet's x8 types and the copy floor, in
ns per element; the ratios glam/dispatched, glam/sse2 and dispatched/copy floor; and issue 3's
target ("Speed to reach": N = 4096 unless said, dispatched backend, deterministic mode unless
said; the glam figures in brackets are the issue's).

    python3 benches/table.py                 # every kernel and N found
    python3 benches/table.py --n 4096        # one size
    python3 benches/table.py --stat mean     # mean instead of median
    python3 benches/table.py --backends      # also every forced backend's column
    python3 benches/table.py --dir A --dir B --dir C   # median of three saved runs

Standard library only.
"""

import argparse
import json
import os
import statistics
import sys
import time

# Issue 3, "Speed to reach": (group or group prefix, N) -> (deterministic target in ns per
# element, fast-mode target or None, the glam figure or None).
TARGETS = {
    ("quat_mul", 4096): (0.50, None, 1.7),
    ("quat_mul", 1024): (0.33, None, None),
    ("rotate_vec3", 4096): (0.40, None, 3.0),
    ("quat_normalize", 4096): (0.45, 0.40, 1.7),
    ("quat_to_mat3", 4096): (0.55, None, 3.5),
    ("mat3_to_quat", 4096): (0.80, None, 10.0),
    ("euler_to_quat_", 4096): (1.2, None, 19.0),
    ("quat_to_euler_", 4096): (3.0, None, 81.0),
    ("axis_angle_to_quat", 4096): (0.60, None, 6.4),
    ("quat_slerp", 4096): (1.5, None, 15.0),
    ("quat_slerp_fast", 4096): (0.65, None, None),
    ("quat_nlerp", 4096): (0.55, None, 2.4),
    ("trs_to_affine", 4096): (0.95, None, 4.0),
}

# The bench's order; groups not listed follow alphabetically.
ORDER = [
    "quat_mul", "quat_conjugate", "quat_inverse", "quat_normalize", "quat_dot", "quat_length",
    "rotate_vec3", "inverse_rotate_vec3", "quat_to_mat3", "quat_to_affine", "mat3_to_quat",
    "axis_angle_to_quat", "quat_to_axis_angle", "rotvec_to_quat", "quat_to_rotvec",
    "euler_to_quat_XYZ", "euler_to_quat_zyx", "euler_to_quat_ZYZ",
    "quat_to_euler_XYZ", "quat_to_euler_zyx", "quat_to_euler_ZYZ",
    "euler_to_mat3_XYZ", "euler_to_mat3_zyx", "mat3_to_euler_XYZ", "mat3_to_euler_zyx",
    "rotation_x", "rotation_y", "rotation_z", "orthonormalize", "trs_to_affine",
    "transform_points", "transform_directions", "transform_points_mat4",
    "transform_directions_mat4", "transform_points_2d", "transform_directions_2d",
    "quat_lerp", "quat_nlerp", "quat_slerp", "quat_slerp_fast",
]

COLUMNS = [
    ("dispatched", "dispatched"),
    ("dispatched-fast", "dispatched fast"),
    ("sse2", "sse2"),
    ("reference", "reference"),
    ("glam", "glam"),
    ("ultraviolet-x8", "ultraviolet x8"),
    ("copy-floor", "copy floor"),
]
BACKENDS = [("scalar", "scalar"), ("avx2", "avx2"), ("avx512", "avx512"), ("neon", "neon")]

# At N = 65536 the issue asks every memory-bound kernel to be within this factor of the floor.
FLOOR_FACTOR_65536 = 1.15


def target_for(group, n):
    """The issue's target for a group at N, matching exact names first, then prefixes."""
    if (group, n) in TARGETS:
        return TARGETS[(group, n)]
    for (key, tn), t in TARGETS.items():
        if key.endswith("_") and group.startswith(key) and tn == n:
            return t
    return None


def load(root, stat):
    """({group: {n: {variant: ns per element}}}, {(group, n): [result file times]}) from
    criterion's output under root."""
    data, times = {}, {}
    for dirpath, _dirs, files in os.walk(root):
        if os.path.basename(dirpath) != "new" or "benchmark.json" not in files:
            continue
        try:
            with open(os.path.join(dirpath, "benchmark.json")) as f:
                bench = json.load(f)
            with open(os.path.join(dirpath, "estimates.json")) as f:
                est = json.load(f)
        except (OSError, ValueError) as e:
            print(f"skipping {dirpath}: {e}", file=sys.stderr)
            continue
        elements = (bench.get("throughput") or {}).get("Elements")
        value = bench.get("value_str")
        if not elements or value is None or stat not in est:
            continue
        try:
            n = int(value)
        except ValueError:
            continue
        ns = est[stat]["point_estimate"] / elements
        times.setdefault((bench["group_id"], n), []).append(
            os.path.getmtime(os.path.join(dirpath, "estimates.json")))
        data.setdefault(bench["group_id"], {}).setdefault(n, {})[bench["function_id"]] = ns
    return data, times


def median_of_runs(runs):
    """The cell-wise median of several `load` results (a cell missing from a run is left out
    of its median)."""
    out = {}
    for data in runs:
        for g, sizes in data.items():
            for n, row in sizes.items():
                for v, ns in row.items():
                    out.setdefault(g, {}).setdefault(n, {}).setdefault(v, []).append(ns)
    for sizes in out.values():
        for row in sizes.values():
            for v, xs in row.items():
                row[v] = statistics.median(xs)
    return out


def fmt(x):
    if x is None:
        return ""
    if x >= 100:
        return f"{x:.0f}"
    if x >= 10:
        return f"{x:.1f}"
    return f"{x:.2f}" if x >= 0.1 else f"{x:.3f}"


def ratio(a, b):
    return f"{a / b:.1f}×" if a is not None and b else ""


def target_cell(group, n, row):
    """The target text and whether the measurement meets it."""
    t = target_for(group, n)
    notes = []
    if t is not None:
        det, fast, glam = t
        disp = row.get("dispatched")
        ok = disp is not None and disp <= det
        text = f"≤ {det:.2f}" + (" ✓" if ok else " ✗" if disp is not None else "")
        if fast is not None:
            f = row.get("dispatched-fast")
            okf = f is not None and f <= fast
            text += f"; fast ≤ {fast:.2f}" + (" ✓" if okf else " ✗" if f is not None else "")
        if glam is not None:
            text += f" (glam {glam:g})"
        notes.append(text)
    if n == 65536 and row.get("dispatched") and row.get("copy-floor"):
        r = row["dispatched"] / row["copy-floor"]
        notes.append(f"≤ {FLOOR_FACTOR_65536}× floor " + ("✓" if r <= FLOOR_FACTOR_65536 else "✗"))
    sse2, glam = row.get("sse2"), row.get("glam")
    if sse2 and glam and glam / sse2 < 2.0:
        notes.append("sse2 < 2× glam")
    return "; ".join(notes)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--dir", action="append",
                    help="criterion's output directory (default: target/criterion); repeated, "
                         "each cell is the median of the runs (copies of that directory)")
    ap.add_argument("--stat", default="median", choices=["median", "mean", "slope"],
                    help="which point estimate (default: median)")
    ap.add_argument("--n", type=int, action="append", help="only this N (repeatable)")
    ap.add_argument("--backends", action="store_true", help="add every forced backend's column")
    args = ap.parse_args()

    dirs = args.dir or [os.path.join(here, "..", "target", "criterion")]
    runs = [load(d, args.stat) for d in dirs]
    data, times = median_of_runs([r[0] for r in runs]), {}
    for _, t in runs:
        for key, ts in t.items():
            times.setdefault(key, []).extend(ts)
    # Kernel groups only: those of the bench's list or with a copy floor (not the skeleton's).
    groups = [g for g in data
              if g in ORDER or any("copy-floor" in v for v in data[g].values())]
    if not groups:
        print(f"no kernel results under {', '.join(map(os.path.normpath, dirs))}; "
              "run `cargo bench --bench kernels` first", file=sys.stderr)
        return 1
    rank = {g: i for i, g in enumerate(ORDER)}
    groups.sort(key=lambda g: (rank.get(g, len(ORDER)), g))

    cols = COLUMNS + (BACKENDS if args.backends else [])
    present = [(k, h) for k, h in cols
               if any(k in row for g in groups for row in data[g].values())]
    head = ["kernel", "N"] + [h for _, h in present] + [
        "glam/disp", "glam/sse2", "disp/floor", "issue target (ns/elem)"]
    runs_note = f", median of {len(dirs)} runs" if len(dirs) > 1 else ""
    print(f"ns per element ({args.stat} of criterion's samples{runs_note})\n")
    print("| " + " | ".join(head) + " |")
    print("|" + "|".join(["---", "---:"] + ["---:"] * (len(head) - 3) + ["---"]) + "|")
    for g in groups:
        for n in sorted(data[g]):
            if args.n and n not in args.n:
                continue
            row = data[g][n]
            disp = row.get("dispatched")
            cells = [g, str(n)] + [fmt(row.get(k)) for k, _ in present] + [
                ratio(row.get("glam"), disp),
                ratio(row.get("glam"), row.get("sse2")),
                ratio(disp, row.get("copy-floor")),
                target_cell(g, n, row),
            ]
            print("| " + " | ".join(cells) + " |")
    shown = [t for (g, n), ts in times.items() if g in groups and (not args.n or n in args.n)
             for t in ts]
    if not shown:
        print(f"\nno results for N = {', '.join(map(str, args.n))}", file=sys.stderr)
        return 1
    stamp = lambda t: time.strftime("%Y-%m-%d %H:%M", time.localtime(t))
    print(f"\nResults written between {stamp(min(shown))} and {stamp(max(shown))} "
          "(compare only numbers from one run, or the medians of runs taken together: this "
          "machine drifts 5-15% between runs; copies keep their results' times with `cp -p`).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
