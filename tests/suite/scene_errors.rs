//! Bad scenes give one clear error with file, line and column; `--set` is checked like the file.

use sph_ecs::scene::{SceneError, load, parse};
use std::path::Path;

fn dambreak_text() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/dambreak.ron"))
        .unwrap()
}

fn err(text: &str, sets: &[&str]) -> SceneError {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    parse(text, Path::new("scenes/x.ron"), &sets).expect_err("must be refused")
}

#[test]
fn syntax_error_names_file_line_and_column() {
    let text = "Scene(\n    name: \"x\",\n    spacing: 0.005\n    viscosity: 1e-3,\n)";
    let e = err(text, &[]);
    assert_eq!(e.at, Some((4, 5)), "{e}");
    let shown = e.to_string();
    assert!(shown.starts_with("scenes/x.ron:4:5: "), "{shown}");
    assert!(
        shown.contains("Expected"),
        "says what was expected: {shown}"
    );
}

#[test]
fn unknown_field_and_wrong_type_are_located() {
    let text = dambreak_text().replace("    gamma: 7.0,", "    gama: 7.0,");
    let e = err(&text, &[]);
    assert!(e.to_string().contains("gama"), "{e}");
    assert!(e.at.is_some(), "{e}");
    let text = dambreak_text().replace("spacing: 0.005,", "spacing: \"fine\",");
    let e = err(&text, &[]);
    let line = text
        .lines()
        .position(|l| l.contains("spacing: \"fine\""))
        .unwrap()
        + 1;
    assert_eq!(e.at.map(|a| a.0), Some(line), "{e}");
}

#[test]
fn values_are_checked_with_the_field_location() {
    let text = dambreak_text();
    let line_of = |key: &str| {
        text.lines()
            .position(|l| l.trim_start().starts_with(key))
            .unwrap()
            + 1
    };
    let e = err(&text.replace("spacing: 0.005,", "spacing: -0.005,"), &[]);
    assert_eq!(e.at, Some((line_of("spacing:"), 14)), "{e}");
    assert!(
        e.message
            .contains("`spacing` must be a positive number (m), got -0.005"),
        "{e}"
    );

    let e = err(&text.replace("time_step: 5e-5,", "time_step: 1e-4,"), &[]);
    assert_eq!(e.at.map(|a| a.0), Some(line_of("time_step:")), "{e}");
    assert!(
        e.message.contains("exceeds the stability bound cfl·h/C"),
        "{e}"
    );
    assert!(e.message.contains("7.1392e-5 s"), "{e}");

    let e = err(
        &text.replace("column: (width: 0.1,", "column: (width: 0.6,"),
        &[],
    );
    assert!(e.message.contains("does not fit in the tank"), "{e}");
    assert_eq!(e.at.map(|a| a.0), Some(line_of("column:")), "{e}");
}

#[test]
fn set_overrides_are_checked_like_the_file() {
    let text = dambreak_text();
    let s = parse(
        &text,
        Path::new("x.ron"),
        &[
            "spacing=0.0025".into(),
            "time_step=2.5e-5".into(),
            "end=Seconds(0.05)".into(),
        ],
    )
    .unwrap();
    assert_eq!(s.spacing, 0.0025);
    assert_eq!(s.end_seconds(), 0.05);
    let e = err(&text, &["spacing=-1"]);
    assert_eq!(e.from_set.as_deref(), Some("spacing=-1"));
    assert!(
        e.to_string()
            .contains("in --set spacing=-1: `spacing` must be a positive number"),
        "{e}"
    );
    let e = err(&text, &["time_step=1.0"]);
    assert!(e.to_string().contains("in --set time_step=1.0"), "{e}");
    let e = err(&text, &["spacing=abc"]);
    assert_eq!(e.from_set.as_deref(), Some("spacing=abc"), "{e}");
    let e = err(&text, &["nonsense=1"]);
    assert!(e.to_string().contains("nonsense"), "{e}");
    let e = err(&text, &["spacing"]);
    assert!(e.to_string().contains("is not FIELD=VALUE"), "{e}");
    // A field the file leaves at its default can be set too.
    let s = parse(
        &text.replace("    cfl: 0.25,\n", ""),
        Path::new("x.ron"),
        &["cfl=0.2".into()],
    )
    .unwrap();
    assert_eq!(s.cfl, 0.2);
}

#[test]
fn huge_scenes_are_refused_with_count_and_memory() {
    let e = err(&dambreak_text(), &["spacing=1e-6", "time_step=1e-9"]);
    assert!(
        e.message.contains("particles") && e.message.contains("GiB"),
        "{e}"
    );
}

