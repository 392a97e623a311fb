//! A sweep on a cluster, without the cluster: `flocdem sweep --point K` runs one point,
//! `--combine` writes the combined outputs only once every point is finished, and `--slurm`
//! writes job arrays of the unfinished points below MaxArraySize (the scripts themselves, array
//! splitting and option checks are unit-tested in src/cli/sweep/slurm.rs; tools/slurm_test.sh
//! runs them on a real one-node Slurm). The sweep is tests/data/slurm/sweep.toml: 4 tiny points.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn sweep_file() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/slurm/sweep.toml")
}

/// `flocdem sweep tests/data/slurm/sweep.toml --out OUT ARGS`.
fn sweep(out: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_flocdem")).arg("sweep").arg(sweep_file()).arg("--out").arg(out).args(args).output().unwrap()
}

fn succeeds(o: Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8(o.stderr).unwrap() + &String::from_utf8(o.stdout).unwrap()
}

/// The one stderr line of a command that must exit `code`.
fn refused(o: Output, code: i32) -> String {
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(o.status.code(), Some(code), "{err}");
    assert_eq!(err.lines().count(), 1, "one line: {err}");
    err
}

const COMBINED: [&str; 4] = ["sweep.csv", "final_aggregates.csv", "fit.json", "report.html"];

#[test]
fn a_point_runs_alone_and_combine_waits_for_every_point_then_matches_the_whole_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cluster");
    succeeds(sweep(&out, &["--point", "1"]));
    assert!(out.join("p001/summary.json").is_file());
    for k in [0, 2, 3] {
        assert!(!out.join(format!("p{k:03}")).exists(), "point {k} ran");
    }
    assert!(COMBINED.iter().all(|f| !out.join(f).exists()), "--point writes nothing combined");
    // Again: finished with the same scene, left alone.
    let before = std::fs::metadata(out.join("p001/summary.json")).unwrap().modified().unwrap();
    assert!(succeeds(sweep(&out, &["--point", "1"])).contains("point 1 (run.seed=1, species[0].volume_fraction=0.3) already finished"));
    assert_eq!(std::fs::metadata(out.join("p001/summary.json")).unwrap().modified().unwrap(), before);
    // Three points missing: exit 1 naming them, nothing combined written.
    let err = refused(sweep(&out, &["--combine"]), 1);
    assert!(err.contains("3 of 4 points") && err.contains("nothing written: 0, 2-3 (not run)"), "{err}");
    assert!(COMBINED.iter().all(|f| !out.join(f).exists()), "a refused --combine wrote {:?}", std::fs::read_dir(&out).unwrap().collect::<Vec<_>>());
    for k in ["0", "2", "3"] {
        succeeds(sweep(&out, &["--point", k]));
    }
    succeeds(sweep(&out, &["--combine"]));
    // The same combined tables as the sweep run here.
    let whole = tmp.path().join("whole");
    succeeds(sweep(&whole, &["--jobs", "2", "--quiet"]));
    for f in ["sweep.csv", "final_aggregates.csv"] {
        assert_eq!(std::fs::read(out.join(f)).unwrap(), std::fs::read(whole.join(f)).unwrap(), "{f}");
    }
    // A point whose run failed is named with its status.
    let summary = out.join("p002/summary.json");
    let failed = std::fs::read_to_string(&summary).unwrap().replace("\"status\": \"finished\"", "\"status\": \"failed\"");
    std::fs::write(&summary, failed).unwrap();
    let err = refused(sweep(&out, &["--combine"]), 1);
    assert!(err.contains("1 of 4 points") && err.contains("2 (failed)"), "{err}");
}

#[test]
fn a_point_number_outside_the_sweep_exits_2_naming_the_flag_and_the_range() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    for k in ["4", "-1", "x", "", "1.0"] {
        let err = refused(sweep(&out, &["--point", k]), 2);
        assert!(err.contains(&format!("--point {k}: allowed 0 to 3")) && err.contains("numbered from 0"), "{err}");
    }
    assert!(!out.exists(), "nothing written for a refused point");
}

