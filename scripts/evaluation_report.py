#!/usr/bin/env python3
"""Builds docs/evaluation.md and its plots from the CSV files of eval/pcl_ge_evaluate.

usage: evaluation_report.py RESULTS_DIR REPORT.md PLOT_DIR [--meta META.json] [--check [--known FILE]]

RESULTS_DIR holds extractions*.csv and violations*.csv (one pair per shard) and, optionally,
bench.json (Google Benchmark output of the peers' programs). --check exits 1 when a listed
posture collides with a true mesh anywhere, or when contact is below 100 % in a case that is
not listed in the --known file (lines "kind,scene,seed,resolution,set,mode").
"""
import csv
import glob
import json
import os
import statistics
import sys

KINDS = ["plush_toy", "pig_toy", "bottle", "mug", "box"]
KIND_NAMES = {"plush_toy": "teddy", "pig_toy": "pig", "bottle": "bottle", "mug": "large cup (mug)",
              "box": "cardboard box"}
SHORT = {"plush_toy": "teddy", "pig_toy": "pig", "bottle": "bottle", "mug": "cup", "box": "box"}


def read_rows(results):
    rows = []
    for path in sorted(glob.glob(os.path.join(results, "extractions*.csv"))):
        with open(path, newline="") as f:
            rows.extend(csv.DictReader(f))
    for r in rows:
        for k in ("q", "q_truth", "envelopes", "valid", "valid_truth", "postures", "palm_hits", "finger_hits",
                  "contact", "obstacle_first", "views", "seed"):
            r[k] = int(float(r[k]))
        for k in ("resolution", "t_render", "t_fuse", "t_objects", "t_fit", "t_map", "t_cells", "t_collision",
                  "t_box", "t_envelopes", "rep_s0", "rep_s2", "rep_s5", "rep_s10", "rand_s0", "rand_s2",
                  "rand_s5", "rand_s10", "pose_sigma_t", "rep_cone_deg", "rand_cone_deg"):
            r[k] = float(r[k])
    return rows


def read_violations(results):
    out = []
    for path in sorted(glob.glob(os.path.join(results, "violations*.csv"))):
        with open(path, newline="") as f:
            out.extend(csv.DictReader(f))
    return out


def case_key(r):
    return ",".join([r["kind"], r["scene"], str(r["seed"]), "%g" % r["resolution"], r["set"], r["mode"]])


def pct(num, den):
    return "–" if den == 0 else "%.1f %%" % (100.0 * num / den)


