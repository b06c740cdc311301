//! Commands outside object blocks: scene-wide settings (`resolution:`, the camera, sampling,
//! occlusion) and `obj:` mesh imports, applied to the parser's state.

use super::*;

impl Parser<'_> {
    pub(super) fn command(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        head: Token<'_>,
        args: &[Token<'_>],
    ) -> Result<(), LegacyError> {
        if let Scope::Object(kinds) = spec.scope {
            return self.property(src, spec, kinds, head, args);
        }
        let Some(&a0) = args.first() else {
            return Ok(());
        };
        match spec.cmd {
            Cmd::Resolution => self.resolution(src, spec, head, args),
            Cmd::FileName => self.file_name = Some(a0.text.to_string()),
            Cmd::Output => self.output_log = Some(a0.text.to_string()),
            Cmd::CameraOrigin => {
                if let Some(v) = self.reals::<3>(src, spec, args) {
                    self.camera_origin = v;
                }
            }
            Cmd::CameraFocus => {
                if let Some(v) = self.reals::<3>(src, spec, args) {
                    self.camera_focus(src, head, args, v);
                }
            }
            Cmd::CameraZoom => {
                if let Some(z) = self.positive(src, spec, a0) {
                    self.zoom = z;
                }
            }
            Cmd::Supersample => {
                if let Some(n) = self.int(src, spec, a0) {
                    if n < 1 {
                        self.warn(
                            src,
                            a0.start,
                            a0.text.len(),
                            "`supersample:` below 1 means 1",
                        );
                    }
                    self.supersample = n.max(1);
                }
            }
            Cmd::SampleMethod => {
                if let Some(m) = self.method(src, spec, a0) {
                    self.sample_method = m;
                }
            }
            Cmd::Recursion => {
                if let Some(n) = self.int(src, spec, a0) {
                    self.recursion = n;
                }
            }
            Cmd::Ambient => {
                if let Some(v) = self.reals::<3>(src, spec, args) {
                    self.ambient = v;
                }
            }
            Cmd::SoftShadows => {
                if let Some(on) = self.flag(src, spec, a0) {
                    self.soft_shadows =
                        on.then(|| src.diag(Severity::Warning, head.start, head.text.len(), ""));
                }
            }
            Cmd::Occlusion => {
                if let Some(on) = self.flag(src, spec, a0) {
                    self.occlusion = on;
                }
            }
            Cmd::OcclusionSamples => {
                self.dialect = Dialect::Nic2020;
                if let Some(n) = self.int(src, spec, a0) {
                    if n == 0 {
                        self.error(
                            src,
                            a0.start,
                            a0.text.len(),
                            "`occlusion-samples:` must be at least 1",
                        );
                    } else {
                        self.occlusion_samples = n;
                    }
                }
            }
            Cmd::OcclusionRadius => {
                self.dialect = Dialect::Nic2020;
                if let Some(r) = self.positive(src, spec, a0) {
                    self.occlusion_radius = r;
                }
            }
            Cmd::OcclusionMethod => {
                self.dialect = Dialect::Nic2020;
                if let Some(m) = self.method(src, spec, a0) {
                    self.occlusion_method = m;
                }
            }
            Cmd::ShadowSample => {
                let parsed = self.real(src, spec, a0).is_some();
                if parsed {
                    self.warn(
                        src,
                        head.start,
                        head.text.len(),
                        "`shadow-sample:` has no effect (the original parsed and ignored it)",
                    );
                }
            }
            Cmd::Obj => self.obj(src, a0)?,
            Cmd::Object => self.object(src, spec, head, a0),
            _ => {}
        }
        Ok(())
    }

    fn resolution(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        head: Token<'_>,
        args: &[Token<'_>],
    ) {
        let Some(v) = self.ints(src, spec, args) else {
            return;
        };
        if v.len() == 4 {
            self.dialect = Dialect::Nic2020;
        }
        let (w, h, d, div) = (v[0], v[1], v[2], v.get(3).copied().unwrap_or(1));
        let mut ok = true;
        for (i, name) in [(0, "width"), (1, "height")] {
            if v[i] == 0 {
                self.error(
                    src,
                    args[i].start,
                    args[i].text.len(),
                    format!("`resolution:` {name} must be at least 1"),
                );
                ok = false;
            }
        }
        if !(2..=256).contains(&d) {
            let msg = format!("`resolution:` levels D must be in 2..=256, found {d}");
            self.push(
                src.diag(Severity::Error, args[2].start, args[2].text.len(), msg)
                    .with_help("D is the number of output levels: PPM maxval is D-1, 256 = 8 bit"),
            );
            ok = false;
        }
        if args.len() == 4 && (div == 0 || (w > 0 && w / div == 0) || (h > 0 && h / div == 0)) {
            let msg = format!(
                "`resolution:` divisor {div} must be at least 1 and leave at least 1 pixel ({w}x{h} / {div})"
            );
            self.error(src, args[3].start, args[3].text.len(), msg);
            ok = false;
        }
        let _ = head;
        if ok {
            self.resolution = Some(Resolution {
                width: w,
                height: h,
                levels: d,
                div,
            });
        }
    }

    fn camera_focus(&mut self, src: &Src<'_>, head: Token<'_>, args: &[Token<'_>], v: [f64; 3]) {
        let (start, len) = span(args);
        let horizontal = v[0].hypot(v[1]);
        let length = horizontal.hypot(v[2]);
        let msg = if length == 0.0 {
            "`camera-focus:` is the zero vector: it is a view direction and must not be zero"
        } else if horizontal <= 1e-12 * length {
            "`camera-focus:` is parallel to the z axis: the camera basis is undefined there"
        } else {
            self.focus = Some(v);
            return;
        };
        let _ = head;
        self.push(
            src.diag(Severity::Error, start, len, msg).with_help(
                "the camera has no roll; its left vector is normalize(-y, x, 0), so x and y must not both be 0",
            ),
        );
    }

    fn obj(&mut self, src: &Src<'_>, a0: Token<'_>) -> Result<(), LegacyError> {
        let anchor = src.diag(Severity::Error, a0.start, a0.text.len(), "");
        let path = self.resolve(a0, &anchor, "OBJ mesh")?;
        let mesh = obj::read_obj(&path).map_err(|e| match e {
            LegacyError::Parse(mut diags) => {
                for d in &mut diags {
                    if d.help.is_none() {
                        d.help = Some(format!(
                            "in the mesh imported by `obj:` at {}",
                            anchor.location
                        ));
                    }
                }
                LegacyError::Parse(diags)
            }
            other => other,
        })?;
        self.items.push(Item::Mesh(ObjImport {
            path,
            location: anchor.location,
            mesh,
            negate_z: true,
        }));
        Ok(())
    }
}
