//! What runs for which scene, and why.

use crate::common::*;

#[test]
fn scene_without_planes_skips_plane_stage_with_reason() {
    let e = engine_with(&scene("spheres-only.ron"));
    let plan = e.plan();
    let planes = plan.entry("gather-planes").expect("stage registered");
    assert!(!planes.run);
    assert_eq!(planes.reason, "no entity has a Plane component");
    assert!(plan.runs("gather-spheres"));
    // 1 sample per pixel: no reduction; no textures: no texture stages.
    assert!(!plan.runs("reduce-supersamples"));
    assert!(!plan.runs("gather-checker") && !plan.runs("gather-solid"));
}

#[test]
fn plan_command_prints_skips() {
    let s = scene("spheres-only.ron");
    let o = raystage(&["plan", s.to_str().unwrap()]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("gather-planes"))
        .expect("listed");
    assert!(
        line.contains("skip") && line.contains("no entity has a Plane component"),
        "{line}"
    );
    let o = raystage(&["plan", s.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let entries = v["entries"].as_array().unwrap();
    let planes = entries
        .iter()
        .find(|e| e["stage"] == "gather-planes")
        .unwrap();
    assert_eq!(planes["run"], false);
}

#[test]
fn run_until_cast_stops_before_shading() {
    let mut e = engine_with(&scene("spheres.ron"));
    e.settings_mut().output = None;
    let report = e.run_until("cast").expect("runs");
    assert_eq!(report.stopped_after, Some("cast"));
    assert!(report.stage_times.iter().any(|t| t.stage == "cast"));
    assert!(!report.stage_times.iter().any(|t| t.stage == "shade"));
    assert!(
        e.resources().get::<raystage_engine::Film>().is_none(),
        "no film before shading"
    );
    assert!(report.counters.camera_rays > 0 && report.counters.shadow_rays == 0);
    // A skipped stage cannot be a stopping point.
    let mut e = engine_with(&scene("spheres-only.ron"));
    assert!(e.run_until("gather-planes").is_err());
    assert!(e.run_until("no-such-stage").is_err());
}
