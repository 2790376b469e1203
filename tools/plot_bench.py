#!/usr/bin/env python3
"""Plots peers_bench's frame times from tools/bench's JSON into a PNG.

  plot_bench.py BENCH_DIR OUT.png

One panel per shading mode; per workload, one bar per renderer and thread
count (log scale, milliseconds per frame, the fastest repetition).
"""
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_table import load_runs, ms, peer_records  # noqa: E402

SERIES = [("Reference_Frame", 1, "tessera reference"),
          ("Tiled_Frame", 1, "tessera tiled, 1 thread"),
          ("Tiled_Frame", 2, "tessera tiled, 2 threads"),
          ("Embree_PrimaryRays", 1, "Embree rays, 1 thread"),
          ("Embree_PrimaryRays", 2, "Embree rays, 2 threads"),
          ("Llvmpipe_Frame", 1, "llvmpipe, 1 thread"),
          ("Llvmpipe_Frame", 2, "llvmpipe, 2 threads")]


def main(bench_dir, out_path):
    path = os.path.join(bench_dir, "peers_bench.json")
    _, runs = load_runs(path)
    rec = peer_records(runs)
    index = {k[1]: b["mesh_index"] for k, b in rec.items()}
    workloads = sorted(index, key=index.get)
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.8), sharey=True)
    width = 0.8 / len(SERIES)
    for shade, ax in zip((0, 1), axes):
        for i, (family, threads, name) in enumerate(SERIES):
            xs, ys = [], []
            for j, w in enumerate(workloads):
                if (family, w, threads, shade) in rec:
                    xs.append(j + (i - len(SERIES) / 2 + 0.5) * width)
                    ys.append(ms(rec[(family, w, threads, shade)]))
            if xs:
                ax.bar(xs, ys, width, label=name)
        ax.set_xticks(range(len(workloads)), workloads)
        ax.set_yscale("log")
        ax.set_title(f"{'depth only' if shade == 0 else 'flat shading'}, 1920×1080")
        ax.grid(axis="y", which="both", alpha=0.3)
    axes[0].set_ylabel("ms per frame (fastest repetition; lower is better)")
    handles, names = axes[0].get_legend_handles_labels()
    fig.legend(handles, names, loc="lower center", ncol=4, fontsize=8)
    fig.tight_layout(rect=(0, 0.1, 1, 1))
    fig.savefig(out_path + ".tmp.png", dpi=110)
    os.replace(out_path + ".tmp.png", out_path)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
