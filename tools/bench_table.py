#!/usr/bin/env python3
"""Turns tools/bench's Google Benchmark JSON into results/bench.md.

  bench_table.py BENCH_DIR OUT.md

Reads every *_bench.json (medians over repetitions, or the single run of
--quick) and machine.json. peers_bench rows become tables of ms per frame,
Mtri/s and tessera/peer ratios, all from the same run; other binaries get a
plain table.
"""
import json
import os
import re
import sys

UNIT_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
NAME = re.compile(r"BM_(\w+)/mesh:(\d+)/threads:(\d+)/shade:(\d+)")
SHADING = {0: "depth", 1: "flat"}


def load_runs(path):
    """(context, [benchmark]) keeping the fastest of repeated runs (the "min"
    statistic peers_bench adds; contention on a shared machine only adds
    time), else the median, else the single run."""
    with open(path) as fh:
        data = json.load(fh)
    runs = data["benchmarks"]
    for statistic in ("min", "median"):
        chosen = [b for b in runs if b.get("aggregate_name") == statistic]
        if chosen:
            return data["context"], chosen
    return data["context"], [b for b in runs if b.get("run_type", "iteration") == "iteration"]


def ms(b):
    return b["real_time"] * UNIT_MS[b["time_unit"]]


def peer_records(runs):
    """{(family, workload, threads, shade): run} for peers_bench names."""
    records = {}
    for b in runs:
        m = NAME.match(b["run_name"] if "run_name" in b else b["name"])
        if not m:
            continue
        family, threads, shade = m.group(1), int(m.group(3)), int(m.group(4))
        workload = b.get("label", "?").split(" ")[0]
        b["mesh_index"] = int(m.group(2))
        records[(family, workload, threads, shade)] = b
    return records


def mtris(b):
    triangles = b.get("triangles")
    if triangles is None:
        return b.get("items_per_second", 0) / 1e6
    return triangles / (ms(b) * 1e3)


def fmt(x, digits=1):
    return "—" if x is None else f"{x:.{digits}f}"


def ratio(a, b):
    return None if a is None or b is None or b == 0 else a / b


def frame_tables(rec):
    index = {k[1]: b["mesh_index"] for k, b in rec.items()}
    workloads = sorted(index, key=index.get)
    get = lambda fam, w, t, s: ms(rec[(fam, w, t, s)]) if (fam, w, t, s) in rec else None
    # From the triangle count and the chosen time: the "min" row's own
    # items_per_second is the minimum rate, i.e. the slowest repetition.
    mtri = lambda fam, w, t, s: (mtris(rec[(fam, w, t, s)]) if (fam, w, t, s) in rec else None)
    cases = [(w, s, t) for w in workloads for s in (0, 1) for t in (1, 2)
             if any((f, w, t, s) in rec for f in ("Tiled_Frame", "Embree_PrimaryRays",
                                                   "Llvmpipe_Frame"))]
    head = ("| workload | shading | threads | reference (1 thread) | tiled | Embree rays "
            "| llvmpipe |")
    rule = "|---|---|---:|---:|---:|---:|---:|"
    out = ["## Frame time, ms (fastest repetition; lower is better)", "", head, rule]
    for w, s, t in cases:
        out.append(f"| {w} | {SHADING[s]} | {t} | {fmt(get('Reference_Frame', w, 1, s))} | "
                   f"{fmt(get('Tiled_Frame', w, t, s))} | "
                   f"{fmt(get('Embree_PrimaryRays', w, t, s))} | "
                   f"{fmt(get('Llvmpipe_Frame', w, t, s))} |")
    out += ["", "## Throughput, Mtri/s (input triangles per second of frame)", "", head, rule]
    for w, s, t in cases:
        out.append(f"| {w} | {SHADING[s]} | {t} | {fmt(mtri('Reference_Frame', w, 1, s), 2)} | "
                   f"{fmt(mtri('Tiled_Frame', w, t, s), 2)} | "
                   f"{fmt(mtri('Embree_PrimaryRays', w, t, s), 2)} | "
                   f"{fmt(mtri('Llvmpipe_Frame', w, t, s), 2)} |")
    out += ["", "## Ratios (time of tessera / time of peer: below 1 tessera is faster)", "",
            "| workload | shading | threads | speed-up tiled over reference | tiled / Embree | "
            "tiled / llvmpipe | reference / Embree | reference / llvmpipe |",
            "|---|---|---:|---:|---:|---:|---:|---:|"]
    for w, s, t in cases:
        ref, tiled = get("Reference_Frame", w, 1, s), get("Tiled_Frame", w, t, s)
        emb, gl = get("Embree_PrimaryRays", w, t, s), get("Llvmpipe_Frame", w, t, s)
        out.append(f"| {w} | {SHADING[s]} | {t} | {fmt(ratio(ref, tiled), 2)} | "
                   f"{fmt(ratio(tiled, emb), 2)} | {fmt(ratio(tiled, gl), 2)} | "
                   f"{fmt(ratio(ref, emb), 2)} | {fmt(ratio(ref, gl), 2)} |")
    out += ["", "## Embree BVH build (robust mode; not part of the ray frame)", "",
            "| workload | threads | ms | Mtri/s |", "|---|---:|---:|---:|"]
    for w in workloads:
        for t in (1, 2):
            if ("Embree_BvhBuild", w, t, 0) in rec:
                out.append(f"| {w} | {t} | {fmt(get('Embree_BvhBuild', w, t, 0))} | "
                           f"{fmt(mtri('Embree_BvhBuild', w, t, 0), 2)} |")
    out += ["", "## Sanity: every renderer draws the same picture", "",
            "Covered pixels of each frame divided by the scalar reference's; llvmpipe "
            "frames outside 1 ± 0.02 are reported as errors by the benchmark itself.", "",
            "| renderer | workload | threads | shading | covered px | vs reference | label |",
            "|---|---|---:|---|---:|---:|---|"]
    for (fam, w, t, s), b in sorted(rec.items()):
        if "covered_px" in b:
            extra = (f", {int(b['process_threads'])} process threads"
                     if "process_threads" in b else "")
            out.append(f"| {fam} | {w} | {t} | {SHADING[s]} | {int(b['covered_px'])} | "
                       f"{b['coverage_vs_reference']:.4f} | "
                       f"{b.get('label', '').split(' ', 1)[-1]}{extra} |")
    return out


