"""raystage against Mitsuba 3 on the same path-traced scenes, on this machine, in one run.

    python tools/bench_vs_mitsuba.py --raystage target/release/raystage [--threads 2]
        [--spp 4,16,64,256] [--ref-spp 4096] [--ref-passes 4] [--out DIR] SCENE.xml...

For each scene: one shared high-spp reference (Mitsuba llvm_ad_rgb, several seeded passes;
cached in OUT/refs/), then at each spp one timed render by raystage (its own render time
from --stats-json, scene loading excluded), by Mitsuba llvm_ad_rgb (timed after a warm-up
render at the same spp, so the JIT is not counted) and by Mitsuba scalar_rgb (timed the
same way), each image's relMSE against the reference (mean of (a - b)^2 / (b^2 + 1e-2), as
mitsuba_ref.py computes it). Prints a table per scene with the efficiency ratio
1 / (relMSE x seconds) of raystage over each Mitsuba variant, the time each needs to reach
a common relMSE, and draws every curve in one log-log SVG (relMSE against seconds).
Needs the reference venv of ../shared/tools/reftools/setup.sh (mitsuba, numpy).
"""
import argparse
import json
import math
import os
import subprocess
import sys
import time

import numpy as np


def relmse(a, b):
    return float(np.mean((a - b) ** 2 / (b * b + 1e-2)))


def read_image(path):
    import mitsuba as mi
    return np.array(mi.Bitmap(path), dtype=np.float64)[..., :3]


def mitsuba_render(variant, scene_path, spp, seed, threads, warm):
    import mitsuba as mi
    import drjit as dr
    mi.set_variant(variant)
    if threads:
        dr.set_thread_count(threads)
    scene = mi.load_file(scene_path, spp=spp)
    if warm:
        img = mi.render(scene, spp=spp, seed=seed + 1000)
        dr.eval(img)
        dr.sync_thread()
    t0 = time.perf_counter()
    img = mi.render(scene, spp=spp, seed=seed)
    dr.eval(img)
    dr.sync_thread()
    return np.array(img, dtype=np.float64)[..., :3], time.perf_counter() - t0


def reference(args, scene):
    name = os.path.splitext(os.path.basename(scene))[0]
    path = os.path.join(args.out, "refs", f"{name}-{args.ref_spp}x{args.ref_passes}.npy")
    if os.path.exists(path):
        return np.load(path)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    acc = None
    for p in range(args.ref_passes):
        img, secs = mitsuba_render("llvm_ad_rgb", scene, args.ref_spp, 7000 + p, None, False)
        acc = img if acc is None else acc + img
        print(f"  reference {name} pass {p + 1}/{args.ref_passes}: {secs:.1f} s", file=sys.stderr)
    ref = acc / args.ref_passes
    np.save(path, ref)
    return ref


def raystage_render(args, scene, spp, out_dir):
    out = os.path.join(out_dir, f"raystage-{spp}.pfm")
    stats = os.path.join(out_dir, f"raystage-{spp}.json")
    cmd = [args.raystage, "render", scene, "-D", f"spp={spp}", "-o", out,
           "--threads", str(args.threads), "-q", "--stats-json", stats]
    subprocess.run(cmd, check=True)
    with open(stats) as f:
        secs = json.load(f)["wall_seconds"]
    return read_image(out), secs


