#!/usr/bin/python3
"""Turns bvh_bench's Google Benchmark JSON into the results table and plots.

    /usr/bin/python3 bench/plot.py <results-dir>

Reads <dir>/bench.json (and machine.txt), writes results.csv (one row per scene and
configuration), scaling.csv, pareto.png, error_vs_time.png, scaling.png and summary.md.
Figures are the median aggregates of the repeated runs; single-thread times are the
benchmark thread's CPU time, multi-thread ones wall-clock time (as bvh_bench registers them).
"""
import csv
import json
import math
import os
import re
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

QUERIES = ["primary-closest", "primary-any", "incoherent-closest", "incoherent-any", "shadow-any"]
POLICIES = ["midpoint", "median", "binned8", "binned16", "binned32", "sweep"]
ERRORS = ["missed", "spurious", "wrong_primitive", "wrong_t", "excused", "shadow_wrong", "shadow_excused",
          "max_rel_dt", "mean_rel_dt"]
TO_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}


def load(path):
    with open(path) as f:
        data = json.load(f)
    runs = {}
    for b in data["benchmarks"]:
        # Median aggregates of repeated runs; single runs (the error counts) as they are.
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = b.get("run_name", b["name"])
        name = name.replace("/real_time", "").split("/iterations:")[0]
        if b.get("run_type") == "iteration" and name in runs:
            continue
        runs[name] = b
    return data.get("context", {}), runs


def ms(b, threads):
    key = "real_time" if threads > 1 else "cpu_time"
    return b[key] * TO_MS[b.get("time_unit", "ns")]


DEFAULT_WIDTH = {"float": 8, "double": 8}


def parse_impl(impl):
    """<policy>-L<leaf>-<scalar>-<test>[-W<width>]; without -W the scalar's default width."""
    if impl.startswith("embree-"):
        return {"policy": impl, "leaf": "", "scalar": "float", "test": "embree", "width": "", "layout_variant": False}
    parts = impl.split("-")
    policy, leaf, scalar, test = parts[:4]
    width = int(parts[4][1:]) if len(parts) > 4 else DEFAULT_WIDTH[scalar]
    return {"policy": policy, "leaf": int(leaf[1:]), "scalar": scalar, "test": test, "width": width,
            "layout_variant": len(parts) > 4}


