//! Every value rule of a scene, with its exact message and the line and column of the value.

use sph_ecs::scene::parse;
use std::path::Path;

fn dambreak() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dambreak.ron"))
        .unwrap()
}

/// Replaces `old` (which must occur once) by `new` in the paper scene, expects the scene to be
/// refused with exactly `message`, located at the first character of `new`.
fn refused(old: &str, new: &str, message: &str) {
    let base = dambreak();
    assert_eq!(base.matches(old).count(), 1, "`{old}` must be unique");
    let text = base.replace(old, new);
    refused_text(&text, value_of(new), message);
}

/// Expects `text` to be refused with `message` at the value of `at`, a unique `key: value`
/// (or a unique value).
fn refused_text(text: &str, at: &str, message: &str) {
    let e = parse(text, Path::new("scenes/rule.ron"), &[]).expect_err(message);
    assert_eq!(e.message, message);
    // Where the value is, found independently of the scanner that locates errors.
    assert_eq!(text.matches(at).count(), 1, "`{at}` must be unique");
    let offset = text.find(at).unwrap() + at.len() - value_of(at).len();
    let line = text[..offset].matches('\n').count() + 1;
    let col = offset - text[..offset].rfind('\n').map_or(0, |i| i + 1) + 1;
    assert_eq!(e.at, Some((line, col)), "{message}");
    assert_eq!(
        e.to_string(),
        format!("scenes/rule.ron:{line}:{col}: {message}")
    );
}

#[test]
fn name() {
    for (bad, shown) in [
        ("\"\"", "\"\""),
        ("\"a/b\"", "\"a/b\""),
        ("\".x\"", "\".x\""),
    ] {
        refused(
            "name: \"dambreak\"",
            &format!("name: {bad}"),
            &format!("`name` must be a plain non-empty file name, got {shown}"),
        );
    }
}

/// The value part of a replacement `key: value`, to locate it.
fn value_of(new: &str) -> &str {
    new.split_once(": ").map_or(new, |(_, v)| v)
}

fn refused_value(old: &str, new: &str, message: &str) {
    let base = dambreak();
    assert_eq!(base.matches(old).count(), 1, "`{old}` must be unique");
    let text = base.replace(old, new);
    // Locate the value on the replaced line.
    let line_start = text.find(new).unwrap();
    let v = line_start + new.find(value_of(new)).unwrap();
    let e = parse(&text, Path::new("scenes/rule.ron"), &[]).expect_err(message);
    assert_eq!(e.message, message);
    let line = text[..v].matches('\n').count() + 1;
    let col = v - text[..v].rfind('\n').map_or(0, |i| i + 1) + 1;
    assert_eq!(e.at, Some((line, col)), "{message}");
}

#[test]
fn positive_numbers() {
    refused_value(
        "gravity: 9.81",
        "gravity: -1.0",
        "`gravity` must be ≥ 0 m/s², got -1",
    );
    // Gravity 0 is allowed (periodic flows) but leaves no dimensionless time to end at.
    refused_value(
        "gravity: 9.81",
        "gravity: 0.0",
        "with gravity 0 there is no t·sqrt(g/H): give times as Seconds(..)",
    );
    refused_value(
        "rho0: 1000.0",
        "rho0: -1.0",
        "`rho0` must be a positive number (kg/m³), got -1",
    );
    refused_value(
        "spacing: 0.005",
        "spacing: 0.0",
        "`spacing` must be a positive number (m), got 0",
    );
    refused_value(
        "cfl: 0.25",
        "cfl: 0.0",
        "`cfl` must be a positive number (Courant number), got 0",
    );
    refused_value(
        "time_step: 5e-5",
        "time_step: -5e-5",
        "`time_step` must be a positive number (s), got -0.00005",
    );
    refused_value(
        "sound_speed: FromDepth(200.0)",
        "sound_speed: FromDepth(0.0)",
        "`sound_speed` must be a positive number (the factor k in C = sqrt(k·g·H)), got 0",
    );
    refused_value(
        "sound_speed: FromDepth(200.0)",
        "sound_speed: Fixed(-3.0)",
        "`sound_speed` must be a positive number (m/s), got -3",
    );
    refused_value(
        "gravity: 9.81",
        "gravity: inf",
        "`gravity` must be ≥ 0 m/s², got inf",
    );
}

