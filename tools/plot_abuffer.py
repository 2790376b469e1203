#!/usr/bin/env python3
"""A-buffer vs MSAA vs supersampled z-buffer: table and plot from abuffer_bench.

  plot_abuffer.py BENCH_DIR OUT_DIR

Reads BENCH_DIR/abuffer_bench*.json (Google Benchmark JSON of
bench/abuffer_bench.cpp, one file or one per part of a split run) and BENCH_DIR/machine.json when tools/bench wrote one
(else the benchmark's own context), writes OUT_DIR/abuffer.md (every case:
time, memory per pixel, peak RSS, error against truth, insertions per core
second; the issue's cost targets checked) and OUT_DIR/abuffer.png (colour error
versus frame time, log axes, one line per method and workload, points labelled
by sample count). Generated: do not edit the outputs by hand.
"""
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_data as bd  # noqa: E402

NAME = re.compile(r"BM_(\w+)/(\w+)/samples:(\d+)")
METHODS = {"ZBuffer": "z-buffer", "ABuffer": "A-buffer", "Msaa": "MSAA z-buffer",
           "Supersample": "supersampled z-buffer", "OrderExact": "A-buffer (order run)",
           "OrderZmin": "A-buffer, zmin order (order run)"}
SCENES = ["glass", "glass_cross", "sphere_1m", "soup_1m"]
PLOT_SCENES = ["glass", "sphere_1m", "soup_1m"]


def load(bench_dir):
    # abuffer_bench.json, or one file per part of a split run
    # (abuffer_bench.PART.json), merged.
    context, benchmarks = bd.load_benchmarks(bench_dir, "abuffer_bench*.json", "plot_abuffer.py")
    rows = {}
    for b in benchmarks:
        # Single runs, or the median of tools/bench's repetitions (it reports
        # aggregates only); of several, the fastest (noisy shared machine).
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        m = NAME.match(b.get("run_name", b["name"]))
        if not m:
            continue
        key = (m.group(2), m.group(1), int(m.group(3)))
        if b.get("error_occurred"):
            rows.setdefault(key, {"skipped": b.get("error_message", "skipped")})
            continue
        old = rows.get(key)
        if old is None or "skipped" in old or b["real_time"] < old["real_time"]:
            rows[key] = b
    return context, bd.load_machine(bench_dir), rows


def machine_lines(context, machine):
    cpu = machine.get("cpu")
    if not cpu:
        # No tools/bench machine.json: this machine's CPU (the benchmark runs
        # and the table are made on the same machine).
        cpu = context.get("host_name", "?")
        if os.path.exists("/proc/cpuinfo"):
            with open("/proc/cpuinfo") as fh:
                names = [l.split(":", 1)[1].strip() for l in fh if l.startswith("model name")]
            cpu = names[0] if names else cpu
    cores = machine.get("cores") or context.get("num_cpus", "?")
    simd = machine.get("cpu_simd", "")
    date = machine.get("date") or context.get("date", "?")
    load = machine.get("load_start")
    if load is None and context.get("load_avg"):
        load = " ".join(f"{x:.2f}" for x in context["load_avg"])
    return [f"- machine: {cpu}, {cores} CPUs{', SIMD ' + simd if simd else ''}",
            f"- date: {date}; load average when the run started: {load or '?'}"
            " (the machine is shared: absolute times are noisy, ratios less so)"]


def fmt(x, digits=1):
    if x is None:
        return "–"
    if abs(x) >= 1000:
        return f"{x:,.0f}".replace(",", " ")
    return f"{x:.{digits}f}"


def sci(x):
    return "–" if x is None else f"{x:.2e}"


