#!/usr/bin/python3
"""The real-performer figures of docs/accuracy.md and the plot docs/images/real_takes.png.

    tools/real_take_report.py BUILD_DIR OUT_DIR [TAKE.csv ...]

Imports each AnimFace take (../shared/data/animface, CC BY-SA 4.0) with the 13 default markers,
once with the face's own marker model (--no-calibrate) and once with the default options (the
performer fitted from the take), then prints a Markdown table per take and writes the plot: the
real marker feature of each region against the solved DOFs over time. Needs Debian's
python3-numpy and python3-matplotlib.
"""
import csv
import json
import os
import subprocess
import sys

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
MAP = {"forehead": "ForeHead_M", "nasion": "NoseTop", "left_outer_eye": "Leye_Outside",
       "right_outer_eye": "Reye_Outside", "left_mid_brow": "Leyebrow_M", "right_mid_brow": "Reyebrow_M",
       "left_cheek": "Lcheek_Up", "right_cheek": "Rcheek_up", "left_mouth_corner": "Mouth_Lend",
       "right_mouth_corner": "Mouth_Rend", "upper_lip": "Mouth_Up", "lower_lip": "Mouth_Down", "chin": "Chin"}
# region: (DOFs summed, or {DOF: weight} per unit of its range, the real feature's two markers, label)
REGIONS = {
    "jaw": (["jaw"], ("Chin", "NoseHead"), "chin–nose tip"),
    "smile": (["zygomatic_major_L", "zygomatic_major_R"], ("Mouth_Lend", "Mouth_Rend"), "mouth corners"),
    "brow L": (["frontalis_major_L", "frontalis_inner_L", "frontalis_outer_L", "frontalis_secondary_L"],
               ("Leyebrow_M", "Leye_Up"), "left brow–upper lid"),
    "brow R": (["frontalis_major_R", "frontalis_inner_R", "frontalis_outer_R", "frontalis_secondary_R"],
               ("Reyebrow_M", "Reye_Up"), "right brow–upper lid"),
    "sneer": (["labii_nasi_L", "labii_nasi_R", "inner_labii_nasi_L", "inner_labii_nasi_R"],
              ("NoseHead_L", "NoseHead_R"), "nose wings"),
    # What widens the mouth less what narrows it, each by its range (default head: 10 and 5).
    "mouth width": ({"zygomatic_major_L": 0.1, "zygomatic_major_R": 0.1, "orbicularis_oris": -0.2},
                    ("Mouth_Lend", "Mouth_Rend"), "mouth corners"),
}


def read_take(path):
    rows = list(csv.reader(open(path)))
    names = [rows[0][i][:-2] for i in range(1, len(rows[0]), 3)]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return data[:, 0], {n: data[:, 1 + 3 * i:4 + 3 * i] * 10.0 for i, n in enumerate(names)}  # cm → mm


def read_dofs(path):
    rows = list(csv.reader(open(path)))
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return {n: data[:, i] for i, n in enumerate(rows[0])}


def evaluate(take_markers, out_dir):
    dofs = read_dofs(os.path.join(out_dir, "dofs.csv"))
    summary = json.load(open(os.path.join(out_dir, "summary.json")))
    frames = dofs["frame"].astype(int)
    row = {"pinned": summary["pinned_fraction"], "median": summary["ik_residual_mm_median"],
           "p95": summary["ik_residual_mm_p95"], "pinned_dofs": summary["pinned_dofs"], "series": {}}
    for region, (names, (a, b), _) in REGIONS.items():
        feature = np.linalg.norm(take_markers[a] - take_markers[b], axis=1)[frames]
        solved = sum(w * dofs[n] for n, w in names.items()) if isinstance(names, dict) else sum(dofs[n] for n in names)
        row[region] = float(np.corrcoef(solved, feature)[0, 1]) if solved.std() > 0 else float("nan")
        row["series"][region] = (dofs["time_s"], feature, solved)
    return row


def main():
    build, out = sys.argv[1], sys.argv[2]
    takes = sys.argv[3:] or [os.path.join(ROOT, "..", "shared", "data", "animface", f)
                             for f in ("JawMoCap.csv", "CheeksMoCap.csv")]
    cli = os.path.join(build, "app", "facecap-cli")
    os.makedirs(out, exist_ok=True)
    map_path = os.path.join(out, "animface_map.json")
    json.dump({"format": "facecap.marker_map", "version": 1, "markers": MAP}, open(map_path, "w"))
    results = {}
    for take in takes:
        name = os.path.basename(take).replace("MoCap.csv", "")
        _, markers = read_take(take)
        for mode, extra in (("face model", ["--no-calibrate"]), ("performer", [])):
            d = os.path.join(out, name + ("_plain" if extra else "_performer"))
            subprocess.run([cli, "import", take, "--units", "cm", "--markers", map_path, "--out", d] + extra,
                           check=True, stdout=subprocess.DEVNULL)
            results[(name, mode)] = evaluate(markers, d)
    print("| take | solve | frames with a DOF pinned | IK residual median / p95 (mm) | jaw r | mouth width r |"
          " smile r | brow L / R r | sneer r |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for (name, mode), r in results.items():
        print(f"| {name} | {mode} | {100 * r['pinned']:.1f} % | {r['median']:.2f} / {r['p95']:.2f} | {r['jaw']:.3f} |"
              f" {r['mouth width']:.2f} | {r['smile']:.2f} | {r['brow L']:.2f} / {r['brow R']:.2f} | {r['sneer']:.2f} |")
    for (name, mode), r in results.items():
        print(f"{name}, {mode}: pinned DOFs " + ", ".join(f"{k} {100 * v:.1f} %" for k, v in r["pinned_dofs"].items()))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = sorted({n for n, _ in results})[::-1]
    shown = ["jaw", "mouth width", "sneer"]
    fig, axes = plt.subplots(len(shown), len(names), figsize=(7 * len(names), 2.6 * len(shown)), squeeze=False)
    for c, name in enumerate(names):
        for r_i, region in enumerate(shown):
            ax = axes[r_i][c]
            t, feature, _ = results[(name, "performer")]["series"][region]
            ax.plot(t, feature, color="black", lw=1.2, label=REGIONS[region][2] + " (real, mm)")
            ax.set_ylabel("mm")
            twin = ax.twinx()
            dofs_label = REGIONS[region][0]
            if isinstance(dofs_label, dict):
                dofs_label = "zygomatics − orbicularis oris (by range)"
            else:
                dofs_label = "+".join(dofs_label[:2]) + ("…" if len(dofs_label) > 2 else "")
            for mode, colour in (("face model", "tab:red"), ("performer", "tab:blue")):
                rr = results[(name, mode)]
                _, _, solved = rr["series"][region]
                twin.plot(t, solved, color=colour, lw=0.9, alpha=0.85, label=f"{dofs_label}, {mode} (r {rr[region]:.2f})")
            twin.set_ylabel("DOF")
            ax.set_title(f"{name} take: {region}")
            lines = ax.get_legend_handles_labels()[0] + twin.get_legend_handles_labels()[0]
            labels = ax.get_legend_handles_labels()[1] + twin.get_legend_handles_labels()[1]
            ax.legend(lines, labels, fontsize=7, loc="upper right")
            if r_i == len(shown) - 1:
                ax.set_xlabel("time (s)")
    fig.tight_layout()
    png = os.path.join(ROOT, "docs", "images", "real_takes.png")
    fig.savefig(png, dpi=80)
    print("wrote", png)


if __name__ == "__main__":
    main()
