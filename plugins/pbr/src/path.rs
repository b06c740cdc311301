//! `path`: unidirectional path tracing with next-event estimation and multiple importance
//! sampling (power heuristic), following Mitsuba 3's `path` integrator: its depth
//! convention (`max_depth` 1 sees emitters only, 2 adds direct light, -1 is unbounded), its
//! Russian roulette (from `rr_depth`, survival `min(max(throughput) * eta^2, 0.95)`), and
//! uniform emitter selection.

use std::f64::consts::PI;

use raystage_core::float::offset_ray_origin;
use raystage_core::{DVec2, DVec3, Ray, Rgb, Sampler, SceneHit, SurfaceHit, UvKind};
use raystage_engine::frame::BOUNCE_IMAGES;
use raystage_engine::{
    Buffer, CameraRays, FrameContext, Phase, PrimaryHits, SampleRadiance, SceneGeometry, Stage,
    StageExt, Tile, integrator_is,
};

use crate::bsdf::ShadingPoint;
use crate::emitter::{EmitterHit, Reference};
use crate::frame::Frame;
use crate::scene::PbrScene;

/// The stage.
#[must_use]
pub fn stage() -> Stage {
    Stage::tile("path", Phase::Shade, shade)
        .about("path tracing: BSDF sampling and emitter sampling weighted by MIS, Russian roulette")
        .requires(integrator_is(crate::NAME))
        .needs::<Buffer<CameraRays>>()
        .needs::<Buffer<PrimaryHits>>()
        .needs::<SceneGeometry>()
        .needs::<PbrScene>()
        .writes::<Buffer<SampleRadiance>>()
        .dump(raystage_engine::dump::dump_path)
}

fn shade(frame: &FrameContext<'_>, tile: &mut Tile) {
    let geometry = frame.resources.need::<SceneGeometry>();
    let scene = frame.resources.need::<PbrScene>();
    let mut out = tile.buffers.take::<SampleRadiance>();
    let spp = frame.spp as usize;
    let mut stats = PathStats::default();
    let mut capture = tile.capture.take();
    for i in 0..tile.pixel_count() {
        let pixel = frame.samples.pixel(tile.global_pixel(i));
        let mut bounces = [Rgb::ZERO; BOUNCE_IMAGES];
        let mut longest = 0;
        for s in 0..spp {
            let k = i * spp + s;
            let mut sampler = pixel.sampler(s as u32).after_camera();
            let (ray, hit) = (tile.ray(k), tile.hit(k));
            let l = trace(
                scene,
                geometry,
                ray,
                hit,
                &mut sampler,
                &mut stats,
                capture.as_ref().map(|_| &mut bounces),
            );
            let finite = l.is_finite();
            out.samples.push(if finite { l } else { Rgb::ZERO });
            out.valid.push(finite);
            longest = longest.max(stats.last_length);
            if s == 0
                && let Some(c) = &mut capture
            {
                let albedo = hit.map_or(Rgb::ZERO, |h| {
                    let surf = geometry.surface(&ray, &h);
                    let sp = ShadingPoint {
                        uv: mitsuba_uv(&surf),
                    };
                    scene.bsdf(h.object).albedo(&sp)
                });
                c.albedo.push(albedo.as_vec3().to_array());
            }
        }
        if let Some(c) = &mut capture {
            let inv = 1.0 / spp.max(1) as f64;
            c.bounces
                .push(bounces.map(|b| (b * inv).as_vec3().to_array()));
            c.reflection_depth.push(longest.min(255) as u8);
        }
    }
    tile.capture = capture;
    tile.counters.shadow_rays += stats.shadow_rays;
    tile.counters.reflection_rays += stats.bounce_rays;
    tile.counters.light_samples += stats.light_samples;
    tile.buffers.put(out);
}

/// Work counted per tile.
#[derive(Default)]
struct PathStats {
    shadow_rays: u64,
    bounce_rays: u64,
    light_samples: u64,
    /// Surface interactions of the last path traced.
    last_length: u32,
}

/// The power heuristic's weight of a strategy of density `a` against one of density `b`.
#[inline]
fn mis(a: f64, b: f64) -> f64 {
    let (a2, b2) = (a * a, b * b);
    if a2 + b2 > 0.0 && (a2 + b2).is_finite() {
        a2 / (a2 + b2)
    } else if a.is_infinite() {
        1.0
    } else {
        0.0
    }
}

/// Texture coordinates in Mitsuba's convention for the shape's parameterisation.
fn mitsuba_uv(s: &SurfaceHit) -> DVec2 {
    match s.uv_kind {
        // A sphere's (phi / 2 pi, theta / pi) about +z, from the outward normal.
        UvKind::Spherical => {
            let n = s.n;
            let mut phi = n.y.atan2(n.x);
            if phi < 0.0 {
                phi += 2.0 * PI;
            }
            DVec2::new(phi / (2.0 * PI), n.z.clamp(-1.0, 1.0).acos() / PI)
        }
        _ => s.uv,
    }
}

/// Where the previous bounce left from, for the MIS weight of an emitter the bounce hits.
#[derive(Clone, Copy)]
struct Bounce {
    p: DVec3,
    pdf: f64,
    delta: bool,
}

