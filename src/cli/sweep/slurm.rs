//! `flocdem sweep SWEEP.toml --slurm`: the sweep as Slurm job arrays and a combine job.
//!
//! Written into `OUT/slurm/`: `array_N.sbatch`, whose task T runs point OFFSET + T
//! (`flocdem sweep SWEEP --out OUT --point K`), `combine.sbatch` (`--combine`, after every array
//! has ended well) and `submit.sh`, which submits them in that order with `sbatch --parsable` and
//! chains the combine job on the arrays' job ids. Slurm refuses an array index at or above its
//! `MaxArraySize`, so the points are split into arrays of indices below it, each with its own
//! offset ([`split_into_arrays`]). Only points not already finished go into arrays: a
//! resubmission runs what is left, and with nothing left only the combine job.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::{Error, Result};
use crate::files::write_atomically;

/// Slurm's `MaxArraySize` when `scontrol show config` does not say (Slurm's own default).
pub const DEFAULT_MAX_ARRAY_SIZE: usize = 1001;

/// The largest `MaxArraySize` Slurm accepts.
pub const LARGEST_MAX_ARRAY_SIZE: usize = 4_000_001;

/// One job array: task T runs point `offset + T`, for each T of `tasks` (increasing, each below
/// the `MaxArraySize` the array was split for).
#[derive(Debug, Clone, PartialEq)]
pub struct JobArray {
    pub offset: usize,
    pub tasks: Vec<usize>,
}

impl JobArray {
    /// The points the array runs, increasing.
    pub fn points(&self) -> Vec<usize> {
        self.tasks.iter().map(|t| self.offset + t).collect()
    }

    /// Its `--array` value: the task ids as ranges, `0-3,5,7-9`.
    pub fn spec(&self) -> String {
        ranges(&self.tasks, ",")
    }
}

/// Increasing numbers as ranges joined by `separator`: `[0, 1, 2, 5]` gives `0-2,5` with ",".
pub fn ranges(numbers: &[usize], separator: &str) -> String {
    let mut parts: Vec<String> = Vec::new();
    let mut k = 0;
    while k < numbers.len() {
        let start = numbers[k];
        let mut end = start;
        while k + 1 < numbers.len() && numbers[k + 1] == end + 1 {
            k += 1;
            end = numbers[k];
        }
        parts.push(if end == start { start.to_string() } else { format!("{start}-{end}") });
        k += 1;
    }
    parts.join(separator)
}

/// Splits `points` (increasing) into job arrays whose task ids are all below `max_array_size`:
/// each array starts at its first point (its offset) and takes every later point less than
/// `max_array_size` beyond it.
pub fn split_into_arrays(points: &[usize], max_array_size: usize) -> Vec<JobArray> {
    assert!(max_array_size >= 1, "MaxArraySize is at least 1");
    let mut arrays: Vec<JobArray> = Vec::new();
    for &p in points {
        match arrays.last_mut() {
            Some(a) if p - a.offset < max_array_size => a.tasks.push(p - a.offset),
            _ => arrays.push(JobArray { offset: p, tasks: vec![0] }),
        }
    }
    arrays
}

/// `--array-max M`: an integer from 1 to [`LARGEST_MAX_ARRAY_SIZE`].
pub fn parse_array_max(text: &str) -> Result<usize> {
    text.parse::<usize>()
        .ok()
        .filter(|m| (1..=LARGEST_MAX_ARRAY_SIZE).contains(m))
        .ok_or_else(|| Error::Input(format!("--array-max {text}: allowed an integer from 1 to {LARGEST_MAX_ARRAY_SIZE} (the cluster's MaxArraySize; array indices stay below it)")))
}

/// How long `scontrol show config` may take: with a controller configured but unreachable it
/// waits about 9 s per try before giving up.
const SCONTROL_TIMEOUT: std::time::Duration = std::time::Duration::from_secs(5);

