//! raystage's BSDFs against values probed from Mitsuba 3 (`scalar_rgb`, single precision):
//! `tools/probe_bsdf.py` wrote `data/mitsuba_bsdf.ron`, so this test needs no Mitsuba.
//! Each record names the component in RON (which also checks the field names a converter
//! of Mitsuba scenes writes) and either `eval`/`pdf` for a pair of directions or a sample
//! for a lobe choice `u1`.

mod common;

use std::sync::Arc;

use common::build;
use raystage_core::{DVec2, DVec3, Rgb};
use raystage_pbr::bsdf::conductor::Conductor;
use raystage_pbr::bsdf::dielectric::Dielectric;
use raystage_pbr::bsdf::diffuse::Diffuse;
use raystage_pbr::bsdf::roughconductor::RoughConductor;
use raystage_pbr::bsdf::thindielectric::ThinDielectric;
use raystage_pbr::{Bsdf, ShadingPoint};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
enum Record {
    Eval {
        kind: String,
        component: String,
        wi: DVec3,
        wo: DVec3,
        value: Rgb,
        pdf: f64,
    },
    Sample {
        kind: String,
        component: String,
        wi: DVec3,
        u1: f64,
        u2: DVec2,
        wo: DVec3,
        pdf: f64,
        weight: Rgb,
        eta: f64,
    },
}

fn component(kind: &str, text: &str) -> Arc<dyn Bsdf> {
    fn parse<C: raystage_pbr::BsdfComponent>(text: &str) -> Arc<dyn Bsdf> {
        build(&ron::from_str::<C>(text).unwrap_or_else(|e| panic!("{text}: {e}")))
    }
    match kind {
        "Diffuse" => parse::<Diffuse>(text),
        "Conductor" => parse::<Conductor>(text),
        "RoughConductor" => parse::<RoughConductor>(text),
        "Dielectric" => parse::<Dielectric>(text),
        "ThinDielectric" => parse::<ThinDielectric>(text),
        _ => panic!("unknown kind {kind}"),
    }
}

/// Relative difference, with single precision's floor: Mitsuba computes in f32.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-3)
}

fn rel3(a: Rgb, b: Rgb) -> f64 {
    (0..3).map(|i| rel(a[i], b[i])).fold(0.0, f64::max)
}

#[test]
fn bsdfs_match_mitsuba() {
    let text = include_str!("data/mitsuba_bsdf.ron");
    let records: Vec<Record> = ron::from_str(text).expect("table parses");
    let sp = ShadingPoint::default();
    let mut worst: Vec<(f64, String)> = Vec::new();
    let mut counts = (0, 0);
    for r in &records {
        match r {
            Record::Eval {
                kind,
                component: c,
                wi,
                wo,
                value,
                pdf,
            } => {
                let b = component(kind, c);
                let (wi, wo) = (wi.normalize(), wo.normalize());
                let d = rel3(b.eval(&sp, wi, wo), *value).max(rel(b.pdf(&sp, wi, wo), *pdf));
                worst.push((d, format!("{kind}{c} eval/pdf at {wi} -> {wo}")));
                counts.0 += 1;
            }
            Record::Sample {
                kind,
                component: c,
                wi,
                u1,
                u2,
                wo,
                pdf,
                weight,
                eta,
            } => {
                let b = component(kind, c);
                let (wi, wo) = (wi.normalize(), wo.normalize());
                let what = format!("{kind}{c} sample at {wi}, u1 {u1}");
                if b.flags().delta {
                    // Same lobe choice for the same u1, then the same direction and values.
                    let s = b.sample(&sp, wi, *u1, *u2).expect(&what);
                    let d = (s.wo - wo).abs().max_element().max(rel(s.pdf, *pdf));
                    let d = d.max(rel3(s.weight, *weight)).max(rel(s.eta, *eta));
                    worst.push((d, what));
                } else {
                    // Mitsuba maps u2 to visible normals differently: compare what its
                    // direction is worth here.
                    let p = b.pdf(&sp, wi, wo);
                    let d = rel(p, *pdf).max(rel3(b.eval(&sp, wi, wo) / p, *weight));
                    worst.push((d, what));
                }
                counts.1 += 1;
            }
        }
    }
    worst.sort_by(|a, b| b.0.total_cmp(&a.0));
    eprintln!(
        "{} eval/pdf and {} sample records; largest relative differences:",
        counts.0, counts.1
    );
    for (d, what) in worst.iter().take(5) {
        eprintln!("  {d:.2e}  {what}");
    }
    assert!(counts.0 > 400 && counts.1 > 100, "{counts:?}");
    assert!(worst[0].0 < 1e-4, "{:.3e} at {}", worst[0].0, worst[0].1);
}
