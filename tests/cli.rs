//! The `flocdem run` command as a user meets it: outputs, determinism, the resolved scene, and
//! one-line errors with exit code 2 for bad scenes.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

fn flocdem() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flocdem"))
}

const SMALL: &str = r#"
name = "small"
[[species]]
count = 60
volume_fraction = 0.1
radius = 0.5e-6
density = 1080.0
[domain]
planar = true
[run]
steps = 300
seed = 5
output_interval = 1e-2
"#;

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(files(&p));
        } else {
            out.push(p);
        }
    }
    out.sort();
    out
}

#[test]
fn run_writes_the_documented_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write(tmp.path(), "small.toml", SMALL);
    let out = tmp.path().join("out");
    let status = flocdem().arg("run").arg(&scene).arg("--out").arg(&out).arg("--quiet").status().unwrap();
    assert!(status.success());
    for f in ["timeseries.csv", "scene.resolved.toml", "summary.json", "particles/000000.csv"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "finished");
    assert_eq!(summary["steps"], 300);
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let header = ts.lines().next().unwrap();
    assert!(header.starts_with("t_s,step,"), "{header}");
    assert!(!ts.contains("NaN") && !ts.contains("inf"));
    let snap = std::fs::read_to_string(out.join("particles/000001.csv")).unwrap();
    assert!(snap.starts_with("id,species,x_m,y_m,z_m,r_m"));
    assert_eq!(snap.lines().count(), 61);
    // No temporary file is left behind.
    assert!(files(&out).iter().all(|p| !p.file_name().unwrap().to_string_lossy().starts_with('.')));
}

#[test]
fn the_same_seed_gives_identical_output_files_and_another_seed_does_not() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write(tmp.path(), "small.toml", SMALL);
    let run = |out: &str, seed: &str| {
        let o = tmp.path().join(out);
        let s = flocdem().args(["run", "--quiet", "--seed", seed]).arg(&scene).arg("--out").arg(&o).status().unwrap();
        assert!(s.success());
        o
    };
    let (a, b, c) = (run("a", "5"), run("b", "5"), run("c", "6"));
    let fa = files(&a);
    assert!(fa.len() > 5);
    for f in &fa {
        let rel = f.strip_prefix(&a).unwrap();
        if rel == Path::new("summary.json") {
            continue; // holds the wall time
        }
        assert_eq!(std::fs::read(f).unwrap(), std::fs::read(b.join(rel)).unwrap(), "{} differs", rel.display());
    }
    let last = fa.iter().rfind(|p| p.extension().is_some_and(|e| e == "csv")).unwrap().strip_prefix(&a).unwrap().to_path_buf();
    assert_ne!(std::fs::read(a.join(&last)).unwrap(), std::fs::read(c.join(&last)).unwrap());
}

#[test]
fn the_resolved_scene_reloads_to_itself() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = write(tmp.path(), "small.toml", SMALL);
    let out = tmp.path().join("out");
    assert!(flocdem().arg("run").arg("-q").arg(&scene).arg("--out").arg(&out).status().unwrap().success());
    let path = out.join("scene.resolved.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let resolved = flocdem::scene::Scene::parse(&text, &path).unwrap();
    assert_eq!(flocdem::scene::Scene::parse(&resolved.resolve(&path).unwrap().to_toml(), &path).unwrap(), resolved, "resolving a resolved scene changes nothing");
    // Rerunning the resolved scene reproduces the run.
    let again = tmp.path().join("again");
    assert!(flocdem().arg("run").arg("-q").arg(&path).arg("--out").arg(&again).status().unwrap().success());
    assert_eq!(std::fs::read(out.join("timeseries.csv")).unwrap(), std::fs::read(again.join("timeseries.csv")).unwrap());
}

/// Runs a bad scene: exit 2, one line on stderr containing every `expected` part, no summary.
fn refused(text: &[u8], expected: &[&str]) {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("bad.toml");
    std::fs::write(&scene, text).unwrap();
    let out = tmp.path().join("out");
    let o = flocdem().arg("run").arg(&scene).arg("--out").arg(&out).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr}");
    assert!(stderr.contains("bad.toml"), "names the file: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "expected {e:?} in: {stderr}");
    }
    assert!(!stderr.contains("panicked"));
    assert!(!out.join("summary.json").exists(), "a refused run leaves nothing looking complete");
}

fn with(key_line_old: &str, new: &str) -> Vec<u8> {
    assert!(SMALL.contains(key_line_old));
    SMALL.replacen(key_line_old, new, 1).into_bytes()
}

