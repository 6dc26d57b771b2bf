//! Fuzzed scene text through `sph_ecs::scene::parse`: mutations of the paper scene, random RON,
//! random `--set` overrides, and random field values. No input may panic or be accepted with an
//! unbounded size; small accepted scenes are built and stepped too.
//!
//! `cargo test --release --test suite -- fuzz_scene:: --nocapture` prints the inputs tried and the time;
//! `FUZZ_CASES=100000` raises the count of each target (the default keeps CI short).

use proptest::prelude::*;
use proptest::test_runner::{Config, TestRunner};
use sph_ecs::app::simulation::Simulation;
use sph_ecs::scene::{MAX_PARTICLES, Scene, parse};
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Instant;

/// Inputs accepted by `parse`, and accepted ones built and stepped, over the whole binary.
static ACCEPTED: AtomicU64 = AtomicU64::new(0);
static BUILT: AtomicU64 = AtomicU64::new(0);

fn dambreak() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dambreak.ron"))
        .unwrap()
}

fn cases(default: u32) -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Runs `check` on `n` inputs from `strategy`; reports the count and the wall time.
fn fuzz<S: Strategy>(name: &str, n: u32, strategy: S, check: impl Fn(S::Value))
where
    S::Value: std::fmt::Debug,
{
    let mut runner = TestRunner::new(Config {
        cases: n,
        failure_persistence: None,
        ..Config::default()
    });
    let started = Instant::now();
    let (a0, b0) = (
        ACCEPTED.load(Ordering::SeqCst),
        BUILT.load(Ordering::SeqCst),
    );
    let result = runner.run(&strategy, |v| {
        check(v);
        Ok(())
    });
    eprintln!(
        "fuzz {name}: {n} inputs in {:.2} s ({} accepted, {} built and stepped; counts may mix with tests running alongside)",
        started.elapsed().as_secs_f64(),
        ACCEPTED.load(Ordering::SeqCst) - a0,
        BUILT.load(Ordering::SeqCst) - b0
    );
    if let Err(e) = result {
        panic!("{name}: {e}");
    }
}

/// What every accepted scene must satisfy; small ones are built and stepped twice.
fn accepted(scene: &Scene) {
    ACCEPTED.fetch_add(1, Ordering::SeqCst);
    let estimate = scene.particle_estimate();
    assert!(estimate <= MAX_PARTICLES, "accepted {estimate} particles");
    assert!(scene.end_seconds() / scene.time_step <= 1e10 * (1.0 + 1e-9));
    if estimate <= 20_000 {
        BUILT.fetch_add(1, Ordering::SeqCst);
        let mut sim = Simulation::new(scene);
        let n = sim.info().total() as u64;
        assert!(n <= 2 * estimate + 100, "estimated {estimate}, built {n}");
        for _ in 0..2 {
            if sim.step().is_err() {
                break;
            }
        }
    }
}

fn parse_any(text: &str, sets: &[String]) {
    if let Ok(s) = parse(text, Path::new("fuzz.ron"), sets) {
        accepted(&s);
    }
}

/// Numbers that break naive code.
const NASTY: &[&str] = &[
    "0",
    "-0.0",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "NaN",
    "inf",
    "-inf",
    "1e20",
    "-1",
    "4294967296",
    "18446744073709551616",
    "9223372036854775807",
    "0x7f",
    "1_000",
    "+1",
    ".5",
    "1.",
    "1e",
    "--1",
    "()",
    "[]",
    "\"\"",
    "Some(1)",
    "None",
    "true",
];

#[derive(Debug, Clone)]
enum Edit {
    Delete(usize, usize),
    Insert(usize, String),
    Number(usize, usize),
    Duplicate(usize, usize, usize),
}

fn edit() -> impl Strategy<Value = Edit> {
    let junk = prop_oneof![
        "[(),:\\[\\]{}\"'/*#a-z0-9 .\\-+e\n]{1,12}",
        any::<String>().prop_map(|s| s.chars().take(8).collect()),
    ];
    prop_oneof![
        (any::<usize>(), 1usize..40).prop_map(|(a, n)| Edit::Delete(a, n)),
        (any::<usize>(), junk).prop_map(|(a, s)| Edit::Insert(a, s)),
        (any::<usize>(), any::<usize>()).prop_map(|(a, k)| Edit::Number(a, k)),
        (any::<usize>(), 1usize..60, any::<usize>()).prop_map(|(a, n, b)| Edit::Duplicate(a, n, b)),
    ]
}

