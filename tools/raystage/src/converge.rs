//! `raystage converge`: error against run time, per sampler.
//!
//! The scene is rendered at increasing samples per pixel with each sampler; every render is
//! measured against a reference (a given image, or a high-sample render cached under
//! `target/convergence-ref/`, keyed by a hash of the scene text and the reference settings).
//! Writes a CSV (one row per render) and a log-log SVG plot of RMSE against seconds, one curve
//! per sampler, and prints each curve's least-squares slope in log-log.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail, ensure};
use raystage_core::{Randomisation, SampleMethod, SamplerKind};
use raystage_engine::error_estimate::{PixelStats, RELATIVE_EPSILON};
use raystage_engine::{Engine, Film};

mod plot;
mod reference;

pub use plot::svg_plot;
pub use reference::{auto_reference, fnv1a, read_pfm, read_reference};

/// Command-line arguments of `raystage converge`.
#[derive(clap::Args, Clone, Debug)]
pub struct ConvergeArgs {
    /// Scene file (rendered with random pixel positions at each sample count).
    pub scene: PathBuf,
    /// Reference image (.pfm best: linear floats; .png/.ppm are read as value / 255).
    /// Default: a high-sample render, cached under `target/convergence-ref/`.
    #[arg(long)]
    pub reference: Option<PathBuf>,
    /// Samples per pixel of the automatic reference.
    #[arg(long, default_value_t = 1024)]
    pub reference_spp: u32,
    /// Sampler of the automatic reference.
    #[arg(long, default_value = "sobol", value_parser = SamplerKind::parse)]
    pub reference_sampler: SamplerKind,
    /// Samples per pixel to measure, comma separated.
    #[arg(long, value_delimiter = ',', default_value = "1,2,4,8,16,32,64")]
    pub spp: Vec<u32>,
    /// Samplers, comma separated (independent, stratified, sobol).
    #[arg(long, value_delimiter = ',', default_value = "independent,stratified,sobol", value_parser = SamplerKind::parse)]
    pub sampler: Vec<SamplerKind>,
    /// Randomisations of the measured stratified and Sobol renders, comma separated: `paired`
    /// (two replicates, calibrated estimate) and/or `single` (one pattern, upper-bound
    /// estimate), one curve each. Default: the scene's (`paired` unless it says otherwise).
    #[arg(long, value_delimiter = ',', value_parser = Randomisation::parse)]
    pub randomisation: Vec<Randomisation>,
    /// Image size WxH instead of the scene's.
    #[arg(long, value_parser = parse_size)]
    pub size: Option<(u32, u32)>,
    /// CSV to write (default: `target/converge/<scene>.csv`).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// SVG plot to write (default: beside the CSV).
    #[arg(long)]
    pub svg: Option<PathBuf>,
    /// Plot title (default: the scene's file name).
    #[arg(long)]
    pub title: Option<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Directory of cached references.
    #[arg(long, default_value = "target/convergence-ref")]
    pub cache_dir: PathBuf,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("size `{s}` is not WxH"))?;
    let p = |v: &str| v.parse::<u32>().map_err(|e| format!("size `{s}`: {e}"));
    Ok((p(w)?, p(h)?))
}

/// One sampler's measurements, in `--spp` order (all with the same randomisation).
pub type Curve = (SamplerKind, Vec<Point>);

/// A curve's name: the sampler, with ` (single)` for one stratified or Sobol randomisation.
#[must_use]
pub fn label(kind: SamplerKind, randomisation: Randomisation) -> String {
    if kind != SamplerKind::Independent && randomisation == Randomisation::Single {
        format!("{kind} (single)")
    } else {
        kind.to_string()
    }
}

fn curve_label((kind, pts): &Curve) -> String {
    label(
        *kind,
        pts.first()
            .map_or(Randomisation::Paired, |p| p.randomisation),
    )
}

