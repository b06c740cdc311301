//! `scene2.nic`'s two mirror spheres, which the comparison with the original leaves out
//! (`legacy::scene2_matches_reference_over_blocks_outside_the_acne`): tested here against the
//! legacy model instead, and pictured in `docs/fidelity/` (see `docs/fidelity.md`).

use std::path::PathBuf;
use std::sync::OnceLock;

use raystage_core::float::offset_ray_origin;
use raystage_core::{Camera, DVec3, Ray, SampleMethod};
use raystage_engine::{Engine, Film, SceneGeometry};
use raystage_legacy_shading::{Light, Surface};
use raystage_shapes::{Plane, Sphere};
use raystage_textures::{Checker, Solid};

use crate::common::*;

fn scene2() -> PathBuf {
    root().join("scenes/legacy/scene2.nic")
}

/// A shape of the scene as the test sees it, read from the world's components.
#[derive(Clone, Copy, Debug)]
enum Shape {
    Sphere(DVec3, f64),
    Plane(DVec3, DVec3),
}

impl Shape {
    /// How far `p` is from the surface, relative to the shape's size.
    fn distance(self, p: DVec3) -> f64 {
        match self {
            Shape::Sphere(c, r) => ((p - c).length() - r).abs() / r,
            Shape::Plane(q, n) => (p - q).dot(n.normalize()).abs(),
        }
    }
}

#[derive(Clone, Copy, Debug)]
struct Object {
    shape: Shape,
    surface: Surface,
    solid: Option<DVec3>,
    checker: Option<Checker>,
}

impl Object {
    /// A perfect mirror: the legacy model gives it no colour of its own.
    fn is_mirror(&self) -> bool {
        self.surface.reflection >= 1.0
    }

    /// The object's colour at `p` (legacy-format.md 4.6: the plane checker's 3-D parity).
    fn colour(&self, p: DVec3) -> DVec3 {
        if let Some(c) = self.checker {
            assert!(matches!(self.shape, Shape::Plane(..)), "checker on a plane");
            let mut flip = false;
            for i in 0..3 {
                flip ^= ((p[i] + 0.001) / c.scale) as i64 % 2 != 0;
                flip ^= p[i] < 0.001;
            }
            return if flip { c.color } else { c.color2 };
        }
        self.solid.unwrap_or(DVec3::ONE)
    }
}

/// The scene's objects, lights and ambient term, from the engine's world.
struct Scene {
    objects: Vec<Object>,
    lights: Vec<Light>,
    ambient: DVec3,
}

impl Scene {
    fn of(e: &Engine) -> Self {
        let w = e.world();
        let mut objects = Vec::new();
        let mut add = |entity, shape| {
            objects.push(Object {
                shape,
                surface: w.get::<&Surface>(entity).map_or(Surface::default(), |s| *s),
                solid: w.get::<&Solid>(entity).ok().map(|s| s.color),
                checker: w.get::<&Checker>(entity).ok().map(|c| *c),
            });
        };
        for (entity, s) in w.query::<&Sphere>().iter() {
            add(entity, Shape::Sphere(s.center, s.radius));
        }
        for (entity, p) in w.query::<&Plane>().iter() {
            add(entity, Shape::Plane(p.point, p.normal));
        }
        let lights = w.query::<&Light>().iter().map(|(_, l)| *l).collect();
        Self {
            objects,
            lights,
            ambient: e.settings().ambient,
        }
    }

    /// The object whose surface `p` lies on (the nearest, and it must be near).
    fn at(&self, p: DVec3) -> &Object {
        let (d, o) = self
            .objects
            .iter()
            .map(|o| (o.shape.distance(p), o))
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("objects");
        assert!(d < 1e-9, "{p} lies on no object ({d:e})");
        o
    }
}

