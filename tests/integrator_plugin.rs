//! A plugin defined here, outside the engine, adds an integrator and a light type of its own
//! and renders with them: the engine needs no edit, and the plan skips the legacy shading.

use raystage_core::{Camera, DVec3, RenderSettings, Rgb, Validate};
use raystage_engine::integrator::RegisterIntegrator;
use raystage_engine::{
    Buffer, CameraRays, EngineBuilder, Film, FrameContext, Phase, Plugin, PrimaryHits,
    RegisterComponents, Render, Resource, SampleRadiance, SceneGeometry, SceneTables, Stage,
    StageContext, StageError, StageExt, Tile, With, integrator_is,
};
use raystage_shapes::Plane;
use serde::{Deserialize, Serialize};

/// A light type the engine has never heard of: a point that lights without shadows.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Glow {
    position: DVec3,
    color: Rgb,
}

impl Validate for Glow {}

/// The glows in file order.
struct Glows(Vec<Glow>);
impl Resource for Glows {}

struct GlowPlugin;

impl Plugin<Render> for GlowPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_integrator("glow", "cosine-weighted glow lights, no shadows");
        b.register_component::<Glow>("Glow");
        b.add_stage(
            Stage::world("extract-glows", Phase::Extract, extract)
                .requires(integrator_is("glow"))
                .needs::<With<Glow>>()
                .needs::<SceneTables>()
                .writes::<Glows>(),
        );
        b.add_stage(
            Stage::tile("shade-glow", Phase::Shade, shade)
                .requires(integrator_is("glow"))
                .needs::<Buffer<CameraRays>>()
                .needs::<Buffer<PrimaryHits>>()
                .needs::<SceneGeometry>()
                .needs::<Glows>()
                .writes::<Buffer<SampleRadiance>>(),
        );
    }
}

fn extract(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let tables = cx.resources.need::<SceneTables>();
    let glows = tables
        .entities_with::<Glow>(cx.world)
        .into_iter()
        .map(|(_, g)| g)
        .collect();
    cx.resources.insert(Glows(glows));
    Ok(())
}

fn shade(frame: &FrameContext<'_>, tile: &mut Tile) {
    let geometry = frame.resources.need::<SceneGeometry>();
    let glows = &frame.resources.need::<Glows>().0;
    let mut out = tile.buffers.take::<SampleRadiance>();
    for k in 0..tile.sample_count() {
        let mut c = Rgb::ZERO;
        if let Some(hit) = tile.hit(k) {
            let s = geometry.surface(&tile.ray(k), &hit);
            for g in glows {
                c += g.color * s.n.dot((g.position - s.p).normalize()).max(0.0);
            }
        }
        out.samples.push(c);
        out.valid.push(true);
    }
    tile.buffers.put(out);
}

fn engine(integrator: &str) -> raystage_engine::Engine {
    let mut e = EngineBuilder::new()
        .add_plugin(raystage_plugins::DefaultPlugins)
        .add_plugin(GlowPlugin)
        .build();
    let mut world = hecs::World::new();
    world.spawn((Camera::legacy(
        DVec3::new(0.0, 0.0, 5.0),
        DVec3::new(0.0, 1e-9, -1.0),
        0.5,
    ),));
    world.spawn((Glow {
        position: DVec3::new(1.5, -0.7, 2.0),
        color: DVec3::new(1.0, 0.5, 0.25),
    },));
    world.spawn((Plane {
        point: DVec3::ZERO,
        normal: DVec3::Z,
    },));
    let settings = RenderSettings {
        width: 12,
        height: 9,
        integrator: Some(integrator.to_string()),
        ..RenderSettings::default()
    };
    e.set_scene(world, settings, None);
    e
}

#[test]
fn a_plugin_integrator_and_light_type_render_and_the_legacy_stages_are_skipped() {
    let mut e = engine("glow");
    let plan = e.plan();
    for legacy in ["extract-lights", "materials", "shade"] {
        let entry = plan
            .entry(legacy)
            .expect("the legacy stages are registered");
        assert!(!entry.run, "{legacy} runs under the glow integrator");
        assert_eq!(entry.reason, "integrator is glow, not legacy");
    }
    assert!(plan.runs("extract-glows") && plan.runs("shade-glow"));
    assert!(!plan.runs("shade-normals"));
    e.run().unwrap();
    let basis = e
        .world()
        .query::<&Camera>()
        .iter()
        .next()
        .unwrap()
        .1
        .try_basis(12, 9);
    let basis = basis.unwrap();
    let film = e
        .resources()
        .get::<Film>()
        .expect("the glow's samples make the film");
    let glow = DVec3::new(1.5, -0.7, 2.0);
    for y in 0..9 {
        for x in 0..12 {
            // One grid sample per pixel, at the pixel's corner: exactly the cosine there.
            let r = basis.ray(f64::from(x), f64::from(y));
            let p = r.origin + r.dir * (-r.origin.z / r.dir.z);
            let want = DVec3::new(1.0, 0.5, 0.25) * (glow - p).normalize().z;
            let got = film.get(x, y);
            assert!(
                (got - want).abs().max_element() < 1e-9,
                "({x}, {y}): {got} vs {want}"
            );
        }
    }
}

#[test]
fn the_normals_integrator_shows_the_floor_normal_and_an_unknown_one_is_an_error() {
    let mut e = engine("normals");
    let plan = e.plan();
    assert!(plan.runs("shade-normals") && !plan.runs("shade") && !plan.runs("shade-glow"));
    e.run().unwrap();
    let film = e.resources().get::<Film>().unwrap();
    assert_eq!(film.get(5, 4), DVec3::new(0.5, 0.5, 1.0));
    let mut bad = engine("glwo");
    let err = bad.run().unwrap_err().to_string();
    assert!(
        err.contains("integrator `glwo` is not registered")
            && err.contains("glow, legacy, normals"),
        "{err}"
    );
}

#[test]
fn two_plugins_registering_one_name_is_an_error_naming_both() {
    struct Other;
    impl Plugin<Render> for Other {
        fn build(&self, b: &mut EngineBuilder) {
            b.register_component::<Glow>("Sphere");
        }
    }
    let err = EngineBuilder::new()
        .add_plugin(raystage_plugins::DefaultPlugins)
        .add_plugin(Other)
        .try_build()
        .err()
        .expect("a duplicate name is refused");
    assert_eq!(
        err.to_string(),
        "component `Sphere` is registered by both `SpherePlugin` and `Other`: rename one of \
         them (names are global to the engine)"
    );
}
