//! The report's analytic-flow section: Taylor–Green and Poiseuille for each preset's physics at
//! three resolutions, with the error against the exact solution and the wall time.

use std::fmt::Write as _;
use std::path::Path;

use super::Options;
use super::analytic::{AnalyticResult, taylor_green_with};
use super::poiseuille::poiseuille_with;
use super::report::{Curve, equal_time_line, figure};

/// The three presets' physics laid over the Taylor–Green scene (which is the accurate one).
const TG_PRESETS: [(&str, &[&str]); 3] = [
    (
        "paper",
        &[
            "kernel=CubicSpline",
            "h_ratio=0.8",
            "viscous_model=Laminar",
            "shifting=Off",
        ],
    ),
    (
        "modern",
        &["shifting=Off", "h_ratio=1.3", "viscous_model=Morris"],
    ),
    ("accurate", &[]),
];

/// The three presets' physics laid over the Poiseuille scene (which is the accurate one).
const PO_PRESETS: [(&str, &[&str]); 3] = [
    (
        "paper",
        &[
            "kernel=CubicSpline",
            "h_ratio=0.8",
            "viscous_model=Laminar",
            "boundary=Dynamic(2)",
        ],
    ),
    ("modern", &["viscous_model=Morris"]),
    ("accurate", &[]),
];

/// One run of a case with a preset's physics.
struct Row {
    preset: &'static str,
    run: AnalyticResult,
}

fn edits(list: &[&str]) -> Vec<String> {
    list.iter().map(|s| s.to_string()).collect()
}

/// Runs both cases for every preset; a run that fails is reported in place of its row.
fn run_all(o: &Options, md: &mut String) -> Vec<Row> {
    let cells_tg: &[u32] = &[25, 50, 100];
    let cells_po: &[u32] = &[10, 20, 40];
    let _ = o;
    let mut rows = Vec::new();
    for (name, list) in TG_PRESETS {
        for &c in cells_tg {
            match taylor_green_with(&o.root, c, &edits(list)) {
                Ok(run) => rows.push(Row { preset: name, run }),
                Err(e) => {
                    let _ = writeln!(md, "Taylor–Green, {name}, {c}²: stopped: {e}\n");
                }
            }
        }
    }
    for (name, list) in PO_PRESETS {
        for &c in cells_po {
            match poiseuille_with(&o.root, c, &edits(list)) {
                Ok(run) => rows.push(Row { preset: name, run }),
                Err(e) => {
                    let _ = writeln!(md, "Poiseuille, {name}, d/{c}: stopped: {e}\n");
                }
            }
        }
    }
    rows
}

/// Section 7: the tables, then one run-time-against-error figure per case.
pub fn section(o: &Options, dir: &Path) -> Result<String, String> {
    eprintln!("analytic flows");
    let mut md = String::from(
        "\n## 7. Analytic flows (periodic boxes)\n\nEach preset's physics on the case's geometry: paper = cubic spline, h = 0.8 l0, the paper's laminar term (for Poiseuille with two layers of dynamic no-slip walls: ghost rows cannot make its ceiling); modern = Wendland C2, h = 1.3 l0, Morris viscosity (Poiseuille: dynamic no-slip walls with the Adami wall velocity); accurate = the scene files as they are (`scenes/taylor_green.ron`: Wendland C2 at h = 1.6 l0, the lattice-normalised Morris term `MorrisWalls(6.0)`, δ+-SPH shifting with C = 0.5 and the velocity correction; `scenes/poiseuille.ron`: modern + `MorrisWalls(6.0)`).\n\nTaylor–Green vortex, Re = 100 on the unit box, to t = 2 s: decay-rate error = |k − 8π²/Re|/(8π²/Re), k fitted to ln max|u| over t ≤ 2 s; KE error = |E(1)/E(0) − e^(−16π²/Re)| relative; max-speed error the same for max |u| at t = 1 s. Poiseuille flow between plates d = 1 mm apart (Morris et al. 1997), steady at 2 s: relative L2 of u(y) against F y (d − y)/(2ν), and the fastest particle over the exact centre speed.\n\n",
    );
    let rows = run_all(o, &mut md);
    md += "| preset | cells | wall s | decay-rate error | KE error, t = 1 s | max-speed error, t = 1 s |\n|---|---|---|---|---|---|\n";
    for r in rows.iter().filter(|r| r.run.case == "Taylor–Green") {
        let rate = r
            .run
            .decay_rate
            .map_or("–".into(), |x| format!("{:.4}", x.1));
        let _ = writeln!(
            md,
            "| {} | {} | {:.1} | {rate} | {:.4} | {:.4} |",
            r.preset, r.run.cells, r.run.wall, r.run.other, r.run.error
        );
    }
    md += "\n| preset | d/l0 | wall s | relative L2 | centre speed / exact |\n|---|---|---|---|---|\n";
    for r in rows.iter().filter(|r| r.run.case == "Poiseuille") {
        let _ = writeln!(
            md,
            "| {} | {} | {:.1} | {:.4} | {:.4} |",
            r.preset, r.run.cells, r.run.wall, r.run.error, r.run.other
        );
    }
    md += "\n";
    md += &equal_time_rows(&rows, "Taylor–Green", tg_error);
    md += &equal_time_rows(&rows, "Poiseuille", |r| r.error);
    md += "\n";
    md += &case_figure(
        dir,
        &rows,
        "Taylor–Green",
        "bench_taylor_green.png",
        tg_error,
    )?;
    md += &case_figure(dir, &rows, "Poiseuille", "bench_poiseuille.png", |r| {
        r.error
    })?;
    Ok(md)
}

/// Taylor–Green's error for the run-time figure: the larger of the decay-rate and KE errors.
fn tg_error(r: &AnalyticResult) -> f64 {
    r.decay_rate.map_or(r.other, |x| x.1.max(r.other))
}

/// The (wall time, error) points of one preset on one case.
fn points(
    rows: &[Row],
    case: &str,
    preset: &str,
    error: &impl Fn(&AnalyticResult) -> f64,
) -> Vec<(f64, f64)> {
    rows.iter()
        .filter(|r| r.run.case == case && r.preset == preset)
        .map(|r| (r.run.wall, error(&r.run)))
        .collect()
}

/// How many times lower the accurate preset's error is than the modern preset's at the same
/// wall time, at each accurate run (– where the modern runs do not span that wall time).
fn equal_time_rows(rows: &[Row], case: &str, error: impl Fn(&AnalyticResult) -> f64) -> String {
    let acc = points(rows, case, "accurate", &error);
    let modern = points(rows, case, "modern", &error);
    equal_time_line(
        &format!("{case}: modern error over accurate error"),
        &acc,
        &modern,
    )
}

/// Wall time against error of one case, one line per preset.
fn case_figure(
    dir: &Path,
    rows: &[Row],
    case: &str,
    file: &str,
    error: impl Fn(&AnalyticResult) -> f64,
) -> Result<String, String> {
    let curves: Vec<Curve> = ["paper", "modern", "accurate"]
        .iter()
        .map(|p| {
            Curve::line(
                p.to_string(),
                rows.iter()
                    .filter(|r| r.run.case == case && r.preset == *p)
                    .map(|r| (r.run.wall.max(1e-3), error(&r.run).max(1e-6)))
                    .collect(),
            )
        })
        .collect();
    let axis = if case == "Taylor–Green" {
        "larger of decay-rate and KE error"
    } else {
        "relative L2 error"
    };
    figure(
        dir,
        file,
        &format!("{case}: wall time against error"),
        ("wall time, s", axis),
        &curves,
        (true, true),
    )
}