/// The cluster's `MaxArraySize` as `scontrol show config` reports it, if scontrol runs, answers
/// within [`SCONTROL_TIMEOUT`] and says.
pub fn max_array_size_from_scontrol() -> Option<usize> {
    let mut child = Command::new("scontrol")
        .args(["show", "config"])
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .ok()?;
    // Read while waiting, so that a long configuration cannot block scontrol on a full pipe.
    let mut stdout = child.stdout.take()?;
    let reader = std::thread::spawn(move || {
        let mut text = Vec::new();
        std::io::Read::read_to_end(&mut stdout, &mut text).map(|_| text)
    });
    let start = std::time::Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break Some(status),
            Ok(None) if start.elapsed() <= SCONTROL_TIMEOUT => std::thread::sleep(std::time::Duration::from_millis(20)),
            _ => {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
        }
    };
    // After a kill the reader is left to finish alone: a child of scontrol may still hold the
    // pipe open.
    if !status?.success() {
        return None;
    }
    let text = reader.join().ok()?.ok()?;
    String::from_utf8_lossy(&text).lines().find_map(|line| {
        let (key, value) = line.split_once('=')?;
        (key.trim() == "MaxArraySize").then(|| value.trim().parse::<usize>().ok()).flatten().filter(|&m| m >= 1)
    })
}

/// `--time T`: one of Slurm's time formats, `M`, `M:S`, `H:M:S`, `D-H`, `D-H:M`, `D-H:M:S`
/// (seconds, and minutes after hours, below 60; hours after days below 24), or `INFINITE` /
/// `UNLIMITED`.
pub fn check_time(text: &str) -> Result<()> {
    let refused = || {
        Error::Input(format!(
            "--time {text}: allowed a Slurm time limit: M, M:S, H:M:S, D-H, D-H:M or D-H:M:S (whole numbers; S and M after H below 60, H after D below 24), or INFINITE"
        ))
    };
    if ["infinite", "unlimited"].contains(&text.to_ascii_lowercase().as_str()) {
        return Ok(());
    }
    let number = |s: &str| (!s.is_empty() && s.len() <= 9 && s.bytes().all(|b| b.is_ascii_digit())).then(|| s.parse::<u64>().expect("digits"));
    let (days, clock) = match text.split_once('-') {
        Some((d, rest)) => (Some(number(d).ok_or_else(refused)?), rest),
        None => (None, text),
    };
    let fields = clock.split(':').map(number).collect::<Option<Vec<u64>>>().ok_or_else(refused)?;
    // The fields' upper bounds, first to last: with days, H[:M[:S]]; without, M, M:S or H:M:S.
    let bounds: &[u64] = match (days.is_some(), fields.len()) {
        (true, 1) => &[24],
        (true, 2) => &[24, 60],
        (true, 3) => &[24, 60, 60],
        (false, 1) => &[u64::MAX],
        (false, 2) => &[u64::MAX, 60],
        (false, 3) => &[u64::MAX, 60, 60],
        _ => return Err(refused()),
    };
    if fields.iter().zip(bounds).all(|(f, b)| f < b) { Ok(()) } else { Err(refused()) }
}

/// `--partition P`: partition names (letters, digits, `_`, `-`, `.`), comma-separated.
pub fn check_partition(text: &str) -> Result<()> {
    let name = |s: &str| !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || "_-.".contains(c));
    if text.split(',').all(name) {
        Ok(())
    } else {
        Err(Error::Input(format!(
            "--partition {:?}: allowed partition names of letters, digits, `_`, `-` and `.`, several separated by commas",
            text
        )))
    }
}

/// What the scripts run and where: absolute paths, so that a job runs the same from any folder.
#[derive(Debug, Clone)]
pub struct ScriptContext {
    /// The flocdem executable the jobs run.
    pub flocdem: PathBuf,
    /// The sweep file.
    pub sweep: PathBuf,
    /// The sweep's out folder; the scripts and the jobs' logs go into its `slurm/`.
    pub out: PathBuf,
    pub partition: Option<String>,
    pub time: Option<String>,
    /// Cores per job; each job's flocdem runs as many threads.
    pub cpus_per_task: usize,
}

/// A path as one word of a POSIX shell line: single-quoted, a quote inside written `'\''`.
fn shell_word(path: &Path) -> String {
    format!("'{}'", path.to_string_lossy().replace('\'', r"'\''"))
}

impl ScriptContext {
    /// Checks that the paths can be written into the scripts: UTF-8 (they are written as text),
    /// and the out folder also free of what Slurm's `#SBATCH --output` reads otherwise
    /// (whitespace, `%` patterns, `\` escapes, quotes).
    pub fn check(&self) -> Result<()> {
        if self.cpus_per_task == 0 {
            return Err(Error::Input("--cpus-per-task 0: allowed 1 or more (cores per job)".into()));
        }
        for (path, what) in [(&self.flocdem, "the flocdem executable"), (&self.sweep, "the sweep file"), (&self.out, "the out folder")] {
            if path.to_str().is_none_or(|s| s.chars().any(crate::error::is_control_or_bidi)) {
                return Err(Error::input(path, format!("{what}: for --slurm a path in UTF-8 without control characters (the job scripts hold it)")));
            }
        }
        let out = self.out.to_string_lossy();
        if let Some(c) = out.chars().find(|c| c.is_whitespace() || "%\\\"'".contains(*c)) {
            return Err(Error::input(
                &self.out,
                format!("the out folder holds {c:?}; allowed for --slurm: a path without whitespace, `%`, `\\` or quotes (Slurm reads it in #SBATCH --output); give another --out"),
            ));
        }
        Ok(())
    }