def table(rows):
    out = ["| scene | method | samples | frame ms | raster ms | resolve ms | × z-buffer 1 |"
           " bytes/px avg | worst | peak RSS MB | coverage error % | colour RMS | colour max |"
           " overflow px | insertions / core·s |",
           "|" + "---|" * 15]
    for scene in SCENES:
        base = rows.get((scene, "ZBuffer", 1))
        keys = sorted((k for k in rows if k[0] == scene),
                      key=lambda k: (k[1] != "ZBuffer", list(METHODS).index(k[1]), k[2]))
        for key in keys:
            r = rows[key]
            method = METHODS[key[1]]
            if "skipped" in r:
                out.append(f"| {scene} | {method} | {key[2]} | skipped: {r['skipped']} |"
                           + " |" * 11)
                continue
            ratio = r["real_time"] / base["real_time"] if base and "skipped" not in base else None
            ins = r.get("insertions_per_core_s")
            out.append("| " + " | ".join([
                scene, method, str(key[2]), fmt(r["real_time"]), fmt(r.get("raster_ms")),
                fmt(r.get("resolve_ms")), fmt(ratio, 2), fmt(r.get("bytes_per_pixel_avg")),
                fmt(r.get("bytes_per_pixel_worst")), fmt(r.get("peak_rss_mb")),
                fmt(100.0 * r.get("coverage_error", 0.0), 3), sci(r.get("colour_rms")),
                sci(r.get("colour_max")),
                fmt(r.get("overflow_pixels"), 0) if "overflow_pixels" in r else "–",
                f"{ins / 1e6:.1f} M" if ins else "–"]) + " |")
    return out


def targets(rows):
    def t(key):
        r = rows.get(key)
        return None if r is None or "skipped" in r else r

    out = []
    a, z, ss = (t(("sphere_1m", "ABuffer", 16)), t(("sphere_1m", "ZBuffer", 1)),
                t(("sphere_1m", "Supersample", 16)))
    if a and z:
        ratio = a["real_time"] / z["real_time"]
        out.append(f"- sphere_1m, A-buffer 16 / z-buffer 1: **{ratio:.2f}×** "
                   f"[target ≤ 2.5×: {'met' if ratio <= 2.5 else 'not met'}]")
    if a and ss:
        ratio = a["real_time"] / ss["real_time"]
        out.append(f"- sphere_1m, A-buffer 16 / supersampled 16: **{ratio:.2f}×** "
                   f"[target ≤ 0.5×: {'met' if ratio <= 0.5 else 'not met'}]")
    g = t(("glass", "ABuffer", 16))
    if g and g.get("insertions_per_core_s"):
        rate = g["insertions_per_core_s"] / 1e6
        out.append(f"- glass, A-buffer 16: **{rate:.2f} M** fragment insertions per core second "
                   f"in the tile stage [target ≥ 100 M: {'met' if rate >= 100 else 'not met'}]")
    return out


def order_section(rows):
    """The exact per-sample order against zmin (issue 17): frame time, and
    what the exact order keeps for its crossing pixels."""
    out = ["| scene | exact frame ms | zmin frame ms | exact / zmin | crossing pixels |"
           " samples ordered per sample | per-sample depths MB | coverage error % exact / zmin |",
           "|" + "---|" * 8]
    found = []
    for scene in ("glass", "glass_cross"):
        e, z = rows.get((scene, "OrderExact", 16)), rows.get((scene, "OrderZmin", 16))
        if not e or not z or "skipped" in e or "skipped" in z:
            continue
        ratio = e["real_time"] / z["real_time"]
        found.append((scene, ratio))
        out.append("| " + " | ".join([
            scene, fmt(e["real_time"]), fmt(z["real_time"]), f"{ratio:.3f}",
            fmt(e.get("crossing_pixels"), 0), fmt(e.get("samples_ordered"), 0),
            fmt(e.get("crossing_bytes", 0) / 1e6, 2),
            f"{100.0 * e.get('coverage_error', 0.0):.3f} / "
            f"{100.0 * z.get('coverage_error', 0.0):.3f}"]) + " |")
    if not found:
        return ["- (the order cases did not run)"]
    notes = []
    for scene, ratio in found:
        if scene == "glass":
            notes.append(f"- glass, exact order / zmin at 16 samples: **{ratio:.3f}×** "
                         f"[target ≤ 1.03×: {'met' if ratio <= 1.03 else 'not met'}]")
    return notes + [""] + out


