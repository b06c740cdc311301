//! `raystage`: render, plan and inspect scenes.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use raystage::load_scene;
use raystage_engine::{Engine, RunReport};

#[derive(Parser)]
#[command(
    name = "raystage",
    version,
    about = "A ray tracer built as an ECS-structured modular engine"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene (RON, legacy .nic or Mitsuba 3 .xml) to PPM, PNG or PFM.
    Render {
        /// Scene file.
        scene: PathBuf,
        /// Output image; the extension picks the format (.ppm, .png, .pfm).
        #[arg(short, long)]
        output: Option<PathBuf>,
        #[command(flatten)]
        options: RenderOptions,
    },
    /// Render at increasing sample counts, measure the error against a reference, and write
    /// a CSV and a log-log plot of error against time, one curve per sampler.
    Converge(raystage::converge::ConvergeArgs),
    /// Run the plan up to and including STAGE and dump what it produced.
    Stage {
        /// Stage name (`raystage stages` lists them).
        name: String,
        /// Scene file.
        scene: PathBuf,
        /// Directory for the dump (images, statistics, the world as RON).
        #[arg(long)]
        dump: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Show which stages run for a scene, and why the others are skipped.
    Plan {
        /// Scene file.
        scene: PathBuf,
        /// Machine-readable output.
        #[arg(long)]
        json: bool,
    },
    /// List every registered stage: phase, plugin, needs, writes.
    Stages,
    /// Cast the rays of a ray file against a mesh's BVH: build time, BVH bytes per triangle,
    /// Mrays/s (file formats: see tools/reftools/raybench.py in the shared tools).
    BenchRays {
        /// OBJ mesh (faces triangulated as fans, numbered in file order).
        mesh: PathBuf,
        /// Ray file (`RAYS` v1).
        rays: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Write the hit file (`HITS` v1) here.
        #[arg(long)]
        hits: Option<PathBuf>,
        /// Builds and casts to repeat (the medians are reported).
        #[arg(long, default_value_t = 5)]
        repeat: usize,
    },
    /// Convert a legacy .nic scene, a Mitsuba 3 .xml scene, or a RON scene of an older
    /// version, to a current RON world.
    Convert {
        /// Legacy, Mitsuba XML or RON scene.
        input: PathBuf,
        /// RON file to write (default for a .nic or .xml input: beside it, with extension
        /// .ron; a RON input needs it).
        #[arg(short, long)]
        output: Option<PathBuf>,
        /// Set a Mitsuba scene parameter (`$NAME`), overriding its <default>.
        #[arg(short = 'D', value_name = "NAME=VALUE")]
        define: Vec<String>,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{}", raystage::diagnostics::cli_message(&e));
            ExitCode::FAILURE
        }
    }
}

fn engine() -> Engine {
    raystage_plugins::default_engine()
}

