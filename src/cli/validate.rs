//! `flocdem validate [--quick]`: the closed-form validation cases as a table; exit 1 if any fails.

use crate::error::{Error, Result};
use crate::validation::{CaseResult, run_all};
use std::time::Instant;

/// Arguments of `flocdem validate`.
#[derive(Debug, Clone, clap::Args)]
pub struct ValidateArgs {
    /// Fewer samples per case, wider statistically safe tolerances: under a minute (CI).
    #[arg(long)]
    pub quick: bool,
}

/// One table row per case; the reason of each tolerance after the table.
pub fn table(results: &[CaseResult]) -> String {
    let mut s = format!(
        "{:<40} {:>13} {:>13} {:>10} {:>9} {:>5}\n",
        "case", "reference", "measured", "rel_error", "tolerance", "pass"
    );
    for r in results {
        let measured = if r.measured.is_finite() { format!("{:.6e}", r.measured) } else { "not finite".to_string() };
        let error = r.relative_error();
        let error = if error.is_finite() { format!("{error:.2e}") } else { "-".to_string() };
        s += &format!(
            "{:<40} {:>13.6e} {:>13} {:>10} {:>9.1e} {:>5}\n",
            r.case,
            r.reference,
            measured,
            error,
            r.tolerance,
            if r.passed() { "yes" } else { "NO" }
        );
    }
    s += "\ntolerances:\n";
    for r in results {
        s += &format!("  {}: {}\n", r.case, r.reason);
    }
    s
}

/// Runs the cases, prints the table; a failed case is a runtime failure (exit 1).
pub fn run(args: &ValidateArgs) -> Result<()> {
    let start = Instant::now();
    let results = run_all(args.quick)?;
    print!("{}", table(&results));
    let failed: Vec<&str> = results.iter().filter(|r| !r.passed()).map(|r| r.case.as_str()).collect();
    println!("{} cases in {:.1} s", results.len(), start.elapsed().as_secs_f64());
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::Runtime(format!("validation failed: {}", failed.join(", "))))
    }
}
