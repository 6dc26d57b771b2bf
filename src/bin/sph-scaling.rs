//! The scaling table: throughput of the benchmark dam break (cubic spline, h = 1.4 l0, artificial
//! viscosity, Fourtakas δ-SPH) from 10k to 1M fluid particles on 1 and 2 threads, with peak memory.
//!
//! `cargo run --release --bin sph-scaling -- --out bench-out/` prints the table and writes
//! `scaling.csv` and `scaling.png` (ns per particle-evaluation against particles) there.
//! Each measurement runs in a child process of this binary, so its peak RSS is its own.

use anyhow::{Context, Result, bail};
use clap::Parser;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use sph_ecs::app::simulation::Simulation;
use sph_ecs::numerics::solver_arrays::{NeighbourMode, SolverArrays};
use sph_ecs::output::plot::{Series, SeriesStyle, plot_xy};
use sph_ecs::perf::{
    cpu_seconds, dam_break_scene, modern_dam_break_scene, paper_scene, peak_rss_bytes,
    per_side_for, stage_times, yardstick,
};

/// Command-line options of the scaling run.
#[derive(Parser, Debug)]
#[command(
    name = "sph-scaling",
    about = "SPH dam-break scaling table (CSV + PNG)"
)]
struct Args {
    /// Output folder for scaling.csv and scaling.png.
    #[arg(long, default_value = "bench-out")]
    out: PathBuf,
    /// Fluid particle counts (k and m suffixes allowed).
    #[arg(long, value_delimiter = ',', default_value = "10k,40k,160k,640k,1m")]
    sizes: Vec<String>,
    /// Thread counts, one rayon pool each.
    #[arg(long, value_delimiter = ',', default_value = "1,2")]
    threads: Vec<usize>,
    /// Timed wall seconds per measurement (at least 3 steps are timed).
    #[arg(long, default_value_t = 4.0)]
    seconds: f64,
    /// Measurements of each (size, threads) pair, interleaved across thread counts; the table
    /// gives the median and the range (this machine's speed drifts by up to ±30 % over minutes).
    #[arg(long, default_value_t = 3)]
    repeat: usize,
    /// Untimed steps before timing.
    #[arg(long, default_value_t = 5)]
    warmup: usize,
    /// Neighbour search: `lists` (default skin), `lists:SKIN` (skin / support) or `cells`.
    #[arg(long, default_value = "lists")]
    neighbours: String,
    /// Instead of the table, print the best time of each stage for these fluid counts.
    #[arg(long)]
    stages: bool,
    /// Repetitions of --stages.
    #[arg(long, default_value_t = 20)]
    reps: usize,
    /// The yardstick binary (../shared/bench/wcsph_ref): run interleaved with each measurement at
    /// the same size and thread count; the table gives sph-ecs's fluid-evaluation rate over its.
    #[arg(long)]
    baseline: Option<PathBuf>,
    /// The physics measured: `bench` (cubic spline h = 1.4 l0, α = 0.02, Fourtakas δ = 0.1, ghost
    /// rows) or `modern` (scenes/dambreak_modern.ron: Wendland C2, dynamic walls).
    #[arg(long, default_value = "bench", value_parser = ["bench", "modern"])]
    physics: String,
    /// Copy the arrays back into the components every step, as `Simulation::step` does by
    /// default; without it the child runs like `sph-ecs` (components written for outputs only).
    #[arg(long)]
    eager: bool,
    /// Internal: run one measurement (fluid per side, threads) and print its CSV row.
    #[arg(long, num_args = 2, hide = true)]
    child: Option<Vec<usize>>,
}

/// One measured row.
struct Row {
    fluid: usize,
    particles: usize,
    threads: usize,
    steps: usize,
    seconds: f64,
    peak_rss: u64,
    /// The yardstick's fluid-evaluation rate and sph-ecs's over it (medians of the interleaved
    /// pairs), with `--baseline`.
    yardstick: Option<(f64, f64)>,
}

