//! The command table: every `.nic` command with its arguments, scope and help text.
//! Parsing, argument-count messages and "did you mean" suggestions are all driven from
//! [`COMMANDS`], so a command is added in exactly one place.

use crate::scene::ObjectKind;

/// Identifies a command for the parser's dispatch.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Cmd {
    Resolution,
    FileName,
    Output,
    CameraOrigin,
    CameraFocus,
    CameraZoom,
    Supersample,
    SampleMethod,
    Recursion,
    Ambient,
    SoftShadows,
    Occlusion,
    OcclusionSamples,
    OcclusionRadius,
    OcclusionMethod,
    ShadowSample,
    Obj,
    Object,
    Origin,
    Normal,
    Radius,
    Vert,
    VertN(usize),
    ImageVert(usize),
    Texture,
    TextureScale,
    Color,
    Color2,
    Color3,
    Reflection,
    Intensity,
    Image,
    Opacity,
    Refraction,
}

/// What a command's arguments are.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Args {
    /// Exactly this many real numbers.
    Reals(usize),
    /// Between `min` and `max` non-negative whole numbers.
    Ints { min: usize, max: usize },
    /// One keyword out of a list.
    Word(&'static [&'static str]),
    /// One file name.
    Path,
}

impl Args {
    /// The most arguments the command uses; later tokens are ignored with a warning.
    pub(crate) fn max(self) -> usize {
        match self {
            Args::Reals(n) => n,
            Args::Ints { max, .. } => max,
            Args::Word(_) | Args::Path => 1,
        }
    }

    /// The fewest arguments the command accepts.
    pub(crate) fn min(self) -> usize {
        match self {
            Args::Reals(n) => n,
            Args::Ints { min, .. } => min,
            Args::Word(_) | Args::Path => 1,
        }
    }

    /// "3 numbers" / "a whole number" / "one of ..." for messages.
    pub(crate) fn describe(self) -> String {
        match self {
            Args::Reals(1) => "1 number".into(),
            Args::Reals(n) => format!("{n} numbers"),
            Args::Ints { min: 1, max: 1 } => "a whole number".into(),
            Args::Ints { min, max } if min == max => format!("{min} whole numbers"),
            Args::Ints { min, max } => format!("{min} or {max} whole numbers"),
            Args::Word(w) => format!("one of `{}`", w.join("`, `")),
            Args::Path => "a file name".into(),
        }
    }
}

/// Where a command may appear.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scope {
    /// Anywhere; does not end the current object.
    Global,
    /// After an `object:` line; has an effect on these kinds only (others: warning).
    Object(&'static [ObjectKind]),
}

/// One row of the table.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CommandSpec {
    /// Name including the colon, as written in files.
    pub name: &'static str,
    pub cmd: Cmd,
    pub args: Args,
    /// Argument names for messages, e.g. "x y z".
    pub form: &'static str,
    pub scope: Scope,
    /// One-line meaning, used in help text.
    pub help: &'static str,
}

use ObjectKind::{Light, Plane, Poly, Sphere, Triangle};
const ALL: &[ObjectKind] = &[Plane, Sphere, Triangle, Poly, Light];
const SURFACES: &[ObjectKind] = &[Plane, Sphere, Triangle, Poly];
const METHODS: &[&str] = &["uniform", "random"];

impl CommandSpec {
    /// The help line of an error about this command's arguments, e.g.
    /// "usage: `camera-zoom: s` (zoom factor, > 0)".
    pub(crate) fn usage(&self) -> String {
        format!("usage: `{} {}` ({})", self.name, self.form, self.help)
    }
}

const fn row(
    name: &'static str,
    cmd: Cmd,
    args: Args,
    form: &'static str,
    scope: Scope,
    help: &'static str,
) -> CommandSpec {
    CommandSpec {
        name,
        cmd,
        args,
        form,
        scope,
        help,
    }
}

const G: Scope = Scope::Global;