def collect(runs):
    rows = {}
    scaling = []
    all_threads = 1

    def row(scene, impl):
        key = (scene, impl)
        if key not in rows:
            rows[key] = {"scene": scene, "impl": impl, **parse_impl(impl)}
        return rows[key]

    for name, b in runs.items():
        parts = name.split("/")
        kind = parts[0]
        if kind == "scaling":
            threads = int(parts[3].split(":")[1])
            scaling.append({"impl": parts[1], "policy": parts[1].split("-")[0], "threads": threads,
                            "n": int(parts[2].split(":")[1]), "build_ms": ms(b, threads),
                            "bytes": b.get("bytes", "")})
            continue
        scene, impl = parts[1], parts[2]
        r = row(scene, impl)
        if kind == "build":
            threads = int(parts[3].split(":")[1])
            all_threads = max(all_threads, threads)
            r["build_ms_1t" if threads == 1 else "build_ms_all"] = ms(b, threads)
            for counter in ["triangles", "sah", "nodes", "depth", "bytes"]:
                if counter in b:
                    r[counter] = b[counter]
        elif kind == "rebuild":
            threads = int(parts[3].split(":")[1])
            r["rebuild_ms_1t" if threads == 1 else "rebuild_ms_all"] = ms(b, threads)
        elif kind == "trace":
            query, threads = parts[3], int(parts[4].split(":")[1])
            all_threads = max(all_threads, threads)
            suffix = "1t" if threads == 1 else "all"
            r[f"{query}_mrays_{suffix}"] = b["Mrays/s"]
            if "nodes/ray" in b:
                r[f"{query}_nodes_per_ray"] = b["nodes/ray"]
                r[f"{query}_prims_per_ray"] = b["prims/ray"]
                if "leaves/ray" in b:
                    r[f"{query}_leaves_per_ray"] = b["leaves/ray"]
        elif kind == "error":
            for counter in ERRORS:
                r[counter] = b.get(counter, "")
            r["error_rays"] = b.get("rays", "")
    # The quick run's 1M scaling point is the soup1M scene (same generator and seed).
    have = {(s["policy"], s["threads"], s["n"]) for s in scaling}
    for (scene, impl), r in rows.items():
        p = r["policy"]
        if scene == "soup1M" and impl == f"{p}-L4-float-wt" and "build_ms_1t" in r and "triangles" in r:
            n = int(r["triangles"])
            if (p, 1, n) not in have and any(s["policy"] == p and s["threads"] == 1 for s in scaling):
                scaling.append({"impl": impl, "policy": p, "threads": 1, "n": n, "build_ms": r["build_ms_1t"],
                                "bytes": r.get("bytes", "")})
    # SAH excess over the sweep SAH tree of the same scene, leaf size and scalar; the
    # triangle count of rows without a build (Möller–Trumbore shares the watertight tree).
    for (scene, impl), r in rows.items():
        if r.get("bytes") and r.get("triangles"):
            r["bytes_per_triangle"] = float(r["bytes"]) / float(r["triangles"])
        if r["test"] == "embree":
            continue
        sweep = rows.get((scene, f"sweep-L{r['leaf']}-{r['scalar']}-wt"))
        if "sah" in r and sweep and "sah" in sweep:
            r["sah_excess_pct"] = 100.0 * (r["sah"] / sweep["sah"] - 1.0)
    for (scene, impl), r in rows.items():
        if "triangles" not in r:
            for (s2, _), other in rows.items():
                if s2 == scene and "triangles" in other:
                    r["triangles"] = other["triangles"]
                    break
    # Our ratio to Embree (medium, and high) for every throughput and build time.
    for (scene, impl), r in rows.items():
        for quality in ["medium", "high"]:
            embree = rows.get((scene, f"embree-{quality}"))
            if not embree or r["test"] == "embree":
                continue
            for query in QUERIES:
                for suffix in ["1t", "all"]:
                    k = f"{query}_mrays_{suffix}"
                    if k in r and k in embree and embree[k] > 0:
                        r[f"{query}_vs_embree_{quality}_{suffix}"] = r[k] / embree[k]
            for k in ["build_ms_1t", "build_ms_all"]:
                if k in r and k in embree and embree[k] > 0:
                    r[f"{k}_vs_embree_{quality}"] = r[k] / embree[k]
    return rows, scaling, all_threads


def columns():
    cols = ["scene", "triangles", "impl", "policy", "leaf", "scalar", "test", "width", "build_ms_1t", "build_ms_all",
            "rebuild_ms_1t", "rebuild_ms_all", "build_ms_1t_vs_embree_medium", "build_ms_all_vs_embree_medium",
            "sah", "sah_excess_pct", "nodes", "depth", "bytes", "bytes_per_triangle"]
    for q in QUERIES:
        cols += [f"{q}_mrays_1t", f"{q}_mrays_all", f"{q}_vs_embree_medium_1t", f"{q}_vs_embree_medium_all",
                 f"{q}_vs_embree_high_1t", f"{q}_nodes_per_ray", f"{q}_leaves_per_ray", f"{q}_prims_per_ray"]
    cols += ["error_rays"] + ERRORS
    return cols


def fmt(v):
    if isinstance(v, float):
        return str(int(v)) if v.is_integer() and abs(v) < 1e15 else f"{v:.6g}"
    return v


def write_csv(path, rows, cols):
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(cols)
        for r in rows:
            w.writerow([fmt(r.get(c, "")) for c in cols])


def fit_exponent(points):
    """Least-squares slope of log(time) over log(n), for n >= 16k (below, fixed costs rule)."""
    pts = [(math.log(n), math.log(t)) for n, t in points if n >= 16384 and t > 0]
    if len(pts) < 2:
        pts = [(math.log(n), math.log(t)) for n, t in points if t > 0]
    if len(pts) < 2:
        return float("nan")
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    return sum((x - mx) * (y - my) for x, y in pts) / sxx if sxx > 0 else float("nan")


def scenes_of(rows):
    seen = []
    for (scene, _) in rows:
        if scene not in seen:
            seen.append(scene)
    return seen