/// Moves `i` down to a char boundary of `s`.
fn floor(s: &str, mut i: usize) -> usize {
    i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

fn apply(text: &str, e: &Edit) -> String {
    let len = text.len().max(1);
    match e {
        Edit::Delete(a, n) => {
            let a = floor(text, a % len);
            let b = floor(text, a + n);
            format!("{}{}", &text[..a], &text[b..])
        }
        Edit::Insert(a, s) => {
            let a = floor(text, a % len);
            format!("{}{s}{}", &text[..a], &text[a..])
        }
        Edit::Number(a, k) => {
            // Replace the number nearest after `a` with a nasty value.
            let b = text.as_bytes();
            let mut i = a % len;
            while i < b.len() && !b[i].is_ascii_digit() {
                i += 1;
            }
            let mut j = i;
            while j < b.len() && (b[j].is_ascii_digit() || b".eE-+".contains(&b[j])) {
                j += 1;
            }
            format!("{}{}{}", &text[..i], NASTY[k % NASTY.len()], &text[j..])
        }
        Edit::Duplicate(a, n, at) => {
            let a = floor(text, a % len);
            let b = floor(text, a + n);
            let at = floor(text, at % len);
            format!("{}{}{}", &text[..at], &text[a..b], &text[at..])
        }
    }
}

#[test]
fn mutated_paper_scenes_never_panic() {
    let base = dambreak();
    fuzz(
        "mutations of scenes/dambreak.ron",
        cases(3000),
        prop::collection::vec(edit(), 1..5),
        |edits| {
            let mut t = base.clone();
            for e in &edits {
                t = apply(&t, e);
            }
            parse_any(&t, &[]);
        },
    );
}

/// Field names the scene knows, so random RON reaches deep into the deserializer and the checks.
const FIELDS: &[&str] = &[
    "name",
    "description",
    "gravity",
    "rho0",
    "spacing",
    "h_ratio",
    "kernel",
    "viscosity",
    "sound_speed",
    "gamma",
    "time_step",
    "cfl",
    "end",
    "snapshots",
    "output_every",
    "vtk_format",
    "tank",
    "column",
    "boundary",
    "free_surface",
    "reference_data",
    "health",
    "length",
    "height",
    "width",
    "density_band",
    "max_speed",
    "min_distance",
    "action",
    "checkpoint_every",
];
const IDENTS: &[&str] = &[
    "Scene",
    "Binary",
    "Ascii",
    "Tn",
    "Seconds",
    "FromDepth",
    "Fixed",
    "CubicSpline",
    "WendlandC2",
    "GhostRows",
    "NoWalls",
    "DensityThreshold",
    "Off",
    "Some",
    "None",
    "Stop",
    "Drop",
    "Steps",
    "WallSeconds",
];

fn ron_value() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        prop::sample::select(NASTY).prop_map(str::to_string),
        any::<f64>().prop_map(|v| format!("{v:?}")),
        any::<i64>().prop_map(|v| v.to_string()),
        "\"[a-z/.\\\\]{0,6}\"",
        prop::sample::select(IDENTS).prop_map(str::to_string),
    ];
    leaf.prop_recursive(6, 64, 6, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..5).prop_map(|v| format!("[{}]", v.join(", "))),
            (
                prop::sample::select(IDENTS),
                prop::collection::vec(inner.clone(), 0..3)
            )
                .prop_map(|(n, v)| format!("{n}({})", v.join(", "))),
            prop::collection::vec((prop::sample::select(FIELDS), inner), 0..8).prop_map(|v| {
                let f: Vec<String> = v.iter().map(|(k, x)| format!("{k}: {x}")).collect();
                format!("({})", f.join(", "))
            }),
        ]
    })
}

#[test]
fn random_ron_never_panics() {
    fuzz(
        "random RON scenes",
        cases(2000),
        prop::collection::vec((prop::sample::select(FIELDS), ron_value()), 0..22),
        |fields| {
            let body: Vec<String> = fields
                .iter()
                .map(|(k, v)| format!("    {k}: {v},"))
                .collect();
            parse_any(&format!("Scene(\n{}\n)", body.join("\n")), &[]);
        },
    );
}

#[test]
fn random_sets_never_panic() {
    let base = dambreak();
    let path = prop_oneof![
        prop::sample::select(FIELDS).prop_map(str::to_string),
        (prop::sample::select(FIELDS), prop::sample::select(FIELDS))
            .prop_map(|(a, b)| format!("{a}.{b}")),
        "[a-z_.]{0,10}",
    ];
    let set = prop_oneof![
        (path, ron_value()).prop_map(|(p, v)| format!("{p}={v}")),
        any::<String>(),
    ];
    fuzz(
        "random --set overrides",
        cases(2000),
        prop::collection::vec(set, 1..4),
        |sets| parse_any(&base, &sets),
    );
}

#[test]
fn random_field_values_are_accepted_only_when_bounded() {
    // Sizes drawn near the feasible region (so many scenes pass and get built), sometimes nasty.
    let pow = |lo: f64, hi: f64| (lo..hi).prop_map(|e| 10f64.powf(e));
    let nasty = || {
        prop_oneof![
            9 => Just(1.0),
            1 => prop::sample::select(&[0.0, -1.0, 1e300, 1e-300, f64::MIN_POSITIVE][..]),
        ]
    };
    let strategy = (
        (pow(-3.0, 1.0), pow(-1.0, 1.0), pow(0.0, 0.7), pow(0.0, 0.5)),
        (
            pow(0.0, 2.5),
            pow(-1.0, 0.1),
            pow(0.0, 11.0),
            pow(-6.0, 0.0),
        ),
        (0u32..20, pow(0.0, 4.0), pow(-2.0, 0.3), 0.3f64..3.5),
        (nasty(), nasty(), nasty()),
    );
    fuzz(
        "random field values",
        cases(1500),
        strategy,
        |(
            (ch, aspect, tank_x, tank_y),
            (cells, f, steps, visc),
            (rows, k, cfl, hr),
            (n1, n2, n3),
        )| {
            let cw = ch * aspect;
            let (tl, th) = (cw * tank_x * n1, ch * tank_y);
            let sp = cw.min(ch) / cells * n2;
            let c = (k * 9.81 * ch).sqrt();
            // Δt as a fraction f of the bound cfl·h/C (f > 1 is refused).
            let dt = f.min(1.2) * cfl * hr * sp / c * n3;
            let end = dt * steps;
            let text = format!(
                "Scene(name: \"f\", spacing: {sp:?}, h_ratio: {hr:?}, viscosity: {visc:?}, time_step: {dt:?}, end: Seconds({end:?}), \
                 tank: (length: {tl:?}, height: {th:?}), column: (width: {cw:?}, height: {ch:?}), \
                 boundary: GhostRows({rows}), sound_speed: FromDepth({k:?}), cfl: {cfl:?})"
            );
            parse_any(&text, &[]);
        },
    );
}