#[test]
fn an_unknown_key_is_refused_with_its_line() {
    refused(&with("density = 1080.0", "density = 1080.0\ncolour = \"red\""), &["line 8", "unknown field `colour`"]);
    refused(&with("[run]", "[runn]"), &["line 10", "runn"]);
}

#[test]
fn invalid_values_are_refused_naming_the_key_and_the_allowed_range() {
    refused(&with("radius = 0.5e-6", "radius = -0.5e-6"), &["species[0].radius", "allowed"]);
    refused(&with("radius = 0.5e-6", "radius = 0.0"), &["species[0].radius", "allowed"]);
    refused(&with("radius = 0.5e-6", "radius = nan"), &["species[0].radius", "allowed"]);
    refused(&with("density = 1080.0", "density = 1e30"), &["species[0].density", "allowed"]);
    refused(&with("steps = 300", "steps = 300\ndt = 0.0"), &["run.dt", "allowed"]);
    refused(&with("steps = 300", "steps = 300\ndt = -1e-5"), &["run.dt", "allowed"]);
    refused(&with("steps = 300", "steps = 300\ndt = \"fast\""), &["run.dt", "\"auto\""]);
    refused(&with("steps = 300", "steps = 300\nduration = 5.0"), &["run", "give one"]);
    refused(&with("count = 60\n", ""), &["species[0]", "count and volume_fraction"]);
    refused(&with("[domain]\nplanar = true", "[domain]\nplanar = true\nsize = [1e-4, 1e-4]"), &["species[0]", "give one"]);
    let sized = |size: &str| {
        SMALL.replacen("volume_fraction = 0.1\n", "", 1).replacen("planar = true", &format!("planar = true\nsize = {size}"), 1)
    };
    refused(sized("[1e-6, 1e-6]").as_bytes(), &["domain.size[0]", "at least"]);
    refused(sized("[1e-5]").as_bytes(), &["domain.size", "allowed 2"]);
    refused(&with("steps = 300", "steps = 300\ndt = 1e-1"), &["run.dt", "radius"]);
    refused(&with("count = 60", "count = 100000000000"), &["species[0].count", "allowed"]);
    refused(&with("steps = 300", "steps = 1000000000000000"), &["run", "steps"]);
}

#[test]
fn a_fraction_that_cannot_be_placed_is_refused() {
    refused(&with("volume_fraction = 0.1", "volume_fraction = 0.7"), &["could not place", "lower the fraction"]);
}

#[test]
fn empty_and_binary_files_are_refused() {
    refused(b"", &["empty scene"]);
    refused(&[0xff, 0xfe, 0x00, 0x13, 0x37], &["not UTF-8"]);
    refused(b"this is not toml", &["line 1"]);
}

#[test]
fn every_command_explains_itself() {
    for args in [vec!["--help"], vec!["run", "--help"]] {
        let o = flocdem().args(&args).output().unwrap();
        assert!(o.status.success());
        assert!(String::from_utf8_lossy(&o.stdout).contains("Usage"));
    }
}