/// One measured render.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Point {
    /// Sampler.
    pub sampler: SamplerKind,
    /// Its randomisation (stratified and Sobol).
    pub randomisation: Randomisation,
    /// Samples per pixel.
    pub spp: u32,
    /// Wall seconds of the render (best of a few repeats for short renders).
    pub seconds: f64,
    /// Root mean square error against the reference, over pixels and channels.
    pub rmse: f64,
    /// Relative MSE, mean of `(x - ref)^2 / (ref^2 + 0.01)`.
    pub rel_mse: f64,
    /// The render's own estimated rms error (`None` at 1 sample per pixel).
    pub estimated: Option<f64>,
    /// The render's own estimated relative MSE.
    pub estimated_rel_mse: Option<f64>,
}

/// The reference a scene is measured against.
#[derive(Clone, Debug)]
pub struct Reference {
    /// Linear image.
    pub film: Film,
    /// Its own estimated rms error, when it was rendered here.
    pub estimated: Option<f64>,
    /// Where it came from (for messages).
    pub source: String,
}

/// Loads a scene for measuring: random pixel positions, no output file, optional size.
pub fn load(scene: &Path, size: Option<(u32, u32)>) -> Result<Engine> {
    let mut e = raystage_plugins::default_engine();
    crate::load_scene(&mut e, scene)?;
    let s = e.settings_mut();
    s.output = None;
    s.sample_method = SampleMethod::Random;
    if let Some((w, h)) = size {
        s.width = w;
        s.height = h;
    }
    Ok(e)
}

fn render(
    e: &mut Engine,
    kind: SamplerKind,
    spp: u32,
    seed: u64,
) -> Result<(Film, f64, Option<PixelStats>)> {
    let s = e.settings_mut();
    s.sampler = kind;
    s.samples = Some(spp);
    s.seed = seed;
    let report = e.run()?;
    let film = e
        .resources()
        .get::<Film>()
        .context("the render produced no image")?
        .clone();
    Ok((
        film,
        report.wall_seconds,
        e.resources().get::<PixelStats>().cloned(),
    ))
}

/// RMSE and relative MSE of `a` against `reference` (same size).
pub fn compare(a: &Film, reference: &Film) -> Result<(f64, f64)> {
    ensure!(
        a.width == reference.width && a.height == reference.height,
        "the reference is {}x{} but the render is {}x{}",
        reference.width,
        reference.height,
        a.width,
        a.height
    );
    let (mut sq, mut rel) = (0.0, 0.0);
    for (x, r) in a.pixels.iter().zip(&reference.pixels) {
        let d = *x - *r;
        sq += (d * d).element_sum();
        rel += (d * d / (*r * *r + RELATIVE_EPSILON)).element_sum();
    }
    let n = 3.0 * a.pixels.len() as f64;
    Ok(((sq / n).sqrt(), rel / n))
}

/// Renders `spp` samples per pixel with `kind` and measures it against `reference`. Short
/// renders are repeated (same image) and the fastest time is kept.
pub fn measure(e: &mut Engine, kind: SamplerKind, spp: u32, reference: &Film) -> Result<Point> {
    let seed = e.settings().seed;
    let (film, mut seconds, stats) = render(e, kind, spp, seed)?;
    let mut spent = seconds;
    let mut repeats = 1;
    while spent < 0.3 && repeats < 8 {
        let (_, t, _) = render(e, kind, spp, seed)?;
        seconds = seconds.min(t);
        spent += t;
        repeats += 1;
    }
    let (rmse, rel_mse) = compare(&film, reference)?;
    let est = stats.as_ref().and_then(PixelStats::estimate);
    Ok(Point {
        sampler: kind,
        randomisation: e.settings().randomisation,
        spp,
        seconds,
        rmse,
        rel_mse,
        estimated: est.map(|e| e.rms),
        estimated_rel_mse: est.map(|e| e.relative * e.relative),
    })
}

