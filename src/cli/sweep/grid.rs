//! The grid of a sweep file: its keys and values, checked key by key, and its points, built and
//! checked one at a time ([`Grid::point`]) or all at once ([`Grid::into_sweep`]).

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::files::{MAX_TEXT_INPUT_BYTES, read_bounded_text};
use crate::scene::Scene;

/// Most points a sweep may have: a point is a whole run with its own folder of outputs, and every
/// point's scene is resolved before any runs. A larger grid is refused before any file is written.
pub const MAX_SWEEP_POINTS: usize = 10_000;

/// One key of the grid: its dotted path and the values it takes.
#[derive(Debug, Clone, PartialEq)]
pub struct GridKey {
    pub path: String,
    pub values: Vec<toml::Value>,
}

/// One point of the grid: its index, the value of each grid key, and its scene text.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    pub index: usize,
    pub values: Vec<toml::Value>,
    pub scene_text: String,
}

/// A parsed sweep file.
#[derive(Debug, Clone)]
pub struct Sweep {
    pub base_file: PathBuf,
    pub out: PathBuf,
    pub keys: Vec<GridKey>,
    pub points: Vec<SweepPoint>,
}

/// A parsed sweep file whose points are not built yet: each key's values are checked on the base
/// scene with the other keys at their first values, and a point's scene is built and checked when
/// asked for. An array task running one point of a large sweep builds that point only.
#[derive(Debug, Clone)]
pub struct Grid {
    pub base_file: PathBuf,
    pub out: PathBuf,
    pub keys: Vec<GridKey>,
    /// The base scene as a table, the points' values set into copies of it.
    base: toml::Table,
    /// The sweep file, named in messages.
    file: PathBuf,
}

/// One step of a dotted key path: a table key, optionally indexing an array (`species[0]`).
#[derive(Debug, Clone, PartialEq)]
struct Segment {
    name: String,
    index: Option<usize>,
}

fn parse_path(path: &str) -> std::result::Result<Vec<Segment>, String> {
    let allowed = "allowed: dotted scene keys such as chemistry.pH or species[0].volume_fraction";
    let mut segments = Vec::new();
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((name, rest)) => {
                let digits = rest.strip_suffix(']').ok_or_else(|| format!("`{part}` has no closing ]; {allowed}"))?;
                let index = digits.parse::<usize>().map_err(|_| format!("`[{digits}]` is not an index; {allowed}"))?;
                (name, Some(index))
            }
            None => (part, None),
        };
        if name.is_empty() {
            return Err(format!("empty key in the path; {allowed}"));
        }
        segments.push(Segment { name: name.to_string(), index });
    }
    Ok(segments)
}

