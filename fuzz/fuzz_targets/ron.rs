//! The RON scene loader with every default component registered, on arbitrary text; scenes
//! that load are also linked (the world stages up to `link` run: gather, validate, build the
//! geometry), without rendering. Rejections are fine; panics, hangs and OOMs are bugs.

use std::cell::RefCell;
use std::path::Path;

thread_local! {
    static ENGINE: RefCell<raystage_engine::Engine> = RefCell::new(raystage_plugins::default_engine());
}

fn main() {
    let path = Path::new("/nonexistent-raystage-fuzz-dir/fuzz.ron");
    afl::fuzz!(|data: &[u8]| {
        let Ok(text) = std::str::from_utf8(data) else {
            return;
        };
        ENGINE.with_borrow_mut(|engine| {
            let Ok(scene) = raystage_engine::scene_file::load(text, path, engine.registry()) else {
                return;
            };
            engine.set_scene(scene.world, scene.settings, Some(path));
            let _ = engine.run_until("link");
        });
    });
}
