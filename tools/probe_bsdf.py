#!/usr/bin/env python3
"""Probe Mitsuba 3's BSDFs (scalar_rgb) and write their values as a RON table that
plugins/pbr/tests/mitsuba.rs compares raystage's BSDFs with.

Run with the reference venv (see ../shared/tools/reftools):
    /root/.cache/raystage-reftools/bin/python tools/probe_bsdf.py > plugins/pbr/tests/data/mitsuba_bsdf.ron

Each record names the raystage component (kind and RON text) and the Mitsuba dict it
mirrors, then either Mitsuba's eval and pdf for a pair of local directions, or its sample
(direction, pdf, weight, eta) for a lobe choice u1.
"""
import math

import mitsuba as mi

mi.set_variant("scalar_rgb")


def unit(theta_deg, phi):
    t = math.radians(theta_deg)
    return [math.sin(t) * math.cos(phi), math.sin(t) * math.sin(phi), math.cos(t)]


def neg(v):
    return [-x for x in v]


def vec(v):
    return "(" + ", ".join(f"{float(x):.9g}" for x in v) + ")"


def rgb(s):
    return vec([s[0], s[1], s[2]])


CTX = mi.BSDFContext()


def interaction(wi):
    si = mi.SurfaceInteraction3f()
    si.wi = mi.Vector3f(wi)
    return si


def eval_records(kind, ron, d, wis, wos):
    b = mi.load_dict(d)
    out = []
    for wi in wis:
        si = interaction(wi)
        for wo in wos:
            v = b.eval(CTX, si, mi.Vector3f(wo))
            p = b.pdf(CTX, si, mi.Vector3f(wo))
            out.append(
                f'    Eval(kind: "{kind}", component: r#"{ron}"#, wi: {vec(wi)}, wo: {vec(wo)}, '
                f"value: {rgb(v)}, pdf: {float(p):.9g}),"
            )
    return out


def sample_records(kind, ron, d, wis, u1s, u2s):
    b = mi.load_dict(d)
    out = []
    for wi in wis:
        si = interaction(wi)
        for u1 in u1s:
            for u2 in u2s:
                bs, w = b.sample(CTX, si, u1, mi.Point2f(u2))
                # Mitsuba flags a failed sample (below the horizon) by a zero weight.
                if not bs.pdf > 0 or max(w[0], w[1], w[2]) == 0:
                    continue
                out.append(
                    f'    Sample(kind: "{kind}", component: r#"{ron}"#, wi: {vec(wi)}, u1: {u1}, '
                    f"u2: {vec(u2)}, wo: {vec(bs.wo)}, pdf: {float(bs.pdf):.9g}, "
                    f"weight: {rgb(w)}, eta: {float(bs.eta):.9g}),"
                )
    return out


def main():
    front = [unit(t, 0.4) for t in (0, 25, 50, 75)]
    both = front + [neg(w) for w in front]
    wos = [unit(t, p) for t in (0, 20, 45, 70, 85) for p in (3.5, 2.9, 1.0)] + [neg(unit(30, 1.0))]
    u2s = [[0.3, 0.7], [0.9, 0.1], [0.55, 0.45]]
    lines = []
    lines += eval_records("Diffuse", "(reflectance: Rgb((0.7, 0.5, 0.3)))",
                          {"type": "diffuse", "reflectance": {"type": "rgb", "value": [0.7, 0.5, 0.3]}},
                          front, wos)
    rough = [
        ("(alpha: 0.05, distribution: GGX)", {"alpha": 0.05}),
        ("(alpha: 0.3, material: Some(\"Au\"), distribution: GGX)", {"alpha": 0.3, "material": "Au"}),
        ("(alpha: 1.0, eta: Some((0.2, 0.9, 1.1)), k: Some((3.9, 2.4, 2.1)), distribution: GGX)",
         {"alpha": 1.0, "eta": {"type": "rgb", "value": [0.2, 0.9, 1.1]},
          "k": {"type": "rgb", "value": [3.9, 2.4, 2.1]}}),
        ("(alpha: 0.6, material: Some(\"Cr\"), specular_reflectance: Rgb((0.5, 0.8, 1.0)), distribution: GGX)",
         {"alpha": 0.6, "material": "Cr",
          "specular_reflectance": {"type": "rgb", "value": [0.5, 0.8, 1.0]}}),
    ]
    for ron, d in rough:
        d = dict(d, type="roughconductor", distribution="ggx")
        lines += eval_records("RoughConductor", ron, d, both, wos)
        lines += sample_records("RoughConductor", ron, d, front, [0.5], u2s)
    smooth = [
        ("()", {}),
        ("(material: Some(\"Au\"))", {"material": "Au"}),
        ("(material: Some(\"Al\"))", {"material": "Al"}),
        ("(eta: Some((0.2, 0.9, 1.1)), k: Some((3.9, 2.4, 2.1)))",
         {"eta": {"type": "rgb", "value": [0.2, 0.9, 1.1]}, "k": {"type": "rgb", "value": [3.9, 2.4, 2.1]}}),
    ]
    for ron, d in smooth:
        lines += sample_records("Conductor", ron, dict(d, type="conductor"), front, [0.5], u2s[:1])
    glass = [
        ("()", {}),
        ("(int_ior: 1.33, ext_ior: 1.0)", {"int_ior": 1.33, "ext_ior": 1.0}),
        ("(int_ior: 1.0, ext_ior: 2.4, specular_reflectance: Rgb((0.5, 0.6, 0.7)), "
         "specular_transmittance: Rgb((0.9, 0.8, 0.7)))",
         {"int_ior": 1.0, "ext_ior": 2.4, "specular_reflectance": {"type": "rgb", "value": [0.5, 0.6, 0.7]},
          "specular_transmittance": {"type": "rgb", "value": [0.9, 0.8, 0.7]}}),
    ]
    for ron, d in glass:
        lines += sample_records("Dielectric", ron, dict(d, type="dielectric"), both, [0.001, 0.999], u2s[:1])
        lines += sample_records("ThinDielectric", ron, dict(d, type="thindielectric"), both,
                                [0.001, 0.999], u2s[:1])
    print("// Mitsuba 3 scalar_rgb BSDF values, written by tools/probe_bsdf.py (mitsuba "
          + mi.__version__ + ").")
    print("[")
    print("\n".join(lines))
    print("]")


if __name__ == "__main__":
    main()
