#!/usr/bin/env python3
"""Summary of one scripts/benchmarks.sh run: every goal row of the performance table with the
median over repetitions, the peer beside it, the ratio, and whether the goal is met.

Reads the folder benchmarks.sh wrote: <row>.json (Google Benchmark output), <row>.time
(/usr/bin/time -v), <row>.load (1-minute load at the row's start). Prints Markdown.
"""
import argparse
import json
import os
import re
import statistics
import sys

UNIT_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}


def load_runs(folder, row):
    """The per-repetition entries of <row>.json (aggregates left out)."""
    path = os.path.join(folder, row + ".json")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        data = json.load(f)
    return [b for b in data.get("benchmarks", []) if b.get("run_type", "iteration") == "iteration"]


def metric(entry, name):
    """A counter by name, or real_ms / cpu_ms converted from the entry's time unit."""
    if name in ("real_ms", "cpu_ms"):
        scale = UNIT_MS.get(entry.get("time_unit", "ns"), 1e-6)
        return entry["real_time" if name == "real_ms" else "cpu_time"] * scale
    return entry.get(name)


def median_of(folder, row, pattern, name):
    """Median over the repetitions of the benchmark whose run name matches pattern."""
    rx = re.compile(pattern)
    values = [metric(b, name) for b in load_runs(folder, row) if rx.search(b.get("run_name", b["name"]))]
    values = [v for v in values if v is not None]
    return (statistics.median(values), len(values)) if values else (None, 0)


def time_v(folder, row):
    """(wall seconds, max RSS MiB) from /usr/bin/time -v, or (None, None)."""
    path = os.path.join(folder, row + ".time")
    if not os.path.exists(path):
        return None, None
    wall = rss = None
    for line in open(path):
        line = line.strip()
        if line.startswith("Elapsed (wall clock) time"):
            parts = line.rsplit(" ", 1)[-1].split(":")
            wall = sum(float(p) * 60 ** i for i, p in enumerate(reversed(parts)))
        elif line.startswith("Maximum resident set size"):
            rss = int(line.rsplit(" ", 1)[-1]) / 1024.0
    return wall, rss


def load_of(folder, row):
    path = os.path.join(folder, row + ".load")
    return open(path).read().strip() if os.path.exists(path) else "?"


def fmt(v, digits=3):
    if v is None:
        return "—"
    if abs(v) >= 100:
        return "%.0f" % v
    return ("%%.%dg" % digits) % v


