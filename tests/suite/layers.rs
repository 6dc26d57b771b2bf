//! The source's layers: every module imports (by `use crate::…`) only modules that do not import
//! it back, directly or through others, and each folder imports only the layers below it:
//! scene → ecs → numerics, output → systems → plugins → app → cli → tools (perf, testing,
//! validate, main).

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every `.rs` file under `src/`, by module path (`app::driver`, `scene`, `lib`).
fn modules(root: &Path) -> BTreeMap<String, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(root).unwrap().with_extension("");
                let mut name = rel.to_string_lossy().replace('/', "::");
                if let Some(parent) = name.strip_suffix("::mod") {
                    name = parent.to_string();
                }
                out.insert(name, p);
            }
        }
    }
    out
}

/// The source before its `#[cfg(test)]` module (tests may reach anywhere).
fn outside_tests(src: &str) -> &str {
    src.find("#[cfg(test)]\nmod tests")
        .map_or(src, |i| &src[..i])
}

/// The text of `use crate::…;` statements outside `#[cfg(test)]` modules (tests may reach
/// anywhere), each as the path list after `crate::`.
fn use_statements(src: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = outside_tests(src);
    while let Some(i) = rest.find("use crate::") {
        let line_start = rest[..i].rfind('\n').map_or(0, |n| n + 1);
        let after = &rest[i + "use crate::".len()..];
        let end = after.find(';').unwrap_or(after.len());
        // Skip `use crate::…` inside comments and doc examples.
        if !rest[line_start..i].contains("//") {
            out.push(after[..end].to_string());
        }
        rest = &after[end..];
    }
    out
}

/// The paths written out in code as `crate::a::b::…` outside `use` statements, comments and
/// `#[cfg(test)]` modules: a dependency as real as an import.
fn inline_paths(src: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in outside_tests(src).lines() {
        let line = line.split("//").next().unwrap_or("");
        let mut rest = line;
        while let Some(i) = rest.find("crate::") {
            let before = rest[..i].trim_end();
            let after = &rest[i + "crate::".len()..];
            let end = after
                .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
                .unwrap_or(after.len());
            if !before.ends_with("use") {
                out.push(after[..end].trim_end_matches(':').to_string());
            }
            rest = &after[end..];
        }
    }
    out
}

/// Expands `a::{b, c::{d, e}}` into `a::b`, `a::c::d`, `a::c::e`.
fn expand(path: &str) -> Vec<String> {
    let path: String = path.split_whitespace().collect::<Vec<_>>().join(" ");
    let Some(open) = path.find('{') else {
        return vec![path.split(" as ").next().unwrap().trim().to_string()];
    };
    let prefix = &path[..open];
    let inner = &path[open + 1..path.rfind('}').unwrap()];
    let (mut depth, mut start, mut parts) = (0, 0, Vec::new());
    for (i, c) in inner.char_indices() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                parts.push(&inner[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&inner[start..]);
    parts
        .into_iter()
        .filter(|p| !p.trim().is_empty())
        .flat_map(|p| expand(&format!("{prefix}{}", p.trim())))
        .collect()
}

/// The longest module path that `path` starts with.
fn resolve(path: &str, mods: &BTreeMap<String, PathBuf>) -> Option<String> {
    let parts: Vec<&str> = path.split("::").map(str::trim).collect();
    (1..=parts.len())
        .rev()
        .map(|k| parts[..k].join("::"))
        .find(|c| mods.contains_key(c))
}

/// Module → the modules it imports.
fn graph() -> BTreeMap<String, BTreeSet<String>> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mods = modules(&root);
    let mut g = BTreeMap::new();
    for (name, path) in &mods {
        let src = std::fs::read_to_string(path).unwrap();
        let deps: BTreeSet<String> = use_statements(&src)
            .iter()
            .flat_map(|u| expand(u))
            .chain(inline_paths(&src))
            .filter_map(|p| resolve(&p, &mods))
            .filter(|d| d != name)
            .collect();
        g.insert(name.clone(), deps);
    }
    g
}

/// The modules reachable from `from`.
fn reachable(g: &BTreeMap<String, BTreeSet<String>>, from: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut stack = vec![from.to_string()];
    while let Some(m) = stack.pop() {
        for d in &g[&m] {
            if seen.insert(d.clone()) {
                stack.push(d.clone());
            }
        }
    }
    seen
}

#[test]
fn no_module_imports_one_that_imports_it_back() {
    let g = graph();
    assert!(g.len() > 40, "found only {} modules", g.len());
    let cycles: Vec<String> = g
        .keys()
        .filter(|m| reachable(&g, m).contains(*m))
        .map(|m| {
            let back: Vec<&String> = g[m]
                .iter()
                .filter(|d| reachable(&g, d).contains(m))
                .collect();
            format!("src/{} ↔ {back:?}", m.replace("::", "/"))
        })
        .collect();
    assert!(cycles.is_empty(), "import cycles:\n{}", cycles.join("\n"));
}

/// The layer of a module, by its top folder; a module may import only lower layers (or its own
/// layer, which the cycle test keeps acyclic).
fn layer(module: &str) -> usize {
    match module.split("::").next().unwrap() {
        "scene" => 0,
        "ecs" => 1,
        "numerics" | "output" => 2,
        "systems" => 3,
        "plugins" => 4,
        "app" => 5,
        "cli" => 6,
        _ => 7,
    }
}

#[test]
fn each_layer_imports_only_the_layers_below_it() {
    let g = graph();
    let mut upward = Vec::new();
    for (m, deps) in &g {
        for d in deps {
            if layer(d) > layer(m) {
                upward.push(format!("src/{} imports {d}", m.replace("::", "/")));
            }
        }
    }
    assert!(upward.is_empty(), "upward imports:\n{}", upward.join("\n"));
    // numerics and output share a layer; output may use numerics, never the other way.
    let wrong: Vec<String> = g
        .iter()
        .filter(|(m, _)| m.starts_with("numerics"))
        .flat_map(|(m, d)| {
            d.iter()
                .filter(|d| d.starts_with("output"))
                .map(move |d| format!("{m} → {d}"))
        })
        .collect();
    assert!(wrong.is_empty(), "numerics imports output: {wrong:?}");
}

#[test]
fn the_parser_finds_nested_imports_and_ignores_comments() {
    let src = "use crate::a::{b, c::{d, e as f}};\n// use crate::z;\nuse crate::g;\n#[cfg(test)]\nmod tests {\n    use crate::h;\n}\n";
    let uses: Vec<String> = use_statements(src).iter().flat_map(|u| expand(u)).collect();
    assert_eq!(uses, ["a::b", "a::c::d", "a::c::e", "g"]);
    let inline =
        "fn f(x: crate::p::q::T) {} // crate::z::w\nuse crate::g;\nlet y = crate::r::s();\n";
    assert_eq!(inline_paths(inline), ["p::q::T", "r::s"]);
}
