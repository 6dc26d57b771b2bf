//! Reads a `.vtu` written by `write_vtu` back with the third-party Python reader meshio, so the
//! files are known to open outside this crate (ParaView uses the same VTK XML format).
//!
//! Ignored by default, as it needs Python's meshio (`pip install meshio`); run it with
//! `cargo test --release --test vtk_meshio -- --ignored`, as .ci/run does. tests/vtu_reader.rs
//! checks the same files with a Rust reader on every `cargo test`.

use std::path::Path;
use std::process::Command;

use glam::DVec2;
use sph_ecs::ecs::components::Kind;
use sph_ecs::output::{Snapshot, vtk::write_vtu};

/// Twelve particles of all three kinds with distinct, non-round values.
fn snapshot() -> Snapshot {
    let kinds = [Kind::Fluid, Kind::Wall, Kind::Ghost];
    let mut s = Snapshot {
        time: 0.0505,
        tn: 0.5,
        ..Snapshot::default()
    };
    for i in 0..12 {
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
#[ignore = "needs Python's meshio: cargo test --release --test vtk_meshio -- --ignored"]
fn meshio_reads_what_write_vtu_wrote() {
    let snap = snapshot();
    let dir = tempfile::tempdir().unwrap();
    let vtu = dir.path().join("snap.vtu");
    write_vtu(&vtu, &snap).unwrap();

    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_vtu.py");
    let out = match Command::new("python3").arg(&script).arg(&vtu).output() {
        Ok(out) => out,
        Err(e) => return missing(&format!("cannot run python3 ({e})")),
    };
    let stderr = String::from_utf8_lossy(&out.stderr);
    // The script exits with 3 when `import meshio` fails.
    if out.status.code() == Some(3) {
        return missing("python3 cannot import meshio");
    }
    assert!(out.status.success(), "read_vtu.py failed: {stderr}");
    let json = String::from_utf8(out.stdout).unwrap();

    assert_eq!(json_number(&json, "points"), snap.len() as f64);
    // Exactly our five point-data arrays.
    assert_eq!(json.matches('[').count(), 5, "{json}");

    let vel: Vec<f64> = snap.velocity.iter().flat_map(|v| [v.x, v.y, 0.0]).collect();
    let kind: Vec<f64> = snap.kind.iter().map(|k| f64::from(k.code())).collect();
    let free: Vec<f64> = snap
        .free_surface
        .iter()
        .map(|&f| f64::from(u8::from(f)))
        .collect();
    let expected: [(&str, usize, &[f64]); 5] = [
        ("velocity", 3, &vel),
        ("density", 1, &snap.density),
        ("pressure", 1, &snap.pressure),
        ("kind", 1, &kind),
        ("free_surface", 1, &free),
    ];
    for (name, components, values) in expected {
        let (n, sum) = json_field(&json, name);
        assert_eq!(n, components, "{name} components");
        let want: f64 = values.iter().sum();
        // Relative to the sum of magnitudes, so mixed signs cannot defeat the tolerance.
        let scale: f64 = values
            .iter()
            .map(|v| v.abs())
            .sum::<f64>()
            .max(f64::MIN_POSITIVE);
        assert!(
            (sum - want).abs() <= 1e-12 * scale,
            "{name}: meshio sum {sum}, written {want}"
        );
    }
}