/// Sets `path` in `table` to `value`, creating tables on the way; arrays must exist (an index
/// beyond the base scene's array is an error).
fn set_path(table: &mut toml::Table, segments: &[Segment], value: toml::Value) -> std::result::Result<(), String> {
    let (first, rest) = segments.split_first().expect("non-empty path");
    if rest.is_empty() && first.index.is_none() {
        table.insert(first.name.clone(), value);
        return Ok(());
    }
    let entry = table.entry(first.name.clone()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let target = match first.index {
        Some(i) => {
            let array = entry.as_array_mut().ok_or_else(|| format!("`{}` is not a list in the base scene", first.name))?;
            let len = array.len();
            let item = array
                .get_mut(i)
                .ok_or_else(|| format!("`{}[{i}]`: the base scene has {len} entries (indices 0 to {})", first.name, len.max(1) - 1))?;
            if rest.is_empty() {
                *item = value;
                return Ok(());
            }
            item
        }
        None => entry,
    };
    let next = target.as_table_mut().ok_or_else(|| format!("`{}` is not a table in the base scene", first.name))?;
    set_path(next, rest, value)
}

/// Reads and checks a sweep file: every point's scene parses and resolves.
pub fn load_sweep(path: &Path, out_override: Option<&Path>) -> Result<Sweep> {
    load_grid(path, out_override)?.into_sweep()
}

/// Reads a sweep file and checks its keys, each value with the other keys at their first values;
/// no point is built.
pub fn load_grid(path: &Path, out_override: Option<&Path>) -> Result<Grid> {
    let text = read_bounded_text(path, MAX_TEXT_INPUT_BYTES, "give a sweep file (TOML)")?;
    parse_grid(&text, path, out_override)
}

/// [`load_sweep`] on the text of a sweep file; `path` names it in messages, and the base scene
/// is read relative to its folder.
pub fn parse_sweep(text: &str, path: &Path, out_override: Option<&Path>) -> Result<Sweep> {
    parse_grid(text, path, out_override)?.into_sweep()
}

/// [`load_grid`] on the text of a sweep file.
pub fn parse_grid(text: &str, path: &Path, out_override: Option<&Path>) -> Result<Grid> {
    let table: toml::Table = toml::from_str(text).map_err(|e| Error::input(path, e.message().trim().replace('\n', " ")))?;
    for key in table.keys() {
        if !["scene", "out", "grid"].contains(&key.as_str()) {
            return Err(Error::input(path, format!("unknown key `{key}`; allowed: scene, out, grid")));
        }
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let base_name = table
        .get("scene")
        .and_then(|v| v.as_str())
        .ok_or_else(|| Error::input(path, "scene: required, the base scene file (a path relative to this file)"))?;
    if base_name.trim().is_empty() {
        return Err(Error::input(path, "scene: is empty; give the base scene file (a path relative to this file)"));
    }
    let base_file = dir.join(base_name);
    let base_text = read_bounded_text(&base_file, MAX_TEXT_INPUT_BYTES, "give the base scene file (TOML) as `scene`")?;
    // The base must be a valid scene on its own.
    Scene::parse(&base_text, &base_file)?;
    let base: toml::Table = toml::from_str(&base_text).map_err(|e| Error::input(&base_file, e.message().trim()))?;
    // The file's `out` is confined to the working folder (checked also under `--out DIR`, which
    // places a sweep anywhere and replaces it).
    if let Some(v) = table.get("out") {
        let text = v.as_str().ok_or_else(|| Error::input(path, "out: must be a folder path (a string)"))?;
        let confined = !text.is_empty()
            && !text.chars().any(char::is_control)
            && Path::new(text).components().all(|c| matches!(c, std::path::Component::Normal(_) | std::path::Component::CurDir));
        if !confined {
            return Err(Error::input(
                path,
                format!("out: is {text:?}, allowed: a relative folder path below the working folder, without `..` (use --out DIR to write elsewhere)"),
            ));
        }
    }
    let out = match (out_override, table.get("out")) {
        (Some(o), _) => o.to_path_buf(),
        (None, Some(v)) => PathBuf::from(v.as_str().expect("checked above")),
        (None, None) => PathBuf::from("out").join(path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "sweep".into())),
    };
    let grid = table
        .get("grid")
        .and_then(|g| g.as_table())
        .ok_or_else(|| Error::input(path, "grid: required, a table of dotted scene keys, each a list of values"))?;
    // The point count, checked before any value is tried or any point built: every list counts
    // at least 1 here (an empty or non-list value is refused below).
    let lengths: Vec<usize> = grid.values().map(|v| v.as_array().map_or(1, |a| a.len().max(1))).collect();
    let count = lengths.iter().try_fold(1usize, |acc, &n| acc.checked_mul(n));
    if count.is_none_or(|n| n > MAX_SWEEP_POINTS) {
        let product = lengths.iter().map(|n| n.to_string()).collect::<Vec<_>>().join(" x ");
        let points = count.map_or(format!("more than {}", usize::MAX), |n| n.to_string());
        return Err(Error::input(
            path,
            format!("grid: {product} = {points} points, allowed at most {MAX_SWEEP_POINTS}; split the sweep into several files"),
        ));
    }
    let mut keys = Vec::new();
    let mut paths = Vec::new();
    for (key, values) in grid {
        let values = values
            .as_array()
            .filter(|a| !a.is_empty())
            .ok_or_else(|| Error::input(path, format!("grid.\"{key}\": must be a non-empty list of values")))?;
        paths.push(parse_path(key).map_err(|e| Error::input(path, format!("grid.\"{key}\": {e}")))?);
        keys.push(GridKey { path: key.clone(), values: values.clone() });
    }
    // Each value on the base with every other key at its first value (so a key may depend on
    // another, as `contact.critical_rolling_displacement` on `contact.rolling`): names the key
    // and value that a scene refuses.
    let mut first = base.clone();
    for (segments, key) in paths.iter().zip(&keys) {
        set_path(&mut first, segments, key.values[0].clone()).map_err(|e| Error::input(path, format!("grid.\"{}\": {e}", key.path)))?;
    }
    for (segments, key) in paths.iter().zip(&keys) {
        for v in &key.values {
            let mut scene = first.clone();
            set_path(&mut scene, segments, v.clone()).expect("set above");
            check_scene(&scene, &base_file).map_err(|e| Error::input(path, format!("grid.\"{}\" = {v}: {e}", key.path)))?;
        }
    }
    if keys.is_empty() {
        return Err(Error::input(path, "grid: give at least one key"));
    }
    Ok(Grid { base_file, out, keys, base, file: path.to_path_buf() })
}

impl Grid {
    /// The number of points: the product of the keys' list lengths.
    pub fn len(&self) -> usize {
        self.keys.iter().map(|k| k.values.len()).product()
    }

    /// Whether the grid has no points (never, once parsed: every key has a value).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Point `index` (below [`Grid::len`]), its scene built and checked.
    pub fn point(&self, index: usize) -> Result<SweepPoint> {
        // Mixed radix, the last key fastest.
        let mut rest = index;
        let mut values = vec![toml::Value::Boolean(false); self.keys.len()];
        for (k, key) in self.keys.iter().enumerate().rev() {
            values[k] = key.values[rest % key.values.len()].clone();
            rest /= key.values.len();
        }
        let mut scene = self.base.clone();
        for (key, v) in self.keys.iter().zip(&values) {
            set_path(&mut scene, &parse_path(&key.path).expect("checked"), v.clone()).expect("checked");
        }
        let described = describe(&self.keys, &values);
        check_scene(&scene, &self.base_file).map_err(|e| Error::input(&self.file, format!("point {index} ({described}): {e}")))?;
        let scene_text = toml::to_string_pretty(&scene).expect("a TOML table serializes");
        Ok(SweepPoint { index, values, scene_text })
    }

    /// Every point, each checked.
    pub fn into_sweep(self) -> Result<Sweep> {
        let points = (0..self.len()).map(|index| self.point(index)).collect::<Result<Vec<_>>>()?;
        Ok(Sweep { base_file: self.base_file, out: self.out, keys: self.keys, points })
    }
}

/// Parses and resolves a scene table; the message is the scene's own (key and allowed values).
fn check_scene(scene: &toml::Table, base_file: &Path) -> std::result::Result<(), String> {
    let text = toml::to_string(scene).map_err(|e| e.to_string())?;
    let parsed: Scene = toml::from_str(&text).map_err(|e| e.message().trim().replace('\n', " "))?;
    let mut parsed = parsed;
    if parsed.run.duration.is_none() && parsed.run.steps.is_none() {
        parsed.run.steps = Some(1);
    }
    parsed.resolve(base_file).map(|_| ()).map_err(|e| {
        let m = e.to_string();
        let prefix = format!("{}: ", base_file.display());
        m.strip_prefix(&prefix).map(str::to_string).unwrap_or(m)
    })
}

/// `chemistry.pH=3, species[0].volume_fraction=0.2`
pub(super) fn describe(keys: &[GridKey], values: &[toml::Value]) -> String {
    keys.iter().zip(values).map(|(k, v)| format!("{}={}", k.path, v)).collect::<Vec<_>>().join(", ")
}

/// The folder of point `index`.
pub fn point_dir(out: &Path, index: usize) -> PathBuf {
    out.join(format!("p{index:03}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A sweep file beside the shipped sweeps, so its base is the shipped reference-study scene.
    fn parse(grid: &str) -> Result<Grid> {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/sweeps/test.toml");
        parse_grid(&format!("scene = \"../scenes/reference_study.toml\"\n[grid]\n{grid}"), &path, None)
    }

    #[test]
    fn a_key_may_depend_on_another_keys_value() {
        // The critical rolling displacement is allowed only with elastic-plastic rolling, which
        // the base scene does not set: the grid sets both.
        let grid = parse("\"contact.rolling\" = [\"elastic_plastic\"]\n\"contact.critical_rolling_displacement\" = [0.2e-9, 0.8e-9]\n").unwrap();
        assert_eq!(grid.len(), 2);
        assert!(grid.point(1).unwrap().scene_text.contains("critical_rolling_displacement = 0.0000000008"));
        // Without the key it depends on, the value is refused, naming the key and the value.
        let e = parse("\"contact.critical_rolling_displacement\" = [0.2e-9]\n").unwrap_err().to_string();
        assert!(e.contains("grid.\"contact.critical_rolling_displacement\" = 0.0000000002") && e.contains("elastic_plastic"), "{e}");
        // A value out of range is named though another key comes first.
        let e = parse("\"contact.rolling\" = [\"elastic_plastic\"]\n\"contact.critical_rolling_displacement\" = [0.2e-9, -1.0]\n").unwrap_err().to_string();
        assert!(e.contains("= -1.0") && e.contains("critical_rolling_displacement"), "{e}");
    }
}
