//! The yardstick of ../shared/bench/: a plain structure-of-arrays WCSPH binary run at the
//! benchmark's size and thread count, so sph-ecs's throughput can be given as a ratio measured
//! in the same minute (this machine's absolute speed drifts by up to 1.5×).

use anyhow::{Context, Result, bail};
use std::path::Path;
use std::process::Command;

/// What one run of the yardstick printed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct YardstickRun {
    /// Fluid particles.
    pub fluid: u64,
    /// Fluid-particle evaluations per second (two per symplectic step).
    pub fluid_evals_per_s: f64,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// The 1-minute load average it printed.
    pub loadavg: f64,
}

/// Runs `exe` on the benchmark dam break with `per_side` fluid particles per side of the 0.1 m
/// column (l0 = 0.1/per_side), the bench physics (cubic spline, h = 1.4 l0, symplectic, α = 0.02,
/// δ = 0.1), `threads` threads and `steps` steps.
pub fn run_yardstick(
    exe: &Path,
    per_side: u32,
    threads: usize,
    steps: usize,
) -> Result<YardstickRun> {
    let dx = 0.1 / per_side as f64;
    let out = Command::new(exe)
        .args([
            "--dx",
            &format!("{dx:e}"),
            "--hfac",
            "1.4",
            "--integ",
            "symp",
        ])
        .args(["--alpha", "0.02", "--delta", "0.1"])
        .args([
            "--threads",
            &threads.to_string(),
            "--steps",
            &steps.to_string(),
        ])
        .output()
        .with_context(|| format!("cannot run the yardstick {}", exe.display()))?;
    if !out.status.success() {
        bail!(
            "the yardstick failed ({}): {}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
    }
    parse_yardstick(&String::from_utf8_lossy(&out.stdout))
}

/// Reads the `key value` pairs the yardstick prints on stdout.
pub fn parse_yardstick(text: &str) -> Result<YardstickRun> {
    let words: Vec<&str> = text.split_whitespace().collect();
    let value = |key: &str| -> Result<f64> {
        let i = words
            .iter()
            .position(|w| *w == key)
            .with_context(|| format!("the yardstick printed no `{key}`"))?;
        let v = words
            .get(i + 1)
            .with_context(|| format!("`{key}` has no value"))?;
        v.parse::<f64>()
            .with_context(|| format!("`{key}` is `{v}`, not a number"))
    };
    if value_str(&words, "finite").is_some_and(|f| f != "true") {
        bail!("the yardstick's run did not stay finite");
    }
    Ok(YardstickRun {
        fluid: value("nfluid")? as u64,
        // The symplectic scheme evaluates the forces twice per step.
        fluid_evals_per_s: 2.0 * value("fluid_particle_steps_per_s")?,
        wall_s: value("wall_s")?,
        loadavg: value("loadavg")?,
    })
}

/// The word after `key`, if any.
fn value_str<'a>(words: &[&'a str], key: &str) -> Option<&'a str> {
    let i = words.iter().position(|w| *w == key)?;
    words.get(i + 1).copied()
}

#[cfg(test)]
mod tests {
    use super::*;

    const PRINTED: &str = "nfluid 40000 ntotal 45418 steps 20 evals 40 t_end 0.0002 wall_s 0.964 \
        (sort 0.149 eval 0.695 integ 0.120) process_cpu_s 0.49 finite true loadavg 1.86\n\
        steps_per_s 20.7 fluid_particle_steps_per_s 8.296e5 total_particle_steps_per_s 9.420e5\n";

    #[test]
    fn reads_the_fluid_evaluation_rate_as_two_per_step() {
        let r = parse_yardstick(PRINTED).unwrap();
        assert_eq!(r.fluid, 40_000);
        assert_eq!(r.fluid_evals_per_s, 2.0 * 8.296e5);
        assert_eq!((r.wall_s, r.loadavg), (0.964, 1.86));
    }

    #[test]
    fn a_diverged_run_or_a_missing_rate_is_an_error() {
        assert!(parse_yardstick(&PRINTED.replace("finite true", "finite false")).is_err());
        let cut = PRINTED.replace("fluid_particle_steps_per_s 8.296e5", "");
        let e = parse_yardstick(&cut).unwrap_err().to_string();
        assert!(e.contains("fluid_particle_steps_per_s"), "{e}");
    }
}
