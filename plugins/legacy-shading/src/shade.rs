//! `shade`: the legacy shading model (legacy-format.md section 4), exactly, with robust ray
//! spawning instead of the original's fixed 1e-4 nudge.
//!
//! ```text
//! no hit: sky (1 - d.z, 1 - d.z, 1) from the un-normalised direction
//! col = reflection < 1 ? texture * lighting : 0        (lighting = 1 for unlit surfaces)
//! col += 0.75 * reflection * Cast(reflected)           (depth permitting)
//! col = (1 - opacity) * col + opacity * Cast(refracted) (depth permitting; TIR reflects)
//! col *= 0.5 + AO / 2                                  (occlusion on, lit surfaces)
//! ```

use crate::{Light, Surface};
use raystage_core::float::offset_ray_origin;
use raystage_core::sampler::PixelSampler;
use raystage_core::{DVec3, Ray, Rgb, SampleMethod, SampleStream, Sampler, SurfaceHit};

mod area_light;
mod features;
mod level_lanes;
mod light_lanes;
mod pixel_lanes;
mod sample_out;

pub use features::Features;
use features::details;
pub(crate) use pixel_lanes::LaneScratch;
use raystage_core::LANES;
use sample_out::{SampleCursor, SampleOut};

use crate::lights::Lights;
use crate::materials::Material;
use crate::materials::Shading;
use raystage_engine::{
    Buffer, CameraRays, Counters, FrameContext, Phase, PrimaryHits, SampleRadiance, SceneGeometry,
    SceneHit, Stage, StageExt, Tile, integrator_is,
};

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::tile("shade", Phase::Shade, run)
        .about("legacy shading: sky, Lambert with shadows, reflection, refraction, occlusion")
        .requires(integrator_is(crate::NAME))
        .needs::<Buffer<PrimaryHits>>()
        .needs::<Shading>()
        .needs::<SceneGeometry>()
        .reads::<Lights>()
        .dump(raystage_engine::dump::dump_shade)
        .writes::<Buffer<SampleRadiance>>()
        .writes::<Buffer<LaneScratch>>()
        .details(details)
}

