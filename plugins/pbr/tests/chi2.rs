//! Every BSDF's sampling against its pdf (the chi-square contract of `raystage-testing`),
//! and the discrete checks of the delta lobes: directions, probabilities and weights
//! against Fresnel's equations.

mod common;

use common::{At, build, dir};
use raystage_core::{DVec2, DVec3, Rgb};
use raystage_pbr::ShadingPoint;
use raystage_pbr::bsdf::conductor::Conductor;
use raystage_pbr::bsdf::dielectric::Dielectric;
use raystage_pbr::bsdf::diffuse::Diffuse;
use raystage_pbr::bsdf::fresnel;
use raystage_pbr::bsdf::roughconductor::RoughConductor;
use raystage_pbr::bsdf::thindielectric::ThinDielectric;
use raystage_pbr::bsdf::twosided::TwoSidedBsdf;
use raystage_pbr::texture::Spectrum;
use raystage_testing::{BsdfContract, BsdfUnderTest, Sampled};

/// Incident directions: normal, oblique and grazing (85 degrees), off the bin edges in phi.
fn incident() -> Vec<DVec3> {
    [0.0, 30.0, 60.0, 85.0]
        .iter()
        .map(|&t| dir(t, 0.3))
        .collect()
}

fn rough(alpha: f64, material: Option<&str>) -> RoughConductor {
    RoughConductor {
        alpha,
        material: material.map(str::to_owned),
        ..RoughConductor::default()
    }
}

#[test]
fn smooth_and_delta_bsdfs_follow_their_pdfs() {
    let wis = incident();
    let back: Vec<DVec3> = wis[1..].iter().map(|w| -*w).collect();
    let diffuse = Diffuse {
        reflectance: Spectrum::Rgb(Rgb::new(0.8, 0.5, 0.2)),
    };
    let mut contract = BsdfContract::new()
        .case("diffuse", At(build(&diffuse)), &wis)
        .reciprocal()
        .conserves_energy()
        .case(
            "twosided diffuse from the back",
            At(std::sync::Arc::new(TwoSidedBsdf::new(build(&diffuse)))),
            &back,
        )
        .reciprocal()
        .conserves_energy();
    for alpha in [0.05, 0.3, 1.0] {
        contract = contract
            .case(
                &format!("roughconductor mirror alpha {alpha}"),
                At(build(&rough(alpha, None))),
                &wis,
            )
            .reciprocal()
            .conserves_energy();
    }
    let glass_in: Vec<DVec3> = [0.0, 30.0, 41.0, 60.0]
        .iter()
        .map(|&t| -dir(t, 0.3))
        .collect();
    contract = contract
        .case(
            "roughconductor Au alpha 0.3",
            At(build(&rough(0.3, Some("Au")))),
            &wis[1..3],
        )
        .reciprocal()
        .conserves_energy()
        .case(
            "conductor Cu",
            At(build(&Conductor {
                material: Some("Cu".into()),
                ..Conductor::default()
            })),
            &wis,
        )
        .conserves_energy()
        .case(
            "dielectric from outside",
            At(build(&Dielectric::default())),
            &wis,
        )
        .conserves_energy()
        .case(
            "dielectric from inside",
            At(build(&Dielectric::default())),
            &glass_in,
        )
        .conserves_energy()
        .case(
            "thindielectric",
            At(build(&ThinDielectric::default())),
            &[wis[1], wis[3], -wis[2]],
        )
        .conserves_energy();
    let outcomes = contract.run();
    assert_eq!(outcomes.len(), 4 + 3 + 3 * 4 + 2 + 4 + 4 + 4 + 3);
    // A nearly smooth mirror seen head-on loses almost nothing to masking or to samples
    // below the horizon.
    let mirror = outcomes
        .iter()
        .find(|o| {
            o.what
                .starts_with("roughconductor mirror alpha 0.05 from wi = [0.000000")
        })
        .map(|o| o.mean_weight.x);
    assert!(mirror.is_some_and(|m| m > 0.99 && m <= 1.0), "{mirror:?}");
}

/// Samples from one rough conductor but reports the pdf and weight of a slightly rougher
/// one: every per-sample check passes, only the distribution of directions is wrong.
struct Mismatched(At, At);

impl BsdfUnderTest for Mismatched {
    fn sample(&self, wi: DVec3, u1: f64, u2: DVec2) -> Option<Sampled> {
        let s = self.0.sample(wi, u1, u2)?;
        let pdf = self.1.pdf(wi, s.wo);
        (pdf > 0.0).then(|| Sampled {
            pdf,
            weight: self.1.eval(wi, s.wo) / pdf,
            ..s
        })
    }
    fn eval(&self, wi: DVec3, wo: DVec3) -> Rgb {
        self.1.eval(wi, wo)
    }
    fn pdf(&self, wi: DVec3, wo: DVec3) -> f64 {
        self.1.pdf(wi, wo)
    }
}

