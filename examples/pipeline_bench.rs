//! The stage table of issue 10: seconds and peak resident memory of every stage of
//! DRACO-STEM (load, analysis, Delaunay, carving, optimization, dual, triangulation, STEM's
//! stages, quality, write) and end to end, medians of several runs, on a label image or on
//! a generated meristem-like tissue of about N cells.
//!
//! ```text
//! cargo run --release --example pipeline_bench -- IMAGE|--synth CELLS [--runs N]
//!     [--no-stem] [--no-quality] [--method draco|voronoi] [--threads N] [--name NAME] [--tsv]
//! cargo run --release --example pipeline_bench -- --synth CELLS --save-image OUT.inr
//! ```
//! `scripts/bench.sh` runs it on the shared images and the generated tissues and adds the
//! peers (VTK SurfaceNets3D, the harness's CGAL baseline). Stage seconds are wall-clock
//! between the stage boundaries the pipeline reports (its progress names and STEM's
//! observed stages); each stage's peak memory is the process's VmHWM over the stage (reset
//! through `/proc/self/clear_refs` at each boundary), so it includes what earlier stages
//! still hold (the image). `--tsv` adds one `RESULT` line per stage for scripts.

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use dracostem::analysis::{AnalysisOptions, analyze};
use dracostem::draco::pipeline::{DracoInput, DracoOptions, Method, reconstruct};
use dracostem::image::synth::{SynthParams, dome_tissue};
use dracostem::image::{LabelVolume, LoadOptions, load};
use dracostem::io::{Format, WriteOptions, write_with};
use dracostem::progress::Progress;
use dracostem::quality::{ImageReference, QualityOptions, compute_with_reference};
use dracostem::stem::enhance::{StemImage, StemOptions, enhance_observed};

/// What to mesh and how.
struct Config {
    input: Input,
    runs: usize,
    stem: bool,
    quality: bool,
    threads: Option<usize>,
    name: String,
    tsv: bool,
    /// The DRACO method (`draco`: DRACO-Star; `voronoi`: no annealing).
    method: Method,
    /// Where to write the generated image (INR) for the peers, then exit.
    save_image: Option<PathBuf>,
}

enum Input {
    File(PathBuf),
    Synth(usize),
}

/// Stage boundaries: the time since the last cut and the peak RSS over it go to the
/// stage named at the cut.
struct Recorder {
    state: Mutex<RecState>,
}

struct RecState {
    last: Instant,
    /// The DRACO progress step now running (stage name for the next cut).
    current: Option<String>,
    stages: Vec<(String, f64, u64)>,
}

impl Recorder {
    fn new() -> Self {
        reset_peak();
        Recorder {
            state: Mutex::new(RecState {
                last: Instant::now(),
                current: None,
                stages: Vec::new(),
            }),
        }
    }

    /// Closes the running stage under `name`.
    fn cut(&self, name: &str) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        cut_locked(&mut s, name);
    }

    /// A progress report of the DRACO steps: a new step name closes the previous step.
    fn step(&self, step: &str) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        if s.current.as_deref() == Some(step) {
            return;
        }
        if let Some(prev) = s.current.take() {
            cut_locked(&mut s, &stage_name(&prev));
        }
        s.current = Some(step.to_string());
    }

    /// Ends the DRACO steps (the last one runs until now).
    fn end_steps(&self, last: &str) {
        let mut s = self.state.lock().unwrap_or_else(|e| e.into_inner());
        let name = s
            .current
            .take()
            .map_or(last.to_string(), |p| stage_name(&p));
        cut_locked(&mut s, &name);
    }

    fn stages(self) -> Vec<(String, f64, u64)> {
        self.state
            .into_inner()
            .unwrap_or_else(|e| e.into_inner())
            .stages
    }
}

fn cut_locked(s: &mut RecState, name: &str) {
    let seconds = s.last.elapsed().as_secs_f64();
    let peak = peak_kib();
    // Stages reported twice (e.g. a second dualization) add up; the peak is the max.
    if let Some(e) = s.stages.iter_mut().find(|e| e.0 == name) {
        e.1 += seconds;
        e.2 = e.2.max(peak);
    } else {
        s.stages.push((name.to_string(), seconds, peak));
    }
    reset_peak();
    s.last = Instant::now();
}

/// The table's name of a DRACO progress step.
fn stage_name(step: &str) -> String {
    match step {
        "dualize" => "dual".into(),
        "carve" => "carving".into(),
        "optimize" => "optimization".into(),
        "done" => "attach".into(),
        other => other.into(),
    }
}

