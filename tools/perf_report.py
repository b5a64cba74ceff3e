#!/usr/bin/env python3
"""Writes docs/performance.md from Google Benchmark JSON files (./facecap.sh bench).

Each BM_<Stage>[/arg] is paired with BM_<Stage>_Baseline[/arg] from the same run; the table
shows the medians over the repetitions (CPU time: the machines are shared, so wall time is
noisier), the ratio baseline / stage, and the target the issues set, met or not.
"""
import json
import os
import platform
import subprocess
import sys
from datetime import datetime, timezone

# name -> (description, target text, check(stage_cpu_s, ratio, counters) -> bool or None)
TARGETS = {
    "BM_ForwardModel/geoface": ("forward model, GeoFace (478 vertices)", "≤ 30 µs",
                                lambda t, r, c: t <= 30e-6),
    "BM_ForwardModel/default": ("forward model, default head (14,211 vertices)", "≤ 0.3 ms",
                                lambda t, r, c: t <= 0.3e-3),
    "BM_IkSolve/geoface": ("IK per 60 fps frame (DLS vs 200 transpose iterations), GeoFace", "≤ 50 µs",
                           lambda t, r, c: t <= 50e-6),
    "BM_IkSolve/default": ("IK per 60 fps frame (DLS vs 200 transpose iterations), default head", "≤ 50 µs",
                           lambda t, r, c: t <= 50e-6),
    "BM_IkToTransposeResidual/geoface": ("IK to the transpose method's residual, GeoFace", "≤ 1/10 of baseline",
                                         lambda t, r, c: r is not None and r >= 10),
    "BM_IkToTransposeResidual/default": ("IK to the transpose method's residual, default head",
                                         "≤ 1/10 of baseline", lambda t, r, c: r is not None and r >= 10),
    "BM_PerformerFit": ("performer calibration of a 30 s take at 60 frames/s (vs its plain solve)", "≤ 2 s",
                        lambda t, r, c: t <= 2.0),
    "BM_DetectFullFrame": ("marker detection, 640×480 YUYV stereo pair, full frame (vs OpenCV)",
                           "≤ 1.5 ms and ≥ 5× baseline",
                           lambda t, r, c: t <= 1.5e-3 and r is not None and r >= 5),
    "BM_DetectRoi": ("marker detection in the tracker's regions of interest (vs OpenCV on the same crops)",
                     "≤ 0.3 ms", lambda t, r, c: t <= 0.3e-3),
    "BM_Pipeline": ("whole pipeline per stereo frame from memory (240 frames; vs the paper's configuration)",
                    "≥ 500 frames/s", lambda t, r, c: c.get("frames/s", 0) >= 500),
    "BM_ProcessVideos": ("`process videos:L,R`, two 640×480 Motion-JPEG videos, decoding included "
                         "(120 frames; vs decoding alone)", "≥ 200 frames/s",
                         lambda t, r, c: c.get("frames/s", 0) >= 200),
    "BM_EyeStage": ("eye stage: both pupils in both views and the gaze, per stereo frame (180 frames; vs OpenCV "
                    "filter2D, minMaxLoc and moments over the same windows)", "≤ 0.3 ms a frame",
                    lambda t, r, c: c.get("us/frame", 1.0) <= 0.3e-3),
    "BM_Triangulate": ("triangulation of 13 markers, linear + refined (vs OpenCV, linear only)", None, None),
    "BM_HeadFrame": ("head frame: rigid fit of the 4 anchors (vs Eigen::umeyama)", None, None),
    "BM_RbfFit/13": ("RBF fit, 13 centres (vs dense LU)", None, None),
    "BM_RbfFit/60": ("RBF fit, 60 centres (vs dense LU)", None, None),
    "BM_SynthRender": ("synthetic performer, one stereo frame (vs the reference rasteriser)", None, None),
    "BM_SessionReplay": ("session replay with CRC checks (vs a plain read)", None, None),
}


def fmt_time(seconds):
    if seconds < 1e-3:
        return f"{seconds * 1e6:.1f} µs"
    if seconds < 1:
        return f"{seconds * 1e3:.2f} ms"
    return f"{seconds:.2f} s"