fn run(frame: &FrameContext<'_>, tile: &mut Tile) {
    let r = frame.resources;
    let geometry = r.need::<SceneGeometry>();
    let shading = r.need::<Shading>();
    let lights = r.get::<Lights>().map_or(&[][..], |l| &l.0);
    let surfaces: Vec<Surface> = shading.materials.iter().map(|m| m.surface).collect();
    let mut features = Features::decide(frame.settings, lights, &surfaces);
    if frame.modes.force_all {
        features = features.forced(frame.settings);
    }
    let shader = Shader {
        geometry,
        shading,
        lights,
        features,
        settings: frame.settings,
        detailed: frame.modes.detailed_stats,
    };
    let spp = frame.spp;
    let recursion = frame.settings.recursion;
    let mut counters = Counters::default();
    let capture = tile.capture.is_some();
    let set = frame.samples;
    let lanes =
        shader.point_lights_only() && geometry.packets_pay_off() && !frame.modes.per_sample_shading;
    // Taken out of the tile for the stage and put back at the end.
    let mut scratch = lanes.then(|| tile.buffers.take::<LaneScratch>());
    let mut shaded = tile.buffers.take::<SampleRadiance>();
    let camera_rays = &tile
        .buffers
        .get::<CameraRays>()
        .expect("planned after camera-rays")
        .0;
    let primary_hits = &tile
        .buffers
        .get::<PrimaryHits>()
        .expect("planned after cast")
        .0;
    if let Some(scratch) = &mut scratch {
        scratch.set_tile(&shader, camera_rays, primary_hits);
    }
    let mut rays = [Ray::new(DVec3::ZERO, DVec3::ZERO); LANES];
    let mut hits: [Option<SceneHit>; LANES] = [None; LANES];
    let (x0, y0, w, image_w) = (tile.x0, tile.y0, tile.width as usize, tile.image_width);
    // The samplers of the tile's pixels, read only where samples are shaded one by one.
    let per_sample = !lanes || !shader.bounces_in_lanes();
    let pixels: Vec<PixelSampler> = (0..if per_sample { tile.pixel_count() } else { 0 })
        .map(|i| {
            let (x, y) = (x0 + (i % w) as u32, y0 + (i / w) as u32);
            set.pixel(u64::from(y) * u64::from(image_w) + u64::from(x))
        })
        .collect();
    let mut cursor = SampleCursor { i: 0, s: 0, spp };
    let SampleRadiance { samples, valid } = &mut *shaded;
    let mut out = SampleOut::new(samples, valid, tile.capture.as_deref_mut(), spp);
    if let Some(mut scratch) = scratch {
        let tile_rays = (&camera_rays[..], &primary_hits[..]);
        let sampling = (&pixels[..], &mut cursor, capture);
        lane_bundles(
            &shader,
            tile_rays,
            sampling,
            &mut counters,
            &mut scratch,
            &mut out,
        );
        tile.counters.add(&counters);
        tile.buffers.put(scratch);
        tile.buffers.put(shaded);
        return;
    }
    for (bundle, bundle_hits) in camera_rays.iter().zip(primary_hits.iter()) {
        // The bundle's rays and hits, one by one, before any is read: built just before
        // each use, they went through memory in pieces and were read whole (a
        // store-forwarding stall per sample).
        for l in 0..bundle.len() {
            rays[l] = bundle.ray(l);
            hits[l] = SceneHit::from_lane(bundle_hits, l);
        }
        for l in 0..bundle.len() {
            let (i, s) = cursor.next();
            let before = counters.light_samples;
            let mut state = SampleState {
                rng: LazySampler::Pending(pixels[i], s),
                occlusion_calls: 0,
                counters: &mut counters,
                deepest: 0,
                direct: None,
                want_direct: capture && s == 0,
                rays_left: RAY_BUDGET,
            };
            let ray = &rays[l];
            let c = out.slot();
            match &hits[l] {
                None => *c = sky(ray),
                Some(hit) => *c = shader.shade_hit(ray, hit, recursion, &mut state),
            }
            let (deepest, direct) = (state.deepest, state.direct);
            let taken = counters.light_samples - before;
            out.finish(deepest, direct, taken, &mut counters);
        }
    }
    tile.counters.add(&counters);
    tile.buffers.put(shaded);
}

raystage_core::glue_dispatch!(
    /// [`lane_bundles_of`] compiled for AVX2 where the CPU has it: the lane path inlined
    /// there measured faster in 256-bit registers than in 512-bit ones or the baseline (the
    /// kernels it calls still take their widest).
    fn lane_bundles(
        shader: &Shader<'_>,
        tile_rays: (&[raystage_core::RayBundle], &[raystage_core::BundleHits]),
        sampling: (&[PixelSampler], &mut SampleCursor, bool),
        counters: &mut Counters,
        scratch: &mut LaneScratch,
        out: &mut SampleOut<'_>,
    ) => lane_bundles_of
);

/// A tile's camera bundles (`tile_rays`: rays and hits) shaded in lanes
/// ([`Shader::shade_lanes`]); `sampling` holds the pixels' samplers, the cursor and whether
/// the capture is kept.
#[inline(always)]
fn lane_bundles_of(
    shader: &Shader<'_>,
    (rays, hits): (&[raystage_core::RayBundle], &[raystage_core::BundleHits]),
    (pixels, cursor, capture): (&[PixelSampler], &mut SampleCursor, bool),
    counters: &mut Counters,
    scratch: &mut LaneScratch,
    out: &mut SampleOut<'_>,
) {
    for (bundle, bundle_hits) in rays.iter().zip(hits) {
        shader.shade_lanes(
            bundle,
            bundle_hits,
            pixels,
            cursor,
            capture,
            counters,
            scratch,
            out,
        );
    }
}

/// Shadow rays test `0 < t < 1 - 2^-30` of the segment to the light (pbrt's shadow epsilon,
/// relative): a light lying exactly on a surface is not shadowed by that surface.
pub const SHADOW_T_MAX: f64 = 1.0 - 1.0 / (1u64 << 30) as f64;

/// Secondary rays one camera sample may spawn. A surface that both reflects and transmits
/// doubles the rays per bounce; at recursion 1000 that would never finish. Past the budget,
/// bounces stop (counted in `Counters::budget_cut`).
pub const RAY_BUDGET: u32 = 1 << 16;

