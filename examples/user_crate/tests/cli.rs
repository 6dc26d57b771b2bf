//! The wave-tank program end to end, through its binary: the outputs of a run, the plan naming
//! this crate's systems, and a bit-identical resume from a checkpoint that holds our paddle state.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The crate's scene.
fn scene() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/wave_tank.ron")
}

/// Runs `wave-tank` on the scene, quietly, with `args`; panics unless it exits with 0.
fn wave_tank(args: &[&str]) -> Output {
    let out = Command::new(env!("CARGO_BIN_EXE_wave-tank"))
        .arg(scene())
        .args(["--quiet", "--threads", "2"])
        .args(args)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{args:?}: {out:?}");
    out
}

/// The names of the snapshot files of `dir` ending in `ext`.
fn snapshots(dir: &Path, ext: &str) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("particles_") && n.ends_with(ext))
        .collect();
    v.sort();
    v
}

#[test]
fn a_short_run_writes_snapshots_figures_and_csv() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("run");
    wave_tank(&[
        "--out",
        out.to_str().unwrap(),
        "--set",
        "end=Seconds(0.02)",
        "--set",
        "snapshots=[Seconds(0.0), Seconds(0.02)]",
    ]);
    for f in ["timeseries.csv", "gauges.csv", "particles.pvd"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert_eq!(snapshots(&out, ".vtu").len(), 2);
    assert_eq!(snapshots(&out, ".png").len(), 2);
    let gauges = std::fs::read_to_string(out.join("gauges.csv")).unwrap();
    let header = gauges.lines().next().unwrap();
    assert!(header.starts_with("t_s,eta_near_m,eta_mid_m,p_floor_mid_Pa,obstacle0_Fx"));
    // A row every 100 steps of 1e-4 s, the first at t = 0.
    assert!(gauges.lines().count() >= 3, "{gauges}");
}

#[test]
fn the_plan_names_the_paddle_the_wall_term_and_the_quintic_kernel() {
    let out = wave_tank(&["--plan"]);
    let plan = String::from_utf8(out.stdout).unwrap();
    for s in [
        "runs     move_paddle (user: obstacle 0 moves as a piston",
        "[paddle]",
        "runs     interactions<Quintic,",
        "repulsive wall (Monaghan 1994)",
        "gather_column<PaddleStart> (paddle_start)",
        "writeback_column<PaddleStart> (paddle_start)",
    ] {
        assert!(plan.contains(s), "`{s}` not in the plan:\n{plan}");
    }
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let (full, part) = (dir.path().join("full"), dir.path().join("part"));
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["--out", out.to_str().unwrap()];
        args.extend(["--set", "snapshots=[Seconds(0.04)]"]);
        args.extend(extra);
        wave_tank(&args);
    };
    run(&full, &["--set", "end=Seconds(0.04)"]);
    run(
        &part,
        &["--set", "end=Seconds(0.02)", "--checkpoint-every", "50"],
    );
    let ck = part.join("checkpoint.sphck");
    // The checkpoint names our particle state among the fields it saved.
    let bytes = std::fs::read(&ck).unwrap();
    assert!(bytes.windows(12).any(|w| w == b"paddle_start"));
    run(
        &part,
        &[
            "--set",
            "end=Seconds(0.04)",
            "--resume",
            ck.to_str().unwrap(),
        ],
    );
    // (timeseries.csv of the resumed run keeps the first run's row at its end, 0.02 s.)
    let vtu = snapshots(&full, ".vtu");
    assert_eq!(vtu.len(), 1, "{vtu:?}");
    assert_eq!(snapshots(&part, ".vtu"), vtu);
    for f in [vtu[0].as_str(), "gauges.csv"] {
        let (a, b) = (full.join(f), part.join(f));
        assert!(
            std::fs::read(&a).unwrap() == std::fs::read(&b).unwrap(),
            "{f} differs"
        );
    }
}