fn run(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Render {
            scene,
            output,
            options,
        } => render(&scene, output, &options),
        Command::Converge(args) => raystage::converge::run(&args),
        Command::Stage {
            name,
            scene,
            dump,
            threads,
        } => {
            let mut e = engine();
            load_scene(&mut e, &scene)?;
            e.settings_mut().output = None;
            e.set_modes(raystage_engine::Modes {
                capture: true,
                ..Default::default()
            });
            let pool = raystage::threads::pool(threads)?;
            let report = pool.install(|| e.run_until(&name))?;
            let files =
                raystage_engine::dump::dump_stage(&e, &name, &dump).map_err(anyhow::Error::msg)?;
            println!(
                "ran {} stages up to `{name}` in {:.3} s",
                report.stage_times.len(),
                report.wall_seconds
            );
            for f in files {
                println!("  {}", f.display());
            }
            Ok(())
        }
        Command::Plan { scene, json } => {
            let mut e = engine();
            load_scene(&mut e, &scene)?;
            set_output(&mut e, &scene, None)?;
            let plan = e.plan();
            if json {
                println!("{}", serde_json::to_string_pretty(&plan)?);
            } else {
                print!("{plan}");
            }
            Ok(())
        }
        Command::Convert {
            input,
            output,
            define,
        } => {
            let e = engine();
            let defines = raystage::scene_load::parse_defines(&define)?;
            let is_xml = input.extension().is_some_and(|x| x == "xml");
            anyhow::ensure!(
                is_xml || defines.is_empty(),
                "-D parameters apply to Mitsuba XML scenes only; {} is not one",
                input.display()
            );
            let is_ron = input.extension().is_some_and(|x| x == "ron");
            anyhow::ensure!(
                !is_ron || output.is_some(),
                "converting {} rewrites it without its comments: name the output with -o",
                input.display()
            );
            let out = output.unwrap_or_else(|| input.with_extension("ron"));
            let text = if is_xml {
                raystage::scene_load::convert_mitsuba(&input, &out, &defines, &e)?
            } else if is_ron {
                raystage::scene_load::convert_ron(&input, &out, &e)?
            } else {
                raystage::scene_load::convert_legacy(&input, &out, &e)?
            };
            raystage_engine::output::write_atomic(&out, text.as_bytes())
                .map_err(anyhow::Error::msg)?;
            println!("wrote {}", out.display());
            Ok(())
        }
        Command::BenchRays {
            mesh,
            rays,
            threads,
            hits,
            repeat,
        } => bench_rays(&mesh, &rays, threads, hits.as_deref(), repeat),
        Command::Stages => {
            let e = engine();
            for s in e.stages() {
                let needs: Vec<String> = s.needs.iter().map(ToString::to_string).collect();
                let mut writes: Vec<String> = s.writes.iter().map(ToString::to_string).collect();
                writes.extend(s.reads.iter().map(|r| format!("(reads {r})")));
                println!(
                    "{:<10} {:<22} plugin {:<14} needs [{}] writes [{}]\n{:<33}{}",
                    s.phase.name(),
                    s.name,
                    s.plugin,
                    needs.join(", "),
                    writes.join(", "),
                    "",
                    s.about
                );
            }
            Ok(())
        }
    }
}

fn bench_rays(
    mesh: &Path,
    rays: &Path,
    threads: Option<usize>,
    hits: Option<&Path>,
    repeat: usize,
) -> Result<()> {
    let t0 = std::time::Instant::now();
    let obj = raystage_legacy::obj::read_obj(mesh).map_err(|e| anyhow::anyhow!("{e}"))?;
    let positions: Vec<glam::Vec3> = obj
        .positions
        .iter()
        .map(|p| glam::DVec3::from_array(*p).as_vec3())
        .collect();
    let triangles: Vec<[u32; 3]> = obj.triangles.iter().map(|t| t.v).collect();
    let load = t0.elapsed().as_secs_f64();
    let rays = raystage_bvh::rayfile::read_rays(rays)
        .with_context(|| format!("cannot read ray file {}", rays.display()))?;
    let r = raystage_bvh::bench::bench_rays(
        &positions,
        &triangles,
        &rays,
        threads.unwrap_or(0),
        repeat,
    )?;
    println!(
        "mesh {} ({} triangles, loaded in {load:.3} s)",
        mesh.display(),
        triangles.len()
    );
    println!(
        "BVH build {:.1} ms (median of {}), {:.1} bytes per triangle, {} nodes, depth {}, SAH cost {:.2}",
        r.build_seconds * 1e3,
        r.build_runs.len(),
        r.stats.bytes_per_triangle,
        r.stats.nodes,
        r.stats.max_depth,
        r.stats.sah_cost
    );
    // Best of the runs too: raybench.py reports Embree's best, so compare like with like.
    let best = r.cast_runs.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "{} rays, {:.2} Mrays/s (median of {}), best {:.2} Mrays/s, {:.2}% hit",
        rays.len(),
        r.mrays_per_sec,
        r.cast_runs.len(),
        rays.len() as f64 / best / 1e6,
        r.hit_fraction * 100.0
    );
    if let Some(h) = hits {
        raystage_bvh::rayfile::write_hits(h, &r.hits)
            .with_context(|| format!("cannot write {}", h.display()))?;
        println!("wrote {}", h.display());
    }
    Ok(())
}