/// The legacy sky: `(1 - d.z, 1 - d.z, 1)` from the un-normalised direction.
#[inline]
#[must_use]
pub fn sky(ray: &Ray) -> Rgb {
    sky_of(ray.dir)
}

/// [`sky`] of a ray with direction `d`.
#[inline]
#[must_use]
pub fn sky_of(d: DVec3) -> Rgb {
    let g = 1.0 - d.z;
    Rgb::new(g, g, 1.0)
}

struct SampleState<'a> {
    rng: LazySampler,
    occlusion_calls: u32,
    counters: &'a mut Counters,
    /// Deepest bounce reached (0: the camera ray's hit).
    deepest: u32,
    /// Lighting term of the primary hit, when `want_direct`.
    direct: Option<Rgb>,
    want_direct: bool,
    /// Secondary rays left for this sample ([`RAY_BUDGET`]).
    rays_left: u32,
}

/// The sample's numbers after the camera's, set up on first use: most samples of most scenes
/// (no soft shadows, no random occlusion, sky) never draw one, and setting up costs hashes.
enum LazySampler {
    Pending(raystage_core::sampler::PixelSampler, u32),
    Ready(Sampler),
}

impl LazySampler {
    #[inline]
    fn get(&mut self) -> &mut Sampler {
        if let LazySampler::Pending(pixel, s) = *self {
            *self = LazySampler::Ready(pixel.sampler(s).after_camera());
        }
        match self {
            LazySampler::Ready(r) => r,
            LazySampler::Pending(..) => unreachable!("set up just above"),
        }
    }
}

impl SampleState<'_> {
    /// Takes one secondary ray from the budget; false (and counted) when none is left.
    #[inline]
    fn take_ray(&mut self) -> bool {
        if self.rays_left == 0 {
            self.counters.budget_cut += 1;
            return false;
        }
        self.rays_left -= 1;
        true
    }
}

struct Shader<'a> {
    geometry: &'a SceneGeometry,
    shading: &'a Shading,
    lights: &'a [Light],
    features: Features,
    settings: &'a raystage_core::RenderSettings,
    detailed: bool,
}

/// A ray leaving `s` along `dir`, offset by the hit's error bound so it cannot re-hit it.
#[inline]
fn spawn(s: &SurfaceHit, dir: DVec3) -> Ray {
    Ray::new(offset_ray_origin(s.p, s.p_error, s.n, dir), dir)
}