#[test]
fn ranges() {
    refused_value(
        "h_ratio: 0.8",
        "h_ratio: 0.4",
        "`h_ratio` (h/l0) must be between 0.5 and 3, got 0.4",
    );
    refused_value(
        "viscosity: 1e-3",
        "viscosity: -1e-3",
        "`viscosity` must be ≥ 0 Pa·s, got -0.001",
    );
    refused_value(
        "gamma: 7.0",
        "gamma: 11.0",
        "`gamma` must be between 1 and 10, got 11",
    );
    refused_value(
        "free_surface: DensityThreshold(0.99)",
        "free_surface: DensityThreshold(0.5)",
        "the free-surface threshold β must be in (0.5, 1], got 0.5",
    );
    refused_value(
        "output_every: 20",
        "output_every: 0",
        "`output_every` must be at least 1 step",
    );
    for rows in [1, 17] {
        refused_value(
            "boundary: GhostRows(4)",
            &format!("boundary: GhostRows({rows})"),
            &format!(
                "`GhostRows({rows})` needs between 2 (to cover the kernel support 2h = 1.60 l0) and 16 layers"
            ),
        );
    }
}

#[test]
fn tank_and_column() {
    let tank = "tank: (length: 0.5, height: 0.3)";
    refused_text(
        &dambreak().replace(tank, "tank: (length: 0.0, height: 0.3)"),
        "length: 0.0",
        "`tank.length` must be a positive number (m), got 0",
    );
    refused_text(
        &dambreak().replace(tank, "tank: (length: 0.5, height: -0.3)"),
        "height: -0.3",
        "`tank.height` must be a positive number (m), got -0.3",
    );
    let column = "column: (width: 0.1, height: 0.1)";
    refused_text(
        &dambreak().replace(column, "column: (width: 0.0, height: 0.1)"),
        "width: 0.0",
        "`column.width` must be a positive number (m), got 0",
    );
    refused_text(
        &dambreak().replace(column, "column: (width: 0.1, height: -1.0)"),
        "height: -1.0",
        "`column.height` must be a positive number (m), got -1",
    );
    refused_text(
        &dambreak().replace(column, "column: (width: 0.6, height: 0.1)"),
        "width: 0.6",
        "the column (0.6 m wide) does not fit in the tank (0.5 m long)",
    );
    refused_text(
        &dambreak().replace(column, "column: (width: 0.1, height: 0.4)"),
        "height: 0.4",
        "the column (0.4 m high) is taller than the tank walls (0.3 m)",
    );
    refused_text(
        &dambreak().replace("spacing: 0.005", "spacing: 0.3"),
        "spacing: 0.3",
        "`spacing` 0.3 m is larger than the column (0.1 m × 0.1 m): no fluid particle fits",
    );
}