fn trace(
    scene: &PbrScene,
    geometry: &SceneGeometry,
    mut ray: Ray,
    mut hit: Option<SceneHit>,
    sampler: &mut Sampler,
    stats: &mut PathStats,
    mut bounces: Option<&mut [Rgb; BOUNCE_IMAGES]>,
) -> Rgb {
    let settings = scene.settings;
    let max_depth = if settings.max_depth < 0 {
        u32::MAX
    } else {
        settings.max_depth as u32
    };
    let emitter_count = scene.emitters.len();
    let select_pdf = if emitter_count > 0 {
        1.0 / emitter_count as f64
    } else {
        0.0
    };
    let mut throughput = Rgb::ONE;
    let mut result = Rgb::ZERO;
    let mut eta = 1.0f64;
    let mut depth = 0u32;
    let mut prev: Option<Bounce> = None;
    // The MIS weight of emission that BSDF sampling found (density `pdf_emitter` had the
    // emitter been sampled instead).
    let weight_of = |prev: Option<Bounce>, pdf_emitter: f64| match prev {
        None => 1.0,
        Some(b) if b.delta => 1.0,
        Some(b) => mis(b.pdf, pdf_emitter * select_pdf),
    };
    loop {
        let show = depth > 0 || !settings.hide_emitters;
        let len = ray.dir.length();
        let dir = ray.dir / len;
        let Some(h) = hit else {
            if let (Some(env), true) = (scene.environment, show) {
                let env = &*scene.emitters[env as usize];
                let e = EmitterHit::escaped(dir);
                let le = env.eval(&e);
                if le != Rgb::ZERO {
                    let pdf = prev.map_or(0.0, |b| env.pdf(&Reference { p: b.p }, &e));
                    let c = throughput * le * weight_of(prev, pdf);
                    result += c;
                    add_bounce(&mut bounces, depth, c);
                }
            }
            break;
        };
        let surf = geometry.surface(&ray, &h);
        let uv = mitsuba_uv(&surf);
        if let (Some(em), true) = (scene.emitter(h.object), show) {
            let e = EmitterHit {
                wi: dir,
                dist: h.hit.t * len,
                p: surf.p,
                n: surf.n,
                shading_n: surf.shading_n,
                uv,
            };
            let le = em.eval(&e);
            if le != Rgb::ZERO {
                let pdf = prev.map_or(0.0, |b| em.pdf(&Reference { p: b.p }, &e));
                let c = throughput * le * weight_of(prev, pdf);
                result += c;
                add_bounce(&mut bounces, depth, c);
            }
        }
        if depth.saturating_add(1) >= max_depth {
            break;
        }
        let bsdf = scene.bsdf(h.object);
        let frame = Frame::from_normal(surf.shading_n);
        let wi = frame.to_local(-dir);
        let sp = ShadingPoint { uv };
        let flags = bsdf.flags();

        // Emitter sampling.
        if flags.smooth && emitter_count > 0 {
            let [us, ux, uy] = sampler.next_3d();
            let index = ((us * emitter_count as f64) as usize).min(emitter_count - 1);
            let em = &*scene.emitters[index];
            stats.light_samples += 1;
            if let Some(es) = em.sample(&Reference { p: surf.p }, DVec2::new(ux, uy)) {
                let wo = frame.to_local(es.wi);
                let f = bsdf.eval(&sp, wi, wo);
                if f != Rgb::ZERO {
                    stats.shadow_rays += 1;
                    let origin = offset_ray_origin(surf.p, surf.p_error, surf.n, es.wi);
                    let visible = if es.dist.is_finite() {
                        let target = offset_ray_origin(es.p, es.p_error, es.n, -es.wi);
                        !geometry.occluded(&Ray::new(origin, target - origin), 1.0)
                    } else {
                        !geometry.occluded(&Ray::new(origin, es.wi), f64::INFINITY)
                    };
                    if visible {
                        let w = if es.delta {
                            1.0
                        } else {
                            mis(es.pdf * select_pdf, bsdf.pdf(&sp, wi, wo))
                        };
                        let c = throughput * f * es.weight * (w / select_pdf);
                        result += c;
                        add_bounce(&mut bounces, depth + 1, c);
                    }
                }
            }
        }

        // BSDF sampling.
        let [u1, ux, uy] = sampler.next_3d();
        let Some(bs) = bsdf.sample(&sp, wi, u1, DVec2::new(ux, uy)) else {
            break;
        };
        throughput *= bs.weight;
        eta *= bs.eta;
        let wo = frame.to_world(bs.wo);
        let origin = offset_ray_origin(surf.p, surf.p_error, surf.n, wo);
        ray = Ray::new(origin, wo);
        prev = Some(Bounce {
            p: surf.p,
            pdf: bs.pdf,
            delta: bs.delta,
        });
        depth += 1;

        let t_max = throughput.max_element();
        if !(t_max > 0.0) {
            break;
        }
        if depth >= settings.rr_depth {
            let q = (t_max * eta * eta).min(0.95);
            let [u, _] = sampler.next_2d();
            if u >= q {
                break;
            }
            throughput /= q;
        }
        stats.bounce_rays += 1;
        hit = geometry.closest(&ray, f64::INFINITY);
    }
    stats.last_length = depth;
    result
}

/// Adds a contribution of a path with `depth` bounces to the per-bounce images.
#[inline]
fn add_bounce(bounces: &mut Option<&mut [Rgb; BOUNCE_IMAGES]>, depth: u32, c: Rgb) {
    if let Some(b) = bounces {
        b[(depth as usize).min(BOUNCE_IMAGES - 1)] += c;
    }
}
