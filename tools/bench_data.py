"""Loads tools/bench's Google Benchmark JSON for bench_table.py, plot_bench.py,
plot_growth.py and plot_abuffer.py.

A benchmark's name carries its parameters: "BM_Family/pos/key:value/..."
(positional tokens such as a workload name in `pos`, key:value tokens in
`params`). peers_bench's "BM_X/mesh:i/threads:t/shade:s" names are indexed
separately (Peers). Where repetitions ran, the "min" aggregate (the fastest
repetition) is used: contention on a shared machine only adds time.
"""
import glob
import json
import os
import re
import sys

UNIT_MS = {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}
SHADING = {0: "depth", 1: "flat"}
STAGES = ("raster_vertex", "raster_frontend", "raster_bin", "raster_backend", "raster_other",
          "shade")
PEER_NAME = re.compile(r"BM_(\w+)/mesh:(\d+)/threads:(\d+)/shade:(\d+)")
DROP = re.compile(r"^(real_time|min_time:.*|repeats:.*|iterations:.*)$")
CULL_ORDER = ["none", "frustum", "frustum+backface", "frustum+backface+small",
              "frustum+backface+small+occlusion"]
SHADING_ORDER = ["none", "ambient", "flat", "gouraud", "phong"]
DEPTH_ORDER = ["f32-reversed", "f32", "u24", "u16"]


def ms(b):
    return b["real_time"] * UNIT_MS[b["time_unit"]]


def ratio(a, b):
    return None if a is None or b is None or b == 0 else a / b


def mtris(b):
    """Input triangles per microsecond of the (fastest) frame time."""
    t = b.get("triangles")
    return None if t is None else t / (ms(b) * 1e3)


def other_ms(b):
    """Wall-clock frame time the timed stages do not account for."""
    if not any(k + "_ms" in b for k in STAGES):
        return None
    return ms(b) - sum(b.get(k + "_ms", 0.0) for k in STAGES)


def fill_rates(b):
    seconds = ms(b) / 1e3
    mhz = b.get("cpu_mhz", 0)
    threads = b.get("threads_used") or int(b["params"]["threads"])
    return {"mtris": b["triangles"] / seconds / 1e6,
            "gpix": b["pixels"] / seconds / 1e9,
            "cpp": seconds * mhz * 1e6 * threads / b["pixels"],
            "written": b.get("samples_written", 0) / b["pixels"]}


def order_index(order, value):
    return order.index(value) if value in order else len(order)


def matrix_key(b):
    p = b["params"]
    return (b["pos"][0], order_index(SHADING_ORDER, p["shading"]),
            order_index(DEPTH_ORDER, p["depth"]), order_index(CULL_ORDER, p["cull"]),
            int(p["threads"]))


def parse_name(b):
    parts = [x for x in b.get("run_name", b["name"]).split("/") if not DROP.match(x)]
    b["family"] = parts[0][3:] if parts[0].startswith("BM_") else parts[0]
    b["params"], b["pos"] = {}, []
    for token in parts[1:]:
        if ":" in token:
            k, v = token.split(":", 1)
            b["params"][k] = v
        else:
            b["pos"].append(token)


def read_json(path, who=None):
    """The JSON document at path, or None when the file is empty or cut short:
    a benchmark binary still running or one that died mid-run (tools/bench
    reports those). `who`, the calling script, says so on stderr."""
    with open(path) as fh:
        try:
            return json.load(fh)
        except json.JSONDecodeError:
            if who:
                sys.stderr.write(f"{who}: {path} is incomplete (still running?); left out\n")
            return None


def load_machine(bench_dir):
    """tools/bench's description of the machine (machine.json), {} without one."""
    path = os.path.join(bench_dir, "machine.json")
    return (read_json(path) or {}) if os.path.exists(path) else {}


def load_benchmarks(bench_dir, pattern, who=None):
    """(context, [benchmark]) of the files in bench_dir named by the glob
    `pattern`, in name order: one file, or the parts of a split run merged
    (the context is the first part's). Every record as the file has it."""
    context, benchmarks = None, []
    for path in sorted(glob.glob(os.path.join(bench_dir, pattern))):
        data = read_json(path, who)
        if data is None:
            continue
        if context is None:
            context = data.get("context", {})
        benchmarks += data.get("benchmarks", [])
    return context or {}, benchmarks


def load_runs(path):
    """(context, [benchmark]): the "min" aggregates, else medians, else iterations."""
    data = read_json(path)
    if data is None:
        return {}, []
    runs = data.get("benchmarks", [])
    for statistic in ("min", "median"):
        chosen = [b for b in runs if b.get("aggregate_name") == statistic]
        if chosen:
            break
    else:
        chosen = [b for b in runs if b.get("run_type", "iteration") == "iteration"
                  and not b.get("error_occurred")]
    for b in chosen:
        parse_name(b)
        # Runs from before the stages were renamed (setup -> frontend,
        # tiles -> backend) read under the new names.
        for old, new in (("raster_setup_ms", "raster_frontend_ms"),
                         ("raster_tiles_ms", "raster_backend_ms")):
            if old in b and new not in b:
                b[new] = b[old]
    return data.get("context", {}), chosen