#[test]
fn time_step_bound_end_and_snapshots() {
    let e = parse(
        &dambreak().replace("time_step: 5e-5", "time_step: 1e-4"),
        Path::new("x.ron"),
        &[],
    )
    .unwrap_err();
    // h = 0.8 × 0.005 m and C = sqrt(200 g H), as the message prints them.
    let h = 0.8 * 0.005;
    let c = (200.0f64 * 9.81 * 0.1).sqrt();
    assert_eq!(
        e.message,
        format!(
            "`time_step` 1e-4 s exceeds the stability bound cfl·h/C = 0.25 × {h} m / {c:.3} m/s = {:.4e} s (eq. 22): use a smaller time step or a larger `cfl`",
            0.25 * h / c
        )
    );
    refused_value(
        "end: Tn(2.0)",
        "end: Tn(0.0)",
        "`end` must be a positive time, got Tn(0.0)",
    );
    refused_value(
        "end: Tn(2.0)",
        "end: Seconds(1e7)",
        "`end` asks for 2.000e11 time steps; at most 1e10 are allowed",
    );
    refused_value(
        "snapshots: [Tn(0.5), Tn(1.0), Tn(1.5), Tn(2.0)]",
        "snapshots: [Tn(0.5), Seconds(-1.0)]",
        "snapshot times must be ≥ 0, got Seconds(-1.0)",
    );
}

#[test]
fn particle_count_limit() {
    // 0.1 m / 1e-5 m = 10⁴ per side: 10⁸ fluid particles, plus (4 + 1) layers of wall and ghost
    // particles, each a floor row of 50,000 + 2 × 5 (the corners) and two sides of 30,000, as
    // setup lays them.
    refused_text(
        &dambreak()
            .replace("spacing: 0.005", "spacing: 1e-5")
            .replace("time_step: 5e-5", "time_step: 1e-8"),
        "spacing: 1e-5",
        "the scene asks for about 100550050 particles, which would need about 56.2 GiB; at most 50000000 are allowed",
    );
}

#[test]
fn health_rules() {
    let with = |h: &str| {
        dambreak().replace(
            "    reference_data:",
            &format!("    health: ({h}),\n    reference_data:"),
        )
    };
    refused_text(
        &with("density_band: (1.2, 1.3)"),
        "density_band: (1.2, 1.3)",
        "`health.density_band` (fractions of rho0) must be (low, high) with 0 < low < 1 < high, got (1.2, 1.3)",
    );
    refused_text(
        &with("max_speed: 0.0"),
        "max_speed: 0.0",
        "`health.max_speed` (a fraction of the sound speed) must be positive, got 0",
    );
    refused_text(
        &with("min_distance: 1.5"),
        "min_distance: 1.5",
        "`health.min_distance` (a fraction of l0) must be in [0, 1), got 1.5",
    );
    refused_text(
        &with("action: Drop(2.0)"),
        "action: Drop(2.0)",
        "`Drop(2)`: the fraction of fluid particles that may be dropped must be in (0, 1]",
    );
    refused_text(
        &with("checkpoint_every: Some(Steps(0))"),
        "checkpoint_every: Some(Steps(0))",
        "`health.checkpoint_every` must be at least 1 step",
    );
    refused_text(
        &with("checkpoint_every: Some(WallSeconds(-1.0))"),
        "checkpoint_every: Some(WallSeconds(-1.0))",
        "`health.checkpoint_every` must be a positive time, got -1 s",
    );
    let ok = parse(
        &with("action: Drop(0.01), checkpoint_every: Some(Steps(100))"),
        Path::new("x.ron"),
        &[],
    )
    .unwrap();
    assert_eq!(ok.health.max_speed, 0.5, "unset fields keep their defaults");
}

#[test]
fn a_rule_on_a_default_value_says_so_and_has_no_location() {
    // h = 2.5 l0 needs 5 ghost rows; the file leaves `boundary` at its default of 4.
    let text = dambreak()
        .replace(
            "    boundary: GhostRows(4),     // wall particles + 4 rows of ghosts\n",
            "",
        )
        .replace("h_ratio: 0.8", "h_ratio: 2.5");
    let e = parse(&text, Path::new("x.ron"), &[]).unwrap_err();
    assert_eq!(e.at, None);
    assert_eq!(
        e.message,
        "`GhostRows(4)` needs between 5 (to cover the kernel support 2h = 5.00 l0) and 16 layers (`boundary` is at its default)"
    );
}