/// What the legacy model's `Cast(ray, 0)` returns (legacy-format.md 4.4-4.5 at depth 0: no
/// further reflection): the sky on a miss, black on a perfect mirror, else the object's colour
/// times its point-light lighting (soft shadows are off in scene2), with the hit and the
/// shadow rays found through the engine's geometry queries and spawned by its offset rule.
fn cast_depth_0(g: &SceneGeometry, scene: &Scene, ray: &Ray) -> (DVec3, Seen) {
    let Some(hit) = g.closest(ray, f64::INFINITY) else {
        let d = ray.dir;
        return (DVec3::new(1.0 - d.z, 1.0 - d.z, 1.0), Seen::Sky);
    };
    let s = g.surface(ray, &hit);
    let o = scene.at(s.p);
    if o.is_mirror() {
        return (DVec3::ZERO, Seen::Mirror);
    }
    let mut lit = scene.ambient;
    for light in &scene.lights {
        let to = light.position - s.p;
        let (b, c) = (s.n.dot(to), s.n.dot(ray.dir));
        if (b < 0.0) == (c < 0.0) {
            continue; // the light is on the far side from the viewer
        }
        let origin = offset_ray_origin(s.p, s.p_error, s.n, to);
        let shadow = Ray::new(origin, light.position - origin);
        // Anything strictly between the point and the light (nothing in scene2 lies within
        // 1e-9 of the light, so the exact end of the segment does not matter).
        if g.closest(&shadow, 1.0 - 1e-9).is_some() {
            continue;
        }
        lit += light.color * light.intensity * (b.abs() / to.length());
    }
    let seen = match o.shape {
        Shape::Plane(..) => Seen::Plane,
        Shape::Sphere(..) => Seen::Ball,
    };
    (o.colour(s.p) * lit, seen)
}

/// What a reflected ray met, to show the sample covers every kind of reflection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Seen {
    Sky,
    Mirror,
    Plane,
    Ball,
}

#[test]
fn scene2_mirror_pixels_are_three_quarters_of_what_their_reflections_see() {
    // scene2 with `sample-method: uniform` (the same 4 x 4 samples per pixel, at the grid
    // positions (x + i/4, y + j/4) of legacy-format.md 4.2, so that the test knows them; the
    // reflections do not depend on where the samples fall). Every 5th pixel in both
    // directions whose 16 camera rays all hit a mirror sphere (reflection 1, recursion 1) is
    // predicted as the mean over its samples of `0.75 * Cast(reflected ray, depth 0)` (the
    // mirror's own term is 0), with the reflected ray `d - 2 (d . n) n` leaving the hit by the
    // engine's offset rule, and compared with the float film (no quantisation or dithering):
    // within 1e-9 (f64 sums of the same terms in another order differ by ~1e-16).
    let mut e = engine_with(&scene2());
    e.settings_mut().sample_method = SampleMethod::Uniform;
    e.settings_mut().output = None;
    e.run().expect("render");
    let (n, recursion) = (e.settings().supersample, e.settings().recursion);
    assert_eq!((n, recursion), (4, 1));
    let scene = Scene::of(&e);
    assert!(scene.objects.iter().filter(|o| o.is_mirror()).count() == 2);
    let film = e.resources().get::<Film>().expect("film");
    let g = e.resources().get::<SceneGeometry>().expect("geometry");
    let cam = *e.world().query::<&Camera>().iter().next().unwrap().1;
    let basis = cam.try_basis(film.width, film.height).unwrap();
    let (mut pixels, mut worst, mut kinds) = (0, 0.0f64, Vec::new());
    for y in (0..film.height).step_by(5) {
        'pixel: for x in (0..film.width).step_by(5) {
            let mut sum = DVec3::ZERO;
            let mut seen = Vec::new();
            for i in 0..n {
                for j in 0..n {
                    let sx = f64::from(x) + f64::from(i) / f64::from(n);
                    let sy = f64::from(y) + f64::from(j) / f64::from(n);
                    let ray = basis.ray(sx, sy);
                    let Some(hit) = g.closest(&ray, f64::INFINITY) else {
                        continue 'pixel;
                    };
                    let s = g.surface(&ray, &hit);
                    let mirror = scene.at(s.p);
                    if !mirror.is_mirror() {
                        continue 'pixel;
                    }
                    let d = ray.dir;
                    let r = d - 2.0 * d.dot(s.n) * s.n;
                    let reflected = Ray::new(offset_ray_origin(s.p, s.p_error, s.n, r), r);
                    let (c, what) = cast_depth_0(g, &scene, &reflected);
                    sum += 0.75 * mirror.surface.reflection * c;
                    seen.push(what);
                }
            }
            let expected = sum / f64::from(n * n);
            let got = film.get(x, y);
            let err = (got - expected).abs().max_element();
            assert!(
                err < 1e-9,
                "pixel ({x}, {y}): film {got}, 0.75 x reflected {expected} (saw {seen:?})"
            );
            worst = worst.max(err);
            pixels += 1;
            kinds.extend(seen);
        }
    }
    let count = |k: Seen| kinds.iter().filter(|&&s| s == k).count();
    let counts = [Seen::Sky, Seen::Mirror, Seen::Plane, Seen::Ball].map(count);
    eprintln!(
        "scene2 mirrors: {pixels} pixels, reflections of sky/mirror/plane/ball {counts:?}, \
         worst {worst:e}"
    );
    assert!(pixels > 4000, "{pixels} mirror pixels tested");
    // The walls reflect each other (black at depth 0), the floor and the ball. Every camera
    // ray points down (d.z < 0 even in the top row) and the walls are nearly vertical, so no
    // reflected ray reaches the sky.
    assert!(
        counts[1..].iter().all(|&c| c >= 100),
        "every kind of reflection is covered: {counts:?}"
    );
}

