//! Crashes, signals and resume: a run killed outright leaves only whole records and no folder
//! that looks finished, and resumed from its last checkpoint writes the very bytes an
//! uninterrupted run writes; a signal writes a checkpoint and marks the run interrupted; two
//! processes with the same scene and seed write identical files.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant, SystemTime};

/// 150 discs at area fraction 0.3 in a periodic box (ghosts across faces), 3000 steps, a
/// checkpoint every 250 steps: about a second of running, long enough to be killed mid-run.
fn scene_text() -> String {
    common::scenes::cells("resume", 150, 0.3, "planar = true")
        + r#"[run]
steps = 3000
dt = 2e-5
seed = 7
output_interval = 2e-3
[output]
checkpoint_interval_steps = 250
"#
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_flocdem"))
}

fn start(scene: &Path, out: &Path) -> Child {
    start_with(scene, out, &[], Stdio::null())
}

/// `flocdem run SCENE --out OUT --quiet ARGS...` in the background, its stderr to `stderr`.
fn start_with(scene: &Path, out: &Path, args: &[&str], stderr: Stdio) -> Child {
    bin().arg("run").arg(scene).arg("--out").arg(out).args(args).arg("--quiet").stdout(Stdio::null()).stderr(stderr).spawn().unwrap()
}

/// Starts a run of `scene` into `out`, waits for its first snapshot, sends it SIGINT and
/// returns what it printed when it ended.
fn run_until_snapshot_then_interrupt(scene: &Path, out: &Path) -> std::process::Output {
    let mut child = start_with(scene, out, &[], Stdio::piped());
    assert!(wait_for(&out.join("particles/000001.csv"), &mut child), "no snapshot written");
    assert!(Command::new("kill").arg("-INT").arg(child.id().to_string()).status().unwrap().success());
    child.wait_with_output().unwrap()
}

fn finish(scene: &Path, out: &Path) {
    let status = start(scene, out).wait().unwrap();
    assert!(status.success());
}

fn resume(dir: &Path) -> std::process::Output {
    bin().arg("run").arg("--resume").arg(dir).arg("--quiet").output().unwrap()
}

fn status(dir: &Path) -> String {
    let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    v["status"].as_str().unwrap().to_string()
}

/// Every row of every CSV under `dir` has the header's number of cells, each a finite number.
fn assert_every_record_whole(dir: &Path) {
    let mut csvs = vec![dir.join("timeseries.csv")];
    csvs.extend(std::fs::read_dir(dir.join("particles")).unwrap().map(|e| e.unwrap().path()).filter(|p| {
        p.extension().is_some_and(|x| x == "csv") && !p.file_name().unwrap().to_string_lossy().starts_with('.')
    }));
    for path in csvs {
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.is_empty() || text.ends_with('\n'), "{} ends mid-line", path.display());
        let mut lines = text.lines();
        let Some(header) = lines.next() else { continue };
        let columns = header.split(',').count();
        for (k, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            assert_eq!(cells.len(), columns, "{} line {}: `{line}`", path.display(), k + 2);
            // Empty cells are values undefined or not measured at that time (documented); every
            // other cell is a finite number.
            for c in cells.iter().filter(|c| !c.is_empty()) {
                assert!(c.parse::<f64>().is_ok_and(f64::is_finite), "{} line {}: `{c}`", path.display(), k + 2);
            }
        }
    }
}

fn random_millis(below: u64) -> u64 {
    let nanos = SystemTime::now().duration_since(SystemTime::UNIX_EPOCH).unwrap().subsec_nanos() as u64;
    // A few rounds of splitmix64 so that nearby clock readings spread over the range.
    let mut z = nanos.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    (z ^ (z >> 31)) % below
}