#[test]
fn a_rule_broken_by_a_set_names_the_set() {
    let e = parse(&dambreak(), Path::new("x.ron"), &["gamma=0.5".into()]).unwrap_err();
    assert_eq!(e.at, None);
    assert_eq!(e.from_set.as_deref(), Some("gamma=0.5"));
    assert_eq!(
        e.to_string(),
        "x.ron: in --set gamma=0.5: `gamma` must be between 1 and 10, got 0.5"
    );
}

#[test]
fn a_tank_too_long_to_count_is_refused_not_wrapped() {
    // 1e300 m / l0 saturates the particle count; it used to overflow and wrap to a small count,
    // pass the check, and then panic (capacity overflow) while spawning the walls.
    let text = dambreak().replace("length: 0.5", "length: 1e300");
    let e = parse(&text, Path::new("x.ron"), &[]).unwrap_err();
    // The saturated count is not the count: the message says "more than", not u64::MAX.
    assert_eq!(
        e.message,
        "the scene asks for more than 50000000 particles (too many to count), which would need more than 27.9 GiB; at most 50000000 are allowed"
    );
}

/// The rules added with periodic flows, each with its exact message and the `--set` it names.
#[test]
fn periodic_flow_rules() {
    let text =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dambreak.ron"))
            .unwrap();
    let refused = |sets: &[&str], message: &str| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let e = parse(&text, Path::new("x.ron"), &sets).expect_err(message);
        assert_eq!(e.message, message, "{sets:?}");
        assert_eq!(
            e.from_set.as_deref(),
            sets.last().map(|s| s.as_str()),
            "{message}"
        );
    };
    // This one names the file's own `sound_speed`, at its line, not the --set that caused it.
    let e = parse(
        &text,
        Path::new("x.ron"),
        &[
            "end=Seconds(0.1)".into(),
            "snapshots=[]".into(),
            "gravity=0.0".into(),
        ],
    )
    .unwrap_err();
    assert_eq!(
        e.message,
        "with gravity 0, C = sqrt(k g H) is 0: use Fixed(c)"
    );
    let line = text
        .lines()
        .position(|l| l.trim_start().starts_with("sound_speed:"))
        .unwrap()
        + 1;
    assert_eq!(e.at.map(|a| a.0), Some(line));
    refused(
        &["body_force=(1.0, inf)"],
        "`body_force` must be finite, got (1.0, inf)",
    );
    refused(
        &["ceiling=true"],
        "a ceiling needs layered walls: boundary Dynamic(n) or Adami(n)",
    );
    refused(
        &["periodic=(x: true)"],
        "periodic scenes need boundary Dynamic(n), Adami(n) or NoWalls",
    );
    refused(
        &[
            "boundary=NoWalls",
            "obstacles=[Circle(x: 0.3, y: 0.05, radius: 0.02)]",
            "periodic=(x: true)",
        ],
        "obstacles in periodic scenes are not supported yet",
    );
    refused(
        &["background_pressure=-1.0"],
        "`background_pressure` must be ≥ 0 Pa, got -1",
    );
    refused(
        &["background_pressure=100.0"],
        "a background pressure needs free_surface: Off (a free surface has p = 0)",
    );
    refused(
        &["initial_flow=TaylorGreen(1.0)"],
        "TaylorGreen(1) needs U > 0 and a box periodic in x and y",
    );
    refused(
        &["time_stepping=Adaptive(1.5)"],
        "`Adaptive(cfl)` needs 0 < cfl ≤ 1, got 1.5",
    );
    refused(
        &["integrator=Verlet(0)"],
        "`Verlet(n)` needs n ≥ 1 (a forward-Euler step every n steps)",
    );
    refused(
        &["density_diffusion=Fourtakas(2.0)"],
        "the δ-SPH coefficient δ must be in (0, 1], got 2",
    );
    refused(
        &["viscous_model=Artificial(-0.1)"],
        "the artificial viscosity α must be in [0, 1], got -0.1",
    );
}