impl Row {
    fn evals_per_s(&self) -> f64 {
        2.0 * self.particles as f64 * self.steps as f64 / self.seconds
    }
    fn ns_per_eval(&self) -> f64 {
        1e9 / self.evals_per_s()
    }
    /// Wall ns per fluid particle and evaluation: ghosts cost almost nothing and their share falls
    /// from 36 % at 10k to 5 % at 1M, which raises the all-particle figure at large sizes.
    fn ns_per_fluid_eval(&self) -> f64 {
        self.ns_per_eval() * self.particles as f64 / self.fluid as f64
    }
    fn fluid_evals_per_s(&self) -> f64 {
        2.0 * self.fluid as f64 * self.steps as f64 / self.seconds
    }
    fn bytes_per_particle(&self) -> f64 {
        self.peak_rss as f64 / self.particles as f64
    }
}

fn parse_count(s: &str) -> Result<u64> {
    let s = s.trim().to_lowercase();
    let (num, mul) = if let Some(n) = s.strip_suffix('k') {
        (n, 1e3)
    } else if let Some(n) = s.strip_suffix('m') {
        (n, 1e6)
    } else {
        (s.as_str(), 1.0)
    };
    let v: f64 = num.parse().with_context(|| format!("bad size `{s}`"))?;
    Ok((v * mul).round() as u64)
}

/// Runs one measurement in this process; prints `fluid,particles,threads,steps,seconds,rss`.
fn parse_mode(s: &str) -> Result<NeighbourMode> {
    Ok(match s {
        "cells" => NeighbourMode::Cells,
        "lists" => NeighbourMode::default(),
        _ => match s.strip_prefix("lists:") {
            Some(skin) => NeighbourMode::Lists {
                skin: skin.parse().with_context(|| format!("bad skin `{skin}`"))?,
            },
            None => bail!("--neighbours must be cells, lists or lists:SKIN, got `{s}`"),
        },
    })
}

fn child(per_side: u32, threads: usize, args: &Args) -> Result<()> {
    let (seconds, warmup) = (args.seconds, args.warmup);
    let mode = parse_mode(&args.neighbours)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    pool.install(|| -> Result<()> {
        let mut sim = Simulation::new(&bench_scene(&args.physics, per_side));
        sim.world.resource_mut::<SolverArrays>().mode = mode;
        sim.set_lazy_components(!args.eager);
        let rss_built = peak_rss_bytes().unwrap_or(0);
        for _ in 0..warmup {
            sim.step().map_err(|f| anyhow::anyhow!("{f}"))?;
        }
        let cpu0 = cpu_seconds().unwrap_or(0.0);
        let t = Instant::now();
        let mut steps = 0;
        let mut times = Vec::new();
        while steps < 3 || t.elapsed().as_secs_f64() < seconds {
            let t1 = Instant::now();
            sim.step().map_err(|f| anyhow::anyhow!("{f}"))?;
            times.push(t1.elapsed().as_secs_f64());
            steps += 1;
        }
        times.sort_by(f64::total_cmp);
        let secs = t.elapsed().as_secs_f64();
        let cpu = cpu_seconds().unwrap_or(0.0) - cpu0;
        let info = sim.info();
        let lists = &sim.world.resource::<SolverArrays>().lists;
        let per_eval = 1e9 / (2.0 * info.total() as f64);
        let solver = sim.world.resource::<SolverArrays>().heap_bytes();
        eprintln!(
            "peak RSS after building the world {:.0} B/particle; solver arrays, lists and grid {:.0} B/particle",
            rss_built as f64 / info.total() as f64,
            solver as f64 / info.total() as f64
        );
        eprintln!(
            "rebuilds {} reuses {}; ns per particle-evaluation: cpu {:.1}, best step {:.1}, median step {:.1}",
            lists.rebuilds,
            lists.reuses,
            cpu * per_eval / steps as f64,
            times[0] * per_eval,
            times[times.len() / 2] * per_eval,
        );
        println!(
            "{},{},{},{},{},{}",
            info.fluid,
            info.total(),
            threads,
            steps,
            secs,
            peak_rss_bytes().unwrap_or(0)
        );
        Ok(())
    })
}