impl Shader<'_> {
    // Inlined into `shade_hit`, where the spawned ray is still in registers (see
    // `SceneGeometry::closest`).
    #[inline(always)]
    fn cast(&self, ray: &Ray, depth: u32, st: &mut SampleState<'_>) -> Rgb {
        let hit = if self.detailed {
            let mut cost = raystage_core::TraversalCost::default();
            let h = self.geometry.closest_counted(ray, f64::INFINITY, &mut cost);
            st.counters.bvh_nodes_visited += cost.bvh_nodes;
            st.counters.primitive_tests += cost.primitives;
            h
        } else {
            self.geometry.closest(ray, f64::INFINITY)
        };
        // By reference: moving the hit out of the `Option` copied it in 16-byte pieces just
        // after the query wrote it field by field (a store-forwarding stall per bounce).
        match &hit {
            None => sky(ray),
            Some(hit) => self.shade_hit(ray, hit, depth, st),
        }
    }

    fn shade_hit(&self, ray: &Ray, hit: &SceneHit, depth: u32, st: &mut SampleState<'_>) -> Rgb {
        let m = &self.shading.materials[hit.object as usize];
        let s = self.hit_surface(ray, hit, m);
        st.deepest = st.deepest.max(self.settings.recursion - depth);
        let mut col = Rgb::ZERO;
        if m.surface.reflection < 1.0 {
            let c = self.own_colour(m, &s, st.counters);
            let l = if m.surface.unlit {
                Rgb::ONE
            } else {
                self.lighting(&s, ray.dir, st)
            };
            if st.want_direct && depth == self.settings.recursion {
                st.direct = Some(l);
            }
            col = c * l;
        }
        self.secondary(ray, &s, m, depth, col, st)
    }

    /// The hit's surface data (texture coordinates only where material `m`'s texture reads
    /// them). Returned alone, not in a tuple: moving it out of one copied it in wider pieces
    /// just after the shape wrote it (a store-forwarding stall).
    #[inline(always)]
    fn hit_surface(&self, ray: &Ray, hit: &SceneHit, m: &Material) -> SurfaceHit {
        if m.texture.is_some() {
            self.geometry.surface(ray, hit)
        } else {
            self.geometry.surface_geometry(ray, hit)
        }
    }

    /// The surface's own colour: its texture's, else its constant colour.
    #[inline(always)]
    fn own_colour(&self, m: &Material, s: &SurfaceHit, counters: &mut Counters) -> Rgb {
        match m.texture {
            None => m.color,
            Some(t) => {
                counters.texture_lookups += 1;
                self.shading.textures[t as usize].eval(s)
            }
        }
    }

    /// What follows the local colour `col` of a hit: reflection, refraction (depth
    /// permitting) and ambient occlusion.
    #[inline]
    fn secondary(
        &self,
        ray: &Ray,
        s: &SurfaceHit,
        m: &Material,
        depth: u32,
        mut col: Rgb,
        st: &mut SampleState<'_>,
    ) -> Rgb {
        let surface = &m.surface;
        let d = ray.dir;
        if depth > 0 && surface.reflection > 0.0 && st.take_ray() {
            let r = d - 2.0 * d.dot(s.n) * s.n;
            st.counters.reflection_rays += 1;
            col += self.cast(&spawn(s, r), depth - 1, st) * (surface.reflection * 0.75);
        }
        if depth > 0 && self.features.refraction && surface.transmission > 0.0 && st.take_ray() {
            let t = refract(d, s.n, surface.ior).unwrap_or_else(|| d - 2.0 * d.dot(s.n) * s.n);
            st.counters.refraction_rays += 1;
            let through = self.cast(&spawn(s, t), depth - 1, st);
            col = (1.0 - surface.transmission) * col + surface.transmission * through;
        }
        if self.features.occlusion && !surface.unlit {
            col *= 0.5 + self.occlusion(s, d, st) / 2.0;
        }
        col
    }

    fn lighting(&self, s: &SurfaceHit, d: DVec3, st: &mut SampleState<'_>) -> Rgb {
        let mut b = self.settings.ambient;
        let soft = self.features.soft_shadows;
        for light in self.lights {
            if !(soft || self.features.forced_light_samples) {
                b += light.color * light.intensity * self.light_sample(s, d, light, false, st);
                continue;
            }
            b += light.color * light.intensity * self.area_light(s, d, light, soft, st);
        }
        b
    }

    /// A light point: random over the light's cube, else its centre.
    #[inline]
    fn light_target(light: &Light, random: bool, st: &mut SampleState<'_>) -> DVec3 {
        if random {
            let u = DVec3::from_array(st.rng.get().next_3d());
            light_point(light.position, light.half_size, u)
        } else {
            light.position
        }
    }

    /// One light sample with its own shadow ray: the point-light path (the soft-shadow
    /// path, [`Shader::light_samples`], gives the same values in bundles).
    fn light_sample(
        &self,
        s: &SurfaceHit,
        d: DVec3,
        light: &Light,
        random: bool,
        st: &mut SampleState<'_>,
    ) -> f64 {
        st.counters.light_samples += 1;
        let target = Self::light_target(light, random, st);
        let (to_light, dot, ray) = shadow_ray(s, d, target);
        let Some(ray) = ray else {
            return 0.0; // the light is on the other side from the viewer
        };
        st.counters.shadow_rays += 1;
        if self.geometry.occluded(&ray, SHADOW_T_MAX) {
            return 0.0;
        }
        lambert(dot, to_light)
    }

    /// Legacy ambient occlusion (4.7, with the 2020 dialect's sample count and radius).
    fn occlusion(&self, s: &SurfaceHit, d: DVec3, st: &mut SampleState<'_>) -> f64 {
        let o = self
            .settings
            .occlusion
            .expect("occlusion feature implies settings");
        let th = o.radius;
        let call = st.occlusion_calls;
        st.occlusion_calls += 1;
        // Uniform: the original reseeded per call index, so every pixel sees the same set.
        let mut fixed = SampleStream::new(self.settings.seed ^ 0xa0_0c, 0, call);
        let mut sum = 0.0;
        for _ in 0..o.samples {
            let u = match o.method {
                SampleMethod::Uniform => [fixed.next_f64(), fixed.next_f64(), fixed.next_f64()],
                SampleMethod::Random => st.rng.get().next_3d(),
            };
            let v = DVec3::from_array(u) - 0.5;
            let mut dir = v.normalize_or_zero();
            if dir == DVec3::ZERO {
                dir = s.n;
            }
            if (s.n.dot(dir) < 0.0) == (s.n.dot(d) < 0.0) {
                dir = -dir;
            }
            st.counters.occlusion_rays += 1;
            let ray = spawn(s, dir);
            sum += match self.geometry.closest(&ray, f64::INFINITY) {
                Some(h2) => {
                    let n2 = self.geometry.surface_geometry(&ray, &h2).n;
                    (h2.hit.t * (1.0 - s.n.dot(n2))).min(th)
                }
                None => th,
            };
        }
        (sum / f64::from(o.samples)).min(th) / th
    }
}

