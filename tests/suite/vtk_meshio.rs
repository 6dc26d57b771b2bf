//! Reads `.vtu` files written by `write_vtu` (the binary default and ASCII) back with the
//! third-party Python reader meshio, so the files are known to open outside this crate (ParaView
//! uses the same VTK XML format).
//!
//! Ignored by default, as it needs Python's meshio (`pip install meshio`); run it with
//! `cargo test --release --test suite -- vtk_meshio:: --ignored`, as .ci/run does. tests/suite/vtu_reader.rs
//! checks the same files with a Rust reader on every `cargo test`.

use std::path::Path;
use std::process::Command;

use glam::DVec2;
use sph_ecs::ecs::components::Kind;
use sph_ecs::output::Snapshot;
use sph_ecs::output::vtk::{VtkFormat, write_vtu};

/// `n` particles of all three kinds with distinct, non-round values.
fn snapshot(n: usize) -> Snapshot {
    let kinds = [Kind::Fluid, Kind::Wall, Kind::Ghost];
    let mut s = Snapshot {
        time: 0.0505,
        tn: 0.5,
        ..Snapshot::default()
    };
    for i in 0..n {
        let f = i as f64;
        s.position
            .push(DVec2::new(0.1 * f + 1.0 / 3.0, 0.05 * f * f));
        s.velocity.push(DVec2::new(0.7 * f - 2.0, 1.0 / (f + 1.0)));
        s.density.push(1000.0 + 0.37 * f - 1e-9 * f * f);
        s.pressure.push(9810.0 * (0.55 - 0.05 * f) + 1.0 / 7.0);
        s.kind.push(kinds[i % 3]);
        s.free_surface.push(i % 3 == 0 && i % 2 == 0);
    }
    s
}

/// Reports that python3 or meshio is missing: a failure unless SPH_ECS_SKIP_MESHIO=1.
fn missing(what: &str) {
    let msg = format!("{what}; install Python 3 and run `pip install meshio` to run this test");
    if std::env::var("SPH_ECS_SKIP_MESHIO").as_deref() == Ok("1") {
        eprintln!("note: skipping the meshio check ({msg}); SPH_ECS_SKIP_MESHIO=1 is set");
    } else {
        panic!("{msg} (or set SPH_ECS_SKIP_MESHIO=1 to skip it)");
    }
}

/// The number after `"key": ` in the script's JSON output.
fn json_number(json: &str, key: &str) -> f64 {
    let pat = format!("\"{key}\": ");
    let start = json
        .find(&pat)
        .unwrap_or_else(|| panic!("no {key} in {json}"))
        + pat.len();
    let rest = &json[start..];
    let end = rest.find([',', '}']).unwrap_or(rest.len());
    rest[..end].trim().parse().unwrap()
}

/// The `[components, sum]` pair the script printed for field `name`.
fn json_field(json: &str, name: &str) -> (usize, f64) {
    let pat = format!("\"{name}\": [");
    let start = json
        .find(&pat)
        .unwrap_or_else(|| panic!("no field {name} in {json}"))
        + pat.len();
    let rest = &json[start..];
    let body = &rest[..rest.find(']').unwrap()];
    let (n, sum) = body.split_once(',').unwrap();
    (n.trim().parse().unwrap(), sum.trim().parse().unwrap())
}

#[test]
#[ignore = "needs Python's meshio: cargo test --release --test suite -- vtk_meshio:: --ignored"]
fn meshio_reads_what_write_vtu_wrote() {
    // Twelve particles, and enough for arrays of several compressed blocks.
    for n in [12, 3 * 8192 + 5] {
        for format in [VtkFormat::Binary, VtkFormat::Ascii] {
            if !meshio_reads(&snapshot(n), format) {
                return;
            }
        }
    }
}

/// What a file of `format` holds for `x`: Float32 in binary, the exact value in ASCII.
fn stored(x: f64, format: VtkFormat) -> f64 {
    match format {
        VtkFormat::Binary => f64::from(x as f32),
        VtkFormat::Ascii => x,
    }
}

/// Checks meshio's reading of `snap` written in `format`; false when meshio is missing.
fn meshio_reads(snap: &Snapshot, format: VtkFormat) -> bool {
    let dir = tempfile::tempdir().unwrap();
    let vtu = dir.path().join("snap.vtu");
    write_vtu(&vtu, snap, format).unwrap();

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_vtu.py");
    let out = match Command::new("python3").arg(&script).arg(&vtu).output() {
        Ok(out) => out,
        Err(e) => {
            missing(&format!("cannot run python3 ({e})"));
            return false;
        }
    };
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The script exits with 3 when `import meshio` fails.
    if out.status.code() == Some(3) {
        missing("python3 cannot import meshio");
        return false;
    }
    assert!(
        out.status.success(),
        "read_vtu.py failed on {format:?}: {stderr}"
    );
    let json = String::from_utf8(out.stdout).unwrap();

    assert_eq!(json_number(&json, "points"), snap.len() as f64);
    assert_eq!(json_number(&json, "cells"), snap.len() as f64);
    let coords: Vec<f64> = snap
        .position
        .iter()
        .flat_map(|p| [p.x, p.y])
        .map(|x| stored(x, format))
        .collect();
    let label = format!("{format:?} points");
    assert_sum(&label, &coords, json_number(&json, "points_sum"));
    // Exactly our five point-data arrays.
    assert_eq!(json.matches('[').count(), 5, "{json}");

    let vel: Vec<f64> = snap
        .velocity
        .iter()
        .flat_map(|v| [v.x, v.y, 0.0])
        .map(|x| stored(x, format))
        .collect();
    let density: Vec<f64> = snap.density.iter().map(|&x| stored(x, format)).collect();
    let pressure: Vec<f64> = snap.pressure.iter().map(|&x| stored(x, format)).collect();
    let kind: Vec<f64> = snap.kind.iter().map(|k| f64::from(k.code())).collect();
    let free: Vec<f64> = snap
        .free_surface
        .iter()
        .map(|&f| f64::from(u8::from(f)))
        .collect();
    let expected: [(&str, usize, &[f64]); 5] = [
        ("velocity", 3, &vel),
        ("density", 1, &density),
        ("pressure", 1, &pressure),
        ("kind", 1, &kind),
        ("free_surface", 1, &free),
    ];
    for (name, components, values) in expected {
        let (n, sum) = json_field(&json, name);
        assert_eq!(n, components, "{name} components");
        assert_sum(&format!("{format:?} {name}"), values, sum);
    }
    true
}

/// The sum meshio read equals the sum of the values written, relative to the sum of their
/// magnitudes, so mixed signs cannot defeat the tolerance.
fn assert_sum(label: &str, values: &[f64], got: f64) {
    let want: f64 = values.iter().sum();
    let scale: f64 = values
        .iter()
        .map(|v| v.abs())
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    assert!(
        (got - want).abs() <= 1e-12 * scale,
        "{label}: meshio sum {got}, written {want}"
    );
}