def load(folder):
    runs, context = {}, None
    for name in sorted(os.listdir(folder)):
        if not name.endswith(".json"):
            continue
        with open(os.path.join(folder, name)) as f:
            data = json.load(f)
        context = context or data.get("context")
        for b in data["benchmarks"]:
            if b.get("aggregate_name") not in (None, "median"):
                continue
            if b.get("run_type") == "aggregate" or b.get("aggregate_name") == "median":
                key = b["run_name"]
            else:
                key = b["name"]
                if key in runs:  # keep the aggregate when both exist
                    continue
            unit = {"ns": 1e-9, "us": 1e-6, "ms": 1e-3, "s": 1.0}[b.get("time_unit", "ns")]
            counters = {k: v for k, v in b.items() if isinstance(v, (int, float)) and k not in (
                "real_time", "cpu_time", "iterations", "repetitions", "repetition_index", "threads",
                "family_index", "per_family_instance_index")}
            runs[key] = {"cpu": b["cpu_time"] * unit, "real": b["real_time"] * unit, "counters": counters,
                         "bench": name[:-5]}
    return runs, context or {}


def baseline_name(name):
    if "/" in name:
        stage, arg = name.split("/", 1)
        return f"{stage}_Baseline/{arg}"
    return name + "_Baseline"


