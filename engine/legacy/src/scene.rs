//! The typed, validated AST of a `.nic` scene. Plain data: the renderer maps it to engine
//! components, the converter to RON. Values are as written in the file (not normalised).

use std::path::{Path, PathBuf};

use crate::diagnostic::{Diagnostic, Location};
use crate::obj::ObjMesh;

/// Where a scene's text came from: its name for diagnostics, and the directory that relative
/// `image:` and `obj:` paths are resolved against (before the working directory).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SourceInfo {
    /// The file name shown in diagnostics and used for the default output name.
    pub name: PathBuf,
    /// Directory for relative paths.
    pub base_dir: PathBuf,
}

impl SourceInfo {
    /// Source info for a scene file on disk: paths resolve against its parent directory.
    #[must_use]
    pub fn for_file(path: &Path) -> Self {
        let base_dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        SourceInfo {
            name: path.to_path_buf(),
            base_dir,
        }
    }

    /// Source info for in-memory text: `name` for diagnostics, paths resolve against `base_dir`.
    #[must_use]
    pub fn new(name: impl Into<PathBuf>, base_dir: impl Into<PathBuf>) -> Self {
        SourceInfo {
            name: name.into(),
            base_dir: base_dir.into(),
        }
    }
}

/// Which variant of the format a file uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Dialect {
    /// The 2016 course version.
    #[default]
    Nic2016,
    /// The 2020 version: 4-value `resolution:` and the `occlusion-samples:`,
    /// `occlusion-radius:`, `occlusion-method:` commands. Detected from their use.
    Nic2020,
}

/// `resolution: W H D [DIV]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Resolution {
    /// Width in pixels before division, >= 1.
    pub width: u32,
    /// Height in pixels before division, >= 1.
    pub height: u32,
    /// Number of output levels D in 2..=256 (PPM maxval D-1; 256 = 8 bit).
    pub levels: u32,
    /// 2020 dialect divisor, default 1; validated so both effective sizes are >= 1.
    pub div: u32,
}

impl Resolution {
    /// Rendered width, `width / div` (integer division).
    #[must_use]
    pub fn effective_width(&self) -> u32 {
        self.width / self.div.max(1)
    }

    /// Rendered height, `height / div` (integer division).
    #[must_use]
    pub fn effective_height(&self) -> u32 {
        self.height / self.div.max(1)
    }
}

/// Pixel (or occlusion) sampling pattern.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum SampleMethod {
    /// Regular N x N grid starting at the pixel's top-left corner.
    #[default]
    Uniform,
    /// N*N uniform random positions.
    Random,
}

/// The camera. `focus` is a view **direction**, not a look-at point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LegacyCamera {
    /// Eye position, default 0 0 0.
    pub origin: [f64; 3],
    /// View direction as written (not normalised); never zero nor parallel to +-z.
    pub focus: [f64; 3],
    /// Zoom, default 1, > 0: the image plane at distance 1 is 1/zoom wide.
    pub zoom: f64,
}

/// Object types of `object: TYPE`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ObjectKind {
    /// Infinite plane through `origin` with `normal`.
    Plane,
    /// Sphere at `origin` with `radius` > 0.
    Sphere,
    /// Triangle with exactly 3 `verts`.
    Triangle,
    /// Planar polygon with 3 or more `verts` in file order (ours, from the report).
    Poly,
    /// Light at `origin`; `radius` is the half-size of the soft-shadow sampling cube.
    Light,
}

impl ObjectKind {
    /// Every kind, in the order listed in messages.
    pub const ALL: [ObjectKind; 5] = [
        ObjectKind::Plane,
        ObjectKind::Sphere,
        ObjectKind::Triangle,
        ObjectKind::Poly,
        ObjectKind::Light,
    ];

    /// The keyword used in `object:` lines.
    #[must_use]
    pub fn keyword(self) -> &'static str {
        match self {
            ObjectKind::Plane => "plane",
            ObjectKind::Sphere => "sphere",
            ObjectKind::Triangle => "triangle",
            ObjectKind::Poly => "poly",
            ObjectKind::Light => "light",
        }
    }

    /// The kind for an `object:` keyword.
    #[must_use]
    pub fn from_keyword(word: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.keyword() == word)
    }
}

/// Surface pattern of `texture:`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum TextureKind {
    /// Checkerboard of `color` and `color2` with cell size `texture_scale`.
    Checker,
    /// The image file `image`.
    Image,
}

/// One `object:` block.
#[derive(Debug, Clone, PartialEq)]
pub struct LegacyObject {
    /// The object type.
    pub kind: ObjectKind,
    /// The `object:` line.
    pub location: Location,
    /// `origin:`, default 0 0 0 (plane point, sphere centre, light position).
    pub origin: [f64; 3],
    /// `normal:` as written; for planes required and non-zero, else 0 0 0 unless given.
    pub normal: [f64; 3],
    /// `radius:`, default 0; > 0 for spheres, >= 0 for lights (0 = point light).
    pub radius: f64,
    /// Triangle: exactly 3, in the original's order (three `vert:` lines end up **reversed**,
    /// `vertN:` sets slot N-1). Poly: 3 or more, in file order. Empty for other kinds.
    pub verts: Vec<[f64; 3]>,
    /// `image-vert1..3:` texture coordinates (u, v) of the triangle's vertices, default 0.
    pub image_verts: [[f64; 2]; 3],
    /// `texture:`; `None` when absent (or `bump`, which is accepted with a warning).
    pub texture: Option<TextureKind>,
    /// `texture-scale:`, default 1, > 0.
    pub texture_scale: f64,
    /// `color:`, default 0 0 0 (as the original's zeroed memory); for a light its colour.
    pub color: [f64; 3],
    /// `color2:` (second checker colour), default 0 0 0.
    pub color2: [f64; 3],
    /// `reflection:` mirror weight, default 0.
    pub reflection: f64,
    /// `intensity:` as written. Lights: `None` means 1. Other objects: exactly 1 means
    /// "full-bright" (unlit). See [`LegacyObject::light_intensity`], [`LegacyObject::full_bright`].
    pub intensity: Option<f64>,
    /// `image:` resolved to an existing file (not decoded).
    pub image: Option<PathBuf>,
    /// `opacity:` transmitted fraction in [0, 1], default 0 (ours).
    pub opacity: f64,
    /// `refraction:` index of refraction of the interior, > 0, default 1 (ours).
    pub refraction: f64,
}