/// scene2 as rendered for the comparison with the original (its own random samples), once
/// for every test that needs it: `(width, height, RGB8)`.
pub fn scene2_rgb8() -> &'static (u32, u32, Vec<u8>) {
    static RENDER: OnceLock<(u32, u32, Vec<u8>)> = OnceLock::new();
    RENDER.get_or_init(|| render_rgb8(&scene2()))
}

/// The original's render of scene2 with the excluded blocks tinted magenta (half and half).
fn mask_picture(original: &[u8], w: u32, excluded: &[bool]) -> Vec<u8> {
    let mut out = original.to_vec();
    for (i, px) in out.chunks_exact_mut(3).enumerate() {
        let (x, y) = (i as u32 % w, i as u32 / w);
        if excluded[((y / 8) * (w / 8) + x / 8) as usize] {
            for (c, tint) in px.iter_mut().zip([255u16, 0, 255]) {
                *c = ((u16::from(*c) + tint) / 2) as u8;
            }
        }
    }
    out
}

/// Each 8x8 block filled with its mean absolute difference between `a` and `b` (per channel,
/// in levels) times `gain`, clamped: what the fidelity test measures, made visible.
fn block_difference_picture(a: &[u8], b: &[u8], w: u32, h: u32, gain: f64) -> Vec<u8> {
    let mut out = vec![0u8; a.len()];
    for by in 0..h / 8 {
        for bx in 0..w / 8 {
            for ch in 0..3 {
                let idx = |x: u32, y: u32| ((y * w + x) * 3 + ch) as usize;
                let (mut sa, mut sb) = (0.0, 0.0);
                for y in by * 8..by * 8 + 8 {
                    for x in bx * 8..bx * 8 + 8 {
                        sa += f64::from(a[idx(x, y)]);
                        sb += f64::from(b[idx(x, y)]);
                    }
                }
                let v = ((sa - sb).abs() / 64.0 * gain).min(255.0) as u8;
                for y in by * 8..by * 8 + 8 {
                    for x in bx * 8..bx * 8 + 8 {
                        out[idx(x, y)] = v;
                    }
                }
            }
        }
    }
    out
}

/// Each pixel's largest channel, in all three: a difference picture in grey.
fn grey(rgb: &[u8]) -> Vec<u8> {
    rgb.chunks_exact(3)
        .flat_map(|p| [p[0].max(p[1]).max(p[2]); 3])
        .collect()
}