/// A scene whose particle count does not even fit in a u64 says "more than" the limit; it used
/// to print the saturated count, 18446744073709551615, as if it were the count.
#[test]
fn scenes_too_large_to_count_say_more_than_the_limit() {
    // cfl=1e30 lets the absurd spacing past the time-step check, which comes first.
    let sets = ["spacing=1e-30", "cfl=1e30"];
    let e = err(&dambreak_text(), &sets);
    assert_eq!(
        e.to_string(),
        "scenes/x.ron: in --set spacing=1e-30: the scene asks for more than 50000000 particles (too many to count), which would need more than 27.9 GiB; at most 50000000 are allowed"
    );
    for wrong in [&u64::MAX.to_string()[..], "inf", "NaN"] {
        assert!(!e.message.contains(wrong), "{e}");
    }
    // A count that fits is still given as one.
    let e = err(&dambreak_text(), &["spacing=1e-6", "time_step=1e-9"]);
    assert!(e.message.starts_with("the scene asks for about "), "{e}");
}

#[test]
fn missing_file_is_an_error_not_a_panic() {
    let e = load(Path::new("no/such/scene.ron"), &[]).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("no/such/scene.ron: cannot read the scene file"),
        "{e}"
    );
}

/// A `--set` of a field the file leaves out is inserted at the top of its struct; an error there
/// names the `--set`, not that place in the file (it used to say `scenes/x.ron:4:7`).
#[test]
fn errors_in_fields_a_set_adds_name_the_set() {
    let text = dambreak_text();
    for (sets, message) in [
        (
            &["nonsense=1"][..],
            "Unexpected field named `nonsense` in `Scene`",
        ),
        (
            &["tank.width=1"],
            "Unexpected field named `width` in `Tank`",
        ),
        (
            &["periodic.z=true"],
            "Unexpected field named `z` in `Periodic`",
        ),
        (
            &["periodic.x=true"],
            "periodic scenes need boundary Dynamic(n), Adami(n) or NoWalls",
        ),
        // A later insertion moves the earlier one; the error still names the earlier one.
        (&["gama=7", "no_slip=true"], "Unexpected field named `gama`"),
    ] {
        let e = err(&text, sets);
        let set = sets[0];
        assert_eq!(e.at, None, "{e}");
        assert_eq!(e.from_set.as_deref(), Some(set), "{e}");
        let shown = format!("scenes/x.ron: in --set {set}: {message}");
        assert!(e.to_string().starts_with(&shown), "{e}");
    }
    let e = err(&text, &["spacing=abc"]);
    assert_eq!(
        e.to_string(),
        "scenes/x.ron: in --set spacing=abc: Expected float"
    );
}

/// A value that is not one whole RON value would eat or break the file text after it, and the
/// parser used to report the damage at a line of the file; it is refused as the `--set`.
#[test]
fn set_values_that_are_not_one_value_are_refused() {
    for set in [
        "end=Tn(1.0",
        "end=Tn(1.0))",
        "name=\"a",
        "spacing=0.004 // finer",
        "spacing=0.004, gamma: 3.0",
    ] {
        let e = err(&dambreak_text(), &[set]);
        assert_eq!(e.at, None, "{e}");
        assert_eq!(
            e.to_string(),
            format!(
                "scenes/x.ron: in --set {set}: the value of `{set}` is not one complete RON value (an unclosed bracket or quote, a comma outside brackets, or a comment)"
            )
        );
    }
}

/// When one `--set` writes inside a struct another wrote, the inner one is named.
#[test]
fn nested_sets_name_the_inner_set() {
    let tank = "tank=(length: 0.5, height: 0.3)";
    let e = err(&dambreak_text(), &[tank, "tank.length=abc"]);
    assert_eq!(
        e.to_string(),
        "scenes/x.ron: in --set tank.length=abc: Expected float"
    );
    let e = err(&dambreak_text(), &[tank, "tank.length=-1"]);
    assert_eq!(
        e.to_string(),
        "scenes/x.ron: in --set tank.length=-1: `tank.length` must be a positive number (m), got -1"
    );
    // The outer one is still named for what it wrote itself.
    let e = err(
        &dambreak_text(),
        &["tank=(length: 0.5, height: -1)", "tank.length=1"],
    );
    assert_eq!(
        e.from_set.as_deref(),
        Some("tank=(length: 0.5, height: -1)")
    );
}

/// Errors in the file keep the file's line and column when a `--set` changed the length of
/// text before them on the same line (they used to get the patched text's column).
#[test]
fn file_errors_keep_their_file_column_under_sets() {
    // RON reports a value of the wrong type from the blank before it.
    for (bad, message, before) in [
        (
            "-0.3",
            "`tank.height` must be a positive number (m), got -0.3",
            0,
        ),
        ("\"x\"", "Expected float", 1),
    ] {
        let tank = format!("tank: (length: 0.5, height: {bad}),");
        let text = dambreak_text().replace("tank: (length: 0.5, height: 0.3),", &tank);
        let line = text
            .lines()
            .position(|l| l.starts_with("    tank:"))
            .unwrap()
            + 1;
        let col = "    tank: (length: 0.5, height: ".len() + 1 - before;
        for sets in [
            &[][..],
            &["tank.length=0.55"],
            &["tank.length=5", "gamma=7.5", "no_slip=true"],
            &["description=\"two\nlines\""],
        ] {
            let e = err(&text, sets);
            assert_eq!(e.from_set, None, "{e}");
            assert_eq!(e.at, Some((line, col)), "{sets:?}: {e}");
            assert_eq!(e.message, message, "{e}");
        }
    }
}
