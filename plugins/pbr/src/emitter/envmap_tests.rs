use raystage_core::TransformStep;

use super::*;

/// An 8 x 4 map whose texel `(x, y)` is `(x, y, 1)`: the value tells where a lookup landed.
fn coordinate_map() -> Arc<BitmapImage> {
    let (w, h) = (8u32, 4u32);
    let texels = (0..h)
        .flat_map(|y| (0..w).map(move |x| [x as f32, y as f32, 1.0]))
        .collect();
    Arc::new(BitmapImage::new(w, h, texels).unwrap())
}

fn emitter(image: Arc<BitmapImage>, scale: f64, to_world: &[TransformStep]) -> EnvMapEmitter {
    let r = rotation_of(&Transform(to_world.to_vec())).unwrap();
    EnvMapEmitter::new(image, scale, r)
}

fn eval(e: &EnvMapEmitter, d: DVec3) -> Rgb {
    e.eval(&EmitterHit::escaped(d.normalize()))
}

fn assert_close(a: Rgb, b: Rgb, tol: f64, what: &str) {
    assert!((a - b).abs().max_element() <= tol, "{what}: {a} vs {b}");
}

/// Direction of Mitsuba's parameterisation: `theta` from `+y`, `phi` from `-z` towards `+x`.
fn dir(theta: f64, phi: f64) -> DVec3 {
    DVec3::new(
        theta.sin() * phi.sin(),
        theta.cos(),
        -theta.sin() * phi.cos(),
    )
}

#[test]
fn orientation_matches_mitsuba() {
    // Values Mitsuba 3.9.1's `envmap` returned for the same map.
    let e = emitter(coordinate_map(), 1.0, &[]);
    let probes = [
        (DVec3::X, Rgb::new(1.5, 1.5, 1.0)),
        (-DVec3::X, Rgb::new(5.5, 1.5, 1.0)),
        (DVec3::Y, Rgb::new(3.5, 0.0, 1.0)),
        (-DVec3::Y, Rgb::new(3.5, 3.0, 1.0)),
        (DVec3::Z, Rgb::new(3.5, 1.5, 1.0)),
        // The seam: the last and the first column blend.
        (-DVec3::Z, Rgb::new(3.5, 1.5, 1.0)),
    ];
    for (d, want) in probes {
        assert_close(eval(&e, d), want, 1e-9, &format!("direction {d}"));
    }
    // Along the equator, texel centres every 1/8 turn from 1/16.
    let equator = [
        (1.0, 0.0),
        (2.0, 0.5),
        (3.0, 1.0),
        (5.0, 2.0),
        (9.0, 4.0),
        (15.0, 7.0),
    ];
    for (k, red) in equator {
        let phi = 2.0 * PI * k / 16.0;
        assert_close(
            eval(&e, dir(PI / 2.0, phi)),
            Rgb::new(red, 1.5, 1.0),
            1e-9,
            &format!("phi {k}/16"),
        );
    }
    // Rows sit on the poles: theta / pi = k / 8 is row 3k / 8.
    for k in 0..=8 {
        let theta = PI * f64::from(k) / 8.0;
        let got = eval(&e, dir(theta, 2.0 * PI * 4.5 / 8.0));
        // At theta = 0 exactly, the pole's own u (1/2) decides, as in Mitsuba.
        let red = if k == 0 { 3.5 } else { 4.0 };
        assert_close(
            got,
            Rgb::new(red, 3.0 * f64::from(k) / 8.0, 1.0),
            1e-9,
            &format!("theta {k}/8"),
        );
    }
}

#[test]
fn to_world_and_scale_match_mitsuba() {
    let rot_y = [TransformStep::Rotate {
        axis: DVec3::Y,
        angle: 90.0,
    }];
    let mirror = [TransformStep::Scale(DVec3::new(-1.0, 1.0, 1.0))];
    let rot_x = [TransformStep::Rotate {
        axis: DVec3::X,
        angle: 90.0,
    }];
    let d = DVec3::new(0.6, 0.0, 0.8);
    // (transform, direction, Mitsuba 3.9.1's value with scale 2)
    let probes: [(&[TransformStep], DVec3, Rgb); 9] = [
        (&rot_y, DVec3::X, Rgb::new(7.0, 3.0, 2.0)),
        (&rot_y, -DVec3::Z, Rgb::new(3.0, 3.0, 2.0)),
        (&rot_y, DVec3::Z, Rgb::new(11.0, 3.0, 2.0)),
        (&rot_y, d, Rgb::new(9.36134, 3.0, 2.0)),
        (&mirror, DVec3::X, Rgb::new(11.0, 3.0, 2.0)),
        (&mirror, d, Rgb::new(8.63866, 3.0, 2.0)),
        (&rot_x, DVec3::X, Rgb::new(3.0, 3.0, 2.0)),
        (&rot_x, -DVec3::Z, Rgb::new(7.0, 6.0, 2.0)),
        (&rot_x, d, Rgb::new(3.0, 1.229, 2.0)),
    ];
    for (t, d, want) in probes {
        let e = emitter(coordinate_map(), 2.0, t);
        assert_close(eval(&e, d), want, 2e-3, &format!("{t:?} at {d}"));
    }
}

