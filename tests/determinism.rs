//! The same scene and seed give the same bytes whatever the thread count.

use crate::common::*;

#[test]
fn one_and_two_threads_write_identical_files() {
    let dir = scratch("determinism");
    let scene = scene("test/random-soft.ron");
    let scene = scene.to_str().unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2", "3"] {
        let out = dir.join(format!("t{threads}.ppm"));
        let o = raystage(&[
            "render",
            scene,
            "-o",
            out.to_str().unwrap(),
            "--threads",
            threads,
            "-q",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        outputs.push(std::fs::read(&out).unwrap());
    }
    assert!(outputs[0].len() > 80 * 60 * 3);
    assert!(outputs[0] == outputs[1], "1 vs 2 threads differ");
    assert!(outputs[0] == outputs[2], "1 vs 3 threads differ");
}

#[test]
fn a_different_seed_gives_a_different_image() {
    let dir = scratch("determinism-seed");
    let scene = scene("test/random-soft.ron");
    let scene = scene.to_str().unwrap();
    let a = dir.join("a.ppm");
    let b = dir.join("b.ppm");
    assert!(
        raystage(&["render", scene, "-o", a.to_str().unwrap(), "-q"])
            .status
            .success()
    );
    assert!(
        raystage(&[
            "render",
            scene,
            "-o",
            b.to_str().unwrap(),
            "-q",
            "--seed",
            "12"
        ])
        .status
        .success()
    );
    assert_ne!(std::fs::read(a).unwrap(), std::fs::read(b).unwrap());
}

#[test]
fn the_streamed_quantisation_equals_the_film_quantised_whole() {
    // The quantize stage runs streamed (bands dithered in order while the tiles render);
    // whatever the threads' interleaving, its image is the whole film's.
    let path = scene("test/random-soft.ron");
    let mut images = Vec::new();
    for threads in [1, 2, 3, 5] {
        let mut e = engine_with(&path);
        e.settings_mut().output = None;
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let report = pool.install(|| e.run()).expect("render");
        assert!(
            report.stage_times.iter().any(|t| t.stage == "quantize"),
            "quantize reports its time"
        );
        let film = e.resources().get::<raystage_engine::Film>().expect("film");
        let q = e
            .resources()
            .get::<raystage_engine::output::Quantized>()
            .expect("quantized");
        let whole = raystage_engine::output::quantize_dither(film, q.levels);
        assert!(film.height > 8, "more than one band");
        assert_eq!(q.data, whole.data, "{threads} threads");
        images.push(q.data.clone());
    }
    assert!(images.windows(2).all(|p| p[0] == p[1]));
}
