//! Samplers, error estimates, progressive rendering and `raystage converge`: the estimated
//! error agrees with the measured one, and renders converge to closed-form answers.

use raystage::converge::{self, Point};
use raystage_core::{
    Camera, CameraBasis, DVec3, Randomisation, RenderSettings, SampleMethod, SamplerKind,
};
use raystage_engine::error_estimate::{PixelStats, ProgressiveOptions, StopReason};
use raystage_engine::{Engine, Film};
use raystage_legacy_shading::Light;
use raystage_shapes::{Plane, Polygon};
use raystage_textures::Solid;

use crate::common;

fn engine(world: hecs::World, settings: RenderSettings) -> Engine {
    let mut e = raystage_plugins::default_engine();
    e.set_scene(world, settings, None);
    e
}

fn film(e: &Engine) -> Film {
    e.resources().get::<Film>().expect("film").clone()
}

fn stats(e: &Engine) -> PixelStats {
    e.resources().get::<PixelStats>().expect("stats").clone()
}

/// Estimated error within a factor 1.5 of the measured RMSE against a high-sample reference,
/// with every sampler, on the three documented scenes (small images, few counts). Stratified
/// and Sobol samples are two replicates (the default `Paired` randomisation), which calibrate
/// the estimate; with `Single` the sample variance is only an upper bound.
#[test]
fn estimated_error_agrees_with_measured_error() {
    let size = Some((48, 36));
    let cache = common::root().join("target").join("convergence-ref");
    for name in ["soft-shadows", "aa-edges", "occlusion"] {
        let scene = common::scene(&format!("convergence/{name}.ron"));
        let reference =
            converge::auto_reference(&scene, size, SamplerKind::Sobol, 256, &cache).unwrap();
        let mut e = converge::load(&scene, size).unwrap();
        for spp in [4, 16] {
            e.settings_mut().randomisation = Randomisation::Paired;
            let mut rmse = Vec::new();
            for kind in SamplerKind::ALL {
                let p: Point = converge::measure(&mut e, kind, spp, &reference.film).unwrap();
                let ratio = p.estimated.unwrap() / p.rmse;
                assert!(
                    (1.0 / 1.5..=1.5).contains(&ratio),
                    "{name} {kind} at {spp} spp: estimated {:?} vs measured {} (ratio {ratio})",
                    p.estimated,
                    p.rmse
                );
                rmse.push(p.rmse);
            }
            // Two replicates cost some of the QMC gain, never all of it.
            for (kind, q) in SamplerKind::ALL.into_iter().zip(&rmse).skip(1) {
                assert!(*q < rmse[0] * 1.1, "{name} {kind}: {q} vs {}", rmse[0]);
            }
            // One randomisation: the sample variance is an upper bound (never a large
            // underestimate), and the error is lower still.
            e.settings_mut().randomisation = Randomisation::Single;
            for kind in [SamplerKind::Stratified, SamplerKind::Sobol] {
                let q = converge::measure(&mut e, kind, spp, &reference.film).unwrap();
                assert!(
                    q.estimated.unwrap() > q.rmse / 1.5,
                    "{name} single {kind} at {spp} spp: estimated {:?} vs measured {}",
                    q.estimated,
                    q.rmse
                );
                assert!(
                    q.rmse < rmse[0] * 1.1,
                    "{name} single {kind}: {} vs {}",
                    q.rmse,
                    rmse[0]
                );
            }
        }
    }
}

fn camera_down(height: f64, zoom: f64) -> Camera {
    Camera::legacy(
        DVec3::new(0.0, 0.0, height),
        DVec3::new(0.0, 1e-9, -1.0),
        zoom,
    )
}

/// Where the camera ray through image point (sx, sy) meets the plane z = 0.
fn on_floor(basis: &CameraBasis, sx: f64, sy: f64) -> DVec3 {
    let r = basis.ray(sx, sy);
    r.origin + r.dir * (-r.origin.z / r.dir.z)
}

fn lambert_world(cam: Camera, light: DVec3) -> hecs::World {
    let mut world = hecs::World::new();
    world.spawn((cam,));
    world.spawn((Light {
        position: light,
        half_size: 0.0,
        color: DVec3::ONE,
        intensity: 1.0,
    },));
    world.spawn((
        Plane {
            point: DVec3::ZERO,
            normal: DVec3::Z,
        },
        Solid { color: DVec3::ONE },
    ));
    world
}