/// Writes an RGB8 picture as PNG, in one channel when it is grey (a third of the bytes).
fn save(path: &std::path::Path, w: u32, h: u32, rgb: &[u8]) {
    if rgb.chunks_exact(3).all(|p| p[0] == p[1] && p[1] == p[2]) {
        let l: Vec<u8> = rgb.iter().step_by(3).copied().collect();
        image::save_buffer(path, &l, w, h, image::ExtendedColorType::L8).expect("write png");
    } else {
        write_png(path, w, h, rgb);
    }
}

#[test]
fn scene2_fidelity_pictures_in_the_docs_are_current() {
    // The pictures in docs/fidelity/ and the figures docs/fidelity.md quotes, from the render
    // the comparison with the original uses. `RAYSTAGE_BLESS=1` rewrites the pictures after an
    // intended change (then look at them). The figures: over the excluded blocks raystage
    // differs from the original by far more than the comparison allows (1.5 levels), while a
    // second run of the original (`scene2_shipped.png`) does not: the original repeats its own
    // speckle, which raystage must not reproduce; elsewhere both differ by a tenth of a level.
    let (w, h, ours) = scene2_rgb8();
    let (w, h) = (*w, *h);
    let reference = |name: &str| read_rgb8(&root().join("scenes/legacy/reference").join(name));
    let (rw, rh, original) = reference("scene2.png");
    let (_, _, shipped) = reference("scene2_shipped.png");
    assert_eq!((w, h), (rw, rh));
    let excluded = crate::legacy::huge_sphere_blocks(&scene2(), 100.0);
    let n = excluded.iter().filter(|&&b| b).count();
    let mad = |a: &[u8], inside: bool| {
        crate::legacy::block_mad(a, &original, w, h, |bx, by| {
            excluded[(by * (w / 8) + bx) as usize] == inside
        })
    };
    let (ours_in, ours_out) = (mad(ours, true), mad(ours, false));
    let (shipped_in, shipped_out) = (mad(&shipped, true), mad(&shipped, false));
    // The sign: the original's speckle is dark (raystage brighter on average inside).
    let (mut brighter, mut channels) = (0.0, 0usize);
    for (i, (a, b)) in ours.iter().zip(&original).enumerate() {
        let (x, y) = ((i / 3) as u32 % w, (i / 3) as u32 / w);
        if excluded[((y / 8) * (w / 8) + x / 8) as usize] {
            brighter += f64::from(*a) - f64::from(*b);
            channels += 1;
        }
    }
    let brighter = brighter / channels as f64;
    eprintln!(
        "scene2: {n} of {} blocks excluded; 8x8 block MAD against the original: raystage \
         {ours_in:.3} inside, {ours_out:.3} outside; the original's second run \
         {shipped_in:.3} inside, {shipped_out:.3} outside; raystage brighter inside by \
         {brighter:.3} levels on average",
        excluded.len()
    );
    assert!(ours_in > 1.5 && shipped_in < 1.5, "{ours_in} {shipped_in}");
    assert!(brighter > 0.9 * ours_in, "{brighter} {ours_in}");
    assert!(
        ours_out < 0.5 && shipped_out < 0.5,
        "{ours_out} {shipped_out}"
    );
    let pictures = [
        ("scene2-mask.png", mask_picture(&original, w, &excluded)),
        ("scene2-diff.png", grey(&diff_image(ours, &original))),
        (
            "scene2-block-diff.png",
            grey(&block_difference_picture(ours, &original, w, h, 16.0)),
        ),
    ];
    let docs = root().join("docs/fidelity");
    let bless = std::env::var_os("RAYSTAGE_BLESS").is_some();
    let scratch = scratch("fidelity-scene2");
    for (name, picture) in pictures {
        let path = docs.join(name);
        if bless {
            std::fs::create_dir_all(&docs).expect("docs/fidelity");
            save(&path, w, h, &picture);
        }
        let (pw, ph, checked_in) = read_rgb8(&path);
        if (pw, ph) != (w, h) || checked_in != picture {
            save(&scratch.join(name), w, h, &picture);
            panic!(
                "{} is out of date: the fresh one is in {}; RAYSTAGE_BLESS=1 rewrites it",
                path.display(),
                scratch.display()
            );
        }
    }
}
