#!/usr/bin/env python3
"""Growth of each visibility method with the triangle count, from visibility_bench.

  plot_growth.py BENCH_DIR OUT_DIR

Reads BENCH_DIR/visibility_bench.json (and machine.json when present) and
writes OUT_DIR/visibility.png (log-log time and peak memory against
triangles, one line per method) and OUT_DIR/visibility.md (the table, the
skipped cases with their reasons, and the fitted growth exponent of every
method: least squares of log t on log n over the sizes it ran, t the
process's CPU time per frame, counter cpu_ms, which other load on a shared
machine does not inflate as it does wall time). Both files
are generated; rerun tools/bench (or this script) instead of editing them.
"""
import math
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_data as bd  # noqa: E402

NAME = re.compile(r"BM_Visibility/([\w-]+)/triangles:(\d+)/threads:(\d+)")
CUTTING = ("painter", "bsp")  # the methods that cut triangles into pieces
TESTING = ("painter", "hidden-line")  # the methods that count pair tests
METHOD_ORDER = ["zbuffer", "zbuffer-reference", "painter", "bsp", "warnock", "hidden-line"]


def load(bench_dir):
    """(context, machine, {(method, n): case}) with each case's fastest run or its skip."""
    context, benchmarks = bd.load_benchmarks(bench_dir, "visibility_bench.json",
                                             "plot_growth.py")
    cases = {}
    for b in benchmarks:
        m = NAME.match(b.get("run_name", b["name"]))
        if not m or b.get("aggregate_name") not in (None, "min"):
            continue
        key = (m.group(1), int(m.group(2)))
        case = cases.setdefault(key, {"threads": int(m.group(3))})
        if b.get("error_occurred"):
            case.setdefault("skip", b.get("error_message", "skipped"))
            continue
        wall = bd.ms(b)
        t = b.get("cpu_ms", wall)
        if "ms" not in case or t < case["ms"]:
            case.update(b, ms=t, wall_ms=wall)
            case.pop("skip", None)
    return context, bd.load_machine(bench_dir), cases


def fit(points):
    """Slope and intercept of log y on log x by least squares; None below 2 points."""
    pts = [(math.log(x), math.log(y)) for x, y in points if x > 0 and y and y > 0]
    if len(pts) < 2:
        return None
    mx = sum(p[0] for p in pts) / len(pts)
    my = sum(p[1] for p in pts) / len(pts)
    sxx = sum((p[0] - mx) ** 2 for p in pts)
    slope = sum((p[0] - mx) * (p[1] - my) for p in pts) / sxx
    return slope, my - slope * mx


def methods(cases):
    present = {m for m, _ in cases}
    return [m for m in METHOD_ORDER if m in present] + sorted(present - set(METHOD_ORDER))


def series(cases, method, field):
    return sorted((n, c[field]) for (m, n), c in cases.items()
                  if m == method and c.get(field) is not None and c[field] > 0)


def short(n):
    return f"{n // 1000000}M" if n >= 1000000 else f"{n // 1000}k" if n >= 1000 else str(n)


def size_range(points):
    return f"{short(points[0][0])}–{short(points[-1][0])}" if points else "—"


def num(x, digits=1):
    if x is None:
        return "—"
    if abs(x) >= 1e6:
        return f"{x / 1e6:.{digits}f}M"
    if abs(x) >= 1e4:
        return f"{x / 1e3:.0f}k"
    return f"{x:.{digits}f}" if x != int(x) else str(int(x))


def caption(context, machine, cases):
    isas = sorted({c.get("label", "?") for c in cases.values() if "label" in c})
    load = context.get("load_avg")
    load_text = ", ".join(f"{x:.2f}" for x in load) if load else "?"
    start = machine.get("load_start")
    # machine.json is tools/bench's; a visibility_bench run of its own has only its context.
    if start and machine.get("date", "")[:10] == context.get("date", "")[:10]:
        load_text += f" (tools/bench start {start}, end {machine.get('load_end', '?')})"
    return (f"{machine.get('cpu', context.get('host_name', '?'))}, "
            f"{machine.get('cores', context.get('num_cpus', '?'))} cores, labels "
            f"{', '.join(isas) or '?'}, 1 thread, {context.get('date', '?')}; "
            f"load average {load_text} (1, 5, 15 min, when the binary started)")


def plot(cases, out_dir, text):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    panels = [("ms", "CPU milliseconds per frame", 1.0),
              ("peak_bytes", "peak RSS added (MB)", 1e-6)]
    for ax, (field, ylabel, scale) in zip(axes, panels):
        for m in methods(cases):
            pts = series(cases, m, field)
            if not pts:
                continue
            f = fit(pts)
            label = m + (f" (slope {f[0]:.2f})" if f else "")
            skipped = sorted(n for (mm, n), c in cases.items() if mm == m and "skip" in c)
            if skipped:
                label += ", skipped " + ", ".join(short(n) for n in skipped)
            ax.plot([p[0] for p in pts], [p[1] * scale for p in pts], marker="o", label=label)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("triangles n (soup, edge 0.02·(10⁶/n)^(1/3), 512×512)")
        ax.set_ylabel(ylabel)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    never = [m for m in methods(cases) if not series(cases, m, "ms")]
    if never:
        axes[0].text(0.98, 0.02, "not run at any size: " + ", ".join(never) +
                     " (visibility.md says why)", transform=axes[0].transAxes, ha="right",
                     fontsize=8)
    axes[0].set_title("time per frame")
    axes[1].set_title("memory")
    fig.text(0.01, 0.005, text, fontsize=7, alpha=0.7)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    path = os.path.join(out_dir, "visibility.png")
    fig.savefig(path + ".tmp.png", dpi=100)
    plt.close(fig)
    os.replace(path + ".tmp.png", path)