/// Waits until `path` exists or `child` has exited; true if it exists.
fn wait_for(path: &Path, child: &mut Child) -> bool {
    let deadline = Instant::now() + Duration::from_secs(30);
    while Instant::now() < deadline {
        if path.exists() {
            return true;
        }
        if child.try_wait().unwrap().is_some() {
            return path.exists();
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    false
}

#[test]
fn a_run_killed_at_a_random_moment_and_resumed_writes_the_uninterrupted_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("resume.toml");
    std::fs::write(&scene, scene_text()).unwrap();
    let whole = tmp.path().join("whole");
    finish(&scene, &whole);
    assert_eq!(status(&whole), "finished");
    assert!(!whole.join("checkpoint.bin").exists(), "a finished run keeps no checkpoint");

    // Killed after its first checkpoint, at a random moment up to ~0.6 s later (the run takes
    // about a second); retried if the run finished before the kill.
    let mut killed_mid_run = false;
    for attempt in 0..4 {
        let cut = tmp.path().join(format!("cut{attempt}"));
        let mut child = start(&scene, &cut);
        assert!(wait_for(&cut.join("checkpoint.bin"), &mut child), "no checkpoint written");
        std::thread::sleep(Duration::from_millis(random_millis(600)));
        child.kill().unwrap(); // SIGKILL
        child.wait().unwrap();
        if status(&cut) == "finished" {
            continue;
        }
        killed_mid_run = true;
        assert_eq!(status(&cut), "running", "a killed run must not look finished");
        assert_every_record_whole(&cut);
        let out = resume(&cut);
        assert!(out.status.success(), "resume: {}", String::from_utf8_lossy(&out.stderr));
        assert_eq!(status(&cut), "finished");
        common::assert_same_files(&whole, &cut, "after kill and resume");
        break;
    }
    assert!(killed_mid_run, "every attempt finished before it was killed");
}

#[test]
fn sigint_writes_a_checkpoint_marks_the_run_interrupted_and_resume_finishes_it() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("resume.toml");
    std::fs::write(&scene, scene_text().replace("checkpoint_interval_steps = 250", "checkpoint_interval_steps = 100000")).unwrap();
    let out = tmp.path().join("run");
    let result = run_until_snapshot_then_interrupt(&scene, &out);
    if status(&out) == "finished" {
        return; // finished before the signal arrived: nothing to check on this machine
    }
    let stderr = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("interrupted at step") && stderr.contains("--resume"), "{stderr}");
    assert_eq!(status(&out), "interrupted");
    assert!(out.join("checkpoint.bin").exists());
    assert_every_record_whole(&out);
    let resumed = resume(&out);
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert_eq!(status(&out), "finished");
    // 3000 steps, a snapshot every 100 steps and at step 0: 31 snapshots and timeseries rows.
    let snapshot_csvs = std::fs::read_dir(out.join("particles"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "csv"))
        .count();
    assert_eq!(snapshot_csvs, 31, "one CSV (beside its .vtp and .vtk) per snapshot");
    assert_eq!(std::fs::read_to_string(out.join("timeseries.csv")).unwrap().lines().count(), 32);
    assert_every_record_whole(&out);
}

#[test]
fn two_processes_with_the_same_scene_and_seed_write_identical_files() {
    // Periodic ghosts used to sit in a HashMap, whose order differs between processes.
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("resume.toml");
    std::fs::write(&scene, scene_text().replace("steps = 3000", "steps = 1000")).unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    finish(&scene, &a);
    finish(&scene, &b);
    assert_eq!(common::contents(&a), common::contents(&b));
}

#[test]
fn resume_without_a_checkpoint_is_refused_with_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let out = resume(tmp.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(stderr.lines().count(), 1);
    assert!(stderr.contains("no checkpoint.bin"), "{stderr}");
}

/// A scene whose zeta potential comes from a table file beside it, relative to its folder.
fn zeta_table_scene() -> String {
    common::scenes::cells("zeta_file", 150, 0.3, "planar = true")
        + r#"[chemistry]
pH = 5.0
ionic_strength_mol_per_l = 0.01
[chemistry.species.cells]
zeta_table = "tables/zeta.csv"
[interactions]
[run]
steps = 20000
dt = 2e-5
seed = 3
output_interval = 2e-2
[output]
checkpoint_interval_steps = 100000
"#
}

const ZETA_CSV: &str = "pH,zeta_V\n3.0,-0.005\n7.0,-0.025\n";

/// The folder of a scene with a relative zeta table file, and the scene's path in it.
fn scene_with_zeta_file(root: &Path) -> PathBuf {
    std::fs::create_dir_all(root.join("tables")).unwrap();
    std::fs::write(root.join("tables/zeta.csv"), ZETA_CSV).unwrap();
    let scene = root.join("scene.toml");
    std::fs::write(&scene, zeta_table_scene()).unwrap();
    scene
}

