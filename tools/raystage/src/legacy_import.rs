//! Legacy `.nic` scenes to engine components (legacy-format.md), with the quirks made explicit
//! as comments for the RON converter.

use std::path::Path;

use hecs::{EntityBuilder, World};
use raystage_core::{Camera, DVec2, DVec3, Name, Occlusion, RenderSettings, SampleMethod};
use raystage_legacy::{Item, LegacyObject, LegacyScene, ObjectKind, TextureKind};
use raystage_legacy_shading::{Light, Surface};
use raystage_shapes::{Mesh, Plane, Polygon, Sphere, Triangle};
use raystage_textures::{Checker, Image, Solid};

/// A legacy scene as a world, settings, and notes for the converter.
pub struct Imported {
    /// Entities in file order (the camera first).
    pub world: World,
    /// Settings from the global commands.
    pub settings: RenderSettings,
    /// `(entity index, comment)`: where a legacy quirk became an explicit value.
    pub comments: Vec<(usize, String)>,
    /// Header lines for the converted file.
    pub header: Vec<String>,
}

fn v3(a: [f64; 3]) -> DVec3 {
    DVec3::from_array(a)
}

fn method(m: raystage_legacy::SampleMethod) -> SampleMethod {
    match m {
        raystage_legacy::SampleMethod::Uniform => SampleMethod::Uniform,
        raystage_legacy::SampleMethod::Random => SampleMethod::Random,
    }
}

/// Builds the world. `scene_dir` is where the RON file will live: image paths are written
/// relative to it when they are inside it.
#[must_use]
pub fn import(scene: &LegacyScene, scene_dir: &Path) -> Imported {
    let mut world = World::new();
    let mut comments = Vec::new();
    let mut count = 0usize;
    let mut spawn = |world: &mut World, b: &mut EntityBuilder| {
        world.spawn(b.build());
        count += 1;
        count - 1
    };

    let r = &scene.resolution;
    let settings = RenderSettings {
        width: r.effective_width(),
        height: r.effective_height(),
        levels: r.levels,
        supersample: scene.supersample.max(1),
        sample_method: method(scene.sample_method),
        recursion: scene.recursion,
        ambient: v3(scene.ambient),
        soft_shadows: scene.soft_shadows,
        occlusion: scene.occlusion.then(|| Occlusion {
            samples: scene.occlusion_samples,
            radius: scene.occlusion_radius,
            method: method(scene.occlusion_method),
        }),
        seed: 0,
        output: Some(scene.output_file_name()),
        ..RenderSettings::default()
    };
    let mut header = vec![
        format!(
            "Converted from the legacy scene {} by `raystage convert`.",
            file_name(&scene.source)
        ),
        "Quirks of the original are explicit values here; see docs/legacy-format.md.".to_string(),
    ];
    if r.div != 1 {
        header.push(format!(
            "resolution: {} {} with DIV {}: the image is {}x{}.",
            r.width, r.height, r.div, settings.width, settings.height
        ));
    }
    if scene.soft_shadows && !scene.effective_soft_shadows() {
        header.push(
            "soft-shadows: 1 has no effect: no light has a radius (as in the original).".into(),
        );
    }

    let cam = &scene.camera;
    let i = spawn(
        &mut world,
        EntityBuilder::new().add(Camera::legacy(v3(cam.origin), v3(cam.focus), cam.zoom)),
    );
    comments.push((
        i,
        "camera-focus: is a view direction, not a look-at point.".into(),
    ));

    for item in &scene.items {
        match item {
            Item::Object(o) => {
                if let Some((b, note)) = object(o, scene_dir) {
                    let mut b = b;
                    let i = spawn(&mut world, &mut b);
                    if let Some(n) = note {
                        comments.push((i, n));
                    }
                }
            }
            Item::Mesh(m) => {
                let shown = m.path.strip_prefix(scene_dir).unwrap_or(&m.path);
                let mut b = EntityBuilder::new();
                b.add(Name(file_name(&m.path)))
                    .add(Mesh {
                        path: shown.to_string_lossy().into_owned(),
                        // The original negated z on load: a mirror in z.
                        scale: if m.negate_z {
                            DVec3::new(1.0, 1.0, -1.0)
                        } else {
                            DVec3::ONE
                        },
                        rotate: DVec3::ZERO,
                        translate: DVec3::ZERO,
                        smooth: false,
                        to_world: Default::default(),
                        flip_normals: false,
                        vertex_normals: Default::default(),
                    })
                    .add(Solid { color: DVec3::ONE });
                let i = spawn(&mut world, &mut b);
                comments.push((
                    i,
                    format!(
                        "obj: {} ({} triangles): z negated on load (scale z = -1), flat, white, no reflection, as the original.",
                        file_name(&m.path),
                        m.mesh.triangles.len()
                    ),
                ));
            }
        }
    }
    Imported {
        world,
        settings,
        comments,
        header,
    }
}

fn file_name(p: &Path) -> String {
    p.file_name().map_or_else(
        || p.display().to_string(),
        |f| f.to_string_lossy().into_owned(),
    )
}

fn texture(o: &LegacyObject, b: &mut EntityBuilder, scene_dir: &Path) {
    let color = v3(o.color);
    match (o.texture, &o.image) {
        (Some(TextureKind::Checker), _) => {
            b.add(Checker {
                color,
                color2: v3(o.color2),
                scale: o.texture_scale,
            });
        }
        (Some(TextureKind::Image), Some(path)) => {
            let shown = path.strip_prefix(scene_dir).unwrap_or(path);
            b.add(Image {
                path: shown.to_string_lossy().into_owned(),
                scale: o.texture_scale,
            });
        }
        _ => {
            b.add(Solid { color });
        }
    }
}

fn object(o: &LegacyObject, scene_dir: &Path) -> Option<(EntityBuilder, Option<String>)> {
    let mut b = EntityBuilder::new();
    let mut note = None;
    let surface = Surface {
        reflection: o.reflection,
        // The legacy names: `opacity:` is the transmitted fraction, `refraction:` the index.
        transmission: o.opacity,
        ior: o.refraction,
        unlit: o.full_bright(),
    };
    if surface.unlit {
        note = Some("intensity: 1 on an object means full-bright: drawn unlit.".to_string());
    }
    match o.kind {
        ObjectKind::Light => {
            b.add(Light {
                position: v3(o.origin),
                half_size: o.radius,
                color: v3(o.color),
                intensity: o.light_intensity(),
            });
            if o.radius != 0.0 {
                note = Some(
                    "radius: became half_size: the half edge of the cube soft-shadow samples come from.".into(),
                );
            }
            return Some((b, note));
        }
        ObjectKind::Sphere => {
            b.add(Sphere {
                center: v3(o.origin),
                radius: o.radius,
            });
        }
        ObjectKind::Plane => {
            b.add(Plane {
                point: v3(o.origin),
                normal: v3(o.normal),
            });
        }
        ObjectKind::Triangle => {
            let vertices = [v3(o.verts[0]), v3(o.verts[1]), v3(o.verts[2])];
            let uvs = (o.texture == Some(TextureKind::Image))
                .then(|| o.image_verts.map(DVec2::from_array));
            b.add(Triangle { vertices, uvs });
            note.get_or_insert_with(|| {
                "vert: lines are pushed to the front: vertices are in reverse file order.".into()
            });
        }
        ObjectKind::Poly => {
            b.add(Polygon {
                vertices: o.verts.iter().map(|v| v3(*v)).collect(),
            });
        }
    }
    if surface != Surface::default() {
        b.add(surface);
    }
    texture(o, &mut b, scene_dir);
    Some((b, note))
}
