//! No NaN or infinity from any BSDF at the extremes of its parameters (index of refraction
//! 1.0001 and 1e4, roughness 1e-4 and 1) and of the geometry (grazing at `z = 1e-9`,
//! exactly normal, exactly in the plane, from behind).

mod common;

use std::sync::Arc;

use common::build;
use raystage_core::{DVec2, DVec3, Rgb};
use raystage_pbr::bsdf::conductor::Conductor;
use raystage_pbr::bsdf::dielectric::Dielectric;
use raystage_pbr::bsdf::diffuse::Diffuse;
use raystage_pbr::bsdf::roughconductor::RoughConductor;
use raystage_pbr::bsdf::thindielectric::ThinDielectric;
use raystage_pbr::bsdf::twosided::TwoSidedBsdf;
use raystage_pbr::{Bsdf, ShadingPoint};

fn bsdfs() -> Vec<(String, Arc<dyn Bsdf>)> {
    let mut out: Vec<(String, Arc<dyn Bsdf>)> = vec![
        ("diffuse".into(), build(&Diffuse::default())),
        ("conductor".into(), build(&Conductor::default())),
    ];
    for alpha in [0.0, 1e-4, 1e-3, 0.5, 1.0] {
        for (material, eta, k) in [
            (None, None, None),
            (Some("Au"), None, None),
            (
                None,
                Some(Rgb::new(1e4, 1.0001, 0.0)),
                Some(Rgb::new(0.0, 0.0, 1e4)),
            ),
        ] {
            let c = RoughConductor {
                alpha,
                material: material.map(str::to_owned),
                eta,
                k,
                ..RoughConductor::default()
            };
            let b = build(&c);
            out.push((format!("roughconductor {c:?}"), b.clone()));
            out.push((
                format!("twosided roughconductor {c:?}"),
                Arc::new(TwoSidedBsdf::new(b)),
            ));
        }
    }
    for (int_ior, ext_ior) in [
        (1.0001, 1.0),
        (1e4, 1.0),
        (1.0, 1e4),
        (1.0, 1.0),
        (1.5, 1.0),
    ] {
        let d = Dielectric {
            int_ior,
            ext_ior,
            ..Dielectric::default()
        };
        out.push((format!("dielectric {d:?}"), build(&d)));
        let t = ThinDielectric {
            int_ior,
            ext_ior,
            ..ThinDielectric::default()
        };
        out.push((format!("thindielectric {t:?}"), build(&t)));
    }
    out
}

fn directions() -> Vec<DVec3> {
    let g = (1.0f64 - 1e-18).sqrt();
    let mut v = vec![
        DVec3::Z,
        -DVec3::Z,
        DVec3::new(g, 0.0, 1e-9),
        DVec3::new(0.6 * g, -0.8 * g, 1e-9),
        DVec3::new(g, 0.0, -1e-9),
        DVec3::new(1.0, 0.0, 0.0),
        DVec3::new(0.0, -1.0, 0.0),
        DVec3::new(1e-12, 0.0, 1.0).normalize(),
        DVec3::new(0.3, 0.4, (1.0f64 - 0.25).sqrt()),
    ];
    for i in 0..16 {
        let phi = f64::from(i) * 0.7;
        let z = 1.0 - 2.0 * f64::from(i) / 15.0;
        let r = (1.0 - z * z).max(0.0).sqrt();
        v.push(DVec3::new(r * phi.cos(), r * phi.sin(), z));
    }
    v
}

#[test]
fn extreme_parameters_and_directions_give_finite_values() {
    let sp = ShadingPoint::default();
    let dirs = directions();
    let us = [0.0, 1e-12, 0.25, 0.5, 0.999_999, 1.0 - f64::EPSILON / 2.0];
    for (name, b) in bsdfs() {
        for &wi in &dirs {
            let mut wos = dirs.clone();
            for &u1 in &us {
                for &ux in &us {
                    for &uy in &us {
                        let Some(s) = b.sample(&sp, wi, u1, DVec2::new(ux, uy)) else {
                            continue;
                        };
                        let ok = s.wo.is_finite()
                            && (s.wo.length() - 1.0).abs() < 1e-9
                            && s.pdf > 0.0
                            && s.pdf.is_finite()
                            && s.weight.is_finite()
                            && s.weight.min_element() >= 0.0
                            && s.eta > 0.0
                            && s.eta.is_finite();
                        assert!(ok, "{name}: sample({wi}, {u1}, {ux}, {uy}) = {s:?}");
                        wos.push(s.wo);
                    }
                }
            }
            for &wo in &wos {
                let f = b.eval(&sp, wi, wo);
                let p = b.pdf(&sp, wi, wo);
                assert!(
                    f.is_finite() && f.min_element() >= 0.0 && p.is_finite() && p >= 0.0,
                    "{name}: eval({wi}, {wo}) = {f}, pdf = {p}"
                );
            }
            assert!(b.albedo(&sp).is_finite(), "{name}");
        }
    }
}

#[test]
fn smooth_samples_stay_consistent_at_the_extremes() {
    // eval / pdf is the weight even for the sharpest lobe and at grazing incidence, up to
    // the rounding of recomputing the half vector from wi + wo (which nearly cancel there).
    let sp = ShadingPoint::default();
    for alpha in [1e-4, 1.0] {
        let b = build(&RoughConductor {
            alpha,
            ..RoughConductor::default()
        });
        for wi in [DVec3::Z, DVec3::new((1.0f64 - 1e-18).sqrt(), 0.0, 1e-9)] {
            let mut n = 0;
            for i in 0..64 {
                for j in 0..64 {
                    let u = DVec2::new((f64::from(i) + 0.5) / 64.0, (f64::from(j) + 0.5) / 64.0);
                    let Some(s) = b.sample(&sp, wi, 0.5, u) else {
                        continue;
                    };
                    n += 1;
                    let (f, p) = (b.eval(&sp, wi, s.wo), b.pdf(&sp, wi, s.wo));
                    assert!(
                        (p / s.pdf - 1.0).abs() < 1e-4,
                        "alpha {alpha}, {wi}: {p} vs {s:?}"
                    );
                    let want = s.weight * s.pdf;
                    assert!(
                        (f - want).abs().max_element() <= 1e-4 * f.max_element(),
                        "alpha {alpha}, {wi}: {f} vs {want}"
                    );
                }
            }
            assert!(n > 0, "alpha {alpha}, {wi}: no sample at all");
        }
    }
}