#[test]
fn to_world_must_be_a_rotation() {
    let env = |to_world: Vec<TransformStep>| EnvMap {
        path: "sky.exr".into(),
        scale: 1.0,
        to_world: Transform(to_world),
    };
    let ok = env(vec![
        TransformStep::Scale(DVec3::splat(3.0)),
        TransformStep::Rotate {
            axis: DVec3::new(1.0, 2.0, 3.0),
            angle: 33.0,
        },
        TransformStep::Translate(DVec3::new(5.0, 0.0, 0.0)),
    ]);
    assert!(ok.validate().is_ok());
    let squash = env(vec![TransformStep::Scale(DVec3::new(1.0, 2.0, 1.0))]);
    let err = squash.validate().unwrap_err();
    assert_eq!(err.field, Some("to_world"));
    assert!(err.message.contains("rotation"), "{}", err.message);
    let mut bad = env(vec![]);
    bad.scale = f64::NAN;
    assert_eq!(bad.validate().unwrap_err().field, Some("scale"));
    bad = env(vec![]);
    bad.path.clear();
    assert_eq!(bad.validate().unwrap_err().field, Some("path"));
}

/// A map with structure the sampler must follow: a bright texel, black rows and columns,
/// colour everywhere else.
fn lumpy_map() -> Arc<BitmapImage> {
    let (w, h) = (12u32, 7u32);
    let mut texels = Vec::new();
    for y in 0..h {
        for x in 0..w {
            let t = if y == 2 || x == 5 || x == 6 {
                [0.0, 0.0, 0.0]
            } else if (x, y) == (9, 4) {
                [200.0, 150.0, 20.0]
            } else {
                let s = (x * 7 + y * 3) % 5;
                [0.2 + 0.1 * s as f32, 0.5, 0.05 * y as f32]
            };
            texels.push(t);
        }
    }
    Arc::new(BitmapImage::new(w, h, texels).unwrap())
}

/// The integral over the sphere of `f(direction)`, by the midpoint rule in (theta, phi).
fn sphere_integral(f: impl Fn(DVec3) -> Rgb) -> Rgb {
    let (nt, np) = (1200, 2400);
    let (dt, dp) = (PI / f64::from(nt), 2.0 * PI / f64::from(np));
    let mut sum = Rgb::ZERO;
    for i in 0..nt {
        let theta = (f64::from(i) + 0.5) * dt;
        let mut ring = Rgb::ZERO;
        for k in 0..np {
            ring += f(dir(theta, (f64::from(k) + 0.5) * dp));
        }
        sum += ring * theta.sin() * dt * dp;
    }
    sum
}

fn stratified(n: u32) -> impl Iterator<Item = DVec2> {
    (0..n).flat_map(move |i| {
        (0..n).map(move |j| {
            DVec2::new(
                (f64::from(i) + 0.5) / f64::from(n),
                (f64::from(j) + 0.5) / f64::from(n),
            )
        })
    })
}

/// Uniform numbers from a fixed seed (xorshift64).
fn uniforms(mut state: u64) -> impl FnMut() -> DVec2 {
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    move || DVec2::new(next(), next())
}

#[test]
fn sampling_estimates_the_integral_of_the_map() {
    let rot = [TransformStep::Rotate {
        axis: DVec3::new(1.0, 1.0, 0.0),
        angle: 40.0,
    }];
    for (name, image) in [("lumpy", lumpy_map()), ("coordinates", coordinate_map())] {
        let e = emitter(image, 1.5, &rot);
        let want = sphere_integral(|d| eval(&e, d));
        let r = Reference { p: DVec3::ZERO };
        let n = 1_000_000;
        let mut u = uniforms(0x9E37_79B9_7F4A_7C15);
        let (mut sum, mut squares) = (Rgb::ZERO, Rgb::ZERO);
        for _ in 0..n {
            if let Some(s) = e.sample(&r, u()) {
                sum += s.weight;
                squares += s.weight * s.weight;
            }
        }
        let mean = sum / f64::from(n);
        let se = ((squares / f64::from(n) - mean * mean) / f64::from(n)).map(f64::sqrt);
        // The test has power: a 1% bias is many standard errors.
        assert!(
            (se / want).max_element() < 2e-3,
            "{name}: standard error {se}"
        );
        let z = ((mean - want) / se).abs().max_element();
        assert!(
            z < 3.0,
            "{name}: E[eval / pdf] = {mean} +- {se}, integral {want}"
        );
    }
}