/// Runs flocdem with `args`; (exit code, stderr).
fn flocdem_with(args: &[&std::ffi::OsStr]) -> (Option<i32>, String) {
    let out = flocdem().args(args).output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn an_output_on_an_input_or_on_another_output_is_refused_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let particles = write(tmp.path(), "p.csv", "x,y,r\n0,0,1\n2,0,1\n10,0,1\n");
    let before = std::fs::read(&particles).unwrap();
    let scene = write(tmp.path(), "s.toml", SMALL);
    let t = tmp.path().join("t.csv");
    let os = |s: &str| std::ffi::OsString::from(s);
    let p = particles.as_os_str().to_owned();
    let t_os = t.as_os_str().to_owned();
    // The same file under another spelling of its path.
    let p_again = tmp.path().join(".").join("p.csv").into_os_string();
    let cases: Vec<(Vec<std::ffi::OsString>, &str)> = vec![
        (vec![os("analyze"), p.clone(), os("-o"), p_again.clone()], "is the input file"),
        (vec![os("surface"), p.clone(), os("-o"), p_again.clone()], "is the input file"),
        (vec![os("fit"), p.clone(), os("-o"), p_again.clone()], "is the input file"),
        (vec![os("dlvo"), scene.as_os_str().to_owned(), os("-o"), scene.as_os_str().to_owned()], "is the input file"),
        (vec![os("analyze"), p.clone(), os("-o"), t_os.clone(), os("--summary"), t_os.clone()], "also the path given to -o"),
        (vec![os("surface"), p.clone(), os("-o"), t_os.clone(), os("--per-particle"), t_os.clone()], "also the path given to -o"),
    ];
    for (args, expected) in cases {
        let refs: Vec<&std::ffi::OsStr> = args.iter().map(|a| a.as_os_str()).collect();
        let (code, stderr) = flocdem_with(&refs);
        assert_eq!(code, Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert_eq!(std::fs::read(&particles).unwrap(), before, "{args:?} changed the input");
        assert!(!t.exists(), "{args:?} wrote an output");
    }
    assert_eq!(std::fs::read(&scene).unwrap(), SMALL.as_bytes());
}

#[test]
fn run_outputs_and_numbered_pictures_never_land_on_the_input() {
    let tmp = tempfile::tempdir().unwrap();
    // `run --out OUT` with the scene where the run writes: OUT/scene.resolved.toml, a file it
    // removes (OUT/summary.json), a file in a folder it fills (OUT/particles/000000.csv).
    for name in ["scene.resolved.toml", "summary.json", "particles/000000.csv"] {
        let out = tmp.path().join(format!("out_{}", name.replace('/', "_")));
        std::fs::create_dir_all(out.join("particles")).unwrap();
        let scene = write(&out, name, SMALL);
        let (code, stderr) = flocdem_with(&[
            "run".as_ref(),
            scene.as_os_str(),
            "--out".as_ref(),
            out.as_os_str(),
            "--quiet".as_ref(),
        ]);
        assert_eq!(code, Some(2), "{name}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{name}: {stderr}");
        assert!(stderr.contains("--out") && stderr.contains("input file"), "{name}: {stderr}");
        assert_eq!(std::fs::read(&scene).unwrap(), SMALL.as_bytes(), "{name}: the scene changed");
        assert!(!out.join("timeseries.csv").exists(), "{name}: the run started");
    }
    // `surface --slice z=A:B:2 --svg pic.svg` writes pic_0.svg and pic_1.svg: an input named
    // pic_1.svg (a particle file; the readers go by content) is refused, before any picture.
    let input = write(tmp.path(), "pic_1.svg", "x,y,z,r\n0,0,0,1\n2,0,0,1\n0,2,0,1\n");
    let before = std::fs::read(&input).unwrap();
    let svg = tmp.path().join("pic.svg");
    let (code, stderr) = flocdem_with(&[
        "surface".as_ref(),
        input.as_os_str(),
        "--slice".as_ref(),
        "z=-0.5:0.5:2".as_ref(),
        "--svg".as_ref(),
        svg.as_os_str(),
    ]);
    assert_eq!(code, Some(2), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("--svg") && stderr.contains("pic_1.svg: is the input file"), "{stderr}");
    assert_eq!(std::fs::read(&input).unwrap(), before, "the input changed");
    assert!(!tmp.path().join("pic_0.svg").exists(), "a picture was written");
}

#[cfg(unix)]
#[test]
fn an_output_onto_a_symlink_writes_its_target_and_keeps_the_link() {
    let tmp = tempfile::tempdir().unwrap();
    let particles = write(tmp.path(), "p.csv", "x,y,r\n0,0,1\n2,0,1\n10,0,1\n");
    let target = write(tmp.path(), "target.csv", "old\n");
    let link = tmp.path().join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let out = flocdem().arg("analyze").arg(&particles).arg("-o").arg(&link).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(std::fs::symlink_metadata(&link).unwrap().file_type().is_symlink(), "the link was replaced by a file");
    assert!(std::fs::read_to_string(&target).unwrap().starts_with("aggregate"), "the target was not written");
    // A link to the input is the input.
    let to_input = tmp.path().join("to_input.csv");
    std::os::unix::fs::symlink(&particles, &to_input).unwrap();
    let out = flocdem().arg("analyze").arg(&particles).arg("-o").arg(&to_input).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(std::fs::read_to_string(&particles).unwrap().starts_with("x,y,r"));
    // A link to a device (a pipe here) is written into, not replaced, and gets no summary beside.
    let out = flocdem().arg("analyze").arg(&particles).arg("-o").arg("/dev/stdout").output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("aggregate,"));
    assert!(std::fs::symlink_metadata("/dev/stdout").unwrap().file_type().is_symlink());
    assert!(!Path::new("/dev/stdout.summary.json").exists());
}