def med(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else float("nan")


def fmt(v, digits=0):
    if v != v:  # NaN
        return "–"
    return ("%." + str(digits) + "f") % v


def ok_rows(rows):
    return [r for r in rows if r["status"] == "ok"]


def totals(rows):
    post = sum(r["postures"] for r in rows)
    free = sum(r["postures"] - max(r["palm_hits"], r["finger_hits"]) for r in rows)
    # a posture may hit with palm and fingers: count the collision-free ones conservatively
    free = post - sum(min(r["postures"], r["palm_hits"] + r["finger_hits"]) for r in rows)
    contact = sum(r["contact"] for r in rows)
    return post, free, contact


def recall(r):
    return r["q"] / r["q_truth"] if r["q_truth"] > 0 else None


def plots(rows, plot_dir):
    try:
        import matplotlib
    except ImportError:
        print("evaluation_report: matplotlib is missing (python3-matplotlib): no plots", file=sys.stderr)
        return []
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    os.makedirs(plot_dir, exist_ok=True)
    main = [r for r in ok_rows(rows) if r["set"] == "main"]
    made = []
    # Fig. 6-like: Q per object and resolution (robot views and hand-held)
    for mode in ("robot", "handheld"):
        sel = [r for r in main if r["mode"] == mode]
        if not sel:
            continue
        res = sorted({r["resolution"] for r in sel})
        fig, ax = plt.subplots(figsize=(8, 4))
        data, labels, pos = [], [], []
        x = 0
        for k in KINDS:
            for i, rr in enumerate(res):
                qs = [r["q"] for r in sel if r["kind"] == k and r["resolution"] == rr]
                if qs:
                    data.append(qs)
                    pos.append(x + i * 0.8)
                    labels.append("%s\n%g mm" % (SHORT[k], rr * 1000))
            x += 0.8 * len(res) + 0.8
        if data:
            ax.boxplot(data, positions=pos, widths=0.6)
            ax.set_xticks(pos)
            ax.set_xticklabels(labels, fontsize=7)
            ax.set_ylabel("Q (valid samples in the best envelope)")
            ax.set_title("Envelope quality per object and resolution (%s views)" % mode)
            fig.tight_layout()
            name = "q_boxplot_%s.png" % mode
            fig.savefig(os.path.join(plot_dir, name), dpi=110)
            made.append(name)
        plt.close(fig)
    # recall per kind
    sel = [r for r in main if recall(r) is not None]
    if sel:
        fig, ax = plt.subplots(figsize=(8, 3.5))
        data, labels = [], []
        for k in KINDS:
            for rr in sorted({r["resolution"] for r in sel}):
                v = [recall(r) for r in sel if r["kind"] == k and r["resolution"] == rr]
                if v:
                    data.append(v)
                    labels.append("%s\n%g mm" % (SHORT[k], rr * 1000))
        ax.boxplot(data)
        ax.set_xticks(range(1, len(labels) + 1))
        ax.set_xticklabels(labels, fontsize=7)
        ax.set_ylabel("recall = Q(fused) / Q(true)")
        fig.tight_layout()
        fig.savefig(os.path.join(plot_dir, "recall.png"), dpi=110)
        made.append("recall.png")
        plt.close(fig)
    # success against displacement
    sel = [r for r in main if r["rep_s0"] >= 0]
    if sel:
        fig, ax = plt.subplots(figsize=(5, 3.5))
        d = [0, 2, 5, 10]
        rep = [statistics.mean(r["rep_s%d" % x] for r in sel) * 100 for x in d]
        rs = [r for r in sel if r["rand_s0"] >= 0]
        ran = [statistics.mean(r["rand_s%d" % x] for r in rs) * 100 for x in d] if rs else None
        ax.plot(d, rep, "o-", label="representative of the best envelope")
        if ran:
            ax.plot(d, ran, "s--", label="random valid sample")
        ax.set_xlabel("target displaced before execution, mm")
        ax.set_ylabel("geometric success, %")
        ax.set_ylim(0, 100)
        ax.legend(fontsize=7)
        fig.tight_layout()
        fig.savefig(os.path.join(plot_dir, "success_displacement.png"), dpi=110)
        made.append("success_displacement.png")
        plt.close(fig)
    return made


def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        out.append("| " + " | ".join(str(x) for x in r) + " |")
    return "\n".join(out)


def load_bench(results, name):
    path = os.path.join(results, name + ".json")
    if not os.path.exists(path):
        return None
    try:
        with open(path) as f:
            # the JSON object first; a program may print a summary after it
            b, _ = json.JSONDecoder().raw_decode(f.read().lstrip())
    except ValueError:
        return None
    return [x for x in b.get("benchmarks", []) if x.get("run_type", "iteration") == "iteration"
            and not x.get("error_occurred")]


def peers_section(results):
    """Ours against the peers measured in the same run: ratios first, then every row."""
    L = []
    env = load_bench(results, "bench_envelope")
    tsdf = load_bench(results, "bench_tsdf")
    if env is None and tsdf is None:
        L.append("## Peers")
        L.append("")
        L.append("Not measured in this run: the benchmark programs (bench_envelope, bench_tsdf in build-bench/, "
                 "which scripts/evaluate.sh builds; FCL and Open3D from `scripts/install_deps.sh bench`) were "
                 "not built, or PCL_GE_EVAL_BENCH=0.")
        L.append("")
        return L
    L.append("## Peers (same run)")
    L.append("")
    if env is not None:
        L.append("**Extraction against the fair FCL brute force** (bench_envelope, a cluttered shelf cloud, the "
                 "paper's 15 × 100 × 7 grid, top 5 envelopes): the same postures and rules — FCL box–octree "
                 "queries of the gripper's palm and fingers against octrees of the target and of everything "
                 "else at the same resolution, the target first, pruned by boxes that enclose a finger over a "
                 "range of openings, first hit stops — then the same box search. Thread CPU time per "
                 "extraction, both measured interleaved in the same iterations; ratio = FCL ÷ ours.")
        L.append("")
        body = []
        for x in env:
            if not x["name"].startswith("BM_extract_fcl/"):
                continue
            res = x["name"].split("/")[1]
            ours = next((y for y in env if y["name"].split("/")[:2] == ["BM_extract", res]), None)
            body.append([res, fmt(x.get("ours_cpu_ms", float("nan")), 1), fmt(x.get("fcl_cpu_ms", float("nan")), 1),
                         fmt(x.get("fcl_over_ours", float("nan")), 1) + " ×",
                         fmt(ours.get("valid", float("nan")), 0) if ours else "–", fmt(x.get("valid", float("nan")), 0),
                         fmt(ours.get("quality", float("nan")), 0) if ours else "–",
                         fmt(x.get("quality", float("nan")), 0), fmt(x.get("fast_valid_not_fcl", float("nan")), 0),
                         fmt(x.get("fcl_queries", float("nan")), 0)])
        if body:
            L.append(md_table(["resolution", "ours CPU ms", "FCL CPU ms", "FCL ÷ ours", "valid (ours)",
                               "valid (FCL)", "Q (ours)", "Q (FCL)", "valid for ours, not for FCL", "FCL queries"], body))
            L.append("")
            L.append("Ours decides on the collision map's cells (conservative by up to a cell), FCL on the "
                     "octree's boxes at the same resolution: the samples ours keeps and FCL rejects are counted "
                     "in the last but one column; the ones FCL keeps beyond ours are what the map's margin costs.")
        else:
            L.append("The FCL rows are missing (bench_envelope was built without FCL).")
        L.append("")
    if tsdf is not None:
        L.append("**Fusion against Open3D** (bench_tsdf, the first 60 frames of 7-Scenes RedKitchen, the same "
                 "voxel size, truncation 4 voxels and depth range; every implementation on the threads in the "
                 "column, Open3D's OpenMP set to the same count): median wall time per integrated frame; "
                 "ratio = peer ÷ ours (above 1: ours is faster). Surface accuracy: the benchmark programs print "
                 "none, so it is not compared here.")
        L.append("")
        rows = {x["name"].split("/")[0]: x for x in tsdf}
        body = []
        for size in ("5mm", "10mm"):
            ours = rows.get("BM_integrate_" + size)
            for peer, label in (("open3d_scalable", "Open3D ScalableTSDFVolume"),
                                ("open3d_vbg", "Open3D VoxelBlockGrid")):
                x = rows.get("BM_integrate_%s_%s" % (peer, size))
                if not x:
                    continue
                o = ours.get("median_ms") if ours else None
                p = x.get("median_ms")
                body.append([size, label, fmt(o, 2) if o else "–", fmt(p, 2) if p else "–",
                             (fmt(p / o, 2) + " ×") if o and p else "–",
                             "%s / %s" % (fmt(ours.get("threads", float("nan")), 0) if ours else "–",
                                          fmt(x.get("threads", float("nan")), 0))])
        if body:
            L.append(md_table(["voxel", "peer", "ours ms / frame", "peer ms / frame", "peer ÷ ours",
                               "threads (ours / peer)"], body))
        else:
            L.append("The Open3D rows are missing (bench_tsdf was built without Open3D).")
        L.append("")
    L.append("Every benchmark row of the run:")
    L.append("")
    body = []
    for name, items in (("bench_envelope", env), ("bench_tsdf", tsdf)):
        for x in items or []:
            extra = ", ".join("%s %s" % (k, fmt(x[k], 2)) for k in ("median_ms", "ours_cpu_ms", "fcl_cpu_ms",
                                                                    "fcl_over_ours", "valid", "quality", "threads")
                              if k in x)
            body.append([name, x["name"], fmt(x["real_time"], 2), x.get("time_unit", ""), extra])
    L.append(md_table(["program", "benchmark", "real time", "unit", "counters"], body))
    L.append("")
    return L


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    check = "--check" in sys.argv
    meta = {}
    if "--meta" in sys.argv:
        with open(sys.argv[sys.argv.index("--meta") + 1]) as f:
            meta = json.load(f)
        args = [a for a in args if a != sys.argv[sys.argv.index("--meta") + 1]]
    if "--known" in sys.argv:
        args = [a for a in args if a != sys.argv[sys.argv.index("--known") + 1]]
    if len(args) != 3:
        print(__doc__, file=sys.stderr)
        return 2
    results, report, plot_dir = args
    rows = read_rows(results)
    if not rows:
        print("evaluation_report: no rows in %s/extractions*.csv" % results, file=sys.stderr)
        return 1
    violations = read_violations(results)
    good = ok_rows(rows)
    made = plots(rows, plot_dir)
    rel = os.path.relpath(plot_dir, os.path.dirname(os.path.abspath(report)))
    main_rows = [r for r in good if r["set"] == "main"]
    L = []
    L.append("# Evaluation")
    L.append("")
    L.append("Generated by `scripts/evaluate.sh` (every number below comes from that run; do not edit by hand).")
    L.append("")
    if meta:
        L.append("- commit: `%s`" % meta.get("commit", "?"))
        L.append("- machine: %s, %s cores; load average %s at the start, %s at the end" % (
            meta.get("cpu", "?"), meta.get("nproc", "?"), meta.get("load_start", "?"), meta.get("load_end", "?")))
        L.append("- run: `%s` (%s); seconds: %s" % (meta.get("command", "?"), meta.get("mode", "?"), meta.get("seconds", "?")))
        if meta.get("parts") and meta["parts"] != "none":
            L.append("- after the simulator: %s" % meta["parts"])
    L.append("- extractions: %d (%d failed before an envelope could be computed)" % (
        len(rows), len(rows) - len(good)))
    L.append("")
    L.append("## Setting")
    L.append("")
    L.append("The simulator renders shelf and table scenes (six objects, the target among clutter) seen from "
             "the three robot observation poses or a hand-held sweep, with the Xtion depth model. The frames are "
             "fused into a semantic multi-TSDF map at the resolution named (background and objects); the target's "
             "primitive is fitted to its fused surface — a sphere to the head of the two plush toys (the fused "
             "points in the head region of the true object, as an operator picks the head), a cylinder to the "
             "bottle, the large cup (the thin-walled mug) and the box. The collision map comes from the "
             "cache, and GraspEnvelopeEstimation extracts the top five envelopes on the paper's "
             "15 × 100 × 7 grid with the Velvet Fingers gripper and the conservative unknown-space rule unless "
             "a sweep changes it.")
    L.append("")
    L.append("Against the truth: every posture the envelopes list (each member at the envelope's common "
             "opening range) is checked by the test oracle (written from the documented gripper solids, no "
             "code shared with the library) against the true meshes sampled every 2 mm (objects) and 4 mm "
             "(furniture): **precision** = share whose palm and fingers at the mid opening hold no sample; "
             "**contact** = share whose fingers, closing from the mid opening, first meet the target (5 mm "
             "tolerance). **Recall** = Q on the fused map ÷ Q on an occupancy of the true meshes (sampled at "
             "0.4 × resolution, no unknown space) with the same primitive, collision map and gripper. Q is "
             "the number of valid samples in the best envelope.")
    L.append("")
    L.append("**Geometric grasp success** (no robot): with the gripper opened to the posture's mid opening, "
             "(1) the straight approach from the pre-grasp 10 cm behind the posture along its approach axis, "
             "checked every 2 mm, holds no true surface sample in the palm or a finger; (2) neither does the "
             "final posture; (3) each finger, closing on its own in 0.005 rad steps, first meets the target "
             "(2 mm tolerance); (4) the line between the two contact points lies inside the friction cone "
             "(μ = 0.5, half-angle 26.6°) about the inward true surface normal at both contacts. Tested for "
             "the representative posture of the best envelope (`representativeIndex()`) and for a uniformly "
             "random valid sample of the collision pass, with the target as seen and displaced by 2, 5 and "
             "10 mm in four horizontal directions (obstacles stay).")
    L.append("")
    # headline
    L.append("## Headline")
    L.append("")
    hdr = ["target", "extractions", "Q median 5 mm", "Q median 10 mm", "precision", "contact", "recall median",
           "success (repr.)", "success (random)"]
    body = []
    for k in KINDS + ["all"]:
        sel = [r for r in main_rows if k == "all" or r["kind"] == k]
        if not sel:
            continue
        post, free, contact = totals(sel)
        q5 = med([r["q"] for r in sel if abs(r["resolution"] - 0.005) < 1e-6])
        q10 = med([r["q"] for r in sel if abs(r["resolution"] - 0.01) < 1e-6])
        s_rep = [r["rep_s0"] for r in sel if r["rep_s0"] >= 0]
        s_ran = [r["rand_s0"] for r in sel if r["rand_s0"] >= 0]
        body.append([KIND_NAMES.get(k, "**all**"), len(sel), fmt(q5), fmt(q10), pct(free, post),
                     pct(contact, post), fmt(med([recall(r) for r in sel]), 2),
                     pct(sum(s_rep), len(s_rep)), pct(sum(s_ran), len(s_ran))])
    L.append(md_table(hdr, body))
    L.append("")
    L.append("Precision and contact count postures (all envelopes of all extractions); success counts "
             "extractions with at least one envelope. The paper's Table I reports 83.7 % success over 92 "
             "robot trials (compliant fingers that pull the object in; the geometric test has none of that).")
    L.append("")
    for name in made:
        if name.startswith("q_boxplot"):
            L.append("![%s](%s/%s)" % (name, rel, name))
            L.append("")
    # per kind, resolution, mode
    L.append("## Precision, contact and recall per target, resolution and views")
    L.append("")
    body = []
    for k in KINDS:
        for mode in ("robot", "handheld"):
            for rr in sorted({r["resolution"] for r in main_rows}):
                sel = [r for r in main_rows if r["kind"] == k and r["mode"] == mode and r["resolution"] == rr]
                if not sel:
                    continue
                post, free, contact = totals(sel)
                body.append([KIND_NAMES[k], mode, "%g mm" % (rr * 1000), len(sel), post, pct(free, post),
                             pct(contact, post), fmt(med([r["q"] for r in sel])),
                             fmt(med([r["q_truth"] for r in sel])), fmt(med([recall(r) for r in sel]), 2),
                             sum(1 for r in sel if r["envelopes"] == 0)])
    L.append(md_table(["target", "views", "resolution", "extractions", "postures", "precision", "contact",
                       "Q median", "Q true median", "recall median", "no envelope"], body))
    L.append("")
    if "recall.png" in made:
        L.append("![recall](%s/recall.png)" % rel)
        L.append("")
    # timing
    L.append("## Time per stage")
    L.append("")
    L.append("Median wall time per extraction, milliseconds, on the loaded machine stated above, each shard's "
             "OpenMP loops on the threads stated there (ratios between rows of the same run are the meaningful "
             "figures). `collision map` is the cache's obtain() (a precomputation only on the first use of a "
             "primitive and resolution).")
    L.append("")
    stages = [("t_render", "simulate"), ("t_fuse", "fuse"), ("t_objects", "objects"), ("t_fit", "fit primitive"),
              ("t_map", "collision map"), ("t_cells", "cells in reach"), ("t_collision", "collision pass"),
              ("t_box", "box search"), ("t_envelopes", "envelopes total")]
    body = []
    for mode in ("robot", "handheld"):
        for rr in sorted({r["resolution"] for r in main_rows}):
            sel = [r for r in main_rows if r["mode"] == mode and r["resolution"] == rr]
            if sel:
                body.append([mode, "%g mm" % (rr * 1000), len(sel)] + [fmt(med([r[s] for r in sel]), 1)
                                                                      for s, _ in stages])
    L.append(md_table(["views", "resolution", "n"] + [n for _, n in stages], body))
    L.append("")
    if good and "cpu_s" in good[0]:
        L.append("The evaluation's own work per extraction (median wall ms: sampling the true meshes near the "
                 "postures and checking every posture with the oracle; the true-geometry reference for recall; "
                 "the success tests) and the whole case's CPU and wall seconds (CPU of all threads of the "
                 "shard's process), over every extraction of the run including the sweeps:")
        L.append("")
        body = []
        groups = {}
        for r in good:
            groups.setdefault((r["set"] == "main", r["mode"], r["resolution"]), []).append(r)
        for (is_main, mode, rr), sel in sorted(groups.items(), key=lambda x: (not x[0][0], x[0][1], x[0][2])):
            body.append(["main" if is_main else "sweeps", mode, "%g mm" % (rr * 1000), len(sel),
                         fmt(med([float(r["t_truth"]) for r in sel]), 0),
                         fmt(med([float(r["t_recall"]) for r in sel]), 0),
                         fmt(med([float(r["t_success"]) for r in sel]), 0),
                         fmt(statistics.mean(float(r["cpu_s"]) for r in sel), 2),
                         fmt(statistics.mean(float(r["wall_s"]) for r in sel), 2),
                         fmt(sum(float(r["cpu_s"]) for r in sel), 0)])
        L.append(md_table(["set", "views", "resolution", "n", "truth check ms", "recall reference ms",
                           "success tests ms", "CPU s / case (mean)", "wall s / case (mean)", "CPU s total"], body))
        L.append("")
    # sweeps
    sweep_rows = [r for r in good if r["set"] != "main"]
    if sweep_rows:
        L.append("## Sweeps")
        L.append("")
        L.append("One shelf and one table scene per target at 10 mm with the robot views; each row changes one "
                 "setting of that base (`main` rows of the same scenes are the base). Pose error: each camera "
                 "pose of the fused frames is perturbed by Gaussian noise of σ per axis in position and "
                 "0.2 × σ rad/m in rotation (kinematic error; the frames are rendered from the true poses). "
                 "Noise `coarse`: a quarter of the Xtion's disparity resolution and 10 × its dropout. Contact inset: "
                 "the default 3 mm raised by σ (at most 12 mm, `--contact-inset`), the same perturbed poses.")
        L.append("")
        base = [r for r in main_rows if r["seed"] == 101 and r["mode"] == "robot" and abs(r["resolution"] - 0.01) < 1e-6]
        groups = [("base (3 views, Xtion noise)", base)]
        for v in (1, 2):
            groups.append(("%d view%s" % (v, "s" if v > 1 else ""), [r for r in sweep_rows if r["set"] == "views" and r["views"] == v]))
        for n in ("none", "coarse"):
            groups.append(("noise %s" % n, [r for r in sweep_rows if r["set"] == "noise" and r["noise"] == n]))
        for e in sorted({r["pose_sigma_t"] for r in sweep_rows if r["set"] == "pose_error"}):
            groups.append(("pose error σ = %g mm" % (e * 1000), [r for r in sweep_rows if r["set"] == "pose_error" and r["pose_sigma_t"] == e]))
            raised = [r for r in sweep_rows if r["set"] == "pose_error_inset" and r["pose_sigma_t"] == e]
            if raised:
                groups.append(("pose error σ = %g mm, contact inset %g mm" % (e * 1000, 1000 * float(raised[0]["contact_inset"])), raised))
        groups.append(("unknown space free", [r for r in sweep_rows if r["set"] == "unknown_free"]))
        body = []
        for name, sel in groups:
            if not sel:
                continue
            post, free, contact = totals(sel)
            body.append([name, len(sel), post, pct(free, post), pct(contact, post), fmt(med([r["q"] for r in sel])),
                         fmt(med([recall(r) for r in sel]), 2), sum(1 for r in sel if r["envelopes"] == 0)])
        L.append(md_table(["setting", "extractions", "postures", "precision", "contact", "Q median",
                           "recall median", "no envelope"], body))
        L.append("")
        mug = [r for r in good if r["kind"] == "mug"]
        if mug:
            L.append("**The thin-walled cup** (5 mm wall) across every setting: ")
            body = []
            for rr in sorted({r["resolution"] for r in mug}):
                sel = [r for r in mug if r["resolution"] == rr]
                post, free, contact = totals(sel)
                body.append(["%g mm" % (rr * 1000), len(sel), post, pct(free, post), pct(contact, post),
                             fmt(med([recall(r) for r in sel]), 2)])
            L.append("")
            L.append(md_table(["resolution", "extractions", "postures", "precision", "contact", "recall median"], body))
            L.append("")
    # success
    L.append("## Geometric grasp success")
    L.append("")
    body = []
    for k in KINDS + ["all"]:
        sel = [r for r in main_rows if (k == "all" or r["kind"] == k) and r["rep_s0"] >= 0]
        if not sel:
            continue
        rs = [r for r in sel if r["rand_s0"] >= 0]
        line = [KIND_NAMES.get(k, "**all**"), len(sel)]
        for who, lst in (("rep", sel), ("rand", rs)):
            for d in (0, 2, 5, 10):
                line.append(pct(sum(r["%s_s%d" % (who, d)] for r in lst), len(lst)) if lst else "–")
        line.append(fmt(med([r["rep_cone_deg"] for r in sel if r["rep_cone_deg"] >= 0]), 1))
        body.append(line)
    L.append(md_table(["target", "n", "repr. 0 mm", "repr. 2 mm", "repr. 5 mm", "repr. 10 mm", "random 0 mm",
                       "random 2 mm", "random 5 mm", "random 10 mm", "repr. cone angle median, °"], body))
    L.append("")
    fails = {}
    for r in main_rows:
        if r["rep_s0"] >= 0 and r["rep_s0"] < 1:
            fails[r["rep_failure"]] = fails.get(r["rep_failure"], 0) + 1
    if fails:
        L.append("Why the representative posture fails (target as seen): " +
                 ", ".join("%s %d" % (k or "?", v) for k, v in sorted(fails.items(), key=lambda x: -x[1])) + ".")
        L.append("")
    if "success_displacement.png" in made:
        L.append("![success](%s/success_displacement.png)" % rel)
        L.append("")
    # violations
    L.append("## Postures that fail the truth")
    L.append("")
    bad_cases = [r for r in good if r["palm_hits"] or r["finger_hits"] or r["contact"] < r["postures"]]
    if not bad_cases:
        L.append("None: every listed posture is collision-free with the true meshes and closes on the target first.")
    else:
        body = []
        for r in bad_cases:
            body.append([r["set"], KIND_NAMES[r["kind"]], r["scene"], r["seed"], "%g mm" % (r["resolution"] * 1000),
                         r["mode"], r["postures"], r["palm_hits"], r["finger_hits"], r["postures"] - r["contact"],
                         r["obstacle_first"]])
        L.append(md_table(["set", "target", "scene", "seed", "resolution", "views", "postures", "palm hits",
                           "finger hits", "no contact", "obstacle met first"], body))
        L.append("")
        if violations:
            L.append("First postures (target, scene, seed, resolution, set, views, envelope rank, grid index "
                     "i j k, opening range, true samples in palm / fingers, what closing from the mid opening "
                     "meets, then how much the fingers must grow, m, to touch the true target and the fused "
                     "target surface while closing: −1 = not within 4 cm):")
            L.append("")
            L.append("```")
            for v in violations[:25]:
                L.append(",".join(v[k] for k in v))
            L.append("```")
    L.append("")
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        L.append("## Extractions that did not run")
        L.append("")
        for r in failed:
            L.append("- %s %s seed %d %g mm %s: %s" % (r["kind"], r["scene"], r["seed"], r["resolution"] * 1000,
                                                       r["mode"], r["status"]))
        L.append("")
    real = os.path.join(results, "real_mosd.csv")
    if os.path.exists(real):
        with open(real, newline="") as f:
            rr = list(csv.DictReader(f))
        L.append("## Real data: mOSD tabletop scenes")
        L.append("")
        L.append("Every labelled object of every mOSD scene (single organized Kinect clouds, label / 10 = object, "
                 "the camera at the origin is the viewpoint of the unknown space) at %s: the primitive fitted "
                 "to the object's labelled points, the estimation on the cloud, and every listed posture checked "
                 "by the test oracle against all observed points (precision) and for contact (closing fingers "
                 "meet the object's points first, 1 mm tolerance). Segmentation: "
                 "UnlabelledInstanceSegmentation's segments matched one-to-one to the labelled objects "
                 "(≥ 500 points) at IoU ≥ 0.5." % (rr[0].get("resolution", "10 mm") if rr else ""))
        L.append("")
        okr = [r for r in rr if r["status"] == "ok"]
        post = sum(int(r["postures"]) for r in okr)
        free = post - sum(min(int(r["postures"]), int(r["palm_hits"]) + int(r["finger_hits"])) for r in okr)
        cont = sum(int(r["contact"]) for r in okr)
        scenes = {}
        for r in rr:
            scenes[r["scene"]] = (int(r["scene_objects"]), int(r["scene_matched"]), int(r["scene_segments"]),
                                  float(r["t_segment"]))
        body = [[len(scenes), len(rr), len(okr), sum(1 for r in okr if int(r["envelopes"]) > 0), post,
                 pct(free, post), pct(cont, post),
                 fmt(med([float(r["q"]) for r in okr if int(r["envelopes"]) > 0])),
                 fmt(med([float(r["t_envelopes"]) for r in okr]), 1),
                 "%d / %d" % (sum(v[1] for v in scenes.values()), sum(v[0] for v in scenes.values())),
                 fmt(med([v[3] for v in scenes.values()]), 0)]]
        L.append(md_table(["scenes", "objects", "fitted", "with envelope", "postures", "precision", "contact",
                           "Q median", "envelopes ms median", "segmentation matched", "segmentation ms median"],
                          body))
        L.append("")
        bad = [r for r in okr if int(r["palm_hits"]) or int(r["finger_hits"]) or int(r["contact"]) < int(r["postures"])]
        if bad:
            L.append("Objects with postures that fail the observed points:")
            L.append("")
            L.append(md_table(["scene", "object", "shape", "postures", "palm hits", "finger hits", "no contact"],
                              [[r["scene"], r["object"], r["shape"], r["postures"], r["palm_hits"], r["finger_hits"],
                                int(r["postures"]) - int(r["contact"])] for r in bad]))
            L.append("")
    seq_path = os.path.join(results, "real_sequences.csv")
    if os.path.exists(seq_path):
        with open(seq_path, newline="") as f:
            seqs = list(csv.DictReader(f))
        L.append("## Real data: the sequences")
        L.append("")
        L.append("`GraspEnvelopePipeline` end to end on each real sequence (default settings unless named; the "
                 "conservative unknown-space rule; Velvet Fingers, the paper's grid unless the grid is fitted): "
                 "**7-Scenes RedKitchen** — 5 of the kept frames (files 0, 3, …, 12, i.e. frames 0–36) fused "
                 "without labels, up = −gravity, the target the object nearest the mug on the table (other mugs: "
                 "every other object the map holds that fits a standing cylinder of 3–6 cm radius and 6–13 cm "
                 "height level with it gets a run of its own); **PCL grabber sequence** — its 3 frames without "
                 "poses, tracked, the target the object nearest the viewing axis; **arc2017 bin** — the two "
                 "cameras with their own intrinsics, views aligned (ICP), the empty-bin frames as background, "
                 "the flashlight (near the point the data describes) at 3 mm with the sample grid fitted to it. "
                 "Every listed posture is checked by the test oracle against the measured points of every frame "
                 "of the sequence within 0.4 m of the target (7-Scenes: all 334 kept frames, every second pixel; "
                 "the others: every pixel of every frame), placed with the poses the pipeline used (tracked or "
                 "aligned) or the data's poses for frames it did not fuse: **precision** = share of postures "
                 "whose palm and fingers at the mid opening hold no point; **contact** = share whose closing "
                 "fingers first meet a point within one cell of the target's fused surface (5 mm tolerance). "
                 "These sequences have no instance labels, so there are no segmentation figures. A run that "
                 "lists no envelope is reported with the estimation's diagnosis (the first rule that removes "
                 "each of the grid's samples).")
        L.append("")
        body = []
        for r in seqs:
            post = int(r["postures"] or 0)
            bad = min(post, int(r["palm_hits"] or 0) + int(r["finger_hits"] or 0))
            shape = "%s r %.3f h %.3f" % (r["shape"], float(r["radius"]), float(r["height"])) if r["shape"] else "–"
            status = r["status"] if r["status"] == "ok" else "%s (%s)" % (r["status"], r["failed_step"])
            body.append([r["sequence"], r["target"], "%g mm" % (float(r["resolution"]) * 1000), r["frames"],
                         r["objects"], status, shape, r["envelopes"], r["q"], r["valid"], post,
                         pct(post - bad, post), pct(int(r["contact"] or 0), post),
                         "%s / %s" % (r["frames_checked"], r["points_checked"]) if post else "–",
                         fmt(float(r["total_ms"]), 0)])
        L.append(md_table(["sequence", "target", "resolution", "frames read", "objects", "run", "primitive",
                           "envelopes", "Q", "valid samples", "postures", "precision", "contact",
                           "frames / points checked", "pipeline ms"], body))
        L.append("")
        stage_names = []
        per = []
        for r in seqs:
            st = {}
            for part in r["stages"].split(";"):
                if "=" in part:
                    k, v = part.rsplit("=", 1)
                    st[k] = float(v)
                    if k not in stage_names:
                        stage_names.append(k)
            per.append((r, st))
        if stage_names:
            L.append("Wall time per pipeline stage, milliseconds (the machine's load above):")
            L.append("")
            L.append(md_table(["sequence", "target"] + stage_names,
                              [[r["sequence"], r["target"]] + [fmt(st[k], 0) if k in st else "–" for k in stage_names]
                               for r, st in per]))
            L.append("")
        none = [r for r in seqs if r["status"] == "ok" and int(r["envelopes"] or 0) == 0]
        if none:
            L.append("Why there is no envelope (the estimation's reason and diagnosis):")
            L.append("")
            for r in none:
                L.append("- %s, %s: %s" % (r["sequence"], r["target"], r["reason"] or r["diagnosis"]))
            L.append("")
        failed_runs = [r for r in seqs if r["status"] != "ok"]
        for r in failed_runs:
            L.append("- %s, %s: the pipeline stopped in step *%s*: %s" % (r["sequence"], r["target"],
                                                                          r["failed_step"], r["status"]))
        if failed_runs:
            L.append("")
    L.extend(peers_section(results))
    os.makedirs(os.path.dirname(os.path.abspath(report)), exist_ok=True)
    with open(report, "w") as f:
        f.write("\n".join(L) + "\n")
    if check:
        known = set()
        kf = sys.argv[sys.argv.index("--known") + 1] if "--known" in sys.argv else ""
        if kf and os.path.exists(kf):
            known = {l.strip() for l in open(kf) if l.strip() and not l.startswith("#")}
        problems = []
        for r in good:
            if r["palm_hits"] or r["finger_hits"]:
                problems.append("%s: %d palm / %d finger hits" % (case_key(r), r["palm_hits"], r["finger_hits"]))
            if r["contact"] < r["postures"] and case_key(r) not in known:
                problems.append("%s: %d of %d without contact" % (case_key(r), r["postures"] - r["contact"], r["postures"]))
        if len(good) < len(rows):
            problems.append("%d extraction(s) did not run" % (len(rows) - len(good)))
        if problems:
            print("evaluation_report --check:\n  " + "\n  ".join(problems), file=sys.stderr)
            return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