    /// `OUT/slurm`.
    pub fn slurm_dir(&self) -> PathBuf {
        self.out.join("slurm")
    }

    /// The job name: `flocdem-` and the sweep file's stem in the characters Slurm shows plainly.
    fn job_name(&self) -> String {
        let stem = self.sweep.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        let stem: String = stem.chars().map(|c| if c.is_ascii_alphanumeric() || "_-.".contains(c) { c } else { '_' }).collect();
        format!("flocdem-{stem}")
    }

    /// The `#SBATCH` lines every job shares: one task on `cpus_per_task` cores, and the options given.
    fn common_directives(&self, job_name: &str, log: &str) -> String {
        let mut lines = vec![
            format!("#SBATCH --job-name={job_name}"),
            "#SBATCH --ntasks=1".to_string(),
            format!("#SBATCH --cpus-per-task={}", self.cpus_per_task),
            format!("#SBATCH --output={}", self.slurm_dir().join(log).display()),
        ];
        if let Some(p) = &self.partition {
            lines.push(format!("#SBATCH --partition={p}"));
        }
        if let Some(t) = &self.time {
            lines.push(format!("#SBATCH --time={t}"));
        }
        lines.join("\n")
    }

    /// `'FLOCDEM' --threads C sweep 'SWEEP' --out 'OUT'`: the start of every job's command line.
    fn sweep_command(&self) -> String {
        format!(
            "{} --threads {} sweep {} --out {}",
            shell_word(&self.flocdem),
            self.cpus_per_task,
            shell_word(&self.sweep),
            shell_word(&self.out)
        )
    }

    /// The script of array `number`.
    pub fn array_script(&self, number: usize, array: &JobArray) -> String {
        let points = array.points();
        format!(
            "#!/bin/sh\n\
             # Written by `flocdem sweep --slurm` for {sweep}: array {number}, points {ranges} ({count} points).\n\
             # Task T runs point {offset} + T; its log is slurm/array_{number}_T.log.\n\
             #SBATCH --array={spec}\n\
             {directives}\n\
             set -eu\n\
             point=$(({offset} + SLURM_ARRAY_TASK_ID))\n\
             echo \"flocdem sweep: array {number} task $SLURM_ARRAY_TASK_ID runs point $point\"\n\
             exec {command} --point \"$point\"\n",
            sweep = self.sweep.display(),
            ranges = ranges(&points, ", "),
            count = points.len(),
            offset = array.offset,
            spec = array.spec(),
            directives = self.common_directives(&self.job_name(), &format!("array_{number}_%a.log")),
            command = self.sweep_command(),
        )
    }

    /// The script of the combine job.
    pub fn combine_script(&self) -> String {
        format!(
            "#!/bin/sh\n\
             # Written by `flocdem sweep --slurm` for {sweep}: the combined outputs (sweep.csv, fit, plots,\n\
             # report.html) once every point has finished; submit.sh submits it after the arrays\n\
             # (--dependency=afterok), and Slurm cancels it if one of them fails.\n\
             {directives}\n\
             #SBATCH --kill-on-invalid-dep=yes\n\
             exec {command} --combine\n",
            sweep = self.sweep.display(),
            directives = self.common_directives(&format!("{}-combine", self.job_name()), "combine.log"),
            command = self.sweep_command(),
        )
    }

    /// `submit.sh`: submits `arrays` array scripts, then the combine job after all of them.
    pub fn submit_script(&self, arrays: usize) -> String {
        let dir = self.slurm_dir();
        let mut text = format!(
            "#!/bin/sh\n\
             # Written by `flocdem sweep --slurm` for {}: submits the arrays, then the combine job after them.\n\
             set -eu\n",
            self.sweep.display()
        );
        let mut after = Vec::new();
        for n in 0..arrays {
            let script = shell_word(&dir.join(format!("array_{n}.sbatch")));
            text += &format!("array_{n}=$(sbatch --parsable {script})\narray_{n}=${{array_{n}%%;*}}\necho \"submitted array_{n}.sbatch: job $array_{n}\"\n");
            after.push(format!("$array_{n}"));
        }
        let dependency = if after.is_empty() { String::new() } else { format!(" --dependency=afterok:{}", after.join(":")) };
        let combine = shell_word(&dir.join("combine.sbatch"));
        text += &format!("combine=$(sbatch --parsable{dependency} {combine})\ncombine=${{combine%%;*}}\necho \"submitted combine.sbatch: job $combine\"\n");
        text
    }
}