/// A white Lambert plane under a point light: each sample is exactly the cosine at its hit
/// point (no falloff), so a one-sample grid render is exact and says its error is unknown, and
/// random pixel positions converge to the pixel's mean cosine (by quadrature) within the
/// estimated error with every sampler.
#[test]
fn lambert_plane_is_the_cosine_and_converges_with_every_sampler() {
    let (w, h) = (12u32, 9u32);
    let cam = camera_down(5.0, 0.5);
    let light = DVec3::new(1.5, -0.7, 2.0);
    let basis = cam.try_basis(w, h).unwrap();
    let cosine = |p: DVec3| (light - p).normalize().z;
    let settings = RenderSettings {
        width: w,
        height: h,
        ..RenderSettings::default()
    };
    let mut e = engine(lambert_world(cam, light), settings.clone());
    let report = e.run().unwrap();
    assert!(report.error.is_none(), "one sample per pixel: no estimate");
    let f = film(&e);
    for y in 0..h {
        for x in 0..w {
            let c = f.get(x, y);
            let exact = cosine(on_floor(&basis, f64::from(x), f64::from(y)));
            assert!((c.x - exact).abs() < 1e-12, "({x}, {y}): {c} vs {exact}");
        }
    }
    // The pixel integral of the cosine, by a 48 x 48 midpoint rule (smooth: error ~1e-7).
    let q = 48;
    let reference: Vec<f64> = (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .map(|(x, y)| {
            let mut s = 0.0;
            for i in 0..q {
                for j in 0..q {
                    let u = (f64::from(i) + 0.5) / f64::from(q);
                    let v = (f64::from(j) + 0.5) / f64::from(q);
                    s += cosine(on_floor(&basis, f64::from(x) + u, f64::from(y) + v));
                }
            }
            s / f64::from(q * q)
        })
        .collect();
    let mut errors = Vec::new();
    for kind in SamplerKind::ALL {
        let mut s = settings.clone();
        s.sample_method = SampleMethod::Random;
        s.samples = Some(16);
        s.sampler = kind;
        let mut e = engine(lambert_world(cam, light), s);
        let report = e.run().unwrap();
        let f = film(&e);
        let sq: f64 = f
            .pixels
            .iter()
            .zip(&reference)
            .map(|(c, r)| (c.x - r) * (c.x - r))
            .sum();
        let rmse = (sq / reference.len() as f64).sqrt();
        let est = report.error.unwrap().rms;
        assert!(rmse < 3.0 * est, "{kind}: rmse {rmse} vs estimated {est}");
        if kind == SamplerKind::Independent {
            assert!(rmse > est / 3.0, "{kind}: rmse {rmse} vs estimated {est}");
        }
        errors.push(rmse);
    }
    // Smooth integrand: stratified and Sobol are far better than independent samples.
    assert!(errors[1] < 0.5 * errors[0], "{errors:?}");
    assert!(errors[2] < 0.5 * errors[0], "{errors:?}");
}

/// Fraction of the light cube visible from receiver point x = `px` (z = 0) past the edge of
/// the half-plane `{x <= 0, z = z0}`, for a cube of half-size `r` centred at (0, 0, `h`) with
/// `h - r > z0`.
///
/// A light point (a, y, h + b) is blocked iff the segment from the receiver crosses z = z0 at
/// x <= 0: `px + z0 / (h + b) * (a - px) <= 0`, i.e. `z0 a + px b <= -px (h - z0)`: one side of
/// a plane through the edge (y plays no part). So the lit fraction is
/// `P(U > -px (h - z0))` for `U = z0 a + px b`, `a, b ~ U[-r, r]`: the sum of two uniforms of
/// half-widths `A = z0 r` and `B = |px| r`, whose CDF is piecewise quadratic:
/// `F(t) = [R(t+A+B) - R(t+A-B) - R(t-A+B) + R(t-A-B)] / (4 A B)`, `R(x) = max(x, 0)^2 / 2`.
fn lit_fraction(px: f64, r: f64, h: f64, z0: f64) -> f64 {
    let (a, b) = (z0 * r, px.abs() * r);
    let t = -px * (h - z0);
    let ramp = |x: f64| x.max(0.0).powi(2) / 2.0;
    let cdf = if b < 1e-12 {
        ((t + a) / (2.0 * a)).clamp(0.0, 1.0)
    } else {
        (ramp(t + a + b) - ramp(t + a - b) - ramp(t - a + b) + ramp(t - a - b)) / (4.0 * a * b)
    };
    1.0 - cdf
}

/// What the legacy soft-shadow estimator averages to when each light sample is `c` (lit) or 0
/// with probability `f`: 15 samples, then `x = floor(1000 c^3)` more when they disagree, and
/// the mean of all. Adaptive stopping biases it (by up to about 0.024 near f = 1/16):
/// `E = c [f^15 + (15 f - 15 f^15 + x f P(mixed)) / (15 + x)]`, `P(mixed) = 1 - f^15 - (1-f)^15`.
fn legacy_expectation(f: f64, c: f64) -> f64 {
    let x = (1000.0 * c * c * c).floor();
    let all = f.powi(15);
    let mixed = 1.0 - all - (1.0 - f).powi(15);
    c * (all + (15.0 * f - 15.0 * all + x * f * mixed) / (15.0 + x))
}

#[test]
fn lit_fraction_is_a_fraction_of_the_cube() {
    let (r, h, z0) = (1.0, 100.0, 50.0);
    assert!((lit_fraction(0.0, r, h, z0) - 0.5).abs() < 1e-12);
    assert_eq!(lit_fraction(2.0, r, h, z0), 1.0);
    assert_eq!(lit_fraction(-2.0, r, h, z0), 0.0);
    for px in [-0.9, -0.3, 0.2, 0.7] {
        let f = lit_fraction(px, r, h, z0);
        assert!(
            (f + lit_fraction(-px, r, h, z0) - 1.0).abs() < 1e-12,
            "symmetry at {px}"
        );
        // Monte Carlo over the cube's (a, b) square, 400 x 400 midpoints.
        let n = 400;
        let mut lit = 0;
        for i in 0..n {
            for j in 0..n {
                let a = -r + 2.0 * r * (f64::from(i) + 0.5) / f64::from(n);
                let b = -r + 2.0 * r * (f64::from(j) + 0.5) / f64::from(n);
                lit += u32::from(px + z0 / (h + b) * (a - px) > 0.0);
            }
        }
        let grid = f64::from(lit) / f64::from(n * n);
        assert!(
            (grid - f).abs() < 5e-3,
            "{px}: closed form {f} vs grid {grid}"
        );
    }
}

/// A cube light (half-size 1, at height 100) behind the straight edge of a half-plane at
/// height 50, over a white floor: each floor point's brightness is the legacy estimator's
/// expectation for the closed-form lit fraction (times the cosine, ~0.9999 here: the light is
/// high so the cosine hardly varies over the cube). Progressive passes of one sample (the
/// Uniform grid keeps each pixel on one floor point) converge to it within the estimated error
/// with every sampler.
#[test]
fn soft_shadow_behind_an_edge_converges_to_the_closed_form() {
    let (r, h, z0) = (1.0, 100.0, 50.0);
    let (w, hh) = (40u32, 2u32);
    let cam = camera_down(10.0, 3.0);
    let basis = cam.try_basis(w, hh).unwrap();
    let world = || {
        let mut world = hecs::World::new();
        world.spawn((cam,));
        world.spawn((Light {
            position: DVec3::new(0.0, 0.0, h),
            half_size: r,
            color: DVec3::ONE,
            intensity: 1.0,
        },));
        world.spawn((
            Plane {
                point: DVec3::ZERO,
                normal: DVec3::Z,
            },
            Solid { color: DVec3::ONE },
        ));
        world.spawn((
            Polygon {
                vertices: vec![
                    DVec3::new(-1e3, -1e3, z0),
                    DVec3::new(0.0, -1e3, z0),
                    DVec3::new(0.0, 1e3, z0),
                    DVec3::new(-1e3, 1e3, z0),
                ],
            },
            Solid { color: DVec3::ONE },
        ));
        world
    };
    let span = (
        on_floor(&basis, 0.0, 0.0).x,
        on_floor(&basis, f64::from(w), 0.0).x,
    );
    assert!(
        span.0.min(span.1) < -1.1 && span.0.max(span.1) > 1.1,
        "{span:?}"
    );
    for kind in SamplerKind::ALL {
        let settings = RenderSettings {
            width: w,
            height: hh,
            soft_shadows: true,
            sampler: kind,
            seed: 3,
            ..RenderSettings::default()
        };
        let mut e = engine(world(), settings);
        let report = e
            .run_progressive(&ProgressiveOptions {
                max_passes: 64,
                ..Default::default()
            })
            .unwrap();
        let p = report.progressive.as_ref().unwrap();
        assert_eq!((p.passes.len(), p.stop), (64, StopReason::MaxPasses));
        let (f, st) = (film(&e), stats(&e));
        let (mut z2, mut n, mut penumbra) = (0.0, 0, 0);
        for y in 0..hh {
            for x in 0..w {
                let pt = on_floor(&basis, f64::from(x), f64::from(y));
                let c = (DVec3::new(0.0, 0.0, h) - pt).normalize().z;
                let lit = lit_fraction(pt.x, r, h, z0);
                let expect = legacy_expectation(lit, c);
                let k = (y * w + x) as usize;
                let got = f.pixels[k].x;
                let sigma = st.pixels[k].mean_variance().unwrap().x.sqrt();
                // 1e-3: the cosine's spread over the cube and the odd extra sample.
                assert!(
                    (got - expect).abs() <= 5.0 * sigma + 1e-3,
                    "{kind} x = {:.3}: {got} vs {expect} (sigma {sigma})",
                    pt.x
                );
                // z-scores in the penumbra (outside it the spread is the cosine's, ~1e-4).
                if (0.05..0.95).contains(&lit) {
                    z2 += ((got - expect) / sigma).powi(2);
                    n += 1;
                    penumbra += 1;
                }
            }
        }
        assert!(penumbra > 20, "{kind}: {penumbra} penumbra pixels");
        if kind == SamplerKind::Independent {
            let chi = z2 / f64::from(n);
            assert!(
                (0.4..2.0).contains(&chi),
                "mean squared z-score {chi} over {n} pixels"
            );
        }
    }
}

fn small_scene(kind: SamplerKind) -> Engine {
    let mut e = common::engine_with(&common::scene("convergence/occlusion.ron"));
    let s = e.settings_mut();
    s.output = None;
    s.width = 24;
    s.height = 18;
    s.sampler = kind;
    e
}

/// Same seed and passes: the same image, whatever the thread count.
#[test]
fn progressive_images_are_deterministic_across_threads() {
    for kind in SamplerKind::ALL {
        for randomisation in Randomisation::ALL {
            let opts = ProgressiveOptions {
                pass_samples: Some(3),
                max_passes: 4,
                ..Default::default()
            };
            let render = |threads: usize| {
                let mut e = small_scene(kind);
                e.settings_mut().randomisation = randomisation;
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let r = pool.install(|| e.run_progressive(&opts)).unwrap();
                assert_eq!(r.samples_per_pixel, 12);
                (film(&e), r.error.unwrap())
            };
            let a = render(1);
            assert_eq!(a, render(2), "{kind} {randomisation}");
            assert_eq!(a, render(3), "{kind} {randomisation}");
        }
    }
}

/// Independent and Sobol passes are the same samples as one render with all of them (a
/// Sobol pass continues both replicates' sequences), so the same image and estimate.
#[test]
fn independent_and_sobol_passes_match_one_render() {
    for (kind, randomisation) in [
        (SamplerKind::Independent, Randomisation::Paired),
        (SamplerKind::Sobol, Randomisation::Paired),
        (SamplerKind::Sobol, Randomisation::Single),
    ] {
        let mut e = small_scene(kind);
        e.settings_mut().randomisation = randomisation;
        let p = e
            .run_progressive(&ProgressiveOptions {
                pass_samples: Some(3),
                max_passes: 4,
                ..Default::default()
            })
            .unwrap();
        let a = film(&e);
        e.settings_mut().samples = Some(12);
        let r = e.run().unwrap();
        assert!(r.progressive.is_none());
        let b = film(&e);
        let max = a
            .pixels
            .iter()
            .zip(&b.pixels)
            .map(|(x, y)| (*x - *y).abs().max_element())
            .fold(0.0, f64::max);
        assert!(max < 1e-12, "{kind} {randomisation}: {max}");
        let (ea, eb) = (p.error.unwrap(), r.error.unwrap());
        assert!(
            (ea.rms - eb.rms).abs() < 1e-9 * eb.rms,
            "{kind} {randomisation}: {ea} vs {eb}"
        );
        assert_eq!(
            ea.scale.is_some(),
            kind == SamplerKind::Sobol && randomisation == Randomisation::Paired
        );
    }
}

#[test]
fn target_error_stops_when_reached() {
    let mut e = small_scene(SamplerKind::Sobol);
    let r = e
        .run_progressive(&ProgressiveOptions {
            pass_samples: Some(4),
            target_error: Some(0.01),
            ..Default::default()
        })
        .unwrap();
    let p = r.progressive.unwrap();
    assert_eq!(p.stop, StopReason::TargetError);
    assert!(r.error.unwrap().rms <= 0.01);
    assert!(p.passes.len() > 1);
    // The pass before did not reach it.
    let before = p.passes[p.passes.len() - 2].error_rms.unwrap();
    assert!(before > 0.01, "{before}");
}

#[test]
fn loglog_slope_and_time_to_error() {
    let pts: Vec<(f64, f64)> = (0..6)
        .map(|k| {
            let x = 2f64.powi(k);
            (x, 3.0 * x.powf(-0.75))
        })
        .collect();
    assert!((converge::loglog_slope(&pts).unwrap() + 0.75).abs() < 1e-12);
    let curve: Vec<Point> = pts
        .iter()
        .map(|&(x, y)| Point {
            sampler: SamplerKind::Sobol,
            randomisation: Randomisation::Paired,
            spp: x as u32,
            seconds: x,
            rmse: y,
            rel_mse: 0.0,
            estimated: None,
            estimated_rel_mse: None,
        })
        .collect();
    let t = converge::time_to_error(&curve, 3.0 * 5f64.powf(-0.75)).unwrap();
    assert!((t - 5.0).abs() < 1e-9, "{t}");
    assert!(converge::time_to_error(&curve, 1e-6).is_none());
}

/// The CLI: `render --sampler --target-error --error-image`, and `converge` writing a CSV and
/// an SVG and printing slopes.
#[test]
fn cli_render_progressive_and_converge() {
    let dir = common::scratch("convergence-cli");
    let scene = common::scene("convergence/aa-edges.ron");
    let (img, err) = (dir.join("a.png"), dir.join("err.pfm"));
    let out = common::raystage(&[
        "render",
        scene.to_str().unwrap(),
        "-o",
        img.to_str().unwrap(),
        "--sampler",
        "stratified",
        "--target-error",
        "0.02",
        "--pass-samples",
        "4",
        "--error-image",
        err.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("estimated error: rms"), "{stdout}");
    assert!(stdout.contains("TargetError"), "{stdout}");
    let e = converge::read_pfm(&err).unwrap();
    assert_eq!((e.width, e.height), (96, 72));
    let (csv, svg) = (dir.join("c.csv"), dir.join("c.svg"));
    let cache = dir.join("cache");
    let out = common::raystage(&[
        "converge",
        scene.to_str().unwrap(),
        "--size",
        "24x18",
        "--spp",
        "2,4,8",
        "--reference-spp",
        "64",
        "--csv",
        csv.to_str().unwrap(),
        "--svg",
        svg.to_str().unwrap(),
        "--cache-dir",
        cache.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(stdout.contains("RMSE vs seconds"), "{stdout}");
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().count(), 1 + 3 * 3, "{text}");
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));
    // A second run reuses the cached reference.
    let out = common::raystage(&[
        "converge",
        scene.to_str().unwrap(),
        "--size",
        "24x18",
        "--spp",
        "2",
        "--sampler",
        "sobol",
        "--reference-spp",
        "64",
        "--csv",
        csv.to_str().unwrap(),
        "--cache-dir",
        cache.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("(cached)"));
}
