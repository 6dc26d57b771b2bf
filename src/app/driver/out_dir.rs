//! The output folder: created, checked for earlier results, cleared of what an earlier run or a
//! killed writer left.

use std::path::{Path, PathBuf};

use crate::app::driver::options::RunError;

/// Files a previous run leaves; their presence means results would be overwritten.
const RESULT_FILES: [&str; 2] = ["timeseries.csv", "particles.pvd"];

/// True when `file` lies in the folder `dir` (both resolved; false if either does not exist).
pub fn same_dir(file: &Path, dir: &Path) -> bool {
    match (
        file.parent().map(|p| {
            if p.as_os_str().is_empty() {
                Path::new(".")
            } else {
                p
            }
        }),
        dir.canonicalize(),
    ) {
        (Some(p), Ok(d)) => p.canonicalize().is_ok_and(|p| p == d),
        _ => false,
    }
}

/// Removes the hidden temporaries (`.NAME.PID.tmp`) of writers that no longer run, which a
/// kill -9 during an atomic write leaves; returns what it removed. Only where `/proc` tells
/// which processes are alive.
pub fn remove_stale_temporaries(dir: &Path) -> Vec<PathBuf> {
    let mut removed = Vec::new();
    if !Path::new("/proc/self").exists() {
        return removed;
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return removed;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(stem) = name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp")) else {
            continue;
        };
        let Some(pid) = stem.rsplit('.').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id()
            && !Path::new(&format!("/proc/{pid}")).exists()
            && std::fs::remove_file(e.path()).is_ok()
        {
            removed.push(e.path());
        }
    }
    removed
}

/// Removes what an earlier run wrote into `dir` (snapshots, figures, CSVs, failure states);
/// returns what it removed. Checkpoints stay: they are inputs of `--resume`.
pub fn remove_previous_results(dir: &Path) -> Vec<PathBuf> {
    let ours = |n: &str| {
        (n.starts_with("particles_") && (n.ends_with(".vtu") || n.ends_with(".png")))
            || [
                "particles.pvd",
                "timeseries.csv",
                "gauges.csv",
                "front.png",
                "failure.vtu",
                "last_good.vtu",
                "interrupted.vtu",
            ]
            .contains(&n)
    };
    let mut removed = Vec::new();
    for e in std::fs::read_dir(dir).into_iter().flatten().flatten() {
        if ours(&e.file_name().to_string_lossy()) && std::fs::remove_file(e.path()).is_ok() {
            removed.push(e.path());
        }
    }
    removed.sort();
    removed
}

/// Creates the output folder, refusing to overwrite earlier results unless forced.
pub fn prepare_out_dir(dir: &Path, force: bool) -> Result<(), RunError> {
    std::fs::create_dir_all(dir).map_err(|e| {
        RunError::Input(format!(
            "cannot create the output folder {}: {e}",
            dir.display()
        ))
    })?;
    if !force
        && let Some(f) = RESULT_FILES
            .iter()
            .map(|f| dir.join(f))
            .find(|p| p.exists())
    {
        return Err(RunError::Input(format!(
            "{} already holds results ({}): pass --force to overwrite them, or --out another folder",
            dir.display(),
            f.display()
        )));
    }
    let probe = dir.join(".sph-ecs-write-test");
    std::fs::write(&probe, b"")
        .and_then(|_| std::fs::remove_file(&probe))
        .map_err(|e| {
            RunError::Input(format!(
                "the output folder {} is not writable: {e}",
                dir.display()
            ))
        })
}