/// Every command of the format (both dialects).
#[rustfmt::skip]
pub(crate) const COMMANDS: &[CommandSpec] = &[
    row("resolution:", Cmd::Resolution, Args::Ints { min: 3, max: 4 }, "W H D [DIV]", G, "image size, output levels and (2020) divisor"),
    row("file-name:", Cmd::FileName, Args::Path, "FILE", G, "output image file"),
    row("output:", Cmd::Output, Args::Path, "FILE", G, "log file for primitive count and render time"),
    row("camera-origin:", Cmd::CameraOrigin, Args::Reals(3), "x y z", G, "eye position"),
    row("camera-focus:", Cmd::CameraFocus, Args::Reals(3), "x y z", G, "view direction (not a look-at point)"),
    row("camera-zoom:", Cmd::CameraZoom, Args::Reals(1), "s", G, "zoom factor, > 0"),
    row("supersample:", Cmd::Supersample, Args::Ints { min: 1, max: 1 }, "N", G, "N x N samples per pixel"),
    row("sample-method:", Cmd::SampleMethod, Args::Word(METHODS), "uniform|random", G, "pixel sample pattern"),
    row("recursion:", Cmd::Recursion, Args::Ints { min: 1, max: 1 }, "n", G, "maximum reflection depth"),
    row("ambient:", Cmd::Ambient, Args::Reals(3), "r g b", G, "ambient light"),
    row("soft-shadows:", Cmd::SoftShadows, Args::Ints { min: 1, max: 1 }, "0|1", G, "area-light sampling"),
    row("occlusion:", Cmd::Occlusion, Args::Ints { min: 1, max: 1 }, "0|1", G, "ambient occlusion"),
    row("occlusion-samples:", Cmd::OcclusionSamples, Args::Ints { min: 1, max: 1 }, "n", G, "ambient occlusion rays (2020)"),
    row("occlusion-radius:", Cmd::OcclusionRadius, Args::Reals(1), "r", G, "ambient occlusion radius (2020)"),
    row("occlusion-method:", Cmd::OcclusionMethod, Args::Word(METHODS), "uniform|random", G, "ambient occlusion pattern (2020)"),
    row("shadow-sample:", Cmd::ShadowSample, Args::Reals(1), "f", G, "unused by the original"),
    row("obj:", Cmd::Obj, Args::Path, "FILE", G, "import a Wavefront OBJ mesh"),
    row("object:", Cmd::Object, Args::Word(&["plane", "sphere", "triangle", "poly", "light"]), "TYPE", G, "start a new object"),
    row("origin:", Cmd::Origin, Args::Reals(3), "x y z", Scope::Object(&[Plane, Sphere, Light]), "point on the plane / centre / light position"),
    row("normal:", Cmd::Normal, Args::Reals(3), "x y z", Scope::Object(&[Plane]), "plane normal"),
    row("radius:", Cmd::Radius, Args::Reals(1), "r", Scope::Object(&[Sphere, Light]), "sphere radius / light cube half-size"),
    row("vert:", Cmd::Vert, Args::Reals(3), "x y z", Scope::Object(&[Triangle, Poly]), "add a vertex"),
    row("vert1:", Cmd::VertN(0), Args::Reals(3), "x y z", Scope::Object(&[Triangle]), "set triangle vertex 1"),
    row("vert2:", Cmd::VertN(1), Args::Reals(3), "x y z", Scope::Object(&[Triangle]), "set triangle vertex 2"),
    row("vert3:", Cmd::VertN(2), Args::Reals(3), "x y z", Scope::Object(&[Triangle]), "set triangle vertex 3"),
    row("image-vert1:", Cmd::ImageVert(0), Args::Reals(2), "u v", Scope::Object(&[Triangle]), "texture coordinates of vertex 1"),
    row("image-vert2:", Cmd::ImageVert(1), Args::Reals(2), "u v", Scope::Object(&[Triangle]), "texture coordinates of vertex 2"),
    row("image-vert3:", Cmd::ImageVert(2), Args::Reals(2), "u v", Scope::Object(&[Triangle]), "texture coordinates of vertex 3"),
    row("texture:", Cmd::Texture, Args::Word(&["checker", "image", "bump"]), "checker|image", Scope::Object(SURFACES), "surface pattern"),
    row("texture-scale:", Cmd::TextureScale, Args::Reals(1), "s", Scope::Object(SURFACES), "checker cell size, > 0"),
    row("color:", Cmd::Color, Args::Reals(3), "r g b", Scope::Object(ALL), "surface or light colour"),
    row("color2:", Cmd::Color2, Args::Reals(3), "r g b", Scope::Object(SURFACES), "second checker colour"),
    row("color3:", Cmd::Color3, Args::Reals(3), "r g b", Scope::Object(ALL), "unused by the original"),
    row("reflection:", Cmd::Reflection, Args::Reals(1), "w", Scope::Object(SURFACES), "mirror weight"),
    row("intensity:", Cmd::Intensity, Args::Reals(1), "i", Scope::Object(ALL), "light multiplier; 1 on a surface = unlit"),
    row("image:", Cmd::Image, Args::Path, "FILE", Scope::Object(SURFACES), "texture image"),
    row("opacity:", Cmd::Opacity, Args::Reals(1), "a", Scope::Object(SURFACES), "transmitted fraction in [0, 1]"),
    row("refraction:", Cmd::Refraction, Args::Reals(1), "n", Scope::Object(SURFACES), "index of refraction, > 0"),
];

/// The command named exactly `name` (colon included).
pub(crate) fn lookup(name: &str) -> Option<&'static CommandSpec> {
    COMMANDS.iter().find(|c| c.name == name)
}

/// The candidate nearest to `word` by edit distance, if close enough to be a likely typo.
pub(crate) fn nearest<'c>(
    word: &str,
    candidates: impl IntoIterator<Item = &'c str>,
) -> Option<&'c str> {
    // Long garbage is never a typo, and edit distance is quadratic: bail out early.
    if word.len() > 64 {
        return None;
    }
    let lower = word.to_ascii_lowercase();
    let limit = (word.chars().count() / 3).max(1);
    candidates
        .into_iter()
        .map(|c| (edit_distance(&lower, c), c))
        .filter(|&(d, _)| d <= limit)
        .min_by_key(|&(d, _)| d)
        .map(|(_, c)| c)
}

/// The nearest command name to `word`.
pub(crate) fn suggest_command(word: &str) -> Option<&'static str> {
    nearest(word, COMMANDS.iter().map(|c| c.name))
}

/// Levenshtein distance over chars.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let cost = usize::from(ca != cb);
            cur[j + 1] = (prev[j] + cost).min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_end_in_colon() {
        for (i, c) in COMMANDS.iter().enumerate() {
            assert!(c.name.ends_with(':'));
            assert!(
                COMMANDS[i + 1..].iter().all(|d| d.name != c.name),
                "{}",
                c.name
            );
        }
    }

    #[test]
    fn suggestions() {
        assert_eq!(suggest_command("camera-zom:"), Some("camera-zoom:"));
        assert_eq!(suggest_command("Resolution:"), Some("resolution:"));
        assert_eq!(suggest_command("colour:"), Some("color:"));
        assert_eq!(suggest_command("banana:"), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }
}