def soak_section(path):
    """The soak run's figures (facecap-cli soak via ./facecap.sh soak): totals and per interval."""
    with open(path) as f:
        s = json.load(f)
    when = datetime.fromtimestamp(os.path.getmtime(path), timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    minutes = s["elapsed_s"] / 60
    dropped_pct = 100.0 * s["frames_dropped"] / max(1, s["frames_processed"] + s["frames_dropped"])
    lines = [
        "", "## Soak", "",
        f"`./facecap.sh soak` (`facecap-cli soak --minutes {s['seconds'] / 60:g} --fps {s['fps']:g}`), finished {when}: "
        f"the synthetic performer ({s['performance']}, {s['face']} head, noise {s['noise']:g}) rendered live on the "
        "capture thread, the pipeline and the forward model on another, for "
        f"{minutes:.1f} minutes after {s['warmup_s']:g} s of warm-up. Latency is from the moment a frame "
        "became available to the deformed mesh being ready (the GUI's display adds to it; see the README).",
        "",
        "| frames processed | dropped | tracked | queue max | latency p50 / p99 / max | processing p50 / p99 | "
        "RSS start → end (max) |",
        "| --- | --- | --- | --- | --- | --- | --- |",
        f"| {s['frames_processed']:,} ({s['frames_processed'] / max(1e-9, s['elapsed_s']):.1f}/s) | "
        f"{s['frames_dropped']:,} ({dropped_pct:.2f} %: {s['source_overrun']} by the source, {s['queue_dropped']} "
        f"from the queue) | {s['tracked_fraction']:.3f} | {s['queue_depth_max']} | "
        f"{s['latency_ms_p50']:.1f} / {s['latency_ms_p99']:.1f} / {s['latency_ms_max']:.1f} ms | "
        f"{s['process_ms_p50']:.2f} / {s['process_ms_p99']:.2f} ms | "
        f"{s['rss_kb_start'] / 1024:.1f} → {s['rss_kb_end'] / 1024:.1f} ({s['rss_kb_max'] / 1024:.1f}) MiB |",
        "", "Per interval:", "",
        "| minute | processed | dropped | latency p50 | latency p99 | RSS |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    for x in s["samples"]:
        lines.append(f"| {x['t_s'] / 60:.1f} | {x['processed']:,} | {x['dropped']} | {x['latency_ms_p50']:.1f} ms | "
                     f"{x['latency_ms_p99']:.1f} ms | {x['rss_kb'] / 1024:.1f} MiB |")
    for n in s.get("notices", []):
        lines.append(f"\n- Notice: {n}")
    return lines


def main():
    folder, out = sys.argv[1], sys.argv[2]
    soak_path = sys.argv[3] if len(sys.argv) > 3 else None
    runs, ctx = load(folder)
    cpu = subprocess.run(["sh", "-c", "lscpu | sed -n 's/^Model name: *//p'"], capture_output=True,
                         text=True).stdout.strip() or platform.processor()
    compiler = subprocess.run(["sh", "-c", "c++ --version | head -1"], capture_output=True, text=True).stdout.strip()
    lines = [
        "# Performance",
        "",
        "Written by `./facecap.sh bench` (tools/perf_report.py) from the Google Benchmark programs in",
        "`bench/`; every figure below comes from that one command. Each stage is measured against its",
        "baseline in the same run; times are medians of 5 repetitions of CPU time (the machine is shared:",
        "compare ratios rather than absolute times).",
        "",
        f"- Run: {datetime.now(timezone.utc).strftime('%Y-%m-%d %H:%M UTC')}",
        f"- Machine: {cpu}, {ctx.get('num_cpus', os.cpu_count())} cores, load average at start "
        f"{', '.join(f'{x:.1f}' for x in ctx.get('load_avg', []))}",
        f"- Build: Release (-O2 via CMake's Release flags), {compiler}",
        "",
        "| stage | median | baseline | ratio (baseline / stage) | target | met |",
        "| --- | --- | --- | --- | --- | --- |",
    ]
    shown = set()
    for name, (desc, target, check) in TARGETS.items():
        if name not in runs:
            continue
        r = runs[name]
        b = runs.get(baseline_name(name))
        ratio = b["cpu"] / r["cpu"] if b and r["cpu"] > 0 else None
        extra = ""
        if "frames/s" in r["counters"]:
            extra = f" ({r['counters']['frames/s']:.0f} frames/s)"
        met = "" if check is None else ("yes" if check(r["cpu"], ratio, r["counters"]) else "**no**")
        lines.append(f"| {desc} | {fmt_time(r['cpu'])}{extra} | {fmt_time(b['cpu']) if b else '—'} | "
                     f"{f'{ratio:.1f}×' if ratio else '—'} | {target or '—'} | {met} |")
        shown.update({name, baseline_name(name)})
    scaling = [("BM_ScaleMarkers/13", "13 markers"), ("BM_ScaleMarkers/30", "30 markers"),
               ("BM_ScaleMarkers/60", "60 markers"), ("BM_ScaleMarkers/120", "120 markers"),
               ("BM_ForwardModel/geoface", "GeoFace, 478 vertices"),
               ("BM_ForwardModel/default", "default head, 14,211 vertices"),
               ("BM_ForwardModel/default-x4", "default head subdivided once, 56,826 vertices"),
               ("BM_ScaleImage/640", "640×480"), ("BM_ScaleImage/1280", "1280×720"),
               ("BM_ScaleImage/1920", "1920×1080")]
    axes = {"markers": "RBF + IK per frame", "vertices": "forward model", "×": "full-frame detection, stereo pair"}
    if any(n in runs for n, _ in scaling):
        lines += ["", "## Scaling", "", "| axis | size | stage | median (CPU) |", "| --- | --- | --- | --- |"]
        for n, label in scaling:
            if n not in runs:
                continue
            axis = next(k for k in axes if k in label)
            lines.append(f"| {axis.replace('×', 'image size')} | {label} | {axes[axis]} | {fmt_time(runs[n]['cpu'])} |")
            shown.add(n)
    rest = [n for n in runs if n not in shown]
    if rest:
        lines += ["", "Other benchmarks in the run:", "", "| benchmark | median (CPU) |", "| --- | --- |"]
        lines += [f"| `{n}` | {fmt_time(runs[n]['cpu'])} |" for n in sorted(rest)]
    if soak_path and os.path.exists(soak_path):
        lines += soak_section(soak_path)
    extra_path = os.path.join(os.path.dirname(out), "performance_notes.md")
    if os.path.exists(extra_path):
        with open(extra_path) as f:
            lines += ["", f.read().rstrip()]
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"wrote {out} ({len(runs)} benchmarks)")


if __name__ == "__main__":
    main()
