//! Argument parsing: numbers that must parse completely and be finite and in range, integers,
//! flags and keywords, each error pointing at its token.

use super::*;

impl Parser<'_> {
    pub(super) fn real(&mut self, src: &Src<'_>, spec: &CommandSpec, t: Token<'_>) -> Option<f64> {
        let bad = |what: String| {
            src.diag(Severity::Error, t.start, t.text.len(), what)
                .with_help(spec.usage())
        };
        let d = match t.text.parse::<f64>() {
            Ok(x) if x.is_finite() && x.abs() <= MAX_MAGNITUDE => return Some(x),
            Ok(x) if x.is_nan() || has_letters(t.text) => bad(format!(
                "`{}`: {} is not a finite number",
                spec.name,
                quote(t.text)
            )),
            Ok(_) => bad(format!(
                "`{}`: {} is too large: numbers are limited to magnitude {MAX_MAGNITUDE:e}",
                spec.name,
                quote(t.text)
            )),
            Err(_) => bad(format!("`{}`: invalid number {}", spec.name, quote(t.text))),
        };
        self.push(d);
        None
    }

    pub(super) fn reals<const N: usize>(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        args: &[Token<'_>],
    ) -> Option<[f64; N]> {
        let mut out = [0.0; N];
        let mut ok = true;
        for (slot, &t) in out.iter_mut().zip(args) {
            match self.real(src, spec, t) {
                Some(x) => *slot = x,
                None => ok = false,
            }
        }
        ok.then_some(out)
    }

    pub(super) fn int(&mut self, src: &Src<'_>, spec: &CommandSpec, t: Token<'_>) -> Option<u32> {
        let s = t.text.strip_prefix('+').unwrap_or(t.text);
        if !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()) {
            if let Ok(v) = s.parse::<u32>() {
                return Some(v);
            }
            self.error(
                src,
                t.start,
                t.text.len(),
                format!("`{}`: {} is too large", spec.name, quote(t.text)),
            );
            return None;
        }
        let why = match t.text.parse::<f64>() {
            Ok(x) if x < 0.0 => "must not be negative",
            Ok(x) if x.is_finite() && x.fract() != 0.0 => "fractions are not allowed",
            Ok(_) => "write it as plain digits",
            Err(_) => "not a number",
        };
        let d = src
            .diag(
                Severity::Error,
                t.start,
                t.text.len(),
                format!(
                    "`{}` takes whole numbers, found {}: {why}",
                    spec.name,
                    quote(t.text)
                ),
            )
            .with_help(spec.usage());
        self.push(d);
        None
    }

    pub(super) fn ints(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        args: &[Token<'_>],
    ) -> Option<Vec<u32>> {
        let mut out = Vec::with_capacity(args.len());
        for &t in args {
            out.push(self.int(src, spec, t));
        }
        out.into_iter().collect()
    }

    pub(super) fn flag(&mut self, src: &Src<'_>, spec: &CommandSpec, t: Token<'_>) -> Option<bool> {
        match self.int(src, spec, t)? {
            0 => Some(false),
            1 => Some(true),
            _ => {
                self.error(
                    src,
                    t.start,
                    t.text.len(),
                    format!("`{}` takes 0 or 1, found {}", spec.name, quote(t.text)),
                );
                None
            }
        }
    }

    pub(super) fn word(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        t: Token<'_>,
    ) -> Option<&'static str> {
        let Args::Word(words) = spec.args else {
            return None;
        };
        if let Some(w) = words.iter().find(|w| **w == t.text) {
            return Some(w);
        }
        let mut d = src.diag(
            Severity::Error,
            t.start,
            t.text.len(),
            format!(
                "`{}`: unknown value {}; valid are {}",
                spec.name,
                quote(t.text),
                quote_all(words)
            ),
        );
        if let Some(s) = commands::nearest(t.text, words.iter().copied()) {
            d = d.with_help(format!("did you mean `{s}`?"));
        }
        self.push(d);
        None
    }

    pub(super) fn positive(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        t: Token<'_>,
    ) -> Option<f64> {
        let x = self.real(src, spec, t)?;
        if x > 0.0 {
            Some(x)
        } else {
            self.error(
                src,
                t.start,
                t.text.len(),
                format!("`{}` must be > 0, found {}", spec.name, quote(t.text)),
            );
            None
        }
    }

    pub(super) fn method(
        &mut self,
        src: &Src<'_>,
        spec: &CommandSpec,
        t: Token<'_>,
    ) -> Option<SampleMethod> {
        Some(match self.word(src, spec, t)? {
            "random" => SampleMethod::Random,
            _ => SampleMethod::Uniform,
        })
    }

    // ---- commands ------------------------------------------------------------------------
}
