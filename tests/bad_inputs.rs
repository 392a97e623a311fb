//! The bad-input corpus (tests/bad_inputs/manifest.tsv): every file is refused with exit code 2
//! and one stderr line naming the file, the line or key, and the problem; no panic, and no output
//! left that looks complete.

use std::path::{Path, PathBuf};
use std::process::Command;

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_inputs")
}

struct Case {
    file: String,
    command: Vec<String>,
    expected: Vec<String>,
}

fn cases() -> Vec<Case> {
    let text = std::fs::read_to_string(corpus().join("manifest.tsv")).unwrap();
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let cells: Vec<&str> = l.split('\t').collect();
            assert_eq!(cells.len(), 3, "manifest line `{l}` has file, command, expected");
            Case {
                file: cells[0].to_string(),
                command: cells[1].split_whitespace().map(str::to_string).collect(),
                expected: cells[2].split('|').map(str::to_string).collect(),
            }
        })
        .collect()
}

/// Runs one case; returns a description of what is wrong, if anything.
fn check(case: &Case, scratch: &Path) -> Option<String> {
    let file = corpus().join(&case.file);
    let out = scratch.join(case.file.replace('.', "_"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_flocdem"));
    cmd.arg(&case.command[0]).arg(&file).args(&case.command[1..]);
    match case.command[0].as_str() {
        "run" | "sweep" => cmd.arg("--out").arg(&out).arg("--quiet"),
        _ => cmd.arg("-o").arg(out.with_extension("csv")),
    };
    let result = cmd.output().unwrap();
    let stderr = String::from_utf8_lossy(&result.stderr);
    let lines: Vec<&str> = stderr.lines().collect();
    let label = format!("{} {}", case.command.join(" "), case.file);
    if result.status.code() != Some(2) {
        return Some(format!("{label}: exit {:?}, stderr {stderr}", result.status.code()));
    }
    if lines.len() != 1 {
        return Some(format!("{label}: {} stderr lines: {stderr}", lines.len()));
    }
    let line = lines[0];
    if line.contains("panicked") {
        return Some(format!("{label}: panic: {line}"));
    }
    if !line.contains(&case.file) {
        return Some(format!("{label}: message does not name the file: {line}"));
    }
    for e in &case.expected {
        if !line.contains(e.as_str()) {
            return Some(format!("{label}: message lacks `{e}`: {line}"));
        }
    }
    if out.with_extension("csv").exists() {
        return Some(format!("{label}: left an output table"));
    }
    let summary = out.join("summary.json");
    if let Ok(text) = std::fs::read_to_string(&summary)
        && text.contains("\"finished\"") {
        return Some(format!("{label}: summary.json says finished"));
    }
    None
}

#[test]
fn every_bad_input_is_refused_with_one_line_naming_file_and_problem() {
    let cases = cases();
    assert!(cases.len() >= 50, "corpus holds {} cases", cases.len());
    let scratch = tempfile::tempdir().unwrap();
    let failures: Vec<String> = cases.iter().filter_map(|c| check(c, scratch.path())).collect();
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
}

#[test]
fn every_corpus_file_is_in_the_manifest() {
    let listed: std::collections::HashSet<String> = cases().into_iter().map(|c| c.file).collect();
    for entry in std::fs::read_dir(corpus()).unwrap() {
        let entry = entry.unwrap();
        let name = entry.file_name().to_string_lossy().into_owned();
        // Folders hold what the cases read (meshes/: the container-mesh cases' files).
        if name != "manifest.tsv" && !entry.file_type().unwrap().is_dir() {
            assert!(listed.contains(&name), "{name} is not in manifest.tsv");
        }
    }
}
