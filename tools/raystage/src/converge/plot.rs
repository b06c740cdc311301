//! The log-log SVG plot of `raystage converge`: RMSE and estimated error against seconds,
//! one colour per sampler and randomisation.

use std::fmt::Write as _;

use raystage_core::{Randomisation, SamplerKind};

use super::{Curve, Point, curve_label, loglog_slope};

fn color(kind: SamplerKind, randomisation: Randomisation) -> &'static str {
    match (kind, randomisation) {
        (SamplerKind::Independent, _) => "#d62728",
        (SamplerKind::Stratified, Randomisation::Paired) => "#1f77b4",
        (SamplerKind::Stratified, Randomisation::Single) => "#17becf",
        (SamplerKind::Sobol, Randomisation::Paired) => "#2ca02c",
        (SamplerKind::Sobol, Randomisation::Single) => "#bcbd22",
    }
}

/// A log-log plot of RMSE (solid, dots) and estimated error (dashed) against seconds.
#[must_use]
pub fn svg_plot(title: &str, curves: &[Curve]) -> String {
    let (w, h) = (640.0, 440.0);
    let (l, r, t, b) = (70.0, 170.0, 40.0, 50.0);
    let all: Vec<&Point> = curves.iter().flat_map(|c| &c.1).collect();
    let xs = all.iter().map(|p| p.seconds).filter(|v| *v > 0.0);
    let ys = all
        .iter()
        .flat_map(|p| [Some(p.rmse), p.estimated])
        .flatten()
        .filter(|v| *v > 0.0);
    let lo_hi = |it: &mut dyn Iterator<Item = f64>| {
        it.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v.log10()), b.max(v.log10()))
        })
    };
    let (x0, x1) = lo_hi(&mut xs.into_iter());
    let (y0, y1) = lo_hi(&mut ys.into_iter());
    let (x0, x1) = (x0.floor(), x1.ceil().max(x0.floor() + 1.0));
    let (y0, y1) = (y0.floor(), y1.ceil().max(y0.floor() + 1.0));
    let px = |v: f64| l + (v.log10() - x0) / (x1 - x0) * (w - l - r);
    let py = |v: f64| h - b - (v.log10() - y0) / (y1 - y0) * (h - t - b);
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
    );
    let _ = writeln!(s, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
    let _ = writeln!(
        s,
        r#"<text x="{}" y="22" text-anchor="middle" font-size="14">{}</text>"#,
        (l + w - r) / 2.0,
        escape(title)
    );
    // Decade grid and labels.
    for k in x0 as i32..=x1 as i32 {
        let x = px(10f64.powi(k));
        let _ = writeln!(
            s,
            r##"<line x1="{x:.1}" y1="{t}" x2="{x:.1}" y2="{}" stroke="#ddd"/><text x="{x:.1}" y="{}" text-anchor="middle">1e{k}</text>"##,
            h - b,
            h - b + 16.0
        );
    }
    for k in y0 as i32..=y1 as i32 {
        let y = py(10f64.powi(k));
        let _ = writeln!(
            s,
            r##"<line x1="{l}" y1="{y:.1}" x2="{}" y2="{y:.1}" stroke="#ddd"/><text x="{}" y="{:.1}" text-anchor="end">1e{k}</text>"##,
            w - r,
            l - 6.0,
            y + 4.0
        );
    }
    let _ = writeln!(
        s,
        r#"<rect x="{l}" y="{t}" width="{}" height="{}" fill="none" stroke="black"/>"#,
        w - l - r,
        h - t - b
    );
    let _ = writeln!(
        s,
        r#"<text x="{}" y="{}" text-anchor="middle">render time (s)</text>"#,
        (l + w - r) / 2.0,
        h - 12.0
    );
    let _ = writeln!(
        s,
        r#"<text x="16" y="{}" text-anchor="middle" transform="rotate(-90 16 {})">RMSE vs reference</text>"#,
        (t + h - b) / 2.0,
        (t + h - b) / 2.0
    );
    for (i, curve) in curves.iter().enumerate() {
        let pts = &curve.1;
        let kind = escape(&curve_label(curve));
        let c = color(
            curve.0,
            pts.first()
                .map_or(Randomisation::Paired, |p| p.randomisation),
        );
        let line: Vec<String> = pts
            .iter()
            .filter(|p| p.seconds > 0.0 && p.rmse > 0.0)
            .map(|p| format!("{:.1},{:.1}", px(p.seconds), py(p.rmse)))
            .collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="2"/>"#,
            line.join(" ")
        );
        for p in pts.iter().filter(|p| p.seconds > 0.0 && p.rmse > 0.0) {
            let _ = writeln!(
                s,
                r#"<circle cx="{:.1}" cy="{:.1}" r="3" fill="{c}"><title>{kind} {} spp: {:.4} s, RMSE {:.3e}</title></circle>"#,
                px(p.seconds),
                py(p.rmse),
                p.spp,
                p.seconds,
                p.rmse
            );
        }
        let est: Vec<String> = pts
            .iter()
            .filter_map(|p| p.estimated.filter(|e| *e > 0.0).map(|e| (p.seconds, e)))
            .map(|(x, e)| format!("{:.1},{:.1}", px(x), py(e)))
            .collect();
        if est.len() > 1 {
            let _ = writeln!(
                s,
                r#"<polyline points="{}" fill="none" stroke="{c}" stroke-width="1" stroke-dasharray="4 3"/>"#,
                est.join(" ")
            );
        }
        let slope = loglog_slope(&pts.iter().map(|p| (p.seconds, p.rmse)).collect::<Vec<_>>());
        let ly = t + 14.0 + 36.0 * i as f64;
        let lx = w - r + 12.0;
        let _ = writeln!(
            s,
            r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{c}" stroke-width="2"/><text x="{}" y="{}">{kind}</text><text x="{}" y="{}" font-size="11">slope {}</text>"#,
            lx + 22.0,
            lx + 28.0,
            ly + 4.0,
            lx + 28.0,
            ly + 18.0,
            slope.map_or("n/a".into(), |v| format!("{v:.2}"))
        );
    }
    let ly = t + 14.0 + 36.0 * curves.len() as f64;
    let lx = w - r + 12.0;
    let _ = writeln!(
        s,
        r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="gray" stroke-dasharray="4 3"/><text x="{}" y="{}" font-size="11">estimated error</text>"#,
        lx + 22.0,
        lx + 28.0,
        ly + 4.0
    );
    s.push_str("</svg>\n");
    s
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}
