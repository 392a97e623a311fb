//! The import rule of docs/architecture.md: a module of `src/` imports only modules of its own
//! layer or below, and neither `engine` nor `forces` imports `analysis`. The rule is read from the
//! source itself (every `crate::MODULE` path outside comments), so a new upward import fails here.

use std::path::{Path, PathBuf};

/// The layers, lowest first; a module may use its own layer and those before it.
const LAYERS: [&[&str]; 12] = [
    &["constants", "error", "geom", "files", "provenance", "threads"],
    &["snapshot"],
    &["theory"],
    &["timestep"],
    &["analysis"],
    &["scene"],
    &["forces"],
    &["engine"],
    &["io"],
    &["plots"],
    &["simulation", "validation"],
    &["cli"],
];

/// Modules that must not import `analysis` although it lies below them (the step never depends
/// on what is measured of it).
const NEVER_ANALYSIS: [&str; 2] = ["engine", "forces"];

fn layer_of(module: &str) -> Option<usize> {
    LAYERS.iter().position(|layer| layer.contains(&module))
}

/// Every upward (or forbidden) import in `text`, the source of a file of top-level module `module`.
fn violations(module: &str, file: &str, text: &str) -> Vec<String> {
    let Some(own) = layer_of(module) else {
        return vec![format!("{file}: module `{module}` has no layer in tests/architecture.rs")];
    };
    let mut found = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let code = line.split("//").next().unwrap_or("");
        let mut rest = code;
        while let Some(at) = rest.find("crate::") {
            rest = &rest[at + "crate::".len()..];
            let target: String = rest.chars().take_while(|c| c.is_ascii_lowercase() || *c == '_').collect();
            // `$crate::` in macros and paths into the crate root's own items are not modules.
            let Some(theirs) = layer_of(&target) else { continue };
            if theirs > own {
                found.push(format!("{file}:{}: {module} (layer {own}) imports {target} (layer {theirs})", n + 1));
            }
            if NEVER_ANALYSIS.contains(&module) && target == "analysis" {
                found.push(format!("{file}:{}: {module} imports analysis", n + 1));
            }
        }
    }
    found
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src is readable") {
        let path = entry.expect("src entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn no_module_imports_a_layer_above_its_own() {
    let root = src();
    let mut files = Vec::new();
    rust_files(&root, &mut files);
    let mut found = Vec::new();
    for path in &files {
        let relative = path.strip_prefix(&root).expect("under src");
        let first = relative.components().next().expect("a component").as_os_str().to_string_lossy().into_owned();
        let module = first.trim_end_matches(".rs");
        if matches!(module, "lib" | "main") {
            continue;
        }
        let text = std::fs::read_to_string(path).expect("source is UTF-8");
        found.extend(violations(module, &relative.display().to_string(), &text));
    }
    assert!(files.len() > 50, "found only {} files under {}", files.len(), root.display());
    assert!(found.is_empty(), "imports against the layers (docs/architecture.md):\n{}", found.join("\n"));
}

#[test]
fn every_top_level_module_has_a_layer() {
    let lib = std::fs::read_to_string(src().join("lib.rs")).expect("lib.rs");
    let modules: Vec<&str> =
        lib.lines().filter_map(|l| l.trim().strip_prefix("pub mod ")).map(|m| m.trim_end_matches(';')).collect();
    assert!(modules.len() >= 12, "lib.rs lists {modules:?}");
    let missing: Vec<&&str> = modules.iter().filter(|m| layer_of(m).is_none()).collect();
    assert!(missing.is_empty(), "modules without a layer in tests/architecture.rs and docs/architecture.md: {missing:?}");
}

#[test]
fn the_checker_finds_upward_and_forbidden_imports() {
    let text = "use crate::geom::Vec3;\nuse crate::engine::World;\n// crate::cli in a comment\nlet x = crate::analysis::aggregates::find_aggregates;\n";
    assert_eq!(violations("theory", "t.rs", text).len(), 2, "engine and analysis above theory");
    assert_eq!(violations("forces", "f.rs", text).len(), 2, "engine above forces; forces never imports analysis");
    assert!(violations("cli", "c.rs", text).is_empty());
    assert_eq!(violations("nowhere", "n.rs", text).len(), 1, "a module without a layer is reported");
}
