//! Records the commit the binary is built from (`FLOCDEM_COMMIT`, "unknown" outside a git
//! checkout), for `flocdem --version`, summary.json and the header of scene.resolved.toml.
//!
//! Reruns when the checkout's HEAD or refs change, watching only the files that exist: cargo
//! counts a missing watched file as changed, so watching `.git/packed-refs` in a checkout
//! without one (or `.git/HEAD` in a source tree without git) rebuilt the whole crate on every
//! `cargo run`, a minute before the example started.

use std::path::PathBuf;
use std::process::Command;

/// `git rev-parse ARGS`'s output, if git runs here and answers.
fn rev_parse(args: &[&str]) -> Option<String> {
    let o = Command::new("git").arg("rev-parse").args(args).output().ok().filter(|o| o.status.success())?;
    let s = String::from_utf8(o.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    let commit = rev_parse(&["--short=12", "HEAD"])
        .filter(|s| s.chars().all(|c| c.is_ascii_hexdigit()))
        .unwrap_or_else(|| "unknown".to_string());
    println!("cargo:rustc-env=FLOCDEM_COMMIT={commit}");
    // HEAD lives in the checkout's git directory, refs in the common one (they differ in a
    // worktree).
    let watched = [("--git-dir", "HEAD"), ("--git-common-dir", "refs"), ("--git-common-dir", "packed-refs")];
    for (dir, name) in watched {
        if let Some(dir) = rev_parse(&[dir]) {
            let path = PathBuf::from(dir).join(name);
            if path.exists() {
                println!("cargo:rerun-if-changed={}", path.display());
            }
        }
    }
}
