//! Inputs no one writes by hand but every command meets: devices, folders, names too long for the
//! file system, files and streams beyond the read bound, sweeps beyond the point limit, a reader
//! that closes the pipe, slices that are not finite, and a degenerate but valid radius
//! distribution. Bad input is refused with exit code 2 and one stderr line naming the file (or
//! the flag), never a panic, a hang or an allocation the input sizes; valid input runs.

#![cfg(unix)]

use std::ffi::OsStr;
use std::io::Write;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use flocdem::files::{MAX_PARTICLE_FILE_BYTES, MAX_TEXT_INPUT_BYTES};

fn flocdem<I: IntoIterator<Item = S>, S: AsRef<OsStr>>(args: I) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_flocdem"));
    c.args(args);
    c
}

const SCENE: &str = "[[species]]\nname = \"cell\"\ncount = 30\nvolume_fraction = 0.1\nradius = 0.5e-6\ndensity = 1080.0\n[domain]\nplanar = true\n[run]\nsteps = 20\n";

const PARTICLES_3D: &str = "x,y,z,r\n0,0,0,1\n2,0,0,1\n0,2,0,1\n";

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Asserts exit code 2 and one stderr line holding `names` and every `expected`; returns the line.
fn refused(cmd: &mut Command, names: &str, expected: &[&str]) -> String {
    let o = cmd.stdin(Stdio::null()).output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr).into_owned();
    assert_eq!(o.status.code(), Some(2), "{cmd:?}: stderr {stderr}");
    assert_eq!(stderr.lines().count(), 1, "{cmd:?}: one line: {stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(stderr.contains(names), "{cmd:?}: names {names}: {stderr}");
    for e in expected {
        assert!(stderr.contains(e), "{cmd:?}: expected {e:?} in {stderr}");
    }
    stderr
}

#[test]
fn devices_folders_missing_files_and_long_names_are_bad_input_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().to_str().unwrap().to_string();
    let out = tmp.path().join("out.csv");
    let long = tmp.path().join(format!("{}.toml", "n".repeat(300)));
    let long = long.to_str().unwrap();
    for command in ["run", "dlvo", "sweep"] {
        refused(&mut flocdem([command, "/dev/zero"]), "/dev/zero", &["NUL byte"]);
        refused(&mut flocdem([command, &dir]), &dir, &["is a folder"]);
        refused(&mut flocdem([command, &format!("{dir}/missing.toml")]), "missing.toml", &["no such file"]);
        refused(&mut flocdem([command, long]), long, &["too long"]);
    }
    for command in ["analyze", "surface"] {
        refused(flocdem([command, "/dev/zero"]).arg("-o").arg(&out), "/dev/zero", &["NUL byte"]);
        refused(flocdem([command, &dir]).arg("-o").arg(&out), &dir, &["is a folder"]);
        refused(flocdem([command, long]).arg("-o").arg(&out), long, &["too long"]);
    }
    // The aggregates table `fit` reads row by row: the same checks as it is read.
    refused(&mut flocdem(["fit", "/dev/zero"]), "/dev/zero", &["NUL byte"]);
    refused(&mut flocdem(["fit", &dir]), &dir, &["is a folder"]);
    refused(&mut flocdem(["fit", long]), long, &["too long"]);
    assert!(!out.exists());
}

#[test]
fn zeta_tables_and_sweep_base_scenes_are_read_with_the_same_checks() {
    let tmp = tempfile::tempdir().unwrap();
    let with_table = |table: &str| {
        format!("{SCENE}[chemistry]\n[chemistry.species.cell]\nzeta_table = \"{table}\"\n[interactions]\n")
    };
    for (table, problem) in [("/dev/zero", "NUL byte"), (".", "is a folder"), ("missing.csv", "no such file")] {
        let scene = write(tmp.path(), "bad.toml", &with_table(table));
        for command in ["run", "dlvo"] {
            refused(flocdem([command]).arg(&scene), "bad.toml", &["chemistry.species.cell.zeta_table", problem]);
        }
    }
    for (base, problem) in [("/dev/zero", "NUL byte"), (".", "is a folder"), ("missing.toml", "no such file")] {
        let sweep = write(tmp.path(), "sweep.toml", &format!("scene = \"{base}\"\n[grid]\n\"run.seed\" = [1, 2]\n"));
        let out = tmp.path().join("sweep_out");
        refused(flocdem(["sweep"]).arg(&sweep).arg("--out").arg(&out), base, &[problem]);
        assert!(!out.exists());
    }
}