#[test]
fn a_resolved_scene_with_a_relative_zeta_table_reruns_from_another_folder_without_the_table() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_with_zeta_file(&tmp.path().join("project"));
    let first = tmp.path().join("first");
    finish(&scene, &first);
    let resolved = std::fs::read_to_string(first.join("scene.resolved.toml")).unwrap();
    assert!(!resolved.contains("zeta.csv"), "the table is written inline:\n{resolved}");
    // The table is gone and the rerun starts elsewhere: the resolved scene alone must do.
    std::fs::remove_dir_all(tmp.path().join("project")).unwrap();
    let elsewhere = tmp.path().join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let again = tmp.path().join("again");
    let out = bin()
        .current_dir(&elsewhere)
        .arg("run")
        .arg(first.join("scene.resolved.toml"))
        .arg("--out")
        .arg(&again)
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(common::contents(&first) == common::contents(&again), "the rerun of the resolved scene writes other bytes");
}

#[test]
fn a_run_with_a_relative_zeta_table_resumes_after_sigint_from_another_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = scene_with_zeta_file(&tmp.path().join("project"));
    let whole = tmp.path().join("whole");
    finish(&scene, &whole);
    let cut = tmp.path().join("cut");
    run_until_snapshot_then_interrupt(&scene, &cut);
    // 20 000 steps take seconds; the signal comes after the first of 20 snapshots.
    assert_eq!(status(&cut), "interrupted");
    std::fs::remove_dir_all(tmp.path().join("project")).unwrap();
    let elsewhere = tmp.path().join("elsewhere");
    std::fs::create_dir_all(&elsewhere).unwrap();
    let resumed = bin().current_dir(&elsewhere).arg("run").arg("--resume").arg(&cut).arg("--quiet").output().unwrap();
    assert!(resumed.status.success(), "{}", String::from_utf8_lossy(&resumed.stderr));
    assert!(common::contents(&whole) == common::contents(&cut), "the resumed run writes other bytes than the uninterrupted one");
}

#[test]
fn a_second_run_or_resume_into_a_held_folder_is_refused_naming_the_holder_and_a_killed_holder_frees_it() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("resume.toml");
    std::fs::write(&scene, scene_text()).unwrap();
    let held = tmp.path().join("held");
    // Ten times the usual length, so that the holder is still running while the others try.
    let mut holder = start_with(&scene, &held, &["--steps", "30000"], Stdio::null());
    assert!(wait_for(&held.join("checkpoint.bin"), &mut holder), "the holder wrote no checkpoint");
    let second = bin().arg("run").arg(&scene).arg("--out").arg(&held).arg("--quiet").output().unwrap();
    let resumed = resume(&held);
    let still_running = holder.try_wait().unwrap().is_none();
    holder.kill().unwrap();
    holder.wait().unwrap();
    assert!(still_running, "the holder ended before the others tried: lengthen the run");
    for (what, out) in [("run", &second), ("--resume", &resumed)] {
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {stderr}");
        assert_eq!(stderr.lines().count(), 1, "{what}: {stderr}");
        assert!(stderr.contains(&held.display().to_string()), "{what}: {stderr}");
        assert!(stderr.contains(&format!("process {}", holder.id())), "{what}: {stderr}");
    }
    // The holder was killed outright: the OS released its lock, its stale file does not hold.
    assert!(held.join(".flocdem.lock").exists());
    let again = bin().arg("run").arg(&scene).arg("--out").arg(&held).arg("--steps").arg("50").arg("--quiet").output().unwrap();
    assert!(again.status.success(), "{}", String::from_utf8_lossy(&again.stderr));
    assert_eq!(status(&held), "finished");
    assert!(!held.join(".flocdem.lock").exists(), "a run that ends removes its lock file");
}

/// Scene text with bonds (default interactions: van der Waals and JKR; `chemistry` sets the
/// charge), 1200 steps and a checkpoint every 300.
fn bonded_scene(name: &str, domain: &str, count: usize, chemistry: &str) -> String {
    common::scenes::cells(name, count, 0.08, domain)
        + &format!(
            r#"[chemistry]
{chemistry}
[interactions]
[run]
steps = 1200
seed = 5
output_interval = 4e-3
[output]
checkpoint_interval_steps = 300
"#
        )
}