def verdict(value, op, goal):
    if value is None:
        return "not measured"
    return "met" if (value <= goal if op == "<=" else value >= goal) else "not met"


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("folder")
    ap.add_argument("--commit", default="unknown")
    a = ap.parse_args()
    d = a.folder
    rows = []  # (measure, ours, peer, ratio, goal, verdict, load)

    # TSDF integration: ours against both Open3D peers, same process, matched threads.
    for mm, goal_ms in (("5mm", 8.0), ("10mm", 4.0)):
        ours, n = median_of(d, "integration", r"^BM_integrate[/_]%s\b" % mm, "median_ms")
        for peer, label, need in (("scalable", "ScalableTSDFVolume", 3.0), ("vbg", "VoxelBlockGrid", 1.5)):
            other, _ = median_of(d, "integration", r"^BM_integrate_open3d[/_]%s_%s\b" % (peer, mm), "median_ms")
            ratio = other / ours if ours and other else None
            rows.append(("TSDF integration %s vs Open3D %s (ms per frame)" % (mm, label), ours, other, ratio,
                         "≥ %g×" % need, verdict(ratio, ">=", need), load_of(d, "integration")))
        rows.append(("TSDF integration %s (ms per frame, %d reps)" % (mm, n), ours, None, None,
                     "≤ %g ms" % goal_ms, verdict(ours, "<=", goal_ms), load_of(d, "integration")))

    # Ours is the default method (z-buffer); Embree's scene, the method before, beside it.
    ray, _ = median_of(d, "raycast", r"^BM_raycast[/_]zbuffer[/_]5mm\b", "real_ms")
    embree, _ = median_of(d, "raycast", r"^BM_raycast[/_]embree[/_]5mm\b", "real_ms")
    rows.append(("ray cast depth + normals 5 mm, z-buffer vs Embree (wall ms)", ray, embree,
                 embree / ray if ray and embree else None, "≤ 5 ms", verdict(ray, "<=", 5.0), load_of(d, "raycast")))

    for mm, goal_ms in (("10mm", 1.0), ("5mm", 3.0)):
        ours, _ = median_of(d, "extraction", r"^BM_extract[/_]%s\b" % mm, "cpu_ms")
        rows.append(("envelope extraction %s, 1 thread (CPU ms)" % mm, ours, None, None, "≤ %g ms" % goal_ms,
                     verdict(ours, "<=", goal_ms), load_of(d, "extraction")))
        fcl, _ = median_of(d, "extraction", r"^BM_extract_fcl[/_]%s\b" % mm, "fcl_cpu_ms")
        mine, _ = median_of(d, "extraction", r"^BM_extract_fcl[/_]%s\b" % mm, "ours_cpu_ms")
        ratio, _ = median_of(d, "extraction", r"^BM_extract_fcl[/_]%s\b" % mm, "fcl_over_ours")
        rows.append(("extraction %s vs fair FCL brute force (CPU ms, same iterations)" % mm, mine, fcl, ratio,
                     "≥ 100×", verdict(ratio, ">=", 100.0), load_of(d, "extraction")))

    for kind in ("Clustered", "Random"):
        for density in ("50", "90"):
            for top in ("1", "5"):
                v, _ = median_of(d, "box_search",
                                 r"^BM_MaxVolumeBox_%s/density_pct:%s/top:%s$" % (kind, density, top), "cpu_ms")
                if v is None:
                    continue
                # The goal is the best envelope's search; top 5 is shown beside it.
                goal, met = ("≤ 0.1 ms", verdict(v, "<=", 0.1)) if top == "1" else ("(no goal)", "")
                rows.append(("box search 15 × 100 × 7 wrap, %s %s %%, top %s (CPU ms)" % (kind.lower(), density, top),
                             v, None, None, goal, met, load_of(d, "box_search")))

    pre, _ = median_of(d, "precompute", r"^BM_CollisionMap_Precompute/sphere:0/parallel_jaw:0/mm:5/threads:2",
                       "real_ms")
    rows.append(("collision-map precompute 5 mm, 2 threads (wall ms)", pre, None, None, "≤ 500 ms",
                 verdict(pre, "<=", 500.0), load_of(d, "precompute")))

    bpv, _ = median_of(d, "integration", r"^BM_integrate[/_]5mm\b", "B_per_voxel")
    rows.append(("memory per allocated voxel, 7-Scenes kitchen 5 mm (B)", bpv, None, None, "≤ 4 B",
                 verdict(bpv, "<=", 4.0), load_of(d, "integration")))
    _, aisle_rss = time_v(d, "aisle")
    rows.append(("10 × 3 × 2.5 m aisle at 5 mm, process peak (MiB)", aisle_rss, None, None, "≤ 320 MiB",
                 verdict(aisle_rss, "<=", 320.0), load_of(d, "aisle")))

    wall, rss = time_v(d, "pipeline")
    rows.append(("default pcl_ge_pipeline with screenshot, warm cache (wall s)", wall, None, None, "≤ 0.5 s",
                 verdict(wall, "<=", 0.5), load_of(d, "pipeline")))
    rows.append(("default pcl_ge_pipeline, maximum resident set (MiB)", rss, None, None, "≤ 300 MB",
                 verdict(rss, "<=", 300e6 / 2 ** 20), load_of(d, "pipeline")))

    print("# Benchmarks: the goals in one run\n")
    print("Commit %s, %s, %d cores. Medians over the repetitions; ratios are the peer's time over"
          " ours, measured in the same process. Load: 1-minute load average at the row's start.\n"
          % (a.commit, cpu_name(), os.cpu_count() or 0))
    print("| measure | ours | peer | peer / ours | goal | | load |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %s | %s | %s | %s | %s | %s | %s |" % (r[0], fmt(r[1]), fmt(r[2]),
                                                      fmt(r[3]) + "×" if r[3] else "—", r[4], r[5], r[6]))
    met = sum(1 for r in rows if r[5] == "met")
    print("\n%d of %d goals met." % (met, sum(1 for r in rows if r[5])))
    return 0


def cpu_name():
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


if __name__ == "__main__":
    sys.exit(main())