#[test]
fn files_and_streams_beyond_the_bound_are_refused_without_being_read_whole() {
    let tmp = tempfile::tempdir().unwrap();
    // A sparse particle file one byte beyond the bound: refused by its length, nothing read.
    let huge = tmp.path().join("huge.csv");
    std::fs::File::create(&huge).unwrap().set_len(MAX_PARTICLE_FILE_BYTES + 1).unwrap();
    refused(flocdem(["analyze"]).arg(&huge).arg("-o").arg(tmp.path().join("a.csv")), "huge.csv", &["4 GiB"]);
    // A scene of comment lines beyond the bound (text, no NUL byte).
    let line = "# a comment line that makes the scene far longer than any scene needs to be\n";
    let long = SCENE.to_string() + &line.repeat((MAX_TEXT_INPUT_BYTES as usize) / line.len() + 1);
    let scene = write(tmp.path(), "long.toml", &long);
    refused(flocdem(["run"]).arg(&scene).arg("--out").arg(tmp.path().join("o")), "long.toml", &["16 MiB"]);
    // A stream with no length and no end: a FIFO fed text until the reader goes away.
    let fifo = tmp.path().join("endless.toml");
    assert!(Command::new("mkfifo").arg(&fifo).status().unwrap().success());
    let writer = {
        let fifo = fifo.clone();
        std::thread::spawn(move || {
            let mut f = std::fs::OpenOptions::new().write(true).open(&fifo).unwrap();
            let block = "# endless\n".repeat(1000);
            let mut written = 0u64;
            while f.write_all(block.as_bytes()).is_ok() {
                written += block.len() as u64;
            }
            written
        })
    };
    refused(flocdem(["dlvo"]).arg(&fifo), "endless.toml", &["more than the 16 MiB allowed"]);
    let written = writer.join().unwrap();
    assert!(written <= 2 * MAX_TEXT_INPUT_BYTES, "the reader stopped at the bound ({written} bytes written)");
}

/// A sparse file of `bytes` at `path` (nothing written, so the test costs no disk).
fn sparse(path: &Path, bytes: u64) {
    std::fs::File::create(path).unwrap().set_len(bytes).unwrap();
}

#[test]
fn checkpoints_and_a_sweep_points_files_are_read_with_a_bound() {
    let tmp = tempfile::tempdir().unwrap();
    // The checkpoint reader: a device is refused on its first block (it does not start as a
    // checkpoint does), a file beyond the bound by its length, before a byte is read.
    let e = flocdem::engine::Checkpoint::read(Path::new("/dev/zero")).unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().starts_with("/dev/zero: does not start as this kind of file does"), "{e}");
    let run = tmp.path().join("run");
    std::fs::create_dir(&run).unwrap();
    sparse(&run.join("checkpoint.bin"), flocdem::engine::world::checkpoint::MAX_CHECKPOINT_BYTES + 1);
    refused(flocdem(["run", "--resume"]).arg(&run), "checkpoint.bin", &["16 GiB"]);
    // A sweep rerun reads each point's point.toml and summary.json: a huge file or a device in
    // their place is refused naming it (a huge file read whole, or /dev/zero read forever, before).
    let base = write(tmp.path(), "base.toml", SCENE);
    let sweep = write(tmp.path(), "sweep.toml", &format!("scene = {:?}\n[grid]\n\"run.seed\" = [1, 2]\n", base.to_str().unwrap()));
    let out = tmp.path().join("sweep_out");
    let o = flocdem(["sweep", "--quiet"]).arg(&sweep).arg("--out").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let point = out.join("p000/point.toml");
    let kept = std::fs::read(&point).unwrap();
    sparse(&point, MAX_TEXT_INPUT_BYTES + 1);
    refused(flocdem(["sweep", "--quiet"]).arg(&sweep).arg("--out").arg(&out), "p000/point.toml", &["16 MiB"]);
    std::fs::write(&point, kept).unwrap();
    let summary = out.join("p001/summary.json");
    std::fs::remove_file(&summary).unwrap();
    std::os::unix::fs::symlink("/dev/zero", &summary).unwrap();
    refused(flocdem(["sweep", "--quiet"]).arg(&sweep).arg("--out").arg(&out), "p001/summary.json", &["NUL byte"]);
}