def shared_machine_note(ctx):
    """A warning when other processes were running: load above the CPU count."""
    load = ctx.get("load_avg") or [0.0]
    cpus = ctx.get("num_cpus", 1)
    if load[0] <= cpus:
        return []
    return [f"- **The machine was shared**: load average {load[0]:.1f} on {cpus} hardware "
            "threads when the run started, so other processes took CPU time from every case "
            "(2-thread cases most) and the ratios carry that noise."]


def notes(rec):
    labels = {b.get("label", "") for k, b in rec.items() if k[0] == "Tiled_Frame"}
    out = []
    if labels and all("engine=reference" in label for label in labels):
        out.append("- The `tiled` column ran `engine=reference`: api::Renderer did not dispatch "
                   "Engine::kTiled in this build, so it fell back to the scalar reference "
                   "(which is single-threaded; `threads` does not change it).")
    isas = sorted({lab.split("isa=")[1].split()[0] for lab in labels if "isa=" in lab})
    if isas:
        out.append(f"- tessera SIMD target (stats.info isa): {', '.join(isas)}.")
    return out


def main(bench_dir, out_path):
    machine = {}
    if os.path.exists(os.path.join(bench_dir, "machine.json")):
        with open(os.path.join(bench_dir, "machine.json")) as fh:
            machine = json.load(fh)
    lines = ["# Benchmarks", "",
             "Generated by `tools/bench` from `results/bench/*.json`; do not edit by hand.", ""]
    for f in sorted(os.listdir(bench_dir)):
        if not f.endswith("_bench.json"):
            continue
        if os.path.getsize(os.path.join(bench_dir, f)) == 0:
            lines += [f"## {f[:-5]}", "", "No benchmark matched the filter.", ""]
            continue
        ctx, runs = load_runs(os.path.join(bench_dir, f))
        load = ", ".join(f"{x:.1f}" for x in ctx.get("load_avg", []))
        busy = shared_machine_note(ctx)
        lines += [f"## {f[:-5]}", "",
                  f"- Machine: {machine.get('cpu', '?')}, {ctx.get('num_cpus', '?')} hardware "
                  f"threads at {ctx.get('mhz_per_cpu', '?')} MHz; CPU SIMD: "
                  f"{machine.get('cpu_simd', '?').strip()}; load average at start: {load}.",
                  f"- Date {machine.get('date', ctx.get('date', '?'))}, commit "
                  f"{machine.get('commit', '?')}, {machine.get('mode', '?')} mode "
                  f"({ctx.get('library_build_type', '?')} build of Google Benchmark itself).",
                  ] + busy
        rec = peer_records(runs)
        if rec:
            lines += [
                  "- 1920×1080, one sample per pixel at the pixel centre, canonical camera "
                  "(terrain from (0, 1.2, 2.2)); meshes from scene::GenerateWorkload.",
                  "- Wall-clock time per frame. tessera: api::Renderer::Render (+ shade::Shade "
                  "for flat). Embree: truth::Tracer::Trace, rtcIntersect16 with the coherent "
                  "context flag, robust scene (+ the same shade::Shade for flat). llvmpipe: "
                  "glClear + glDrawElements + glFinish into a 1920×1080 FBO (RGBA8, 24-bit "
                  "depth), OpenGL 3.3 core on EGL surfaceless, mesh uploaded beforehand; "
                  "depth: colour writes off, empty fragment shader; flat: face normal from "
                  "derivatives, one light. llvmpipe threads: LP_NUM_THREADS.",
                  ] + notes(rec) + [""] + frame_tables(rec)
        else:
            lines += ["", "| benchmark | label | ms (median) | M items/s |", "|---|---|---:|---:|"]
            for b in runs:
                lines.append(f"| {b.get('run_name', b['name'])} | {b.get('label', '')} | "
                             f"{ms(b):.2f} | {b.get('items_per_second', 0) / 1e6:.2f} |")
        lines.append("")
    with open(out_path + ".tmp", "w") as fh:
        fh.write("\n".join(lines))
    os.replace(out_path + ".tmp", out_path)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