class Peers:
    """peers_bench records keyed by (family, workload, threads, shade)."""

    def __init__(self, runs):
        self.records = {}
        for b in runs:
            m = PEER_NAME.match(b.get("run_name", b["name"]))
            if not m:
                continue
            b["mesh_index"] = int(m.group(2))
            workload = b.get("label", "?").split(" ")[0]
            self.records[(m.group(1), workload, int(m.group(3)), int(m.group(4)))] = b

    def __bool__(self):
        return bool(self.records)

    def get(self, family, w, t, s):
        return self.records.get((family, w, t, s))

    def ms(self, family, w, t, s):
        b = self.get(family, w, t, s)
        return ms(b) if b else None

    def workloads(self):
        index = {k[1]: b["mesh_index"] for k, b in self.records.items()}
        return sorted(index, key=index.get)

    def cases(self):
        return [(w, s, t) for w in self.workloads() for s in (0, 1) for t in (1, 2)
                if any((f, w, t, s) in self.records
                       for f in ("Tiled_Frame", "Embree_PrimaryRays", "Llvmpipe_Frame"))]


class BenchData:
    def __init__(self, bench_dir):
        self.machine = load_machine(bench_dir)
        self.runs, self.contexts = {}, {}
        for f in sorted(os.listdir(bench_dir)):
            if f.endswith("_bench.json"):
                ctx, runs = load_runs(os.path.join(bench_dir, f))
                self.runs[f[:-5]], self.contexts[f[:-5]] = runs, ctx

    def family(self, binary, family):
        return [b for b in self.runs.get(binary, []) if b["family"] == family]

    def peers(self):
        return Peers(self.runs.get("peers_bench", []))

    def load_averages(self):
        return [c["load_avg"][0] for c in self.contexts.values() if c.get("load_avg")]

    def isas(self):
        labels = set()
        for runs in self.runs.values():
            for b in runs:
                label = b.get("label", "")
                if "isa=" in label and "engine=tiled" in label:
                    labels.add(label.split("isa=")[1].split()[0])
                elif b["family"] in ("Matrix", "Fillrate", "Scaling", "TileSize") and label:
                    labels.add(label)
        return sorted(labels)

    def bandwidth(self, kind, threads):
        """Bytes per second of memory_bench's `kind` at `threads` (else the nearest)."""
        runs = self.family("memory_bench", "Memory")
        runs = [b for b in runs if b["pos"] and b["pos"][0] == kind]
        if not runs:
            return None
        best = min(runs, key=lambda b: abs(int(b["params"]["threads"]) - threads))
        return best.get("bytes_per_second")

    def floor_ms(self, b, threads):
        """Mesh read + depth written once at this machine's streaming bandwidth."""
        read, write = self.bandwidth("read", threads), self.bandwidth("write", threads)
        if not read or not write or "mesh_bytes" not in b:
            return None
        return (b["mesh_bytes"] / read + b["depth_bytes"] / write) * 1e3

    def matrix_time(self, b, **change):
        """Frame time of the matrix case equal to b but for the params in change."""
        want = dict(b["params"], **change)
        for other in self.family("matrix_bench", "Matrix"):
            if other["pos"] == b["pos"] and other["params"] == want:
                return ms(other)
        return None

    def targets(self):
        """The engine's targets (engine v2) against this run's numbers (2 threads, depth only;
        peers_bench culls back faces on sphere and terrain, nothing on the soup)."""
        p = self.peers()
        checks = []
        limits = {"sphere_1m": 8.0, "soup_1m": 40.0, "terrain_2m": 15.0}
        for w, limit in limits.items():
            t = p.ms("Tiled_Frame", w, 2, 0)
            if t is not None:
                checks.append({"what": f"{w}, depth only, 2 threads", "target": f"≤ {limit:g} ms",
                               "measured": f"{t:.1f} ms", "met": t <= limit})
        for w in limits:
            t, gl = p.ms("Tiled_Frame", w, 2, 0), p.ms("Llvmpipe_Frame", w, 2, 0)
            emb = p.ms("Embree_PrimaryRays", w, 2, 0)
            if t is not None and gl is not None:
                checks.append({"what": f"{w}: faster than llvmpipe", "target": "≥ 5×",
                               "measured": f"{gl / t:.2f}×", "met": gl / t >= 5})
            if t is not None and emb is not None:
                checks.append({"what": f"{w}: faster than Embree trace", "target": "≥ 3×",
                               "measured": f"{emb / t:.2f}×", "met": emb / t >= 3})
        for b in self.family("fillrate_bench", "Fillrate"):
            if b["pos"][0] == "index_order" and b["params"]["threads"] == "1":
                rate = fill_rates(b)["mtris"]
                checks.append({"what": f"{b['params']['leg']} px triangles, index order, "
                                       "per core", "target": "≥ 100 M/s",
                               "measured": f"{rate:.1f} M/s", "met": rate >= 100})
        scaling = self.family("raster_bench", "Scaling")
        one = {b["pos"][0]: ms(b) for b in scaling if b["params"]["threads"] == "1"}
        for b in scaling:
            w = b["pos"][0]
            if b["params"]["threads"] == "2" and w in one:
                s = one[w] / ms(b)
                checks.append({"what": f"{w}: 2 threads over 1", "target": "≥ 1.8×",
                               "measured": f"{s:.2f}×", "met": s >= 1.8})
        return checks