#[test]
fn slurm_arrays_hold_the_unfinished_points_below_array_max_with_absolute_paths() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    succeeds(sweep(&out, &["--point", "1"]));
    // The sweep file given relative to the working folder: the scripts hold its absolute path.
    let o = Command::new(env!("CARGO_BIN_EXE_flocdem"))
        .current_dir(sweep_file().parent().unwrap())
        .args(["sweep", "sweep.toml", "--slurm", "--array-max", "2", "--partition", "debug", "--time", "0:30", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let printed = succeeds(o);
    assert!(printed.contains("3 of 4 points to run (1 already finished), job arrays: 2, indices below MaxArraySize 2 (--array-max)"), "{printed}");
    let slurm = out.join("slurm");
    let read = |name: &str| std::fs::read_to_string(slurm.join(name)).unwrap();
    let has_line = |text: &str, line: &str| text.lines().any(|l| l == line);
    // Points 0, 2, 3 (1 finished): array 0 is point 0; array 1 points 2 and 3 at offset 2.
    let (a0, a1) = (read("array_0.sbatch"), read("array_1.sbatch"));
    assert!(has_line(&a0, "#SBATCH --array=0") && has_line(&a0, "point=$((0 + SLURM_ARRAY_TASK_ID))"), "{a0}");
    assert!(has_line(&a1, "#SBATCH --array=0-1") && has_line(&a1, "point=$((2 + SLURM_ARRAY_TASK_ID))"), "{a1}");
    assert!(!slurm.join("array_2.sbatch").exists());
    let exe = std::fs::canonicalize(env!("CARGO_BIN_EXE_flocdem")).unwrap();
    let command = format!("exec '{}' --threads 1 sweep '{}' --out '{}'", exe.display(), sweep_file().display(), out.display());
    assert!(has_line(&a1, &format!("{command} --point \"$point\"")), "{a1}");
    assert!(has_line(&read("combine.sbatch"), &format!("{command} --combine")));
    for script in [&a0, &a1] {
        for line in ["#SBATCH --cpus-per-task=1", "#SBATCH --partition=debug", "#SBATCH --time=0:30"] {
            assert!(has_line(script, line), "{line}");
        }
    }
    assert!(has_line(&a1, &format!("#SBATCH --output={}/array_1_%a.log", slurm.display())));
    assert!(read("submit.sh").contains("--dependency=afterok:$array_0:$array_1 "));
    // Every point finished: the combine job alone, and the earlier arrays' scripts gone.
    for k in ["0", "2", "3"] {
        succeeds(sweep(&out, &["--point", k]));
    }
    let printed = succeeds(sweep(&out, &["--slurm", "--array-max", "2"]));
    assert!(printed.contains("0 of 4 points to run (4 already finished), job arrays: 0"), "{printed}");
    assert!(!slurm.join("array_0.sbatch").exists() && !slurm.join("array_1.sbatch").exists());
    assert!(!read("submit.sh").contains("array_") && read("submit.sh").contains("combine.sbatch"));
}

#[test]
fn bad_slurm_options_exit_2_with_one_line_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("o");
    for (args, expected) in [
        (vec!["--slurm", "--time", "1h"], "--time 1h: allowed a Slurm time limit"),
        (vec!["--slurm", "--time", "1:75"], "--time 1:75: allowed"),
        (vec!["--slurm", "--partition", "a b"], "--partition \"a b\": allowed partition names"),
        (vec!["--slurm", "--array-max", "0"], "--array-max 0: allowed an integer from 1 to 4000001"),
    ] {
        let err = refused(sweep(&out, &args), 2);
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    // --submit where there is no sbatch.
    let empty = tmp.path().join("empty_path");
    std::fs::create_dir(&empty).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_flocdem"))
        .env("PATH", &empty)
        .arg("sweep")
        .arg(sweep_file())
        .args(["--slurm", "--submit", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert!(refused(o, 2).contains("--submit: sbatch is not on PATH"));
    // An out folder Slurm's #SBATCH --output would misread.
    let spaced = tmp.path().join("my out");
    let err = refused(sweep(&spaced, &["--slurm"]), 2);
    assert!(err.contains("without whitespace"), "{err}");
    assert!(!out.exists() && !spaced.join("slurm").exists(), "nothing written");
    // Slurm options without --slurm, and --jobs with --point: clap's usage error, exit 2, in
    // one line with the usage.
    for args in [vec!["--time", "10"], vec!["--submit"], vec!["--point", "0", "--jobs", "2"], vec!["--combine", "--slurm"]] {
        let err = refused(sweep(&out, &args), 2);
        assert!(err.starts_with("flocdem: ") && err.contains("(usage: flocdem sweep "), "{args:?}: {err}");
    }
}

/// `--slurm` without `--array-max` asks `scontrol show config` for MaxArraySize. A controller
/// configured but unreachable makes scontrol wait (about 9 s per try): flocdem gives it 5 s,
/// then uses Slurm's default and says so. Here a stand-in scontrol that answers after 60 s, and
/// one that answers at once with MaxArraySize = 3 (the 4 points split into two arrays).
#[cfg(unix)]
#[test]
fn scontrol_that_hangs_is_given_up_on_and_its_answer_is_used_when_it_gives_one() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let run = |name: &str, script: &str| {
        let bin = tmp.path().join(name);
        std::fs::create_dir(&bin).unwrap();
        let scontrol = bin.join("scontrol");
        std::fs::write(&scontrol, format!("#!/bin/sh\n{script}\n")).unwrap();
        std::fs::set_permissions(&scontrol, std::fs::Permissions::from_mode(0o755)).unwrap();
        let start = std::time::Instant::now();
        let o = Command::new(env!("CARGO_BIN_EXE_flocdem"))
            .env("PATH", &bin)
            .arg("sweep")
            .arg(sweep_file())
            .arg("--slurm")
            .arg("--out")
            .arg(tmp.path().join(format!("out_{name}")))
            .output()
            .unwrap();
        (succeeds(o), start.elapsed())
    };
    let (log, took) = run("hangs", "/bin/sleep 60");
    assert!(took < std::time::Duration::from_secs(30), "waited {took:?} for scontrol");
    assert!(log.contains("Slurm's default; scontrol did not say"), "{log}");
    let (log, _) = run("answers", "echo 'MaxArraySize           = 3'");
    assert!(log.contains("scontrol show config"), "{log}");
    assert_eq!(std::fs::read_dir(tmp.path().join("out_answers/slurm")).unwrap().filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().starts_with("array")).count(), 2, "{log}");
}