/// The surface-forces part of the line `flocdem run` prints at its start, and the first line
/// `flocdem dlvo` prints, for `scene`.
fn surface_forces_of_run_and_dlvo(dir: &Path, scene: &Path) -> (String, String, String) {
    let run = flocdem().arg("run").arg(scene).arg("--out").arg(dir.join("out")).arg("--steps").arg("20").output().unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr).into_owned();
    assert!(run.status.success(), "{stderr}");
    let line = stderr.lines().find(|l| l.starts_with("force models: ")).unwrap_or_else(|| panic!("no start line: {stderr}"));
    let (_, surface) = line.split_once("; surface forces: ").unwrap_or_else(|| panic!("{line}"));
    let dlvo = flocdem().arg("dlvo").arg(scene).output().unwrap();
    assert!(dlvo.status.success(), "{}", String::from_utf8_lossy(&dlvo.stderr));
    let stdout = String::from_utf8_lossy(&dlvo.stdout).into_owned();
    (line.to_string(), format!("surface forces: {surface}"), stdout.lines().next().unwrap().to_string())
}

#[test]
fn run_and_dlvo_state_the_same_surface_forces_and_chemistry_without_interactions_is_named() {
    let tmp = tempfile::tempdir().unwrap();
    let chemistry = format!("{SMALL}[chemistry]\npH = 3.5\nionic_strength_mol_per_l = 0.1\n");
    let scene = write(tmp.path(), "charged.toml", &chemistry);
    let (line, run_says, dlvo_says) = surface_forces_of_run_and_dlvo(tmp.path(), &scene);
    assert!(line.starts_with("force models: drag, Brownian (translational and rotational)"), "{line}");
    assert!(run_says.contains("none: [chemistry] is set, but the scene has no [interactions] table"), "{run_says}");
    assert!(dlvo_says.starts_with(&run_says), "run: {run_says}\ndlvo: {dlvo_says}");
    assert!(dlvo_says.contains("the profile below is what [interactions] would give"), "{dlvo_says}");

    let with = format!("{chemistry}[interactions.vdw]\nhamaker_constant = 5e-21\n[interactions.jkr]\nenabled = false\n");
    let scene = write(tmp.path(), "interacting.toml", &with);
    let (line, run_says, dlvo_says) = surface_forces_of_run_and_dlvo(tmp.path(), &scene);
    assert!(line.contains("surface_forces"), "{line}");
    assert!(run_says.contains("vdW A = 5e-21 J") && run_says.contains("EDL zeta") && !run_says.contains("JKR"), "{run_says}");
    assert_eq!(run_says, dlvo_says);
}

#[test]
fn version_and_provenance_name_the_build_and_hash_the_resolved_scene() {
    let out = flocdem().arg("--version").output().unwrap();
    let version = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(out.status.success());
    assert!(version.starts_with(&format!("flocdem {} (commit ", env!("CARGO_PKG_VERSION"))), "{version}");

    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("s.toml");
    std::fs::write(&scene, "[[species]]\ncount = 20\nvolume_fraction = 0.1\nradius = 0.5e-6\ndensity = 1080.0\n[domain]\nplanar = true\n[run]\nsteps = 20\nseed = 11\n").unwrap();
    let dir = tmp.path().join("o");
    let run = flocdem().arg("run").arg(&scene).arg("--out").arg(&dir).arg("--quiet").output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let p = &summary["provenance"];
    assert_eq!(p["flocdem_version"], env!("CARGO_PKG_VERSION"));
    assert_eq!(p["seed"], 11);
    let commit = p["commit"].as_str().unwrap();
    assert!(version.contains(&format!("(commit {commit})")), "{version} vs {commit}");
    // The documented check, by the system's sha256sum: the resolved scene's non-comment, non-blank lines.
    let resolved = std::fs::read_to_string(dir.join("scene.resolved.toml")).unwrap();
    assert!(resolved.starts_with("# flocdem ") && resolved.lines().next().unwrap().ends_with(p["resolved_scene_sha256"].as_str().unwrap()));
    let keys: String = resolved.lines().filter(|l| !l.is_empty() && !l.starts_with('#')).map(|l| format!("{l}\n")).collect();
    let keys_file = tmp.path().join("keys");
    std::fs::write(&keys_file, keys).unwrap();
    let sum = Command::new("sha256sum").arg(&keys_file).output().expect("sha256sum (coreutils)");
    let sum = String::from_utf8_lossy(&sum.stdout).split_whitespace().next().unwrap_or("").to_string();
    assert_eq!(p["resolved_scene_sha256"].as_str().unwrap(), sum);
}