def table(header, rows, align):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    out += ["| " + " | ".join(str(x) for x in r) + " |" for r in rows]
    return out + [""]


def page(context, machine, cases, text):
    lines = ["# Visibility methods: growth with the triangle count", "",
             "Generated by `tools/plot_growth.py` from `bench/visibility_bench.json` "
             "(`bench/visibility_bench.cpp`, run by `tools/bench`); do not edit by hand. "
             "Plot: [visibility.png](visibility.png).", "",
             f"Measured on {text}. The machine is shared: times carry noise, compare ratios.", "",
             "Scene family: n independent triangles (WORKLOADS.md's soup, seed 1) with centres "
             "uniform in [-1,1]³ and edge 0.02·(10⁶/n)^⅓, so that interpenetrations per triangle "
             "are the same at every size (1M is `soup_1m`); the canonical camera at aspect 1, "
             "512×512, 1 sample, f32-reversed depth, 1 thread. Memory is the peak resident set the"
             " frame adds over the process before it (Linux VmHWM after clear_refs); glibc's free "
             "memory is returned to the system first (malloc_trim), so reuse is counted too. Up to"
             " 10k the frame's own buffers (512² samples, ≈ 5 MB each) dominate, which flattens "
             "the memory exponents. The fastest repetition is shown where several ran. A size is "
             "skipped, with the reason, when the extrapolation from the method's two largest "
             "smaller sizes exceeds a limit: the run mode's CPU time per frame (quick 20 s, "
             "default 120 s, full 900 s), 4 GB of memory, or the painter's 2^28 pair tests (beyond"
             " which it stops with an Error).", "",
             "## Growth exponents", "",
             "Least squares of log(t) on log(n) over the sizes each method ran (t ∝ n^k), t the "
             "process's CPU time per frame (1 thread: the frame's work; wall time on a shared "
             "machine also counts the waits for a core); the memory exponent likewise over the "
             "sizes with a non-zero peak. Small sizes carry per-frame constants (the "
             "512×512 clear, setup), so k over 1k–1M understates the growth at large n: the "
             "last column is the local exponent between the two largest sizes measured.", ""]
    rows = []
    for m in methods(cases):
        t, b = series(cases, m, "ms"), series(cases, m, "peak_bytes")
        ft, fb, fl = fit(t), fit(b), fit(t[-2:])
        rows.append([m, f"{ft[0]:.2f}" if ft else "—", size_range(t) if ft else "—",
                     f"{fb[0]:.2f}" if fb else "—", size_range(b) if fb else "—",
                     f"{fl[0]:.2f} ({size_range(t[-2:])})" if fl else "—"])
    lines += table(["method", "time exponent k", "over", "memory exponent", "over",
                    "local k, largest sizes"], rows, ["---", "---:", "---", "---:", "---", "---:"])
    lines += ["## Measurements", ""]
    rows = []
    for m in methods(cases):
        for n in sorted(n for mm, n in cases if mm == m):
            c = cases[(m, n)]
            if "skip" in c:
                rows.append([m, short(n), "—", "—", "—", "—", "—", "—", c["skip"]])
                continue
            peak = c.get("peak_bytes")
            rows.append([m, short(n), num(c["ms"], 2), num(c["wall_ms"], 2),
                         num(peak / 1e6, 1) if peak is not None and peak >= 0 else "?",
                         num(c.get("pieces")),
                         num(c.get("splits")) if m in CUTTING else "—",
                         num(c.get("pair_tests")) if m in TESTING else "—",
                         c.get("label", "")])
    lines += table(["method", "triangles", "CPU ms/frame", "wall ms", "peak MB", "pieces",
                    "splits", "pair tests", "label / skipped"], rows,
                   ["---", "---:", "---:", "---:", "---:", "---:", "---:", "---:", "---"])
    lines += ["pieces: triangles after cuts (painter fragments, BSP pieces), for "
              "hidden-line the visible and hidden edge pieces; splits: cuts made; pair tests: "
              "the painter's overlap tests, hidden-line's edge-against-triangle tests. Skipped "
              "cases were not run: the prediction from the method's smaller sizes, or the "
              "method itself, gave the reason shown.", ""]
    return lines


def main(argv):
    if len(argv) != 3:
        sys.exit("usage: plot_growth.py BENCH_DIR OUT_DIR")
    path = os.path.join(argv[1], "visibility_bench.json")
    if not os.path.exists(path):
        print(f"plot_growth.py: {path} not found; visibility.* not written", file=sys.stderr)
        return
    context, machine, cases = load(argv[1])
    if not cases:
        print(f"plot_growth.py: {path} holds no BM_Visibility cases", file=sys.stderr)
        return
    text = caption(context, machine, cases)
    plot(cases, argv[2], text)
    out = os.path.join(argv[2], "visibility.md")
    with open(out + ".tmp", "w") as fh:
        fh.write("\n".join(page(context, machine, cases, text)))
    os.replace(out + ".tmp", out)


if __name__ == "__main__":
    main(sys.argv)