def svg_plot(curves, path, title):
    """curves: {label: [(seconds, relmse), ...]}: a log-log plot, no dependencies."""
    pts = [p for c in curves.values() for p in c if p[0] > 0 and p[1] > 0]
    lx = [math.log10(p[0]) for p in pts]
    ly = [math.log10(p[1]) for p in pts]
    x0, x1 = math.floor(min(lx)), math.ceil(max(lx))
    y0, y1 = math.floor(min(ly)), math.ceil(max(ly))
    w, h, m = 640, 420, 60
    sx = lambda v: m + (math.log10(v) - x0) / max(x1 - x0, 1e-9) * (w - 2 * m)
    sy = lambda v: h - m - (math.log10(v) - y0) / max(y1 - y0, 1e-9) * (h - 2 * m)
    colours = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e"]
    out = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" font-family="sans-serif" font-size="12">',
           f'<rect width="{w}" height="{h}" fill="white"/>',
           f'<text x="{w / 2}" y="20" text-anchor="middle">{title}</text>']
    for e in range(x0, x1 + 1):
        x = sx(10.0 ** e)
        out.append(f'<line x1="{x}" y1="{m}" x2="{x}" y2="{h - m}" stroke="#ddd"/>')
        out.append(f'<text x="{x}" y="{h - m + 16}" text-anchor="middle">1e{e} s</text>')
    for e in range(y0, y1 + 1):
        y = sy(10.0 ** e)
        out.append(f'<line x1="{m}" y1="{y}" x2="{w - m}" y2="{y}" stroke="#ddd"/>')
        out.append(f'<text x="{m - 6}" y="{y + 4}" text-anchor="end">1e{e}</text>')
    out.append(f'<text x="14" y="{h / 2}" transform="rotate(-90 14 {h / 2})" text-anchor="middle">relMSE</text>')
    for i, (label, c) in enumerate(curves.items()):
        col = colours[i % len(colours)]
        d = " ".join(f"{sx(s):.1f},{sy(r):.1f}" for s, r in c)
        out.append(f'<polyline points="{d}" fill="none" stroke="{col}" stroke-width="2"/>')
        for s, r in c:
            out.append(f'<circle cx="{sx(s):.1f}" cy="{sy(r):.1f}" r="3" fill="{col}"/>')
        out.append(f'<text x="{w - m - 150}" y="{m + 16 * i + 10}" fill="{col}">{label}</text>')
    out.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(out))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("scenes", nargs="+")
    ap.add_argument("--raystage", required=True)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--spp", default="4,16,64,256")
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--ref-passes", type=int, default=4)
    ap.add_argument("--out", default="target/bench-vs-mitsuba")
    args = ap.parse_args()
    spps = [int(s) for s in args.spp.split(",")]
    os.makedirs(args.out, exist_ok=True)
    summary = []
    for scene in args.scenes:
        name = os.path.splitext(os.path.basename(scene))[0]
        out_dir = os.path.join(args.out, name)
        os.makedirs(out_dir, exist_ok=True)
        ref = reference(args, scene)
        rows = {"raystage": [], "llvm_ad_rgb": [], "scalar_rgb": []}
        for spp in spps:
            img, secs = raystage_render(args, scene, spp, out_dir)
            rows["raystage"].append((spp, secs, relmse(img, ref)))
            for variant in ("llvm_ad_rgb", "scalar_rgb"):
                img, secs = mitsuba_render(variant, scene, spp, 1, args.threads, True)
                rows[variant].append((spp, secs, relmse(img, ref)))
        print(f"\n{name} ({args.threads} threads; reference {args.ref_spp} x {args.ref_passes} spp)")
        print("| spp | raystage s | relMSE | llvm_ad_rgb s | relMSE | scalar_rgb s | relMSE | efficiency raystage/llvm | raystage/scalar |")
        print("|---|---|---|---|---|---|---|---|---|")
        effs = []
        for i, spp in enumerate(spps):
            r, l, s = rows["raystage"][i], rows["llvm_ad_rgb"][i], rows["scalar_rgb"][i]
            el = (l[1] * l[2]) / (r[1] * r[2])
            es = (s[1] * s[2]) / (r[1] * r[2])
            effs.append((el, es))
            print(f"| {spp} | {r[1]:.3f} | {r[2]:.3e} | {l[1]:.3f} | {l[2]:.3e} | {s[1]:.3f} | {s[2]:.3e} | {el:.2f} | {es:.2f} |")
        # Time to reach the common relMSE: the largest spp's error of the worst renderer,
        # from each renderer's relMSE x seconds at its largest spp (relMSE ~ 1 / time).
        target = max(v[-1][2] for v in rows.values())
        reach = {k: v[-1][1] * v[-1][2] / target for k, v in rows.items()}
        print(f"time to reach relMSE {target:.3e}: " + ", ".join(f"{k} {t:.2f} s" for k, t in reach.items()))
        med = lambda xs: sorted(xs)[len(xs) // 2]
        summary.append((name, med([e[0] for e in effs]), med([e[1] for e in effs]),
                        reach["llvm_ad_rgb"] / reach["raystage"]))
        svg_plot({k: [(s, r) for _, s, r in v] for k, v in rows.items()},
                 os.path.join(out_dir, "relmse-vs-seconds.svg"), f"{name}: relMSE against render time")
    print("\n| scene | efficiency raystage/llvm_ad_rgb (median over spp) | raystage/scalar_rgb | llvm time / raystage time to the common relMSE |")
    print("|---|---|---|---|")
    for name, el, es, tr in summary:
        print(f"| {name} | {el:.2f} | {es:.2f} | {tr:.2f} |")


if __name__ == "__main__":
    main()
