//! Object blocks: `object: TYPE`, the property lines that follow it, and the checks made when
//! the block ends.

use super::geometry::{is_planar, polygon_area2};
use super::*;

impl Parser<'_> {
    pub(super) fn object(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        head: Token<'_>,
        a0: Token<'_>,
    ) {
        self.end_object();
        let Some(kind) = self.word(src, spec, a0).and_then(ObjectKind::from_keyword) else {
            self.current = Current::Poisoned;
            return;
        };
        let anchor = src.diag(
            Severity::Error,
            head.start,
            a0.start + a0.text.len() - head.start,
            "",
        );
        self.items.push(Item::Object(LegacyObject::new(
            kind,
            anchor.location.clone(),
        )));
        self.current = Current::Object(Box::new(ObjState {
            index: self.items.len() - 1,
            anchor,
            slots: [None; 3],
            vert_lines: 0,
            normal_set: false,
            radius_set: false,
            texture_anchor: None,
            image_anchor: None,
        }));
    }

    pub(super) fn property(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        kinds: &[ObjectKind],
        head: Token<'_>,
        args: &[Token<'_>],
    ) -> Result<(), LegacyError> {
        let kind = match &self.current {
            Current::None => {
                let d = src
                    .diag(
                        Severity::Error,
                        head.start,
                        head.text.len(),
                        format!("`{}` must follow an `object: TYPE` line", spec.name),
                    )
                    .with_help("start an object first, e.g. `object: sphere`");
                self.push(d);
                return Ok(());
            }
            Current::Poisoned => return Ok(()),
            Current::Object(st) => match &self.items[st.index] {
                Item::Object(o) => o.kind,
                Item::Mesh(_) => return Ok(()),
            },
        };
        if !kinds.contains(&kind) {
            let names: Vec<&str> = kinds.iter().map(|k| k.keyword()).collect();
            let d = src
                .diag(
                    Severity::Warning,
                    head.start,
                    head.text.len(),
                    format!("`{}` has no effect on {}", spec.name, kind.keyword()),
                )
                .with_help(format!("`{}` applies to: {}", spec.name, names.join(", ")));
            self.push(d);
            return Ok(());
        }
        let Some(&a0) = args.first() else {
            return Ok(());
        };
        let whole = span(args);
        // Convert first (needs &mut self), then store.
        let value = match spec.args {
            Args::Reals(_) => {
                let mut v = [0.0; 3];
                let Some(r) = self.reals::<3>(src, spec, args) else {
                    return Ok(());
                };
                v.copy_from_slice(&r[..3]);
                Value::Reals(v)
            }
            Args::Word(_) => match self.word(src, spec, a0) {
                Some(w) => Value::Word(w),
                None => return Ok(()),
            },
            Args::Path => Value::None,
            Args::Ints { .. } => return Ok(()),
        };
        let v = match value {
            Value::Reals(v) => v,
            _ => [0.0; 3],
        };
        let diag = |sev: Severity, msg: String| src.diag(sev, a0.start, a0.text.len(), msg);
        let mut out: Vec<Diagnostic> = Vec::new();
        let Current::Object(st) = &mut self.current else {
            return Ok(());
        };
        let Some(Item::Object(o)) = self.items.get_mut(st.index) else {
            return Ok(());
        };
        match spec.cmd {
            Cmd::Origin => o.origin = v,
            Cmd::Normal => {
                if v == [0.0; 3] {
                    // Counts as given, so the object is not reported again as lacking one.
                    st.normal_set = true;
                    out.push(src.diag(
                        Severity::Error,
                        whole.0,
                        whole.1,
                        "`normal:` is the zero vector; a plane needs a non-zero normal",
                    ));
                } else {
                    o.normal = v;
                    st.normal_set = true;
                }
            }
            Cmd::Radius => {
                let r = v[0];
                st.radius_set = true;
                if r < 0.0 || (r == 0.0 && kind == ObjectKind::Sphere) {
                    let need = if kind == ObjectKind::Sphere {
                        "> 0"
                    } else {
                        ">= 0 (0 = point light)"
                    };
                    out.push(diag(
                        Severity::Error,
                        format!(
                            "`radius:` of a {} must be {need}, found {}",
                            kind.keyword(),
                            quote(a0.text)
                        ),
                    ));
                } else {
                    o.radius = r;
                }
            }
            Cmd::Vert => {
                st.vert_lines += 1;
                if kind == ObjectKind::Poly {
                    o.verts.push(v);
                } else if st.vert_lines > 3 {
                    out.push(
                        src.diag(
                            Severity::Error,
                            head.start,
                            head.text.len(),
                            format!(
                                "a triangle takes 3 `vert:` lines; this is number {}",
                                st.vert_lines
                            ),
                        )
                        .with_help("use `object: poly` for polygons with more vertices"),
                    );
                } else {
                    st.slots = [Some(v), st.slots[0], st.slots[1]];
                }
            }
            Cmd::VertN(i) => st.slots[i] = Some(v),
            Cmd::ImageVert(i) => o.image_verts[i] = [v[0], v[1]],
            Cmd::Texture => {
                o.texture = match value {
                    Value::Word("checker") => Some(TextureKind::Checker),
                    Value::Word("image") => Some(TextureKind::Image),
                    _ => {
                        out.push(diag(
                            Severity::Warning,
                            "`texture: bump` is not supported: treated as no texture".into(),
                        ));
                        None
                    }
                };
                st.texture_anchor = Some(src.diag(
                    Severity::Error,
                    head.start,
                    a0.start + a0.text.len() - head.start,
                    "",
                ));
            }
            Cmd::TextureScale => {
                if v[0] > 0.0 {
                    o.texture_scale = v[0];
                } else {
                    out.push(diag(
                        Severity::Error,
                        format!("`texture-scale:` must be > 0, found {}", quote(a0.text)),
                    ));
                }
            }
            Cmd::Color => o.color = v,
            Cmd::Color2 => o.color2 = v,
            Cmd::Color3 => out.push(src.diag(
                Severity::Warning,
                head.start,
                head.text.len(),
                "`color3:` has no effect (the original parsed and ignored it)",
            )),
            Cmd::Reflection => o.reflection = v[0],
            Cmd::Intensity => o.intensity = Some(v[0]),
            Cmd::Opacity => {
                if (0.0..=1.0).contains(&v[0]) {
                    o.opacity = v[0];
                } else {
                    out.push(diag(
                        Severity::Error,
                        format!("`opacity:` must be in [0, 1], found {}", quote(a0.text)),
                    ));
                }
            }
            Cmd::Refraction => {
                if v[0] > 0.0 {
                    o.refraction = v[0];
                } else {
                    out.push(diag(
                        Severity::Error,
                        format!(
                            "`refraction:` (index of refraction) must be > 0, found {}",
                            quote(a0.text)
                        ),
                    ));
                }
            }
            Cmd::Image => {
                let anchor = src.diag(Severity::Warning, a0.start, a0.text.len(), "");
                match paths::resolve(a0.text, &self.source.base_dir) {
                    Ok(p) => {
                        o.image = Some(p);
                        st.image_anchor = Some(anchor);
                    }
                    Err(tried) => {
                        // Fatal: report it at once (the renderer could not proceed anyway).
                        return Err(LegacyError::MissingFile {
                            what: format!("texture image {}", quote(a0.text)),
                            tried,
                            location: Some(anchor.location),
                        });
                    }
                }
            }
            _ => {}
        }
        for d in out {
            self.push(d);
        }
        Ok(())
    }

    /// Checks the current object when it is complete (next `object:` or end of file).
    pub(super) fn end_object(&mut self) {
        let Current::Object(st) = std::mem::replace(&mut self.current, Current::None) else {
            return;
        };
        let Some(Item::Object(o)) = self.items.get_mut(st.index) else {
            return;
        };
        let mut out: Vec<Diagnostic> = Vec::new();
        let err = |msg: String, help: &str| {
            let mut d = st.anchor.clone();
            d.message = msg;
            d.help = Some(help.to_string());
            d
        };
        match o.kind {
            ObjectKind::Plane if !st.normal_set => out.push(err(
                "plane has no `normal:`".into(),
                "add e.g. `normal: 0 0 1`",
            )),
            ObjectKind::Sphere if !st.radius_set => out.push(err(
                "sphere has no `radius:`".into(),
                "add e.g. `radius: 1`",
            )),
            ObjectKind::Triangle => {
                let missing: Vec<String> = (0..3)
                    .filter(|&i| st.slots[i].is_none())
                    .map(|i| format!("vertex {}", i + 1))
                    .collect();
                if missing.is_empty() {
                    o.verts = st.slots.iter().flatten().copied().collect();
                    if polygon_area2(&o.verts) == 0.0 {
                        out.push(err(
                            "degenerate triangle: its vertices are collinear (zero area)".into(),
                            "a triangle needs 3 vertices that are not on one line",
                        ));
                    }
                } else {
                    out.push(err(
                        format!("triangle is missing {}", missing.join(", ")),
                        "give 3 `vert:` lines or `vert1:` `vert2:` `vert3:`",
                    ));
                }
            }
            ObjectKind::Poly => {
                if o.verts.len() < 3 {
                    out.push(err(
                        format!(
                            "poly needs at least 3 `vert:` lines, found {}",
                            o.verts.len()
                        ),
                        "add more `vert: x y z` lines",
                    ));
                } else if polygon_area2(&o.verts) == 0.0 {
                    out.push(err(
                        "degenerate poly: its vertices are collinear (zero area)".into(),
                        "a polygon needs vertices that span a plane",
                    ));
                } else if !is_planar(&o.verts) {
                    let mut d = err(
                        "poly is not planar".into(),
                        "all vertices of a poly must lie in one plane",
                    );
                    d.severity = Severity::Warning;
                    out.push(d);
                }
            }
            _ => {}
        }
        if o.texture == Some(TextureKind::Image) && o.image.is_none() {
            let mut d = st
                .texture_anchor
                .clone()
                .unwrap_or_else(|| st.anchor.clone());
            d.message = "`texture: image` without an `image:` file".into();
            d.help = Some("add `image: FILE` to this object".into());
            out.push(d);
        }
        if let (Some(anchor), false) = (&st.image_anchor, o.texture == Some(TextureKind::Image)) {
            let mut d = anchor.clone();
            d.message = "`image:` has no effect without `texture: image`".into();
            d.help = Some("add `texture: image` to this object".into());
            out.push(d);
        }
        for d in out {
            self.push(d);
        }
    }
}