impl LegacyObject {
    /// A new object of `kind` with every default.
    #[must_use]
    pub fn new(kind: ObjectKind, location: Location) -> Self {
        LegacyObject {
            kind,
            location,
            origin: [0.0; 3],
            normal: [0.0; 3],
            radius: 0.0,
            verts: Vec::new(),
            image_verts: [[0.0; 2]; 3],
            texture: None,
            texture_scale: 1.0,
            color: [0.0; 3],
            color2: [0.0; 3],
            reflection: 0.0,
            intensity: None,
            image: None,
            opacity: 0.0,
            refraction: 1.0,
        }
    }

    /// A light's multiplier: `intensity:` or the default 1.
    #[must_use]
    pub fn light_intensity(&self) -> f64 {
        self.intensity.unwrap_or(1.0)
    }

    /// True for a non-light whose `intensity:` is exactly 1: drawn unlit, as the original did.
    #[must_use]
    pub fn full_bright(&self) -> bool {
        self.kind != ObjectKind::Light && self.intensity == Some(1.0)
    }
}

/// An `obj:` line: a mesh imported at this point of the file order. Every face is white
/// (colour 1 1 1), reflection 0, no texture, as in the original.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjImport {
    /// The resolved mesh file.
    pub path: PathBuf,
    /// The `obj:` line.
    pub location: Location,
    /// The mesh exactly as in the file: the reader does **not** flip z.
    pub mesh: ObjMesh,
    /// Always true for `obj:` in legacy files: the original negated z of every vertex on load,
    /// and the caller must do the same (see [`ObjImport::world_positions`]) to match it.
    pub negate_z: bool,
}

impl ObjImport {
    /// Vertex positions in scene space, with the z flip applied when `negate_z`.
    #[must_use]
    pub fn world_positions(&self) -> Vec<[f64; 3]> {
        let s = if self.negate_z { -1.0 } else { 1.0 };
        self.mesh
            .positions
            .iter()
            .map(|&[x, y, z]| [x, y, s * z])
            .collect()
    }
}

/// A scene item, in file order (order matters: the first object wins ties).
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// An `object:` block (lights included).
    Object(LegacyObject),
    /// An `obj:` mesh import.
    Mesh(ObjImport),
}

/// A whole `.nic` scene.
#[derive(Debug, Clone, PartialEq)]
pub struct LegacyScene {
    /// The scene file (from [`SourceInfo::name`]).
    pub source: PathBuf,
    /// Detected dialect.
    pub dialect: Dialect,
    /// `resolution:` (required).
    pub resolution: Resolution,
    /// `file-name:` as written; see [`LegacyScene::output_file_name`] for the default.
    pub file_name: Option<String>,
    /// `output:` log file as written; `None` when absent (then no log is written).
    pub output_log: Option<String>,
    /// The camera.
    pub camera: LegacyCamera,
    /// `supersample:` N (N x N samples per pixel), >= 1, default 1.
    pub supersample: u32,
    /// `sample-method:`, default uniform.
    pub sample_method: SampleMethod,
    /// `recursion:` maximum reflection depth, default 0.
    pub recursion: u32,
    /// `ambient:`, default 0 0 0.
    pub ambient: [f64; 3],
    /// `soft-shadows:` as written; see [`LegacyScene::effective_soft_shadows`].
    pub soft_shadows: bool,
    /// `occlusion:` ambient occlusion, default off.
    pub occlusion: bool,
    /// `occlusion-samples:` (2020), default 25, >= 1.
    pub occlusion_samples: u32,
    /// `occlusion-radius:` (2020), default 1, > 0.
    pub occlusion_radius: f64,
    /// `occlusion-method:` (2020), default random.
    pub occlusion_method: SampleMethod,
    /// Objects and meshes in file order.
    pub items: Vec<Item>,
    /// Warnings, in file order (capped; a final warning says how many were dropped).
    pub warnings: Vec<Diagnostic>,
}

impl LegacyScene {
    /// Output image name: `file-name:` or the scene file's stem + `.ppm`.
    #[must_use]
    pub fn output_file_name(&self) -> String {
        match &self.file_name {
            Some(f) => f.clone(),
            None => {
                let stem = self
                    .source
                    .file_stem()
                    .map_or_else(|| "out".into(), |s| s.to_string_lossy());
                format!("{stem}.ppm")
            }
        }
    }

    /// Soft shadows as the original rendered them: on only if requested **and** some light
    /// has a non-zero radius.
    #[must_use]
    pub fn effective_soft_shadows(&self) -> bool {
        self.soft_shadows && self.lights().any(|l| l.radius != 0.0)
    }

    /// All `object:` items (lights included), in file order.
    pub fn objects(&self) -> impl Iterator<Item = &LegacyObject> {
        self.items.iter().filter_map(|i| match i {
            Item::Object(o) => Some(o),
            Item::Mesh(_) => None,
        })
    }

    /// The lights, in file order.
    pub fn lights(&self) -> impl Iterator<Item = &LegacyObject> {
        self.objects().filter(|o| o.kind == ObjectKind::Light)
    }
}