#[test]
fn the_contract_rejects_a_sampler_that_does_not_follow_its_pdf() {
    let wrong = Mismatched(At(build(&rough(0.3, None))), At(build(&rough(0.33, None))));
    let err = BsdfContract::new()
        .case("mismatched", wrong, &[dir(30.0, 0.3)])
        .samples(300_000)
        .try_run()
        .unwrap_err();
    assert!(err.contains("chi-square"), "{err}");
}

const SP: ShadingPoint = ShadingPoint { uv: DVec2::ZERO };

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * a.abs().max(b.abs()).max(1.0)
}

#[test]
fn dielectric_lobes_are_fresnel_weighted_and_obey_snell() {
    let tint_r = Rgb::new(0.9, 0.8, 0.7);
    let tint_t = Rgb::new(0.5, 0.6, 0.7);
    for (int_ior, ext_ior) in [(1.5046, 1.000_277), (1.0, 1.333), (1.0001, 1.0), (1e4, 1.0)] {
        let b = build(&Dielectric {
            int_ior,
            ext_ior,
            specular_reflectance: Spectrum::Rgb(tint_r),
            specular_transmittance: Spectrum::Rgb(tint_t),
        });
        let eta = int_ior / ext_ior;
        for theta in [0.0, 20.0, 45.0, 70.0, 89.0] {
            for wi in [dir(theta, 0.7), -dir(theta, 0.7)] {
                let f = fresnel::dielectric(wi.z, eta);
                let (n_i, n_t) = if wi.z > 0.0 {
                    (ext_ior, int_ior)
                } else {
                    (int_ior, ext_ior)
                };
                let r = b.sample(&SP, wi, 0.0, DVec2::splat(0.5));
                if f.r > 0.0 {
                    let r = r.expect("reflection");
                    assert!(r.delta && close(r.pdf, f.r) && r.eta == 1.0, "{r:?}");
                    assert_eq!(r.wo, DVec3::new(-wi.x, -wi.y, wi.z));
                    assert_eq!(r.weight, tint_r);
                }
                let Some(t) = b.sample(&SP, wi, 1.0 - 1e-16, DVec2::splat(0.5)) else {
                    assert_eq!(f.r, 1.0, "only total internal reflection has no refraction");
                    continue;
                };
                if f.r == 1.0 {
                    assert_eq!(t.wo, DVec3::new(-wi.x, -wi.y, wi.z), "TIR reflects");
                    continue;
                }
                assert!(t.delta && close(t.pdf, 1.0 - f.r), "{t:?}");
                assert!(t.wo.z * wi.z < 0.0, "refraction crosses: {wi} -> {}", t.wo);
                // Snell: n_i sin_i = n_t sin_t, in the plane of incidence, opposite azimuth.
                let (si, st) = (wi.truncate().length(), t.wo.truncate().length());
                assert!(
                    (n_i * si - n_t * st).abs() < 1e-12 * n_i.max(n_t),
                    "{theta} {eta}"
                );
                assert!(wi.truncate().dot(t.wo.truncate()) <= 0.0);
                assert!(close(t.eta, n_t / n_i), "{} vs {}", t.eta, n_t / n_i);
                // Radiance is divided by the square of the relative index crossed.
                let want = tint_t * (n_i / n_t).powi(2);
                assert!((t.weight - want).abs().max_element() < 1e-12 * want.max_element());
            }
        }
    }
}

#[test]
fn conductor_and_thin_dielectric_weights_are_their_reflectances() {
    let au = build(&Conductor {
        material: Some("Au".into()),
        specular_reflectance: Spectrum::Rgb(Rgb::new(0.5, 1.0, 1.0)),
        ..Conductor::default()
    });
    let (eta, k) = raystage_pbr::bsdf::conductor::named_conductor("Au").unwrap();
    let thin = build(&ThinDielectric::default());
    let glass_eta = 1.5046 / 1.000_277;
    for theta in [0.0, 30.0, 60.0, 85.0, 89.9] {
        let wi = dir(theta, 1.1);
        let s = au.sample(&SP, wi, 0.3, DVec2::splat(0.5)).unwrap();
        let want = fresnel::conductor(wi.z, eta, k) * Rgb::new(0.5, 1.0, 1.0);
        assert!(s.delta && s.pdf == 1.0 && s.wo == DVec3::new(-wi.x, -wi.y, wi.z));
        assert!((s.weight - want).abs().max_element() < 1e-15, "{theta}");
        assert!(
            au.sample(&SP, -wi, 0.3, DVec2::splat(0.5)).is_none(),
            "one-sided"
        );
        for w in [wi, -wi] {
            let r1 = fresnel::dielectric(w.z.abs(), glass_eta).r;
            let t1 = 1.0 - r1;
            let total = r1 + t1 * t1 * r1 / (1.0 - r1 * r1);
            let r = thin.sample(&SP, w, 0.0, DVec2::ZERO).unwrap();
            assert!(close(r.pdf, total) && r.weight == Rgb::ONE && r.wo.z == w.z);
            let t = thin.sample(&SP, w, 1.0 - 1e-16, DVec2::ZERO).unwrap();
            assert!(close(t.pdf, 1.0 - total) && t.wo == -w && t.eta == 1.0);
        }
    }
}