#[test]
fn pdf_is_a_density_and_agrees_with_sample() {
    let e = emitter(
        lumpy_map(),
        1.0,
        &[TransformStep::Rotate {
            axis: DVec3::Z,
            angle: 25.0,
        }],
    );
    let r = Reference { p: DVec3::ONE };
    let total = sphere_integral(|d| Rgb::splat(e.pdf(&r, &EmitterHit::escaped(d))));
    assert!(
        (total.x - 1.0).abs() < 2e-3,
        "pdf integrates to {}",
        total.x
    );
    let (mut returned, mut black) = (0, 0);
    for u in stratified(200) {
        let Some(s) = e.sample(&r, u) else { continue };
        returned += 1;
        let hit = EmitterHit::escaped(s.wi);
        assert!((s.wi.length() - 1.0).abs() < 1e-12);
        assert_eq!(e.pdf(&r, &hit), s.pdf, "pdf at {}", s.wi);
        assert_close(s.weight * s.pdf, e.eval(&hit), 1e-9, "weight * pdf = eval");
        assert!(s.dist.is_infinite() && !s.delta);
        if e.eval(&hit) == Rgb::ZERO {
            black += 1;
        }
    }
    assert!(
        returned > 39_000,
        "only {returned} of 40000 samples returned"
    );
    // Cells next to black texels are partly black; few samples land there.
    assert!(
        black < 1000,
        "{black} of 40000 samples where the map is black"
    );
}

#[test]
fn samples_follow_the_bright_texel() {
    // The bright texel (9, 4) holds almost all the luminance: most samples land near it.
    let e = emitter(lumpy_map(), 1.0, &[]);
    let r = Reference { p: DVec3::ZERO };
    let mut near = 0;
    let n = 100;
    for u in stratified(n) {
        let s = e.sample(&r, u).unwrap();
        let uv = e.uv_of(s.wi);
        let (x, y) = (uv.x * 12.0 - 0.5, uv.y * 6.0);
        if (x - 9.0).abs() <= 1.5 && (y - 4.0).abs() <= 1.0 {
            near += 1;
        }
    }
    assert!(
        near > n * n * 3 / 4,
        "{near} of {} samples near the sun",
        n * n
    );
}

#[test]
fn black_and_tiny_maps() {
    let black = Arc::new(BitmapImage::new(4, 2, vec![[0.0; 3]; 8]).unwrap());
    let e = emitter(black, 1.0, &[]);
    let r = Reference { p: DVec3::ZERO };
    assert!(e.sample(&r, DVec2::splat(0.3)).is_none());
    assert_eq!(e.pdf(&r, &EmitterHit::escaped(DVec3::X)), 0.0);
    assert_eq!(e.eval(&EmitterHit::escaped(DVec3::X)), Rgb::ZERO);

    // One texel: the same radiance everywhere, and the estimator is exact.
    let one = Arc::new(BitmapImage::new(1, 1, vec![[0.5, 1.0, 2.0]]).unwrap());
    let e = emitter(one, 1.0, &[]);
    for d in [DVec3::X, DVec3::Y, -DVec3::Y, DVec3::new(1.0, -2.0, 3.0)] {
        assert_close(eval(&e, d), Rgb::new(0.5, 1.0, 2.0), 1e-12, "1 x 1 map");
    }
    let mut sum = Rgb::ZERO;
    for u in stratified(100) {
        sum += e.sample(&r, u).unwrap().weight;
    }
    let want = Rgb::new(0.5, 1.0, 2.0) * 4.0 * PI;
    assert_close(sum / 1e4, want, 1e-3 * want.x, "1 x 1 integral");
    // A NaN direction sees nothing rather than panicking.
    assert_eq!(e.eval(&EmitterHit::escaped(DVec3::NAN)), Rgb::ZERO);
    assert_eq!(e.pdf(&r, &EmitterHit::escaped(DVec3::NAN)), 0.0);
}