#[test]
fn a_resumed_runs_own_tables_are_read_only_as_far_as_its_checkpoint_counts() {
    use flocdem::io::timeseries::StreamedCsv;
    // A device in the place of timeseries.csv: refused on its first block, not read forever.
    let e = StreamedCsv::resume(Path::new("/dev/zero"), &["t_s"], 3).err().expect("refused");
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("NUL byte"), "{e}");
    // A table that grew after the checkpoint: the counted records are kept, the rest dropped,
    // and appending goes on from there.
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("timeseries.csv");
    std::fs::write(&path, "t_s\n1\n2\n3\n").unwrap();
    let mut csv = StreamedCsv::resume(&path, &["t_s"], 2).unwrap();
    csv.append(&[4.0]).unwrap();
    drop(csv);
    assert_eq!(std::fs::read_to_string(&path).unwrap(), "t_s\n1\n2\n4\n");
    // Fewer whole records than counted: refused.
    std::fs::write(&path, "t_s\n1\n2").unwrap();
    assert!(StreamedCsv::resume(&path, &["t_s"], 2).is_err());
}

#[test]
fn a_sweep_beyond_the_point_limit_is_refused_before_any_file_is_written() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs");
    let tmp = tempfile::tempdir().unwrap();
    for (file, expected) in [
        ("sweep_too_many_points.toml", "10100 points"),
        ("sweep_points_overflow.toml", "more than 18446744073709551615 points"),
    ] {
        let out = tmp.path().join(file);
        let started = std::time::Instant::now();
        refused(flocdem(["sweep"]).arg(corpus.join(file)).arg("--out").arg(&out), file, &[expected, "at most 10000"]);
        assert!(started.elapsed().as_secs() < 20, "refused before any point was checked");
        assert!(!out.exists(), "{file}: the out folder was created");
    }
    // Within the limit the count is not refused: a grid of 10000 points reaches the value checks
    // (here: a pH below 0, refused naming the key).
    let base = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/flocculation.toml");
    let values = |lo: i32| (lo..lo + 100).map(|v| format!("{v}.0")).collect::<Vec<_>>().join(", ");
    let sweep = write(
        tmp.path(),
        "at_limit.toml",
        &format!("scene = {:?}\n[grid]\n\"chemistry.pH\" = [{}]\n\"run.seed\" = [{}]\n", base.to_str().unwrap(), values(-1), values(1)),
    );
    refused(flocdem(["sweep"]).arg(&sweep).arg("--out").arg(tmp.path().join("at")), "at_limit.toml", &["chemistry.pH"]);
}

/// Runs the command with its stdout closed before it writes: it must end quietly, with exit code 0
/// or killed by SIGPIPE, and nothing on stderr.
fn quiet_on_closed_stdout(cmd: &mut Command) {
    let mut child = cmd.stdout(Stdio::piped()).stderr(Stdio::piped()).stdin(Stdio::null()).spawn().unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success() || o.status.signal() == Some(13), "{cmd:?}: {:?}, stderr {stderr}", o.status);
    assert!(stderr.is_empty(), "{cmd:?}: stderr {stderr}");
}