/// The scripts written for a sweep.
#[derive(Debug, Clone)]
pub struct SlurmScripts {
    /// Each array's script and the array.
    pub arrays: Vec<(PathBuf, JobArray)>,
    pub combine: PathBuf,
    pub submit: PathBuf,
}

/// Writes `OUT/slurm/array_N.sbatch` for each of `arrays`, `combine.sbatch` and `submit.sh`, and
/// removes the array scripts of an earlier, longer split (`array_N.sbatch` from N = the number
/// of arrays on), so that the folder holds the arrays `submit.sh` submits.
pub fn write_scripts(context: &ScriptContext, arrays: &[JobArray]) -> Result<SlurmScripts> {
    let dir = context.slurm_dir();
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let mut written = Vec::new();
    for (n, array) in arrays.iter().enumerate() {
        let path = dir.join(format!("array_{n}.sbatch"));
        write_atomically(&path, context.array_script(n, array).as_bytes())?;
        written.push((path, array.clone()));
    }
    for n in arrays.len().. {
        let stale = dir.join(format!("array_{n}.sbatch"));
        match std::fs::remove_file(&stale) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => break,
            Err(e) => return Err(Error::io(&stale, e)),
        }
    }
    let combine = dir.join("combine.sbatch");
    write_atomically(&combine, context.combine_script().as_bytes())?;
    let submit = dir.join("submit.sh");
    write_atomically(&submit, context.submit_script(arrays.len()).as_bytes())?;
    make_executable(&submit)?;
    Ok(SlurmScripts { arrays: written, combine, submit })
}

#[cfg(unix)]
fn make_executable(path: &Path) -> Result<()> {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).map_err(|e| Error::io(path, e))
}

#[cfg(not(unix))]
fn make_executable(_path: &Path) -> Result<()> {
    Ok(())
}

/// Whether `program` is an executable file in a folder of `PATH`.
pub fn on_path(program: &str) -> bool {
    let Some(path) = std::env::var_os("PATH") else { return false };
    std::env::split_paths(&path).any(|dir| {
        let candidate = dir.join(program);
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            candidate.metadata().is_ok_and(|m| m.is_file() && m.permissions().mode() & 0o111 != 0)
        }
        #[cfg(not(unix))]
        {
            candidate.is_file()
        }
    })
}

/// `sbatch --parsable [ARGS] SCRIPT`: the job id it prints (without a `;cluster` suffix).
fn sbatch(args: &[String], script: &Path) -> Result<String> {
    let output = Command::new("sbatch")
        .arg("--parsable")
        .args(args)
        .arg(script)
        .output()
        .map_err(|e| Error::Runtime(format!("sbatch {}: {e}", script.display())))?;
    let stdout = String::from_utf8_lossy(&output.stdout);
    let id = stdout.trim().split(';').next().unwrap_or("").to_string();
    if !output.status.success() || id.is_empty() || !id.bytes().all(|b| b.is_ascii_digit()) {
        let stderr = String::from_utf8_lossy(&output.stderr);
        return Err(Error::Runtime(format!("sbatch {} ({}): {}", script.display(), output.status, stderr.trim().replace('\n', "; "))));
    }
    Ok(id)
}

/// One submitted job: its script and job id.
#[derive(Debug, Clone, PartialEq)]
pub struct Submitted {
    pub script: PathBuf,
    pub job: String,
}