/// One measurement in a child process of this binary, so its peak RSS is its own.
fn measure(
    exe: &std::path::Path,
    per_side: u32,
    threads: usize,
    args: &Args,
    size: &str,
) -> Result<Row> {
    let out = Command::new(exe)
        .args(["--child", &per_side.to_string(), &threads.to_string()])
        .args(["--seconds", &args.seconds.to_string()])
        .args(["--warmup", &args.warmup.to_string()])
        .args(["--neighbours", &args.neighbours])
        .args(["--physics", &args.physics])
        .args(args.eager.then_some("--eager"))
        .output()?;
    if !out.status.success() {
        bail!(
            "measurement {size} × {threads} threads failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let text = String::from_utf8(out.stdout)?;
    let f: Vec<&str> = text.trim().split(',').collect();
    if f.len() != 6 {
        bail!("unexpected child output `{text}`");
    }
    Ok(Row {
        fluid: f[0].parse()?,
        particles: f[1].parse()?,
        threads: f[2].parse()?,
        steps: f[3].parse()?,
        seconds: f[4].parse()?,
        peak_rss: f[5].parse()?,
        yardstick: None,
    })
}

/// The benchmark scene of `physics` with `per_side` fluid particles per side.
fn bench_scene(physics: &str, per_side: u32) -> sph_ecs::scene::Scene {
    match physics {
        "modern" => modern_dam_break_scene(per_side),
        _ => dam_break_scene(per_side),
    }
}

/// Prints where one step's time goes, stage by stage, on one thread.
fn stages(args: &Args) -> Result<()> {
    let mode = parse_mode(&args.neighbours)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(*args.threads.first().unwrap_or(&1))
        .build()?;
    for size in &args.sizes {
        // `paper` is scenes/dambreak.ron itself (h = 0.8 l0, 1545 particles).
        let scene = if size == "paper" {
            paper_scene()
        } else {
            dam_break_scene(per_side_for(parse_count(size)?))
        };
        pool.install(|| -> Result<()> {
            let mut sim = Simulation::new(&scene);
            sim.world.resource_mut::<SolverArrays>().mode = mode;
            sim.set_lazy_components(!args.eager);
            for _ in 0..args.warmup {
                sim.step().map_err(|f| anyhow::anyhow!("{f}"))?;
            }
            let n = sim.info().total() as f64;
            println!(
                "{} fluid, {} particles, {} thread(s), {}: best of {} reps, ns per particle",
                sim.info().fluid,
                n,
                pool.current_num_threads(),
                args.neighbours,
                args.reps
            );
            for (name, t) in stage_times(&mut sim, args.reps) {
                println!("  {name:<34} {:>9.1}", t * 1e9 / n);
            }
            Ok(())
        })?;
    }
    Ok(())
}

/// Runs the mode the arguments ask for: one child measurement, the stage times or the table.
fn main() -> Result<()> {
    let args = Args::parse();
    if let Some(c) = &args.child {
        return child(c[0] as u32, c[1], &args);
    }
    if args.stages {
        return stages(&args);
    }
    scaling(&args)
}

/// The scaling table: measures every size on every thread count, prints the table and writes
/// scaling.csv and scaling.png.
fn scaling(args: &Args) -> Result<()> {
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create {}", args.out.display()))?;
    let exe = std::env::current_exe()?;
    print_header(args.repeat.max(1));
    let mut rows = Vec::new();
    let mut ranges = Vec::new();
    for size in &args.sizes {
        for (row, range) in measure_size(&exe, size, args)? {
            rows.push(row);
            ranges.push(range);
        }
    }
    let csv_path = write_csv(&args.out, &rows, &ranges)?;
    let pngs = write_png(&args.out, &rows)?;
    let names: Vec<String> = pngs.iter().map(|p| p.display().to_string()).collect();
    println!("wrote {} and {}", csv_path.display(), names.join(", "));
    Ok(())
}

/// Measures one size `repeat` times on each thread count (and the yardstick beside each run
/// with `--baseline`); prints and returns each count's median row with its throughput range.
fn measure_size(exe: &Path, size: &str, args: &Args) -> Result<Vec<(Row, (f64, f64))>> {
    let per_side = per_side_for(parse_count(size)?);
    let n = args.threads.len();
    let mut runs: Vec<Vec<Row>> = (0..n).map(|_| Vec::new()).collect();
    let mut yard: Vec<Vec<(f64, f64)>> = (0..n).map(|_| Vec::new()).collect();
    // Interleaved, so a drift of the machine's speed falls on every thread count alike.
    for _ in 0..args.repeat.max(1) {
        for (k, &threads) in args.threads.iter().enumerate() {
            let row = measure(exe, per_side, threads, args, size)?;
            if let Some(bin) = &args.baseline {
                let y = yardstick::run_yardstick(bin, per_side, threads, row.steps)?;
                yard[k].push((
                    y.fluid_evals_per_s,
                    row.fluid_evals_per_s() / y.fluid_evals_per_s,
                ));
                eprintln!("{size} × {threads}: yardstick load {:.2}", y.loadavg);
            }
            runs[k].push(row);
        }
    }
    let mut one_thread: Option<f64> = None;
    let mut medians = Vec::new();
    for (k, mut measured) in runs.into_iter().enumerate() {
        measured.sort_by(|a, b| a.evals_per_s().total_cmp(&b.evals_per_s()));
        let (lo, hi) = (
            measured[0].evals_per_s(),
            measured[measured.len() - 1].evals_per_s(),
        );
        let mut row = measured.swap_remove(measured.len() / 2);
        row.yardstick = median_pair(&mut yard[k]);
        if args.threads[k] == 1 {
            one_thread = Some(row.evals_per_s());
        }
        let speedup = one_thread.map_or(String::from("-"), |b| {
            format!("{:.2}", row.evals_per_s() / b)
        });
        print_row(&row, &speedup, (lo, hi));
        medians.push((row, (lo, hi)));
    }
    Ok(medians)
}

/// The median yardstick rate and the median ratio, each over the interleaved pairs.
fn median_pair(pairs: &mut [(f64, f64)]) -> Option<(f64, f64)> {
    if pairs.is_empty() {
        return None;
    }
    let mid = pairs.len() / 2;
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    let rate = pairs[mid].0;
    pairs.sort_by(|a, b| a.1.total_cmp(&b.1));
    Some((rate, pairs[mid].1))
}

/// Prints the table's column headings.
fn print_header(repeat: usize) {
    println!(
        "{:>9} {:>9} {:>7} {:>6} {:>14} {:>12} {:>11} {:>10} {:>8} {:>8} {:>9} {:>8}   (range of {} runs)",
        "fluid",
        "particles",
        "threads",
        "steps",
        "p-evals/s",
        "ns/p-eval",
        "ns/fluid-ev",
        "peak MiB",
        "B/part",
        "speedup",
        "yard-ev/s",
        "ratio",
        repeat
    );
}

/// Prints one row of the table.
fn print_row(row: &Row, speedup: &str, (lo, hi): (f64, f64)) {
    println!(
        "{:>9} {:>9} {:>7} {:>6} {:>14.4e} {:>12.1} {:>11.1} {:>10.1} {:>8.0} {:>8} {:>9} {:>8}   ({:.2e}..{:.2e})",
        row.fluid,
        row.particles,
        row.threads,
        row.steps,
        row.evals_per_s(),
        row.ns_per_eval(),
        row.ns_per_fluid_eval(),
        row.peak_rss as f64 / (1 << 20) as f64,
        row.bytes_per_particle(),
        speedup,
        row.yardstick
            .map_or(String::from("-"), |(y, _)| format!("{y:.3e}")),
        row.yardstick
            .map_or(String::from("-"), |(_, r)| format!("{r:.3}")),
        lo,
        hi
    );
}

/// Writes `out/scaling.csv`, one line per row with its throughput range; returns its path.
fn write_csv(out: &Path, rows: &[Row], ranges: &[(f64, f64)]) -> Result<PathBuf> {
    let mut csv = String::from(
        "fluid,particles,threads,steps,seconds,particle_evals_per_s,ns_per_particle_eval,peak_rss_bytes,bytes_per_particle,min_evals_per_s,max_evals_per_s,ns_per_fluid_eval,yardstick_fluid_evals_per_s,ratio_to_yardstick\n",
    );
    for (r, (lo, hi)) in rows.iter().zip(ranges) {
        csv.push_str(&format!(
            "{},{},{},{},{:.6},{:.6e},{:.3},{},{:.1},{lo:.6e},{hi:.6e},{:.3},{},{}\n",
            r.fluid,
            r.particles,
            r.threads,
            r.steps,
            r.seconds,
            r.evals_per_s(),
            r.ns_per_eval(),
            r.peak_rss,
            r.bytes_per_particle(),
            r.ns_per_fluid_eval(),
            r.yardstick
                .map_or(String::new(), |(y, _)| format!("{y:.6e}")),
            r.yardstick
                .map_or(String::new(), |(_, q)| format!("{q:.4}")),
        ));
    }
    let csv_path = out.join("scaling.csv");
    std::fs::write(&csv_path, csv)?;
    Ok(csv_path)
}

/// Draws `out/scaling.png`, ns per fluid-particle evaluation against fluid particles with one
/// line per thread count (and the yardstick's beside them), and with `--baseline` also
/// `out/ratio.png`, sph-ecs's rate over the yardstick's; returns the paths.
fn write_png(out: &Path, rows: &[Row]) -> Result<Vec<PathBuf>> {
    let mut threads: Vec<usize> = rows.iter().map(|r| r.threads).collect();
    threads.sort_unstable();
    threads.dedup();
    let per_thread = |t: usize, f: &dyn Fn(&Row) -> Option<f64>| -> Vec<(f64, f64)> {
        rows.iter()
            .filter(|r| r.threads == t)
            .filter_map(|r| f(r).map(|y| (r.fluid as f64, y)))
            .collect()
    };
    let mut sets: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    let mut ratios: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for &t in &threads {
        sets.push((
            format!("sph-ecs, {t} thread(s)"),
            per_thread(t, &|r| Some(r.ns_per_fluid_eval())),
        ));
        let yard = per_thread(t, &|r| r.yardstick.map(|(y, _)| 1e9 / y));
        if !yard.is_empty() {
            sets.push((format!("yardstick, {t} thread(s)"), yard));
            ratios.push((
                format!("{t} thread(s)"),
                per_thread(t, &|r| r.yardstick.map(|(_, q)| q)),
            ));
        }
    }
    let png = out.join("scaling.png");
    draw(
        &png,
        "sph-ecs dam break: cost per fluid-particle evaluation",
        "ns per fluid-particle evaluation",
        &sets,
        true,
    )?;
    let mut paths = vec![png];
    if !ratios.is_empty() {
        let png = out.join("ratio.png");
        let title = "sph-ecs fluid-evaluation rate over the yardstick's, interleaved";
        draw(&png, title, "sph-ecs rate / yardstick rate", &ratios, false)?;
        paths.push(png);
    }
    Ok(paths)
}

/// One log-x plot of `sets` against fluid particles.
fn draw(
    png: &Path,
    title: &str,
    y: &str,
    sets: &[(String, Vec<(f64, f64)>)],
    log_y: bool,
) -> Result<()> {
    let series: Vec<Series> = sets
        .iter()
        .map(|(l, p)| Series {
            label: l,
            points: p,
            style: SeriesStyle::Line,
        })
        .collect();
    plot_xy(png, title, "fluid particles", y, &series, true, log_y)?;
    Ok(())
}