/// Least-squares slope of `ln y` against `ln x` (points with non-positive values left out).
#[must_use]
pub fn loglog_slope(points: &[(f64, f64)]) -> Option<f64> {
    let p: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    if p.len() < 2 {
        return None;
    }
    let n = p.len() as f64;
    let mx = p.iter().map(|q| q.0).sum::<f64>() / n;
    let my = p.iter().map(|q| q.1).sum::<f64>() / n;
    let sxy: f64 = p.iter().map(|q| (q.0 - mx) * (q.1 - my)).sum();
    let sxx: f64 = p.iter().map(|q| (q.0 - mx) * (q.0 - mx)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// Seconds a curve needs to reach `error`: log-log interpolation between the first two points
/// that bracket it; `None` if it never gets there.
#[must_use]
pub fn time_to_error(points: &[Point], error: f64) -> Option<f64> {
    if let Some(first) = points.first()
        && first.rmse <= error
    {
        return Some(first.seconds);
    }
    points.windows(2).find_map(|w| {
        let (a, b) = (w[0], w[1]);
        (b.rmse <= error && a.rmse > error).then(|| {
            let t = (error.ln() - a.rmse.ln()) / (b.rmse.ln() - a.rmse.ln());
            (a.seconds.ln() + t * (b.seconds.ln() - a.seconds.ln())).exp()
        })
    })
}

/// The CSV: one row per render.
#[must_use]
pub fn csv(curves: &[Curve]) -> String {
    let mut s = String::from(
        "sampler,randomisation,spp,seconds,rmse,rel_mse,estimated_error,estimated_rel_mse,estimated_over_measured\n",
    );
    for (_, pts) in curves {
        for p in pts {
            let opt = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:.6e}"));
            let _ = writeln!(
                s,
                "{},{},{},{:.6},{:.6e},{:.6e},{},{},{}",
                p.sampler,
                p.randomisation,
                p.spp,
                p.seconds,
                p.rmse,
                p.rel_mse,
                opt(p.estimated),
                opt(p.estimated_rel_mse),
                p.estimated
                    .map_or(String::new(), |e| format!("{:.3}", e / p.rmse))
            );
        }
    }
    s
}

/// Writes the standard error of each pixel's mean of the engine's last run: PFM as linear
/// values; PNG/PPM scaled so the 99th percentile is white.
pub fn write_error_image(e: &Engine, path: &Path) -> Result<()> {
    let stats = e
        .resources()
        .get::<PixelStats>()
        .context("the run kept no per-pixel statistics (shading did not run)")?;
    let mut film = stats.std_error_film();
    let format =
        raystage_engine::output::ImageFormat::from_path(path).map_err(anyhow::Error::msg)?;
    let bytes = match format {
        raystage_engine::output::ImageFormat::Pfm => raystage_engine::output::encode_pfm(&film),
        other => {
            let mut v: Vec<f64> = film.pixels.iter().map(|c| c.max_element()).collect();
            v.sort_by(f64::total_cmp);
            let p99 = v.get(v.len() * 99 / 100).copied().unwrap_or(0.0);
            if p99 > 0.0 {
                for c in &mut film.pixels {
                    *c /= p99;
                }
            }
            let q = raystage_engine::output::quantize_dither(&film, 256);
            if other == raystage_engine::output::ImageFormat::Png {
                raystage_engine::output::encode_png(&q).map_err(anyhow::Error::msg)?
            } else {
                raystage_engine::output::encode_ppm(&q)
            }
        }
    };
    raystage_engine::output::write_atomic(path, &bytes).map_err(anyhow::Error::msg)
}

/// The measurements of one scene: the reference, then each sampler's curve.
pub fn converge(args: &ConvergeArgs) -> Result<(Reference, Vec<Curve>)> {
    ensure!(!args.spp.is_empty(), "--spp needs at least one count");
    ensure!(
        !args.sampler.is_empty(),
        "--sampler needs at least one sampler"
    );
    let reference = match &args.reference {
        Some(p) => Reference {
            film: read_reference(p)?,
            estimated: None,
            source: p.display().to_string(),
        },
        None => auto_reference(
            &args.scene,
            args.size,
            args.reference_sampler,
            args.reference_spp,
            &args.cache_dir,
        )?,
    };
    let mut e = load(&args.scene, args.size)?;
    let randomisations = if args.randomisation.is_empty() {
        vec![e.settings().randomisation]
    } else {
        args.randomisation.clone()
    };
    let mut curves = Vec::new();
    for &kind in &args.sampler {
        // Independent samples are the same with either randomisation: one curve.
        let n = if kind == SamplerKind::Independent {
            1
        } else {
            randomisations.len()
        };
        for &r in &randomisations[..n] {
            e.settings_mut().randomisation = r;
            let mut pts = Vec::new();
            for &spp in &args.spp {
                if spp == 0 {
                    bail!("--spp counts must be at least 1");
                }
                pts.push(measure(&mut e, kind, spp, &reference.film)?);
            }
            curves.push((kind, pts));
        }
    }
    Ok((reference, curves))
}

/// `raystage converge`.
pub fn run(args: &ConvergeArgs) -> Result<()> {
    let pool = crate::threads::pool(args.threads)?;
    let (reference, curves) = pool.install(|| converge(args))?;
    let stem = args
        .scene
        .file_stem()
        .map_or("scene".into(), |s| s.to_string_lossy().into_owned());
    let csv_path = args
        .csv
        .clone()
        .unwrap_or_else(|| PathBuf::from("target/converge").join(format!("{stem}.csv")));
    let svg_path = args
        .svg
        .clone()
        .unwrap_or_else(|| csv_path.with_extension("svg"));
    for p in [&csv_path, &svg_path] {
        if let Some(d) = p.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(d).with_context(|| format!("cannot create {}", d.display()))?;
        }
    }
    std::fs::write(&csv_path, csv(&curves))
        .with_context(|| format!("cannot write {}", csv_path.display()))?;
    let title = args.title.clone().unwrap_or_else(|| {
        args.scene
            .file_name()
            .map_or(stem.clone(), |s| s.to_string_lossy().into_owned())
    });
    std::fs::write(&svg_path, svg_plot(&title, &curves))
        .with_context(|| format!("cannot write {}", svg_path.display()))?;
    println!("reference: {}", reference.source);
    if let Some(r) = reference.estimated {
        println!("reference estimated error: {r:.3e}");
    }
    println!(
        "{:<21} {:>6} {:>10} {:>11} {:>11} {:>11} {:>8}",
        "sampler", "spp", "seconds", "RMSE", "relMSE", "estimated", "est/RMSE"
    );
    for (_, pts) in &curves {
        for p in pts {
            println!(
                "{:<21} {:>6} {:>10.4} {:>11.3e} {:>11.3e} {:>11} {:>8}",
                label(p.sampler, p.randomisation),
                p.spp,
                p.seconds,
                p.rmse,
                p.rel_mse,
                p.estimated.map_or("-".into(), |v| format!("{v:.3e}")),
                p.estimated
                    .map_or("-".into(), |v| format!("{:.2}", v / p.rmse))
            );
        }
    }
    println!("slopes (least squares in log-log):");
    for curve in &curves {
        let pts = &curve.1;
        let by_time = loglog_slope(&pts.iter().map(|p| (p.seconds, p.rmse)).collect::<Vec<_>>());
        let by_spp = loglog_slope(
            &pts.iter()
                .map(|p| (f64::from(p.spp), p.rmse))
                .collect::<Vec<_>>(),
        );
        let f = |v: Option<f64>| v.map_or("n/a".into(), |v| format!("{v:.3}"));
        println!(
            "  {:<21} RMSE vs seconds {:>7}   RMSE vs spp {:>7}",
            curve_label(curve),
            f(by_time),
            f(by_spp)
        );
    }
    // The error every curve reaches: the largest of the curves' smallest errors.
    let target = curves
        .iter()
        .filter_map(|(_, p)| p.iter().map(|q| q.rmse).reduce(f64::min))
        .reduce(f64::max);
    if let Some(target) = target {
        println!("time to reach RMSE {target:.3e}:");
        for curve in &curves {
            println!(
                "  {:<21} {}",
                curve_label(curve),
                time_to_error(&curve.1, target)
                    .map_or("not reached".into(), |t| format!("{t:.4} s"))
            );
        }
    }
    println!("wrote {} and {}", csv_path.display(), svg_path.display());
    Ok(())
}