def plot(rows, out_path, caption):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(PLOT_SCENES), figsize=(15, 5))
    styles = {"ABuffer": "o-", "Msaa": "s--", "Supersample": "^:", "ZBuffer": "kx"}
    for ax, scene in zip(axes, PLOT_SCENES):
        for method, style in styles.items():
            pts = sorted((k[2], r) for k, r in rows.items()
                         if k[0] == scene and k[1] == method and "skipped" not in r
                         and r.get("colour_rms", 0) > 0)
            if not pts:
                continue
            xs = [r["real_time"] for _, r in pts]
            ys = [r["colour_rms"] for _, r in pts]
            ax.plot(xs, ys, style, label=METHODS[method], markersize=6)
            for (n, _), x, y in zip(pts, xs, ys):
                ax.annotate(str(n), (x, y), textcoords="offset points", xytext=(4, 4),
                            fontsize=7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(scene)
        ax.set_xlabel("frame time, ms (1920×1080)")
        ax.set_ylabel("colour RMS error vs Embree truth")
        ax.grid(True, which="both", alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    fig.suptitle("Anti-aliasing: error versus time (labels: samples per pixel)")
    fig.text(0.01, 0.005, caption, fontsize=7, alpha=0.7)
    fig.tight_layout(rect=(0, 0.03, 1, 0.95))
    fig.savefig(out_path, dpi=110)


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    context, machine, rows = load(argv[1])
    if not rows:
        # tools/bench with a --filter that left abuffer_bench out: nothing to write.
        sys.stderr.write(f"plot_abuffer.py: no abuffer_bench results in {argv[1]}; "
                         "abuffer.md and abuffer.png left as they were\n")
        return 0
    threads = sorted({int(r.get("threads", 0)) for r in rows.values() if "skipped" not in r})
    isas = sorted({r.get("label", "") for r in rows.values() if "skipped" not in r} - {""})
    lines = ["# A-buffer vs MSAA vs supersampled z-buffer",
             "",
             "Generated by `tools/plot_abuffer.py` from `bench/abuffer_bench.cpp` "
             "(`tools/bench`, or `abuffer_bench --benchmark_out=DIR/abuffer_bench.json` and "
             "`tools/plot_abuffer.py DIR results`). Do not edit by hand.",
             ""]
    lines += machine_lines(context, machine)
    lines += [f"- threads: {', '.join(map(str, threads))}; SIMD target: {', '.join(isas)}",
              "- 1920×1080, flat shading, one run per case (tools/bench: the median of its "
              "repetitions), each timing a frame after a first untimed one (the renderer and "
              "frame reused, as a render loop does: the first frame also grows the memory they "
              "keep); frame = "
              "raster + resolve (shading, box filter or A-buffer resolve)",
              "- error against the Embree all-hits truth (every surface along each sample's "
              "ray, composited front to back) at the method's own sample positions, on the same "
              "camera at 480×270 (a quarter of the width and height: tracing 64 samples of every "
              "layer at 1080p would outlast the benchmark). Coverage error: samples whose "
              "surface list (A-buffer) or front surface (z-buffers) differs from the truth's; "
              "colour error over the pixels' RGB channels. A z-buffer treats transparent "
              "surfaces as opaque, hence its large colour error on glass. Against the truth "
              "at the same samples, the error measures how exactly each method resolves "
              "visibility there (edge samples within the fill rule's band), not how well "
              "N samples approximate the pixel's area.",
              "- memory per pixel: A-buffer lists (40 B per fragment + 5 B per pixel), "
              "z-buffers 20 B per sample; peak RSS is the process's over the case",
              "- insertions / core·s: fragment insertions divided by the tile stage's CPU "
              "time summed over its threads (raster.tiles_cpu; runs before it divided the "
              "wall time × threads, which other load on the machine inflates)",
              "- sample counts run (the others were left out of this run): " +
              "; ".join(f"{s} " + ", ".join(str(n) for n in sorted({k[2] for k in rows
                                                                  if k[0] == s}))
                        for s in SCENES if any(k[0] == s for k in rows)),
              "", "## Targets (issue 5)", ""]
    lines += targets(rows) or ["- (the cases the targets need did not run)"]
    lines += ["", "## Exact per-sample order against zmin (issue 17)", "",
              "A sample composites its surfaces in its own depth order wherever a pixel's "
              "fragments overlap in depth (`--abuffer-order exact`, the default); zmin sorts a "
              "pixel by one depth per fragment (Carpenter's). glass has nested shells that "
              "never cross (what the crossing test costs); glass_cross two shells that "
              "interpenetrate.", ""]
    lines += order_section(rows)
    lines += ["", "## Every case", ""] + table(rows)
    lines += ["", "![error versus time](abuffer.png)", ""]
    out_dir = argv[2]
    with open(os.path.join(out_dir, "abuffer.md"), "w") as fh:
        fh.write("\n".join(lines))
    caption = " ".join(machine_lines(context, machine)).replace("- ", "")
    plot(rows, os.path.join(out_dir, "abuffer.png"), caption[:200])
    print(f"wrote {out_dir}/abuffer.md and {out_dir}/abuffer.png")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
