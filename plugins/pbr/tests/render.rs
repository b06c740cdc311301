//! The BSDFs in the `path` integrator: registered under their scene-file names, finite
//! images at extreme parameters, and the lossless ones invisible in a white furnace.

use std::path::Path;

use raystage_core::Rgb;
use raystage_engine::stages::CorePlugin;
use raystage_engine::{Engine, EngineBuilder, Film};
use raystage_pbr::PbrPlugin;
use raystage_shapes::{BuiltinMeshPlugin, SpherePlugin};

fn render(entities: &str, size: u32, spp: u32) -> (Engine, Vec<Rgb>) {
    let text = format!(
        "Scene(version: 2,
          settings: (width: {size}, height: {size}, sample_method: Random, samples: {spp},
                     integrator: \"path\"),
          entities: [
            {{ \"PathIntegrator\": (max_depth: -1) }},
            {{ \"Camera\": (look_at: (origin: (0, 0, 6), target: (0, 0, 0), up: (0, 1, 0)),
                          fov: 30) }},
            {{ \"ConstantEmitter\": (radiance: (1, 1, 1)) }},
            {entities}
          ])"
    );
    let mut e = EngineBuilder::new()
        .add_plugin(CorePlugin)
        .add_plugin(SpherePlugin)
        .add_plugin(BuiltinMeshPlugin)
        .add_plugin(PbrPlugin)
        .build();
    e.load_scene_str(&text, Path::new("test.ron"))
        .unwrap_or_else(|err| panic!("{err}"));
    let report = e.run().unwrap_or_else(|err| panic!("{err}"));
    assert_eq!(report.counters.nonfinite_dropped, 0, "non-finite samples");
    let film = e.resources().get::<Film>().expect("film");
    let pixels = (0..size)
        .flat_map(|y| (0..size).map(move |x| (x, y)))
        .map(|(x, y)| film.get(x, y))
        .collect();
    (e, pixels)
}

#[test]
fn every_bsdf_renders_finite_at_extreme_parameters() {
    let (_, px) = render(
        r#"{ "Sphere": (center: (-1.1, 0.6, 0), radius: 0.5), "Conductor": (material: "Au") },
           { "Sphere": (center: (0, 0.6, 0), radius: 0.5),
             "RoughConductor": (alpha: 0.0001, eta: (10000, 1.0001, 0), k: (0, 0, 10000)) },
           { "Sphere": (center: (1.1, 0.6, 0), radius: 0.5), "RoughConductor": (alpha: 1, material: "Cu"),
             "TwoSided": () },
           { "Sphere": (center: (-1.1, -0.6, 0), radius: 0.5), "Dielectric": (int_ior: 1.0001) },
           { "Sphere": (center: (0, -0.6, 0), radius: 0.5), "Dielectric": (int_ior: 10000) },
           { "Rectangle": (to_world: [Scale((0.5, 0.5, 1)), Translate((1.1, -0.6, 0))]),
             "ThinDielectric": (int_ior: 1.7, specular_transmittance: Rgb((0.5, 0.9, 0.9))) }"#,
        24,
        4,
    );
    assert!(px.iter().all(|p| p.is_finite() && p.min_element() >= 0.0));
}

#[test]
fn lossless_interfaces_vanish_in_a_white_furnace() {
    // Every path through a mirror or a thin pane keeps weight 1; through glass, the
    // 1 / eta^2 of entering cancels the eta^2 of leaving, up to Russian roulette's noise.
    let (_, mirror) = render(
        r#"{ "Sphere": (center: (0, 0, 0), radius: 1), "Conductor": () },
           { "Rectangle": (to_world: [Rotate(axis: (0, 1, 0), angle: 30)]), "ThinDielectric": () }"#,
        16,
        4,
    );
    for p in &mirror {
        assert!((*p - Rgb::ONE).abs().max_element() < 1e-9, "{p}");
    }
    // The control: a half-silvered sphere is seen, at half the background.
    let (_, half) = render(
        r#"{ "Sphere": (center: (0, 0, 0), radius: 1),
             "Conductor": (specular_reflectance: Rgb((0.5, 0.5, 0.5))) }"#,
        16,
        1,
    );
    assert!((half[8 * 16 + 8] - Rgb::splat(0.5)).abs().max_element() < 1e-9);
    assert_eq!(half[0], Rgb::ONE);
    let (_, glass) = render(
        r#"{ "Sphere": (center: (0, 0, 0), radius: 1.2), "Dielectric": (int_ior: 1.5) }"#,
        16,
        64,
    );
    let mean = glass.iter().sum::<Rgb>() / glass.len() as f64;
    assert!((mean - Rgb::ONE).abs().max_element() < 0.01, "{mean}");
}