/// Peak resident set (VmHWM) since the last reset, KiB.
fn peak_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        })
        .unwrap_or(0)
}

/// Resets VmHWM to the current RSS (Linux ≥ 4.0; ignored where not permitted).
fn reset_peak() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

fn parse_args() -> Result<Config, String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut config = Config {
        input: Input::Synth(1000),
        runs: 3,
        stem: true,
        quality: true,
        threads: None,
        name: String::new(),
        tsv: false,
        save_image: None,
        method: Method::Draco,
    };
    let mut input = None;
    let mut i = 0;
    let value = |i: usize| {
        args.get(i + 1)
            .cloned()
            .ok_or(format!("{} needs a value", args[i]))
    };
    while i < args.len() {
        match args[i].as_str() {
            "--synth" => {
                let n = value(i)?.parse().map_err(|e| format!("--synth: {e}"))?;
                input = Some(Input::Synth(n));
                i += 1;
            }
            "--runs" => {
                config.runs = value(i)?.parse().map_err(|e| format!("--runs: {e}"))?;
                i += 1;
            }
            "--threads" => {
                config.threads = Some(value(i)?.parse().map_err(|e| format!("--threads: {e}"))?);
                i += 1;
            }
            "--name" => {
                config.name = value(i)?;
                i += 1;
            }
            "--save-image" => {
                config.save_image = Some(PathBuf::from(value(i)?));
                i += 1;
            }
            "--method" => {
                config.method = match value(i)?.as_str() {
                    "draco" => Method::Draco,
                    "voronoi" => Method::Voronoi,
                    m => return Err(format!("--method: {m} is not draco or voronoi")),
                };
                i += 1;
            }
            "--no-stem" => config.stem = false,
            "--no-quality" => config.quality = false,
            "--tsv" => config.tsv = true,
            a if a.starts_with("--") => return Err(format!("unknown option {a}")),
            path => input = Some(Input::File(PathBuf::from(path))),
        }
        i += 1;
    }
    config.input = input.ok_or("usage: pipeline_bench IMAGE|--synth CELLS [options]")?;
    config.runs = config.runs.max(1);
    if config.name.is_empty() {
        config.name = match &config.input {
            Input::File(p) => p
                .file_name()
                .map_or("image".into(), |n| n.to_string_lossy().into()),
            Input::Synth(n) => format!("synth-{n}"),
        };
    }
    Ok(config)
}

/// What one run measured besides the stages.
struct RunFacts {
    stages: Vec<(String, f64, u64)>,
    total: f64,
    peak_kib: u64,
    summary: String,
}

fn input_volume(config: &Config) -> dracostem::Result<LabelVolume> {
    match &config.input {
        Input::File(p) => load(p, &LoadOptions::default()),
        Input::Synth(n) => Ok(dome_tissue(&SynthParams::meristem_cells(*n, 1))?.volume),
    }
}

fn one_run(config: &Config, out: &std::path::Path) -> dracostem::Result<RunFacts> {
    let start = Instant::now();
    let rec = Recorder::new();
    let volume = input_volume(config)?;
    rec.cut(match config.input {
        Input::File(_) => "load",
        Input::Synth(_) => "generate",
    });
    let adjacency = analyze(&volume, &AnalysisOptions::default(), &Progress::none())?;
    rec.cut("analysis");
    let callback = |step: &str, _: f64| {
        rec.step(step);
        true
    };
    let progress = Progress::new(&callback);
    let input = DracoInput::new(&volume, &adjacency);
    let options = DracoOptions {
        method: config.method,
        ..DracoOptions::default()
    };
    let draco = reconstruct(input, &options, &progress)?;
    rec.end_steps("attach");
    let mut mesh = draco.mesh;
    let mut stem_seconds = None;
    if config.stem {
        let image = StemImage {
            volume: &volume,
            corners: &adjacency.corners,
        };
        let mut observe = |stage: &str, _: &dracostem::mesh::TissueMesh| {
            rec.cut(&format!("stem {stage}"));
        };
        let (m, report) = enhance_observed(
            &mesh,
            Some(image),
            &StemOptions::default(),
            &Progress::none(),
            &mut observe,
        )?;
        rec.cut("stem final check");
        stem_seconds = Some(report.seconds);
        mesh = m;
    }
    let mut quality_text = String::new();
    if config.quality {
        let reference = ImageReference {
            cells: &adjacency.cells,
            corners: &adjacency.corners,
        };
        let q = compute_with_reference(&mesh, &volume, reference, &QualityOptions::default())?;
        quality_text = format!(", quality mean {:.3} min {:.3}", q.mean, q.min);
        rec.cut("quality");
    }
    let write_options = WriteOptions {
        cell_properties: None,
        ascii: false,
    };
    write_with(&mesh, out, Format::Ply, &write_options)?;
    rec.cut("write");
    let total = start.elapsed().as_secs_f64();
    let stages = rec.stages();
    let peak_kib = stages.iter().map(|s| s.2).max().unwrap_or(0);
    let summary = format!(
        "{:?} voxels ({} B/sample), {} image cells, {} meshed, {} triangles{quality_text}{}",
        volume.shape(),
        volume.data().bytes_per_sample(),
        adjacency.cells.len(),
        mesh.topology().cell_labels.len(),
        mesh.triangles.len(),
        stem_seconds.map_or(String::new(), |s| format!(", STEM {s:.2} s")),
    );
    Ok(RunFacts {
        stages,
        total,
        peak_kib,
        summary,
    })
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => 0.0,
        n if n % 2 == 1 => v[n / 2],
        n => 0.5 * (v[n / 2 - 1] + v[n / 2]),
    }
}

fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_default()
}

fn print_table(config: &Config, runs: &[RunFacts]) {
    let mut order: Vec<String> = Vec::new();
    let mut seconds: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    let mut peaks: BTreeMap<String, Vec<f64>> = BTreeMap::new();
    for run in runs {
        for (name, s, p) in &run.stages {
            if !order.contains(name) {
                order.push(name.clone());
            }
            seconds.entry(name.clone()).or_default().push(*s);
            peaks
                .entry(name.clone())
                .or_default()
                .push(*p as f64 / 1024.0);
        }
    }
    println!(
        "## {}: {} (median of {} runs)",
        config.name,
        runs[0].summary,
        runs.len()
    );
    println!("| stage | seconds | min | max | peak MiB |");
    println!("|---|---:|---:|---:|---:|");
    let row = |name: &str, v: &[f64], peak: f64| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = v.iter().copied().fold(0.0, f64::max);
        println!(
            "| {name} | {:.3} | {lo:.3} | {hi:.3} | {peak:.0} |",
            median(v.to_vec())
        );
    };
    for name in &order {
        let v = &seconds[name];
        row(name, v, median(peaks[name].clone()));
    }
    let totals: Vec<f64> = runs.iter().map(|r| r.total).collect();
    let peak = median(runs.iter().map(|r| r.peak_kib as f64 / 1024.0).collect());
    row("**end to end**", &totals, peak);
    if config.tsv {
        for name in &order {
            println!(
                "RESULT\t{}\t{name}\t{:.4}\t{:.1}",
                config.name,
                median(seconds[name].clone()),
                median(peaks[name].clone())
            );
        }
        println!(
            "RESULT\t{}\ttotal\t{:.4}\t{peak:.1}",
            config.name,
            median(totals)
        );
    }
}

fn main() {
    let config = match parse_args() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("{e}");
            std::process::exit(2);
        }
    };
    let pool = match rayon::ThreadPoolBuilder::new()
        .num_threads(config.threads.unwrap_or(0))
        .build()
    {
        Ok(p) => p,
        Err(e) => {
            eprintln!("thread pool: {e}");
            std::process::exit(1);
        }
    };
    println!(
        "# machine: {}, {} cores available, {} rayon threads, load average {}",
        cpu_model(),
        std::thread::available_parallelism().map_or(0, |n| n.get()),
        pool.current_num_threads(),
        load_average()
    );
    if let Some(path) = &config.save_image {
        let saved = input_volume(&config)
            .and_then(|v| dracostem::image::inr::write_inr(&v, path).map(|()| v));
        match saved {
            Ok(v) => println!("wrote {} ({:?} voxels)", path.display(), v.shape()),
            Err(e) => {
                eprintln!("{}: {e}", path.display());
                std::process::exit(1);
            }
        }
        return;
    }
    let out = std::env::temp_dir().join(format!("pipeline_bench_{}.ply", std::process::id()));
    let mut runs = Vec::new();
    for _ in 0..config.runs {
        match pool.install(|| one_run(&config, &out)) {
            Ok(r) => runs.push(r),
            Err(e) => {
                eprintln!("{}: {e}", config.name);
                std::process::exit(1);
            }
        }
    }
    let _ = std::fs::remove_file(&out);
    print_table(&config, &runs);
}
