//! A plugin defined outside the workspace's plugins: a `Stripes` texture, added to an engine
//! built from the library, used by a scene held in a string, rendered to the file named on the
//! command line.
//!
//! ```text
//! cargo run --release -p raystage-examples --bin custom_plugin -- /tmp/stripes.png
//! ```

use std::path::Path;
use std::process::ExitCode;

use raystage_core::validate::{InField, Invalid, check_color, check_positive};
use raystage_core::{Rgb, SurfaceHit, Texture, Validate};
use raystage_engine::tables::TextureBinding;
use raystage_engine::{
    EngineBuilder, Phase, Plugin, SceneTables, Stage, StageContext, StageError, TEXTURE_LOOKUP,
};
use raystage_engine::{RegisterComponents as _, Render, StageExt as _, With};
use serde::{Deserialize, Serialize};

/// Horizontal stripes: `color` and `color2` alternate every `width` units of height (world z).
///
/// ```ron
/// { "Sphere": (center: (0, 0, 1), radius: 1),
///   "Stripes": (color: (0.9, 0.2, 0.1), color2: (1, 1, 1), width: 0.25) }
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Stripes {
    /// Colour of the even stripes.
    color: Rgb,
    /// Colour of the odd stripes.
    color2: Rgb,
    /// Stripe height, > 0.
    width: f64,
}

impl Validate for Stripes {
    fn validate(&self) -> Result<(), Invalid> {
        check_color("stripes color", self.color).in_field("color")?;
        check_color("stripes color2", self.color2).in_field("color2")?;
        check_positive("stripes width", self.width).in_field("width")
    }
}

impl Texture for Stripes {
    fn eval(&self, hit: &SurfaceHit) -> Rgb {
        // floor, not truncation: stripes stay the same width across z = 0. A NaN z gives
        // `NaN as i64 = 0`, an even stripe, not a panic.
        let band = (hit.p.z / self.width).floor() as i64;
        if band.rem_euclid(2) == 0 {
            self.color
        } else {
            self.color2
        }
    }
}

/// Registers `Stripes` and its `gather-stripes` stage.
struct StripesPlugin;

impl Plugin<Render> for StripesPlugin {
    fn build(&self, b: &mut EngineBuilder) {
        b.register_tagged_component::<Stripes>("Stripes", &[TEXTURE_LOOKUP]);
        b.add_stage(
            Stage::world("gather-stripes", Phase::Extract, gather)
                .about("bind Stripes textures to their objects")
                .needs::<With<Stripes>>()
                .needs::<SceneTables>()
                .writes::<SceneTables>(),
        );
    }
}

fn gather(cx: &mut StageContext<'_>) -> Result<(), StageError> {
    let tables = cx.resources.need_mut::<SceneTables>();
    for (entity, stripes) in tables.entities_with::<Stripes>(cx.world) {
        let slot = tables.add_texture(Box::new(stripes));
        tables.texture_of.insert(entity, TextureBinding::Slot(slot));
    }
    Ok(())
}

/// Uses the new component next to built-in ones and the other plugins' `Torus` and `Marble`.
const SCENE: &str = r#"
Scene(
    version: 2,
    settings: (width: 320, height: 240, supersample: 2, recursion: 1, ambient: (0.1, 0.1, 0.1)),
    entities: [
        { "Camera": (origin: (0, -6, 2.5), direction: (0, 1, -0.3), zoom: 0.9) },
        { "Light": (position: (-5, -8, 10), intensity: 0.9) },
        { "Name": "striped ball", "Sphere": (center: (-1.2, 0, 1), radius: 1),
          "Stripes": (color: (0.9, 0.2, 0.1), color2: (1, 1, 1), width: 0.25) },
        { "Name": "striped torus", "Torus": (center: (1.4, 0.5, 0.4), axis: (0, 0, 1), major: 1, minor: 0.4),
          "Stripes": (color: (0.1, 0.3, 0.9), color2: (1, 1, 1), width: 0.1) },
        { "Name": "floor", "Plane": (point: (0, 0, 0), normal: (0, 0, 1)),
          "Marble": (color: (0.3, 0.3, 0.35), color2: (0.9, 0.9, 0.88), scale: 3, turbulence: 4) },
    ],
)
"#;

fn main() -> ExitCode {
    let Some(out) = std::env::args().nth(1) else {
        eprintln!("usage: custom_plugin OUTPUT.png|.ppm|.pfm");
        return ExitCode::FAILURE;
    };
    match run(&out) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn run(out: &str) -> Result<(), Box<dyn std::error::Error>> {
    let mut engine = EngineBuilder::new()
        .add_plugin(raystage_plugins::DefaultPlugins)
        .add_plugin(StripesPlugin)
        .build();
    // Like `raystage stages`: the new plugin's stage is in the list, in its phase.
    for s in engine.stages() {
        println!("{:<10} {:<22} plugin {}", s.phase.name(), s.name, s.plugin);
    }
    // The path only names the scene in error messages and anchors relative file names.
    engine.load_scene_str(SCENE, Path::new("custom_plugin.ron"))?;
    engine.settings_mut().output = Some(out.to_string());
    let plan = engine.plan();
    if !plan.runs("gather-stripes") {
        return Err("the plan skips gather-stripes".into());
    }
    let report = engine.run()?;
    println!(
        "wrote {out}: {}x{}, {} rays in {:.2} s",
        report.width,
        report.height,
        report.counters.total_rays(),
        report.wall_seconds
    );
    Ok(())
}