fn default_output(scene: &Path) -> PathBuf {
    let stem = scene
        .file_stem()
        .map_or("out".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from(format!("{stem}.ppm"))
}

/// The output file: `-o`, else the scene's own, else the scene's stem with `.ppm`.
fn set_output(e: &mut Engine, scene: &Path, output: Option<PathBuf>) -> Result<PathBuf> {
    let out = output
        .or_else(|| e.settings().output.as_ref().map(PathBuf::from))
        .unwrap_or_else(|| default_output(scene));
    raystage_engine::output::ImageFormat::from_path(&out).map_err(anyhow::Error::msg)?;
    e.settings_mut().output = Some(out.to_string_lossy().into_owned());
    Ok(out)
}

/// The options of `raystage render`.
#[derive(clap::Args)]
struct RenderOptions {
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Seed of every random stream (overrides the scene's).
    #[arg(long)]
    seed: Option<u64>,
    /// Samples per pixel at random positions in the pixel (sets `samples` and
    /// `sample_method: Random`, overriding the scene's).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    spp: Option<u32>,
    /// No progress bar and no summary.
    #[arg(short, long)]
    quiet: bool,
    /// Detailed counters (BVH nodes visited, primitive tests: slower traversal).
    #[arg(long)]
    stats: bool,
    /// Write the run's timings and counters as JSON to this file (`-` for stdout).
    #[arg(long, value_name = "FILE")]
    stats_json: Option<PathBuf>,
    /// Run every stage and path even where the scene does not need it (same image, more
    /// work: the baseline for measuring what leaving work out saves).
    #[arg(long)]
    force_all: bool,
    /// Flush the image to the disk before renaming it into place, so that it also survives a
    /// power cut (costs a disk flush; without it the file still appears whole or not at all)
    #[arg(long)]
    sync: bool,
    /// Sampler for random pixel positions, light samples and occlusion directions
    /// (overrides the scene's `sampler`).
    #[arg(long, value_parser = parse_sampler)]
    sampler: Option<raystage_core::SamplerKind>,
    /// `paired` (default): stratified and Sobol samples are two independently randomised
    /// patterns, which calibrate the error estimate; `single`: one pattern (a little less
    /// error; the estimate is then an upper bound). Overrides the scene's `randomisation`.
    #[arg(long, value_parser = raystage_core::Randomisation::parse)]
    randomisation: Option<raystage_core::Randomisation>,
    /// Render progressively (passes of samples) for at most this many seconds.
    #[arg(long, value_name = "SECONDS")]
    time_budget: Option<f64>,
    /// Render progressively until the estimated rms error is at most E.
    #[arg(long, value_name = "E")]
    target_error: Option<f64>,
    /// Samples per pixel in each progressive pass (default: the scene's samples per pixel).
    #[arg(long, value_name = "N")]
    pass_samples: Option<u32>,
    /// Write the per-pixel standard error of the mean as an image (.pfm, .png, .ppm).
    #[arg(long, value_name = "FILE")]
    error_image: Option<PathBuf>,
    /// Set a Mitsuba scene parameter (`$NAME`), overriding its <default>.
    #[arg(short = 'D', value_name = "NAME=VALUE")]
    define: Vec<String>,
}

fn parse_sampler(s: &str) -> Result<raystage_core::SamplerKind, String> {
    raystage_core::SamplerKind::parse(s)
}

fn render(scene: &Path, output: Option<PathBuf>, o: &RenderOptions) -> Result<()> {
    let (threads, seed, quiet) = (o.threads, o.seed, o.quiet);
    let pool = raystage::threads::pool(threads)?;
    let mut e = engine();
    let defines = raystage::scene_load::parse_defines(&o.define)?;
    let loaded = raystage::scene_load::load_scene_with(&mut e, scene, &defines)?;
    if !quiet {
        for w in &loaded.warnings {
            eprintln!("{w}");
        }
    }
    let out = set_output(&mut e, scene, output)?;
    if let Some(s) = seed {
        e.settings_mut().seed = s;
    }
    if let Some(n) = o.spp {
        e.settings_mut().samples = Some(n);
        e.settings_mut().sample_method = raystage_core::SampleMethod::Random;
    }
    if let Some(k) = o.sampler {
        e.settings_mut().sampler = k;
    }
    if let Some(r) = o.randomisation {
        e.settings_mut().randomisation = r;
    }
    let progressive = (o.time_budget.is_some() || o.target_error.is_some()).then(|| {
        raystage_engine::ProgressiveOptions {
            pass_samples: o.pass_samples,
            target_error: o.target_error,
            time_budget: o.time_budget,
            ..Default::default()
        }
    });
    anyhow::ensure!(
        progressive.is_some() || o.pass_samples.is_none(),
        "--pass-samples needs --time-budget or --target-error"
    );
    let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
        let bar = indicatif::ProgressBar::new(0);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} bands {elapsed} eta {eta}",
            )
            .expect("static template"),
        );
        bar
    });
    if let Some(bar) = &bar {
        let bar = bar.clone();
        e.set_progress(Some(Arc::new(move |done, total| {
            bar.set_length(total);
            bar.set_position(done);
        })));
    }
    let plan = e.plan();
    if !plan.runs("write-image") {
        // Say which link of the chain to an image is missing, not just that none was written.
        let missing = [
            "extract-camera",
            "camera-rays",
            "cast",
            "shade",
            "quantize",
            "write-image",
        ]
        .iter()
        .filter_map(|s| plan.entry(s))
        .find(|e| !e.run);
        let why = missing.map_or_else(
            || "the plan has no write-image stage".to_string(),
            |m| format!("stage `{}` is skipped: {}", m.stage, m.reason),
        );
        anyhow::bail!("{}: nothing to render: {why}", scene.display());
    }
    e.set_modes(raystage_engine::Modes {
        detailed_stats: o.stats,
        force_all: o.force_all,
        capture: false,
        // Only the summary, the error image and the JSON report read the estimate.
        no_error_estimate: quiet && o.error_image.is_none() && o.stats_json.is_none(),
        per_sample_shading: false,
        sync_output: o.sync,
    });
    let report = match &progressive {
        Some(p) => pool.install(|| e.run_progressive(p))?,
        None => pool.install(|| e.run())?,
    };
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    if !quiet {
        print_summary(&report, &out, pool.current_num_threads(), o.stats);
    }
    if let Some(path) = &o.error_image {
        raystage::converge::write_error_image(&e, path)?;
        if !quiet {
            println!(
                "wrote {} (standard error of each pixel's mean)",
                path.display()
            );
        }
    }
    if let Some(path) = &o.stats_json {
        let json = serde_json::to_string_pretty(&report)?;
        if path.as_os_str() == "-" {
            println!("{json}");
        } else {
            std::fs::write(path, json)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    if let Some(log) = &loaded.log_file {
        // The original appended these two facts to its `output:` log.
        let prims = e
            .resources()
            .get::<raystage_engine::SceneGeometry>()
            .map_or(0, |g| g.primitive_count());
        let line = format!(
            "Number of primatives: {prims}\nRender time: {:.3}\n",
            report.wall_seconds
        );
        use std::io::Write as _;
        std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(log)
            .and_then(|mut f| f.write_all(line.as_bytes()))
            .with_context(|| format!("cannot append to the output: log {}", log.display()))?;
    }
    // The process ends after this: freeing the world's buffers one by one (each unmapping a
    // TLB-flush interrupt to the workers' CPUs) and waking the workers to stop would only
    // delay the exit, which frees everything at once.
    std::mem::forget(e);
    std::mem::forget(pool);
    Ok(())
}

fn print_summary(r: &RunReport, out: &Path, threads: usize, detailed: bool) {
    let c = &r.counters;
    println!("wrote {}", out.display());
    println!(
        "resolution {}x{}, {} samples/pixel, {} threads",
        r.width, r.height, r.samples_per_pixel, threads
    );
    println!(
        "rays cast {} (camera {}, shadow {}, reflection {}, refraction {}, occlusion {})",
        c.total_rays(),
        c.camera_rays,
        c.shadow_rays,
        c.reflection_rays,
        c.refraction_rays,
        c.occlusion_rays
    );
    println!(
        "light samples {}, texture lookups {}, non-finite samples dropped {}",
        c.light_samples, c.texture_lookups, c.nonfinite_dropped
    );
    if detailed {
        println!(
            "closest-hit queries: BVH nodes visited {}, primitive tests {}",
            c.bvh_nodes_visited, c.primitive_tests
        );
    }
    println!("wall time {:.3} s", r.wall_seconds);
    match &r.error {
        Some(est) => println!("{est}"),
        None => println!("estimated error: unknown (fewer than 2 samples per pixel)"),
    }
    if let Some(p) = &r.progressive {
        println!(
            "progressive: {} passes of {} samples/pixel, stopped: {:?}",
            p.passes.len(),
            p.pass_samples,
            p.stop
        );
    }
    for t in &r.stage_times {
        println!(
            "  {:<10} {:<22} {:>9.3} ms",
            t.phase,
            t.stage,
            t.seconds * 1e3
        );
    }
}