#[test]
fn validate_case_refuses_an_unknown_case_and_bad_seeds_in_one_line() {
    let validate = |args: &[&str]| std::process::Command::new(env!("CARGO_BIN_EXE_flocdem")).arg("validate").args(args).output().unwrap();
    for (args, expected) in [
        (&["--case", "nope"][..], &["--case nope", "allowed", "encounter_model_w7e2_100mM"][..]),
        (&["--case", "encounter_model_w7e2_100mM", "--seeds", "5-3"], &["--seeds", "FIRST-LAST"]),
        (&["--case", "encounter_model_w7e2_100mM", "--seeds", "1-5000"], &["--seeds", "at most 1000"]),
        (&["--seeds", "1-3"], &["--case"]),
        (&["--quick", "--case", "encounter_model_w1e3_1mM"], &["--quick", "--case"]),
    ] {
        let o = validate(args);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        assert_eq!(lines.len(), 1, "{args:?}: {stderr}");
        assert!(expected.iter().all(|e| stderr.contains(e)), "{args:?}: {stderr}");
    }
}

#[test]
fn a_run_with_the_encounter_model_off_says_so_and_records_it() {
    // 0.1 mM, -8 mV: a 15.8 kT barrier 8.7 nm wide, 0.6 rms steps at the default step, which the
    // encounter model takes; `run.encounter_model = false` leaves it to the explicit step.
    let dir = tempfile::tempdir().unwrap();
    let scene = |model: &str| {
        format!("[[species]]\nname = \"cells\"\ncount = 20\nradius = 0.5e-6\ndensity = 1080.0\n[domain]\nsize = [2e-5, 2e-5, 2e-5]\n[chemistry]\nionic_strength_mol_per_l = 1e-4\n[chemistry.species.cells]\nzeta = -0.008\n[interactions]\n[gravity]\nenabled = false\n[run]\nsteps = 3\n{model}")
    };
    for (model, treatment, said) in [("", "encounter_model", "the encounter model captures"), ("encounter_model = false\n", "encounter_model_off", "the encounter model is off")] {
        let file = write(dir.path(), "wide.toml", &scene(model));
        let out = dir.path().join(format!("out_{treatment}"));
        let o = flocdem().arg("run").arg(&file).arg("--out").arg(&out).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let start = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
        assert!(start.contains(said), "{start}");
        let summary = std::fs::read_to_string(out.join("summary.json")).unwrap();
        assert!(summary.contains(&format!("\"treatment\": \"{treatment}\"")), "{summary}");
        let resolved = std::fs::read_to_string(out.join("scene.resolved.toml")).unwrap();
        assert_eq!(resolved.contains("encounter_model = false"), !model.is_empty());
        let dlvo = flocdem().arg("dlvo").arg(&file).output().unwrap();
        assert!(String::from_utf8_lossy(&dlvo.stdout).contains(said));
    }
}

#[test]
fn a_run_on_a_wide_barrier_says_its_substeps_and_records_them() {
    // 10 uM, -6 mV: an 11.7 kT barrier 28 nm wide, 2.0 rms steps at the default step: the
    // explicit step crosses it, its pairs within the barrier's range in substeps.
    let dir = tempfile::tempdir().unwrap();
    let text = "[[species]]\nname = \"cells\"\ncount = 20\nradius = 0.5e-6\ndensity = 1080.0\n[domain]\nsize = [2e-5, 2e-5, 2e-5]\n[chemistry]\nionic_strength_mol_per_l = 1e-5\n[chemistry.species.cells]\nzeta = -0.006\n[interactions]\n[gravity]\nenabled = false\n[run]\nsteps = 3\n";
    let file = write(dir.path(), "wide.toml", text);
    let out = dir.path().join("out");
    let o = flocdem().arg("run").arg(&file).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let start = String::from_utf8_lossy(&o.stdout).to_string() + &String::from_utf8_lossy(&o.stderr);
    assert!(start.contains("substeps per step"), "{start}");
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let pair = &summary["encounters"]["pairs"][0];
    assert_eq!(pair["treatment"], "resolved", "{pair}");
    let count = pair["substeps_per_step"].as_u64().expect("substeps recorded");
    assert!((50..=256).contains(&count), "{pair}");
    let window = pair["substep_window_gap_m"].as_f64().unwrap();
    assert!(window > pair["barrier_gap_m"].as_f64().unwrap() && window < 1e-6, "{pair}");
    assert!(summary["encounters"]["counts"]["substepped"].is_u64(), "{summary}");
    let header = std::fs::read_to_string(out.join("timeseries.csv")).unwrap().lines().next().unwrap().to_string();
    assert!(header.contains(",substepped_pairs,substep_captures,"), "{header}");
    let dlvo = flocdem().arg("dlvo").arg(&file).output().unwrap();
    assert!(String::from_utf8_lossy(&dlvo.stdout).contains(&format!("in {count} substeps per step")));
}
