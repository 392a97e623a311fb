//! `flocdem validate [--quick]`: the closed-form validation cases as a table; exit 1 if any fails.
//! `flocdem validate --case NAME [--seeds A-B]`: one case over the seeds given, with each seed's
//! result (the encounter cases, whose standard error falls with the seeds).

use crate::error::{Error, Result};
use crate::validation::{CaseResult, encounters, run_all, wide_barriers};
use std::ops::RangeInclusive;
use std::time::Instant;

/// Arguments of `flocdem validate`.
#[derive(Debug, Clone, clap::Args)]
pub struct ValidateArgs {
    /// Fewer samples per case, wider statistically safe tolerances: under a minute (CI).
    #[arg(long, conflicts_with = "case")]
    pub quick: bool,
    /// Run only this case (one of the encounter_model_* cases), over --seeds.
    #[arg(long, value_name = "NAME")]
    pub case: Option<String>,
    /// The seeds of --case, FIRST-LAST (default 1-6, the full validation's).
    #[arg(long, value_name = "A-B", requires = "case", value_parser = parse_seeds)]
    pub seeds: Option<RangeInclusive<u64>>,
}

/// Seeds as `FIRST-LAST` (or one seed), first <= last, at most 1000 of them.
fn parse_seeds(text: &str) -> std::result::Result<RangeInclusive<u64>, String> {
    let allowed = "allowed FIRST-LAST, e.g. 1-30 (first <= last, at most 1000 seeds)";
    let (a, b) = text.split_once('-').unwrap_or((text, text));
    let (Ok(a), Ok(b)) = (a.trim().parse::<u64>(), b.trim().parse::<u64>()) else {
        return Err(format!("{text:?}: {allowed}"));
    };
    if a > b || b - a >= 1000 {
        return Err(format!("{text:?}: {allowed}"));
    }
    Ok(a..=b)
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
    let results = match &args.case {
        None => run_all(args.quick)?,
        Some(name) => {
            let seeds = args.seeds.clone().unwrap_or(1..=6);
            if let Some(&(name, zeta, ionic_strength, dt_factor)) = wide_barriers::CASES.iter().find(|c| c.0 == name) {
                // Forward-flux sampling: one sampling per seed.
                let results =
                    seeds.map(|seed| wide_barriers::case(name, zeta, ionic_strength, dt_factor, 4000, seed)).collect::<Result<Vec<_>>>()?;
                print!("{}", table(&results));
                return Ok(());
            }
            let Some((result, ratios)) = encounters::named_case(name, seeds.clone())? else {
                let names: Vec<&str> = encounters::CASES.iter().map(|c| c.name).chain(wide_barriers::CASES.iter().map(|c| c.0)).collect();
                return Err(Error::Input(format!("--case {name}: no such case, allowed: {}", names.join(", "))));
            };
            let listed: Vec<String> = seeds.zip(&ratios).map(|(seed, r)| format!("{seed}: {r:.4}")).collect();
            println!("per seed: {}\n", listed.join(", "));
            vec![result]
        }
    };
    print!("{}", table(&results));
    let failed: Vec<&str> = results.iter().filter(|r| !r.passed()).map(|r| r.case.as_str()).collect();
    println!("{} cases in {:.1} s", results.len(), start.elapsed().as_secs_f64());
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Error::Runtime(format!("validation failed: {}", failed.join(", "))))
    }
}