#[test]
fn a_reader_that_closes_the_pipe_ends_the_command_quietly() {
    let tmp = tempfile::tempdir().unwrap();
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    quiet_on_closed_stdout(flocdem(["dlvo"]).arg(scenes.join("dlvo_cells.toml")));
    quiet_on_closed_stdout(flocdem(["dlvo"]).arg(scenes.join("flocculation.toml")));
    let particles = write(tmp.path(), "p.csv", PARTICLES_3D);
    quiet_on_closed_stdout(flocdem(["analyze"]).arg(&particles));
    quiet_on_closed_stdout(flocdem(["surface"]).arg(&particles));
}

#[test]
fn slices_that_are_not_finite_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let particles = write(tmp.path(), "p.csv", PARTICLES_3D);
    let out = tmp.path().join("s.csv");
    for spec in ["z=nan", "y=inf", "x=-inf", "z=-1e308:1e308:3", "z=1.5e308:-1.5e308:2", "z=NaN:1:2"] {
        refused(flocdem(["surface"]).arg(&particles).arg("--slice").arg(spec).arg("-o").arg(&out), spec, &["--slice", "finite"]);
    }
    assert!(!out.exists());
    // The same spec in a scene names the key.
    let scene3d = SCENE.replace("planar = true", "planar = false").replace("0.1\n", "0.02\n");
    let scene = write(tmp.path(), "slice.toml", &format!("{scene3d}[analysis]\nslice = \"z=-1e308:1e308:5\"\n"));
    refused(flocdem(["run"]).arg(&scene).arg("--out").arg(tmp.path().join("o")), "slice.toml", &["analysis.slice", "finite"]);
}