/// The point of a light's cube for `u` in [0, 1)^3: `position + (2u - 1) radius`.
#[inline(always)]
fn light_point(position: DVec3, radius: f64, u: DVec3) -> DVec3 {
    position + (u * 2.0 - 1.0) * radius
}

/// The shadow ray from hit `s` (seen along `d`) to the light point `target`, with
/// `to_light = target - p` and `dot = shading_n . to_light`; no ray when the light is on the
/// other side from the viewer. Lambert is on the shading normal (equal to `n` for every flat
/// legacy shape); the sign test needs only the dot product, and the length is taken after
/// the shadow ray, so its square root and division overlap with it.
#[inline(always)]
fn shadow_ray(s: &SurfaceHit, d: DVec3, target: DVec3) -> (DVec3, f64, Option<Ray>) {
    let to_light = target - s.p;
    let dot = s.shading_n.dot(to_light);
    if (dot < 0.0) == (s.n.dot(d) < 0.0) {
        return (to_light, dot, None);
    }
    let origin = offset_ray_origin(s.p, s.p_error, s.n, to_light);
    (to_light, dot, Some(Ray::new(origin, target - origin)))
}

/// The Lambert factor `|n . l| / |l|` of an unoccluded light sample, from `dot = n . l`;
/// 0 for a degenerate (zero or non-finite) `to_light`.
#[inline(always)]
fn lambert(dot: f64, to_light: DVec3) -> f64 {
    let len = to_light.length();
    if len > 0.0 && len.is_finite() {
        (dot / len).abs()
    } else {
        0.0
    }
}

/// Refracted direction for incident `d` (any length, kept) at a surface with normal `n` and
/// interior index `ior`; `None` on total internal reflection. Entering when `d . n < 0`.
#[must_use]
pub fn refract(d: DVec3, n: DVec3, ior: f64) -> Option<DVec3> {
    let len = d.length();
    let wi = d / len;
    let mut cos_i = -n.dot(wi);
    let (mut nn, mut eta) = (n, 1.0 / ior); // eta = n_from / n_to
    if cos_i < 0.0 {
        cos_i = -cos_i;
        nn = -n;
        eta = ior;
    }
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if !(sin2_t < 1.0) {
        return None;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    let t = eta * wi + (eta * cos_i - cos_t) * nn;
    Some(t * len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn refract_index_one_is_straight() {
        let d = DVec3::new(0.3, -0.2, -1.0);
        let t = refract(d, DVec3::Z, 1.0).unwrap();
        assert!((t - d).length() < 1e-12);
    }

    #[test]
    fn refract_obeys_snell_and_tir() {
        let d = DVec3::new(1.0, 0.0, -1.0); // 45 degrees onto z = 0 from above
        let t = refract(d, DVec3::Z, 1.5).unwrap().normalize();
        let sin_t = t.x.hypot(t.y);
        assert!((sin_t * 1.5 - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        // Leaving glass at 45 degrees: sin_t = 1.5 * 0.707 > 1, total internal reflection.
        assert!(refract(DVec3::new(1.0, 0.0, 1.0), DVec3::Z, 1.5).is_none());
    }
}