/// Submits the arrays, then the combine job with `--dependency=afterok` on all of them. When a
/// submission fails, the error names the jobs already submitted (to cancel with `scancel`).
pub fn submit(scripts: &SlurmScripts) -> Result<Vec<Submitted>> {
    let mut submitted: Vec<Submitted> = Vec::new();
    let failed = |e: Error, submitted: &[Submitted]| {
        if submitted.is_empty() {
            return e;
        }
        let jobs: Vec<&str> = submitted.iter().map(|s| s.job.as_str()).collect();
        Error::Runtime(format!("{e}; already submitted: jobs {} (scancel {} to cancel them)", jobs.join(", "), jobs.join(" ")))
    };
    for (script, _) in &scripts.arrays {
        let job = sbatch(&[], script).map_err(|e| failed(e, &submitted))?;
        submitted.push(Submitted { script: script.clone(), job });
    }
    let dependency: Vec<String> = if submitted.is_empty() {
        Vec::new()
    } else {
        vec![format!("--dependency=afterok:{}", submitted.iter().map(|s| s.job.as_str()).collect::<Vec<_>>().join(":"))]
    };
    let job = sbatch(&dependency, &scripts.combine).map_err(|e| failed(e, &submitted))?;
    submitted.push(Submitted { script: scripts.combine.clone(), job });
    Ok(submitted)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn context() -> ScriptContext {
        ScriptContext {
            flocdem: PathBuf::from("/opt/flocdem/bin/flocdem"),
            sweep: PathBuf::from("/home/u/study's/sweep.toml"),
            out: PathBuf::from("/scratch/u/out/sweep"),
            partition: Some("short".into()),
            time: Some("0-01:30:00".into()),
            cpus_per_task: 1,
        }
    }

    #[test]
    fn arrays_split_at_max_array_size_with_offsets_and_no_index_at_or_above_it() {
        let points: Vec<usize> = (0..2500).collect();
        let arrays = split_into_arrays(&points, 1001);
        assert_eq!(arrays.iter().map(|a| a.offset).collect::<Vec<_>>(), vec![0, 1001, 2002]);
        assert_eq!(arrays.iter().map(JobArray::spec).collect::<Vec<_>>(), vec!["0-1000", "0-1000", "0-497"]);
        assert!(arrays.iter().flat_map(|a| &a.tasks).all(|&t| t < 1001));
        assert_eq!(arrays.iter().flat_map(JobArray::points).collect::<Vec<_>>(), points);
        // Exactly at the boundary: 1001 points fit one array (indices 0 to 1000), 1002 do not.
        assert_eq!(split_into_arrays(&(0..1001).collect::<Vec<_>>(), 1001).len(), 1);
        assert_eq!(split_into_arrays(&(0..1002).collect::<Vec<_>>(), 1001).len(), 2);
        // MaxArraySize 1: one point per array, each task 0.
        let single = split_into_arrays(&[3, 4, 9], 1);
        assert_eq!(single, vec![JobArray { offset: 3, tasks: vec![0] }, JobArray { offset: 4, tasks: vec![0] }, JobArray { offset: 9, tasks: vec![0] }]);
    }

    #[test]
    fn finished_points_are_left_out_of_the_arrays() {
        // Points 3, 4, 7 and 8 finished: the rest, split below 4.
        let unfinished = [0, 1, 2, 5, 6, 9, 10, 11];
        let arrays = split_into_arrays(&unfinished, 4);
        assert_eq!(
            arrays,
            vec![
                JobArray { offset: 0, tasks: vec![0, 1, 2] },
                JobArray { offset: 5, tasks: vec![0, 1] },
                JobArray { offset: 9, tasks: vec![0, 1, 2] },
            ]
        );
        assert_eq!(arrays[1].spec(), "0-1");
        assert_eq!(split_into_arrays(&[0, 2, 3, 5], 1001)[0].spec(), "0,2-3,5");
        assert!(split_into_arrays(&[], 1001).is_empty(), "all finished: no array");
    }

    #[test]
    fn an_array_script_runs_offset_plus_task_with_absolute_paths_on_one_core() {
        let c = context();
        let script = c.array_script(1, &JobArray { offset: 1001, tasks: vec![0, 1, 2, 5] });
        assert!(script.starts_with("#!/bin/sh\n"));
        for line in [
            "#SBATCH --array=0-2,5",
            "#SBATCH --cpus-per-task=1",
            "#SBATCH --ntasks=1",
            "#SBATCH --output=/scratch/u/out/sweep/slurm/array_1_%a.log",
            "#SBATCH --partition=short",
            "#SBATCH --time=0-01:30:00",
            "#SBATCH --job-name=flocdem-sweep",
            "point=$((1001 + SLURM_ARRAY_TASK_ID))",
            r#"exec '/opt/flocdem/bin/flocdem' --threads 1 sweep '/home/u/study'\''s/sweep.toml' --out '/scratch/u/out/sweep' --point "$point""#,
        ] {
            assert!(script.lines().any(|l| l == line), "no line {line:?} in\n{script}");
        }
        assert!(!script.contains("--jobs"));
        // Cores asked per job are the threads each job runs.
        let four = ScriptContext { cpus_per_task: 4, ..context() }.array_script(1, &JobArray { offset: 0, tasks: vec![0] });
        assert!(four.lines().any(|l| l == "#SBATCH --cpus-per-task=4"), "{four}");
        assert!(four.contains("flocdem' --threads 4 sweep"), "{four}");
        assert!(ScriptContext { cpus_per_task: 0, ..context() }.check().unwrap_err().to_string().contains("--cpus-per-task 0"));
        // Every #SBATCH line comes before the first command (sbatch stops reading them there).
        let first_command = script.lines().position(|l| !l.starts_with('#')).unwrap();
        assert!(script.lines().skip(first_command).all(|l| !l.starts_with("#SBATCH")));
    }

    #[test]
    fn the_combine_script_and_submit_sh_chain_the_combine_job_on_every_array() {
        let c = context();
        let combine = c.combine_script();
        assert!(combine.lines().any(|l| l == "exec '/opt/flocdem/bin/flocdem' --threads 1 sweep '/home/u/study'\\''s/sweep.toml' --out '/scratch/u/out/sweep' --combine"));
        assert!(combine.contains("#SBATCH --output=/scratch/u/out/sweep/slurm/combine.log\n"));
        assert!(combine.contains("#SBATCH --kill-on-invalid-dep=yes\n"));
        let submit = c.submit_script(2);
        assert!(submit.contains("array_0=$(sbatch --parsable '/scratch/u/out/sweep/slurm/array_0.sbatch')\n"));
        assert!(submit.contains("array_1=$(sbatch --parsable '/scratch/u/out/sweep/slurm/array_1.sbatch')\n"));
        assert!(submit.contains("combine=$(sbatch --parsable --dependency=afterok:$array_0:$array_1 '/scratch/u/out/sweep/slurm/combine.sbatch')\n"));
        // Nothing left to run: the combine job alone, without a dependency.
        let alone = c.submit_script(0);
        assert!(!alone.contains("array_") && alone.contains("combine=$(sbatch --parsable '/scratch/u/out/sweep/slurm/combine.sbatch')\n"));
    }

    #[test]
    fn slurm_time_formats_are_accepted_and_others_refused_naming_the_flag() {
        for ok in ["0", "30", "90", "30:00", "1:30:00", "100:00:00", "2-0", "2-12", "2-12:30", "2-12:30:59", "INFINITE", "unlimited"] {
            assert!(check_time(ok).is_ok(), "{ok}");
        }
        for bad in ["", "1h", "1:2:3:4", "1:60", "1:00:60", "2-24", "2-1:60", "-1", "1-", "1--2", ":30", "1::2", "2-1:2:3:4", " 30", "1e3", "9999999999"] {
            let e = check_time(bad).unwrap_err();
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().starts_with(&format!("--time {bad}: allowed")), "{e}");
        }
    }

    #[test]
    fn bad_partitions_array_maxima_and_out_folders_are_refused_naming_them() {
        assert!(check_partition("debug").is_ok() && check_partition("short,long.q").is_ok());
        for bad in ["", "a b", "a,", "x;rm", "p\n#SBATCH --x"] {
            let e = check_partition(bad).unwrap_err();
            assert!(e.to_string().starts_with("--partition") && e.exit_code() == 2, "{bad}: {e}");
        }
        assert_eq!(parse_array_max("1001").unwrap(), 1001);
        for bad in ["0", "-1", "x", "4000002", ""] {
            let e = parse_array_max(bad).unwrap_err();
            assert!(e.to_string().starts_with(&format!("--array-max {bad}: allowed an integer from 1 to 4000001")), "{e}");
        }
        let mut c = context();
        assert!(c.check().is_ok());
        for bad in ["/scratch/my out", "/scratch/100%", "/scratch/a\\b"] {
            c.out = PathBuf::from(bad);
            let e = c.check().unwrap_err();
            assert!(e.to_string().starts_with(bad) && e.to_string().contains("--slurm") && e.exit_code() == 2, "{e}");
        }
    }

    #[test]
    fn ranges_join_runs_of_consecutive_numbers() {
        assert_eq!(ranges(&[0, 1, 2, 5, 7, 8], ", "), "0-2, 5, 7-8");
        assert_eq!(ranges(&[4], ","), "4");
        assert_eq!(ranges(&[], ","), "");
    }
}