#[test]
fn an_analysis_interval_that_is_not_finite_in_steps_is_refused_naming_the_key() {
    let tmp = tempfile::tempdir().unwrap();
    for (dt, interval) in [("1e-4", "1.7e308"), ("1e-9", "1e300")] {
        let text = SCENE.replace("steps = 20\n", &format!("steps = 20\ndt = {dt}\n")) + &format!("[analysis]\ninterval = {interval}\n");
        let scene = write(tmp.path(), "interval.toml", &text);
        refused(flocdem(["run"]).arg(&scene).arg("--out").arg(tmp.path().join("o")), "interval.toml", &["analysis.interval", "allowed"]);
    }
    // A large interval that stays finite in steps is still valid (one analysis, at the end).
    let text = SCENE.replace("steps = 20\n", "steps = 20\ndt = 1e-4\n") + "[analysis]\ninterval = 1e300\n";
    let scene = write(tmp.path(), "large.toml", &text);
    let o = flocdem(["run", "--quiet"]).arg(&scene).arg("--out").arg(tmp.path().join("large")).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn a_lognormal_radius_of_sigma_zero_runs_at_the_median() {
    let tmp = tempfile::tempdir().unwrap();
    for sigma in ["0.0", "1e-300"] {
        let text = SCENE.replace(
            "radius = 0.5e-6",
            &format!("radius = {{ distribution = \"lognormal\", median = 0.37e-6, sigma = {sigma} }}"),
        );
        let scene = write(tmp.path(), "sigma0.toml", &text);
        let out = tmp.path().join(format!("o{sigma}"));
        let o = flocdem(["run", "--quiet"]).arg(&scene).arg("--out").arg(&out).output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let snapshot = std::fs::read_to_string(out.join("particles/000000.csv")).unwrap();
        for row in snapshot.lines().skip(1) {
            assert_eq!(row.split(',').nth(5), Some("3.7e-7"), "{row}");
        }
    }
}

#[test]
fn lognormal_draws_are_the_library_draws_and_degenerate_ones_are_the_median() {
    use flocdem::engine::placement::draw_radius;
    use flocdem::scene::{RadiusDistribution, RadiusSpec};
    use rand::SeedableRng;
    use rand_distr::{Distribution, LogNormal};
    // The draw the placement made before sigma = 0 was handled: LogNormal::sample, redrawn
    // outside [lo, hi]. For sigma > 0 the same stream gives the same radii, bit for bit.
    for (median, sigma) in [(0.5e-6, 0.2), (1e-6, 1.0), (3e-8, 0.05)] {
        let spec = RadiusSpec::Distribution(RadiusDistribution::Lognormal { median, sigma });
        let (lo, hi) = (spec.lower_bound(), spec.upper_bound());
        let mut a = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let mut b = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let law = LogNormal::new(median.ln(), sigma).unwrap();
        for _ in 0..100_000 {
            let old = loop {
                let r = law.sample(&mut b);
                if r >= lo && r <= hi && r > 0.0 {
                    break r;
                }
            };
            assert_eq!(draw_radius(&spec, &mut a).to_bits(), old.to_bits());
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for k in 0..1000 {
        let median = 1e-9 * 1.0137f64.powi(k);
        for sigma in [0.0, 1e-300, 1e-17] {
            let spec = RadiusSpec::Distribution(RadiusDistribution::Lognormal { median, sigma });
            let r = draw_radius(&spec, &mut rng);
            assert!(r >= spec.lower_bound() && r <= spec.upper_bound(), "median {median}, sigma {sigma}: {r}");
        }
    }
}

#[test]
fn messages_quote_keys_never_other_content_and_escape_control_characters() {
    let tmp = tempfile::tempdir().unwrap();
    // A file that is not a scene, given as one: its first line is not quoted.
    let not_a_scene = write(tmp.path(), "accounts", "admin:SECRET-TOKEN-41:0:0:/root:/bin/sh\nmore\n");
    for command in ["run", "dlvo", "sweep"] {
        let line = refused(&mut flocdem([command, not_a_scene.to_str().unwrap()]), "accounts", &[]);
        assert!(!line.contains("SECRET"), "{command}: {line}");
    }
    for command in ["analyze", "surface"] {
        let line = refused(&mut flocdem([command, not_a_scene.to_str().unwrap()]), "accounts", &["missing column"]);
        assert!(!line.contains("SECRET"), "{command}: {line}");
    }
    // A key=value line of another format: the key is quoted, never the value.
    let config = write(tmp.path(), "app.conf", "token = \"SECRET-TOKEN-42\" trailing\n");
    let line = refused(&mut flocdem(["run", config.to_str().unwrap()]), "app.conf", &["`token`"]);
    assert!(!line.contains("SECRET"), "{line}");
    // ANSI escapes, bells and bidi overrides in a key, a value (TOML escapes in the scene) and a
    // file name reach the terminal escaped.
    let keys = write(tmp.path(), "keys.toml", "\"\\u001b[2J\\u0007\" = 1\n[[species]]\ncount = 1\nradius = 1e-6\ndensity = 1000.0\n");
    let named = write(tmp.path(), "named.toml", &format!("name = \"x\\u001b]0;title\\u0007\"\n{SCENE}"));
    let bad_file = tmp.path().join("in\u{1b}[31mred\u{202e}.csv");
    std::fs::write(&bad_file, "x,y,r\n0,0,\u{1b}[5m\n").unwrap();
    for (cmd, names) in [
        (flocdem(["run", keys.to_str().unwrap()]), "keys.toml"),
        (flocdem(["run", named.to_str().unwrap()]), "named.toml"),
        (flocdem([OsStr::new("analyze"), bad_file.as_os_str()]), "red"),
        (flocdem([OsStr::new("analyze"), tmp.path().join("gone\u{1b}[1m.csv").as_os_str()]), "gone"),
    ] {
        let mut cmd = cmd;
        let line = refused(&mut cmd, names, &[]);
        assert!(!line.chars().any(|c| c.is_control() && c != '\n' || c == '\u{202e}'), "{cmd:?}: {line:?}");
        assert!(line.contains("\\u{1b}"), "{cmd:?}: {line:?}");
    }
}