/// Runs `scene` whole, then for each scheduled checkpoint (steps 300, 600, 900) runs it again,
/// kills it (SIGKILL) as soon as that checkpoint is on disk, resumes it, and compares every file
/// with the whole run's.
fn assert_resumes_exactly_after_each_checkpoint(root: &Path, name: &str, text: &str) {
    let scene = root.join(format!("{name}.toml"));
    std::fs::write(&scene, text).unwrap();
    let whole = root.join(format!("{name}_whole"));
    finish(&scene, &whole);
    assert_eq!(status(&whole), "finished");
    for checkpoint_step in [300u64, 600, 900] {
        let cut = root.join(format!("{name}_cut{checkpoint_step}"));
        let mut child = start(&scene, &cut);
        let path = cut.join("checkpoint.bin");
        let deadline = Instant::now() + Duration::from_secs(60);
        loop {
            let step = path.exists().then(|| flocdem::engine::Checkpoint::read(&path).ok()).flatten().map(|c| c.world.step);
            if step.is_some_and(|s| s >= checkpoint_step) || child.try_wait().unwrap().is_some() || Instant::now() > deadline {
                break;
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        child.kill().ok();
        child.wait().unwrap();
        if status(&cut) == "finished" {
            panic!("{name}: the run finished before it could be killed after step {checkpoint_step}");
        }
        assert_every_record_whole(&cut);
        let out = resume(&cut);
        assert!(out.status.success(), "{name} resume after {checkpoint_step}: {}", String::from_utf8_lossy(&out.stderr));
        common::assert_same_files(&whole, &cut, &format!("in {name} after a kill past step {checkpoint_step} and resume"));
    }
}

#[test]
fn runs_with_bonds_resume_exactly_after_each_checkpoint_in_3d_periodic_walled_and_planar_boxes() {
    let tmp = tempfile::tempdir().unwrap();
    // pH 2.5, 100 mM: no barrier, fast aggregation; bonds form within the first checkpoint.
    let fast = "pH = 2.5\nionic_strength_mol_per_l = 0.1";
    for (name, domain, count) in [
        ("periodic3d", "boundary = \"periodic\"", 150),
        ("walls3d", "boundary = \"walls\"", 150),
        ("planar", "planar = true\nboundary = \"periodic\"", 150),
    ] {
        let text = bonded_scene(name, domain, count, fast);
        assert_resumes_exactly_after_each_checkpoint(tmp.path(), name, &text);
        let whole = tmp.path().join(format!("{name}_whole"));
        let timeseries = std::fs::read_to_string(whole.join("timeseries.csv")).unwrap();
        let contacts: f64 = timeseries.lines().last().unwrap().split(',').nth(2).unwrap().parse().unwrap();
        assert!(contacts > 0.0, "{name}: no bond formed, the test would not test bonds");
    }
}

#[test]
fn a_run_behind_a_barrier_resumes_exactly_with_the_encounter_models_draws() {
    let tmp = tempfile::tempdir().unwrap();
    // 10 mM, -14 mV: a 6.8 kT barrier 2.7 nm out, W = 1.8: the encounter model decides and captures.
    let text = bonded_scene("barrier", "boundary = \"periodic\"", 150, "ionic_strength_mol_per_l = 0.01\n[chemistry.species.cells]\nzeta = -0.014");
    assert_resumes_exactly_after_each_checkpoint(tmp.path(), "barrier", &text);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("barrier_whole/summary.json")).unwrap()).unwrap();
    assert_eq!(summary["encounters"]["pairs"][0]["treatment"], "encounter_model", "{}", summary["encounters"]);
    assert!(summary["encounters"]["counts"]["approaches"].as_u64().unwrap() > 0, "{}", summary["encounters"]);
}

#[test]
fn a_run_with_elastic_plastic_rolling_resumes_exactly_with_its_bonds_elastic_angles() {
    // The bonds' elastic rolling angles are pair history (4 values per pair) in the checkpoint.
    let tmp = tempfile::tempdir().unwrap();
    let text = bonded_scene("elastic", "planar = true\nboundary = \"periodic\"", 150, "pH = 2.5\nionic_strength_mol_per_l = 0.1")
        + "[contact]\nrolling = \"elastic_plastic\"\n";
    assert_resumes_exactly_after_each_checkpoint(tmp.path(), "elastic", &text);
    let timeseries = std::fs::read_to_string(tmp.path().join("elastic_whole/timeseries.csv")).unwrap();
    let contacts: f64 = timeseries.lines().last().unwrap().split(',').nth(2).unwrap().parse().unwrap();
    assert!(contacts > 0.0, "no bond formed, the test would not test elastic bonds");
}