MARKERS = {"midpoint": "v", "median": "^", "binned8": "s", "binned16": "o", "binned32": "D", "sweep": "*"}
COLORS = {"midpoint": "tab:gray", "median": "tab:brown", "binned8": "tab:cyan", "binned16": "tab:blue",
          "binned32": "tab:purple", "sweep": "tab:green"}


def pareto_front(points):
    """Indices of the points not beaten in both coordinates (smaller is better)."""
    order = sorted(range(len(points)), key=lambda i: (points[i][0], points[i][1]))
    front, best = [], float("inf")
    for i in order:
        if points[i][1] < best:
            front.append(i)
            best = points[i][1]
    return front


def plot_pareto(path, rows, scenes):
    fig, axes = plt.subplots(len(scenes), 2, figsize=(12, 3.6 * len(scenes)), squeeze=False)
    for row_axes, scene in zip(axes, scenes):
        ours = [r for (s, _), r in rows.items()
                if s == scene and r["test"] == "wt" and r["scalar"] == "float" and "build_ms_1t" in r
                and not r["layout_variant"]]
        for ax, ykey, ylabel in [(row_axes[0], "sah_excess_pct", "SAH excess over sweep SAH (%)"),
                                 (row_axes[1], "incoherent-closest_mrays_1t", "incoherent closest, ns/ray")]:
            pts = []
            for r in ours:
                if ykey not in r:
                    continue
                y = r[ykey] if ykey == "sah_excess_pct" else 1e3 / r[ykey]
                pts.append((r["build_ms_1t"], y, r))
                ax.scatter(r["build_ms_1t"], y, marker=MARKERS[r["policy"]], color=COLORS[r["policy"]],
                           s=40 + 8 * r["leaf"], zorder=3)
                ax.annotate(f"{r['policy']} L{r['leaf']}", (r["build_ms_1t"], y), fontsize=6,
                            xytext=(3, 3), textcoords="offset points")
            if pts:
                front = pareto_front([(x, y) for x, y, _ in pts])
                ax.plot([pts[i][0] for i in front], [pts[i][1] for i in front], "k--", lw=0.8, zorder=2,
                        label="Pareto front")
            if ykey != "sah_excess_pct":
                for quality, marker in [("medium", "P"), ("high", "X")]:
                    e = rows.get((scene, f"embree-{quality}"))
                    if e and "build_ms_1t" in e and "incoherent-closest_mrays_1t" in e:
                        ax.scatter(e["build_ms_1t"], 1e3 / e["incoherent-closest_mrays_1t"], marker=marker,
                                   color="tab:red", s=90, zorder=4, label=f"Embree {quality}")
            ax.set_xscale("log")
            ax.set_xlabel("build time, 1 thread (ms)")
            ax.set_ylabel(ylabel)
            tri = next((r.get("triangles") for r in ours if r.get("triangles")), None)
            ax.set_title(f"{scene} ({int(tri):,} triangles)" if tri else scene, fontsize=10)
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=7)
    fig.suptitle("Build time against tree quality (float, watertight; marker size = leaf size)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_errors(path, rows, scenes):
    fig, axes = plt.subplots(1, len(scenes), figsize=(4.2 * len(scenes), 4.2), squeeze=False)
    floor = 1e-20
    for ax, scene in zip(axes[0], scenes):
        for (s, impl), r in rows.items():
            if s != scene or "max_rel_dt" not in r or "incoherent-closest_mrays_1t" not in r:
                continue
            if r["test"] != "embree" and (r["leaf"] != 4 or r["layout_variant"]):
                continue
            x = 1e3 / r["incoherent-closest_mrays_1t"]
            y = max(float(r["max_rel_dt"] or 0), floor)
            wrong = sum(int(float(r.get(k) or 0)) for k in ["missed", "spurious", "wrong_primitive", "wrong_t",
                                                              "shadow_wrong"])
            color = {"wt": "tab:blue", "mt": "tab:orange", "embree": "tab:red"}[r["test"]]
            marker = "o" if r["scalar"] == "float" else "s"
            ax.scatter(x, y, color=color, marker=marker, s=45, zorder=3)
            ax.annotate(f"{impl}" + (f" ({wrong} wrong)" if wrong else ""), (x, y), fontsize=6,
                        xytext=(3, 3), textcoords="offset points")
        ax.set_yscale("log")
        ax.set_xlabel("incoherent closest hit, ns/ray (1 thread)")
        ax.set_ylabel("max relative |Δt| vs long-double brute force")
        ax.set_title(scene, fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
    handles = [plt.Line2D([], [], color=c, marker="o", ls="", label=l) for c, l in
               [("tab:blue", "watertight"), ("tab:orange", "Möller–Trumbore"), ("tab:red", "Embree")]]
    handles += [plt.Line2D([], [], color="k", marker=m, ls="", label=l) for m, l in
                [("o", "float"), ("s", "double")]]
    axes[0][0].legend(handles=handles, fontsize=7)
    fig.suptitle("Error against run time (leaf 4; wrong = missed + spurious + wrong primitive/t, "
                 "closest and shadow rays)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def plot_scaling(path, scaling):
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    exponents = {}
    n_log_n_exponent = float("nan")
    for threads in sorted({s["threads"] for s in scaling}):
        for policy in POLICIES:
            pts = sorted((s["n"], s["build_ms"], s["bytes"]) for s in scaling
                         if s["policy"] == policy and s["threads"] == threads)
            if not pts:
                continue
            k = fit_exponent([(n, t) for n, t, _ in pts])
            exponents[(policy, threads)] = k
            if (policy, threads) == ("binned16", 1):  # what N log N alone fits at the same sizes
                n_log_n_exponent = fit_exponent([(n, n * math.log(n)) for n, _, _ in pts])
            style = "-" if threads == 1 else ":"
            axes[0].plot([p[0] for p in pts], [p[1] for p in pts], style, marker=MARKERS[policy],
                         color=COLORS[policy], label=f"{policy}, {threads} thr: N^{k:.2f}")
            if threads == 1:
                axes[1].plot([p[0] for p in pts], [p[2] for p in pts], "-", marker=MARKERS[policy],
                             color=COLORS[policy], label=policy)
    for ax, ylabel in [(axes[0], "build time (ms)"), (axes[1], "memory (bytes)")]:
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("triangles (random soup)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_title("Build time vs N (leaf 4, float; exponent fitted for N >= 16k)", fontsize=10)
    axes[1].set_title("Tree memory vs N", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return exponents, n_log_n_exponent


# The wide-traversal issue's targets, each checked per scene from the same run.
REAL_MESHES = ["bunny", "armadillo", "elephant", "fandisk"]
MILLION_SCENES = ["instanced16", "soup1M"]
DEFAULT = "binned16-L4-float-wt"


def targets(rows, exponents, n_log_n_exponent, all_threads):
    """Rows of (target, scene, measured, goal, met) for the summary."""
    out = []

    def check(target, scene, value, goal, at_least):
        if value is None or value == "":
            return
        met = value >= goal if at_least else value <= goal
        out.append([target, scene, f"{value:.3f}", (">= " if at_least else "<= ") + f"{goal:g}", "yes" if met else "no"])

    for scene in scenes_of(rows):
        r = rows.get((scene, DEFAULT))
        if not r:
            continue
        primary_goal = 1.3 if scene in REAL_MESHES else 1.0 if scene in MILLION_SCENES else None
        if primary_goal:
            check("primary closest, 1 thread, x Embree", scene, r.get("primary-closest_vs_embree_medium_1t"),
                  primary_goal, True)
        check("incoherent closest, 1 thread, x Embree", scene, r.get("incoherent-closest_vs_embree_medium_1t"), 1.0,
              True)
        check("shadow any-hit, 1 thread, x Embree", scene, r.get("shadow-any_vs_embree_medium_1t"), 1.2, True)
        e = rows.get((scene, "embree-medium"), {})
        if r.get("bytes") and e.get("bytes"):
            check("memory, x Embree (its buffers shared)", scene, r["bytes"] / e["bytes"], 1.0, False)
        check("build time, 1 thread, x Embree", scene, r.get("build_ms_1t_vs_embree_medium"), 1.0, False)
        if all_threads >= 2:
            check(f"build time, {all_threads} threads, x Embree", scene, r.get("build_ms_all_vs_embree_medium"), 1.0,
                  False)
        d = rows.get((scene, "binned16-L4-double-wt"), {})
        for q in ["primary-closest", "incoherent-closest", "shadow-any"]:
            if d.get(f"{q}_mrays_1t") and r.get(f"{q}_mrays_1t"):
                check(f"{q}, double / float", scene, d[f"{q}_mrays_1t"] / r[f"{q}_mrays_1t"], 0.7, True)
        if all_threads >= 2:
            for q in ["primary-closest", "incoherent-closest", "shadow-any"]:
                one, many = r.get(f"{q}_mrays_1t"), r.get(f"{q}_mrays_all")
                if one and many:
                    check(f"{q}, {all_threads} threads / 1 thread", scene, many / one, 1.9, True)
        excess = r.get("sah_excess_pct")
        check("binned SAH cost / sweep SAH cost", scene, None if excess is None else 1 + excess / 100, 1.02, False)
    k = exponents.get(("binned16", 1))
    if k is not None and not math.isnan(k):
        out.append(["build time exponent (binned, 1 thread, N >= 16k)", "soup", f"{k:.2f}",
                    f"N log N: {n_log_n_exponent:.2f}", "shown"])
    return out


def md_table(header, lines):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in line) + " |" for line in lines]
    return "\n".join(out)


def num(v, digits=3):
    if v is None or v == "":
        return "–"
    return f"{v:.{digits}g}"


def flags_table(path):
    """The default tree built with -march=native and without -m flags (bench/run.sh): medians
    over the alternating rounds of bvh_trace_probe's Mrays/s and of its ratio to Embree."""
    if not os.path.exists(path):
        return []
    runs = {}  # (scene, rays, flags) -> lists
    kernels = {}
    flags = scene = None
    with open(path) as f:
        for line in f:
            m = re.match(r"== (\w+) (\S+) round", line)
            if m:
                flags, scene = m.group(1), m.group(2)
                continue
            m = re.search(r"\((?:default tree, )?(\w+) kernels\)", line)
            if m and flags:
                kernels[flags] = m.group(1)
            m = re.match(r"\s+(primary closest|incoherent closest|shadow any)\s.*ours\s+([\d.]+) Mrays/s.*?ratio ([\d.]+)", line)
            if m and flags:
                entry = runs.setdefault((scene, m.group(1), flags), {"mrays": [], "ratio": [], "robust": []})
                entry["mrays"].append(float(m.group(2)))
                entry["ratio"].append(float(m.group(3)))
                robust = re.search(r"robust Embree\s+[\d.]+ Mrays/s ratio ([\d.]+)", line)
                if robust:
                    entry["robust"].append(float(robust.group(1)))
    if not runs:
        return []
    body = []
    for scene in sorted({k[0] for k in runs}):
        for rays in ["primary closest", "incoherent closest", "shadow any"]:
            native, baseline = runs.get((scene, rays, "native")), runs.get((scene, rays, "baseline"))
            if not native or not baseline:
                continue
            n, b = statistics.median(native["mrays"]), statistics.median(baseline["mrays"])
            robust = num(statistics.median(native["robust"]), 2) if native["robust"] else "–"
            body.append([scene, rays, num(n), num(statistics.median(native["ratio"]), 2), robust, num(b),
                         num(statistics.median(baseline["ratio"]), 2), num(b / n, 3)])
    rounds = max(len(v["mrays"]) for v in runs.values())
    return ["## Compiler flags: -march=native against none (run-time dispatch)", "",
            f"bvh_trace_probe (1 thread, 128 x 128 rays, Embree MEDIUM in the same process), built with "
            f"-march=native ({kernels.get('native', '?')} kernels) and with the project's flags alone "
            f"({kernels.get('baseline', '?')} kernels, chosen at run time); medians of {rounds} alternating "
            f"processes. \"vs robust\": against Embree with RTC_SCENE_FLAG_ROBUST (its conservative mode).", "",
            md_table(["scene", "rays", "native Mrays/s", "vs Embree", "vs robust", "baseline Mrays/s", "vs Embree",
                      "baseline / native"], body), ""]


def load_animation(path):
    """bvh_animate's CSV (bench/run.sh): a dict of columns, or None when it was not run."""
    if not os.path.exists(path):
        return None
    with open(path) as f:
        rows = list(csv.DictReader(f))
    if not rows:
        return None
    return {k: [float(r[k]) for r in rows] for k in rows[0]}


def plot_animation(path, a):
    """Trace speed of the refitted tree relative to a tree rebuilt every frame, and the ratio
    of their SAH costs, frame by frame; Embree's refitted scene on the same rays beside it."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.2))
    frames = a["frame"]
    for key, label, style in [("primary", "primary rays", "-"), ("incoherent", "incoherent rays", "--")]:
        left.plot(frames, [r / b for r, b in zip(a[key + "_refit_mrays"], a[key + "_rebuild_mrays"])], style,
                  color="C0", label=f"ours refitted, {label}")
        if any(a[key + "_embree_refit_mrays"]):
            left.plot(frames, [e / b for e, b in zip(a[key + "_embree_refit_mrays"], a[key + "_rebuild_mrays"])],
                      style, color="C3", label=f"Embree refitted, {label}")
    left.axhline(1.0, color="gray", lw=0.8)
    left.set_xlabel("frame (the twist grows every frame)")
    left.set_ylabel("trace speed / ours rebuilt every frame")
    left.legend(fontsize=8)
    left.grid(alpha=0.3)
    right.plot(frames, [r / b for r, b in zip(a["sah_refit"], a["sah_rebuild"])], color="C0")
    right.set_xlabel("frame")
    right.set_ylabel("SAH cost refitted / rebuilt")
    right.grid(alpha=0.3)
    fig.suptitle("Animated bunny, 1 thread: refit every frame against rebuild every frame")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def animation_table(a):
    if not a:
        return []
    med = statistics.median
    n = len(a["frame"])
    lines = ["## Animation: refit against rebuild", "",
             f"bvh_animate (bench/animate.cpp): the bunny twisted a little more every frame for {n} frames, "
             "1 thread; per-frame medians (ms), and the refitted tree against one rebuilt every frame.", "",
             md_table(["", "ours refit", "ours rebuild", "Embree refit", "Embree MEDIUM build"],
                      [["time per frame (ms)", num(med(a["refit_ms"])), num(med(a["rebuild_ms"])),
                        num(med(a["embree_refit_ms"])), num(med(a["embree_build_ms"]))]]), ""]
    body = []
    for i in sorted({0, n // 10, n // 4, n // 2, n - 1}):
        body.append([int(a["frame"][i]), num(a["sah_refit"][i] / a["sah_rebuild"][i], 3),
                     num(a["primary_refit_mrays"][i] / a["primary_rebuild_mrays"][i], 3),
                     num(a["incoherent_refit_mrays"][i] / a["incoherent_rebuild_mrays"][i], 3)])
    lines += [md_table(["frame", "SAH refitted / rebuilt", "primary speed refitted / rebuilt",
                        "incoherent speed refitted / rebuilt"], body), ""]
    return lines


def summary(path, rows, scaling, exponents, n_log_n_exponent, context, machine, all_threads):
    scenes = scenes_of(rows)
    lines = ["# bvh_bench results", ""]
    if machine:
        lines += ["```", machine.strip(), f"flags: {context.get('bvh_bench_flags', '?')}",
                  f"embree: {context.get('bvh_bench_embree', '?')}", "```", ""]
    lines += ["## Headline: default tree (binned SAH 16 bins, 32 above 128 primitives, leaf 4, float, watertight) vs Embree 3 medium", "",
              "Ratios > 1: ours is faster (throughput) — for build, ours/Embree time (< 1: ours faster).", ""]
    head = ["scene", "tris", "build ms 1t", "Embree ms 1t", "build ratio", "rebuild ms 1t"]
    for q in ["primary-closest", "incoherent-closest", "shadow-any"]:
        head += [f"{q} Mrays/s 1t", "vs Embree"]
    body = []
    for scene in scenes:
        r = rows.get((scene, "binned16-L4-float-wt"))
        e = rows.get((scene, "embree-medium"), {})
        if not r:
            continue
        line = [scene, f"{int(r.get('triangles', 0)):,}", num(r.get("build_ms_1t")), num(e.get("build_ms_1t")),
                num(r.get("build_ms_1t_vs_embree_medium"), 2), num(r.get("rebuild_ms_1t"))]
        for q in ["primary-closest", "incoherent-closest", "shadow-any"]:
            line += [num(r.get(f"{q}_mrays_1t")), num(r.get(f"{q}_vs_embree_medium_1t"), 2)]
        body.append(line)
    lines += [md_table(head, body), ""]
    lines += ["## Targets of the wide-traversal issue (default tree: binned SAH 16/32 bins, leaf 4, float)", "",
              "Trace ratios: our Mrays/s over Embree MEDIUM's; build ratios: our time over Embree's; "
              "the build-time exponent is shown beside that of N log N over the same sizes.", ""]
    lines += [md_table(["target", "scene", "measured", "goal", "met"], targets(rows, exponents, n_log_n_exponent, all_threads)), ""]
    lines += ["## Traversal layouts: binary, 4-wide and 8-wide (binned SAH 16/32, leaf 4, watertight, 1 thread)", "",
              "The same binary tree, collapsed into nodes of 2, 4 or 8 children. 'nodes/ray' counts the walk's "
              "sequential node visits; bytes per triangle: everything the queries read (Embree: its BVH and "
              "leaves, the vertex and index buffers being the application's).", ""]
    head = ["scene", "scalar", "width", "B/tri"]
    for q in ["primary-closest", "incoherent-closest", "shadow-any"]:
        head += [f"{q} Mrays/s", "vs Embree", "nodes/ray"]
    body = []
    for scene in scenes:
        for scalar in ["float", "double"]:
            for width in [2, 4, 8]:
                impl = f"binned16-L4-{scalar}-wt" + ("" if width == DEFAULT_WIDTH[scalar] else f"-W{width}")
                r = rows.get((scene, impl))
                if not r:
                    continue
                line = [scene, scalar, width, num(r.get("bytes_per_triangle"))]
                for q in ["primary-closest", "incoherent-closest", "shadow-any"]:
                    line += [num(r.get(f"{q}_mrays_1t")), num(r.get(f"{q}_vs_embree_medium_1t"), 2),
                             num(r.get(f"{q}_nodes_per_ray"))]
                body.append(line)
        e = rows.get((scene, "embree-medium"))
        if e:
            line = [scene, "float", "Embree", num(e.get("bytes_per_triangle"))]
            for q in ["primary-closest", "incoherent-closest", "shadow-any"]:
                line += [num(e.get(f"{q}_mrays_1t")), "1", "–"]
            body.append(line)
    lines += [md_table(head, body), ""]
    lines += flags_table(os.path.join(os.path.dirname(path), "flags.txt"))
    lines += [f"## All cores ({all_threads} threads), default tree vs Embree medium", ""]
    head = (["scene", "build ms", "Embree ms", "rebuild ms"] + [f"{q} Mrays/s" for q in QUERIES] +
            ["vs Embree (primary/incoherent/shadow)"])
    body = []
    for scene in scenes:
        r = rows.get((scene, "binned16-L4-float-wt"))
        e = rows.get((scene, "embree-medium"), {})
        if not r:
            continue
        ratios = "/".join(num(r.get(f"{q}_vs_embree_medium_all"), 2) for q in
                          ["primary-closest", "incoherent-closest", "shadow-any"])
        body.append([scene, num(r.get("build_ms_all")), num(e.get("build_ms_all")), num(r.get("rebuild_ms_all"))] +
                    [num(r.get(f"{q}_mrays_all")) for q in QUERIES] + [ratios])
    lines += [md_table(head, body), ""]
    lines += ["## Policies (leaf 4, float, watertight, 1 thread)", ""]
    head = ["scene", "policy", "build ms", "SAH", "SAH excess %", "nodes", "depth", "MB",
            "primary Mrays/s", "incoherent Mrays/s", "shadow Mrays/s", "nodes/ray (inc.)", "prims/ray (inc.)"]
    body = []
    for scene in scenes:
        for policy in POLICIES + ["embree-medium", "embree-high"]:
            impl = policy if policy.startswith("embree") else f"{policy}-L4-float-wt"
            r = rows.get((scene, impl))
            if not r:
                continue
            body.append([scene, policy, num(r.get("build_ms_1t")), num(r.get("sah"), 4), num(r.get("sah_excess_pct"), 3),
                         num(r.get("nodes"), 4), num(r.get("depth"), 3),
                         num(r["bytes"] / 1e6 if r.get("bytes") else None),
                         num(r.get("primary-closest_mrays_1t")), num(r.get("incoherent-closest_mrays_1t")),
                         num(r.get("shadow-any_mrays_1t")), num(r.get("incoherent-closest_nodes_per_ray")),
                         num(r.get("incoherent-closest_prims_per_ray"))])
    lines += [md_table(head, body), ""]
    lines += ["## Errors against the long-double brute force (leaf 4)", "",
              "Counts over the judged rays (closest: half primary, half incoherent; shadow: any hit). "
              "'excused' = the reference itself calls the ray ambiguous at 64 float ulps.", ""]
    head = ["scene", "impl", "rays", "missed", "spurious", "wrong prim", "wrong t", "excused", "shadow wrong",
            "max rel Δt", "mean rel Δt", "incoherent ns/ray"]
    body = []
    for (scene, impl), r in rows.items():
        if "max_rel_dt" not in r or (r["test"] != "embree" and (r["leaf"] != 4 or r["layout_variant"])) or r["policy"] not in (
                "binned16", "embree-medium", "embree-high"):
            continue
        speed = r.get("incoherent-closest_mrays_1t")
        body.append([scene, impl, r.get("error_rays", "")] +
                    [int(float(r.get(k) or 0)) for k in ["missed", "spurious", "wrong_primitive", "wrong_t", "excused",
                                                         "shadow_wrong"]] +
                    [num(float(r["max_rel_dt"] or 0), 2), num(float(r["mean_rel_dt"] or 0), 2),
                     num(1e3 / speed if speed else None)])
    lines += [md_table(head, body), ""]
    lines += ["## Build-time scaling (random soup, leaf 4, float)", ""]
    head = ["policy", "threads", "fitted exponent (N >= 16k)", "largest N", "ms at largest N", "bytes/triangle"]
    body = []
    for (policy, threads), k in sorted(exponents.items(), key=lambda kv: (kv[0][1], POLICIES.index(kv[0][0]))):
        pts = sorted((s["n"], s["build_ms"], s["bytes"]) for s in scaling
                     if s["policy"] == policy and s["threads"] == threads)
        n, t, b = pts[-1]
        body.append([policy, threads, f"{k:.2f}", f"{n:,}", num(t), num(float(b) / n if b else None)])
    lines += [md_table(head, body), ""]
    with open(path, "w") as f:
        f.write("\n".join(lines))


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "results")
    context, runs = load(os.path.join(out, "bench.json"))
    rows, scaling, all_threads = collect(runs)
    scenes = scenes_of(rows)
    cols = columns()
    write_csv(os.path.join(out, "results.csv"), list(rows.values()), cols)
    write_csv(os.path.join(out, "scaling.csv"), sorted(scaling, key=lambda s: (s["threads"], s["policy"], s["n"])),
              ["impl", "policy", "threads", "n", "build_ms", "bytes"])
    if scenes:
        plot_pareto(os.path.join(out, "pareto.png"), rows, scenes)
        plot_errors(os.path.join(out, "error_vs_time.png"), rows, scenes)
    exponents, n_log_n_exponent = (plot_scaling(os.path.join(out, "scaling.png"), scaling) if scaling
                                   else ({}, float("nan")))
    machine = ""
    if os.path.exists(os.path.join(out, "machine.txt")):
        with open(os.path.join(out, "machine.txt")) as f:
            machine = f.read()
    summary(os.path.join(out, "summary.md"), rows, scaling, exponents, n_log_n_exponent, context, machine, all_threads)
    animation = load_animation(os.path.join(out, "animate.csv"))
    if animation:
        plot_animation(os.path.join(out, "animation.png"), animation)
        with open(os.path.join(out, "summary.md"), "a") as f:
            f.write("\n".join(animation_table(animation)))
    print(f"wrote results.csv ({len(rows)} rows), scaling.csv, plots and summary.md to {out}")


if __name__ == "__main__":
    main()
