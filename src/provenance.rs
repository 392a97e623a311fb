//! What produced an output: the flocdem version, the commit it was built from (where known) and a
//! hash of the resolved scene, so that a figure can be traced to the run that made it.

use serde::Serialize;
use sha2::{Digest, Sha256};

/// The crate version.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The commit the binary was built from (12 hex digits), or "unknown" outside a git checkout.
pub const COMMIT: &str = env!("FLOCDEM_COMMIT");

/// `flocdem --version`: "0.1.0 (commit abc123def456)".
pub const LONG_VERSION: &str = concat!(env!("CARGO_PKG_VERSION"), " (commit ", env!("FLOCDEM_COMMIT"), ")");

/// Lower-case hex SHA-256 of `text`.
pub fn sha256_hex(text: &str) -> String {
    Sha256::digest(text.as_bytes()).iter().map(|b| format!("{b:02x}")).collect()
}

/// The provenance of a run, as summary.json records it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Provenance {
    pub flocdem_version: &'static str,
    pub commit: &'static str,
    /// SHA-256 of the resolved scene's keys: the lines of scene.resolved.toml that are neither
    /// comments nor blank, each ending in a newline (`grep -v '^#' F | grep -v '^$' | sha256sum`).
    pub resolved_scene_sha256: String,
    pub seed: u64,
}

impl Provenance {
    /// For the resolved scene whose TOML is `resolved_toml` and seed `seed`.
    pub fn of(resolved_toml: &str, seed: u64) -> Provenance {
        let keys: String = resolved_toml
            .lines()
            .filter(|l| !l.is_empty() && !l.starts_with('#'))
            .flat_map(|l| [l, "\n"])
            .collect();
        Provenance { flocdem_version: VERSION, commit: COMMIT, resolved_scene_sha256: sha256_hex(&keys), seed }
    }

    /// The first line of scene.resolved.toml.
    pub fn header(&self) -> String {
        format!(
            "# flocdem {} (commit {}), seed {}; sha256 of this scene's keys (its lines that are neither comments nor blank): {}\n",
            self.flocdem_version,
            self.commit,
            self.seed,
            self.resolved_scene_sha256
        )
    }
}
