//! README's table of allowed ranges (`### Allowed ranges`) and the scene loader agree: for every
//! row, a value just outside each bound is refused naming the key and saying what is allowed,
//! and the bound itself (or, for an excluded bound, a value just inside it) is not refused for
//! that key.

use flocdem::scene::Scene;
use std::path::Path;

/// A scene every key of the table can be set in.
const BASE: &str = r#"
[[species]]
count = 100
volume_fraction = 0.1
radius = 0.5e-6
density = 1080.0
[domain]
planar = true
[chemistry.species.species0]
zeta = -0.02
[interactions.vdw]
enabled = true
[interactions.jkr]
enabled = true
[run]
steps = 10
"#;

struct Row {
    key: String,
    lo: f64,
    lo_included: bool,
    hi: f64,
    hi_included: bool,
}

fn readme_rows() -> Vec<Row> {
    let readme = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("README.md")).unwrap();
    let start = readme.find("### Allowed ranges").expect("README has `### Allowed ranges`");
    let rows: Vec<Row> = readme[start..]
        .lines()
        .skip_while(|l| !l.starts_with('|'))
        .take_while(|l| l.starts_with('|'))
        .skip(2)
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let key = cells[1].trim_matches('`').to_string();
            let range = cells[2];
            let (lo_included, hi_included) = (range.starts_with('['), range.ends_with(']'));
            let inner = range.trim_matches(['[', ']', '(', ')']);
            let (lo, hi) = inner.split_once(',').unwrap_or_else(|| panic!("range `{range}` of {key}"));
            Row { key, lo: lo.trim().parse().unwrap(), lo_included, hi: hi.trim().parse().unwrap(), hi_included }
        })
        .collect();
    assert!(rows.len() >= 15, "README's range table has {} rows", rows.len());
    rows
}

/// The base scene with `key` (README's dotted key; `species.` is the first species) set to `value`.
fn scene_with(key: &str, value: toml::Value) -> String {
    let mut table: toml::Table = toml::from_str(BASE).unwrap();
    let segments: Vec<&str> = key.split('.').collect();
    let mut at: &mut toml::Table = &mut table;
    if segments[0] == "species" {
        at = table.get_mut("species").unwrap().as_array_mut().unwrap()[0].as_table_mut().unwrap();
    } else {
        for s in &segments[..segments.len() - 1] {
            at = at.entry(s.to_string()).or_insert_with(|| toml::Value::Table(Default::default())).as_table_mut().unwrap();
        }
    }
    at.insert(segments[segments.len() - 1].to_string(), value);
    toml::to_string(&table).unwrap()
}

/// The loader's message for `key = value`, or None when the scene resolves.
fn refusal(key: &str, value: f64) -> Option<String> {
    let value = if key == "species.count" {
        if value < 0.0 { return Some(format!("{key}: a count is not negative")) }
        toml::Value::Integer(value as i64)
    } else {
        toml::Value::Float(value)
    };
    let text = scene_with(key, value);
    let file = Path::new("range.toml");
    Scene::parse(&text, file).and_then(|s| s.resolve(file)).err().map(|e| e.to_string())
}

/// The loader's name of README's key.
fn loader_key(key: &str) -> String {
    match key.strip_prefix("species.") {
        Some(k) => format!("species[0].{k}"),
        None => key.to_string(),
    }
}

/// `bound` moved by a millionth outward (`outward` = 1) or inward (-1); a zero bound by a
/// millionth of the range's `scale`.
fn nudged(bound: f64, outward: f64, scale: f64) -> f64 {
    if bound == 0.0 { outward * 1e-6 * scale } else { bound * (1.0 + outward * 1e-6 * bound.signum()) }
}

#[test]
fn readme_ranges_are_the_loaders_limits() {
    let mut failures = Vec::new();
    for row in readme_rows() {
        let named = loader_key(&row.key);
        let integer = row.key == "species.count";
        for (bound, included, outward) in [(row.lo, row.lo_included, -1.0), (row.hi, row.hi_included, 1.0)] {
            let outside = if integer { bound + outward } else if included { nudged(bound, outward, row.hi) } else { bound };
            let inside = if integer || included { bound } else { nudged(bound, -outward, row.hi) };
            match refusal(&row.key, outside) {
                Some(m) if m.contains(&format!("{named}: ")) && m.contains("allowed") => {}
                other => failures.push(format!("{} = {outside:e} (outside README's range) gave {other:?}", row.key)),
            }
            if let Some(m) = refusal(&row.key, inside)
                && m.contains(&format!("{named}: ")) {
                failures.push(format!("{} = {inside:e} (inside README's range) refused: {m}", row.key));
            }
        }
    }
    assert!(failures.is_empty(), "README and the loader disagree:\n{}", failures.join("\n"));
}
