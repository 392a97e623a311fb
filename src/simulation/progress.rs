//! Progress of a run on stderr: an indicatif bar with ETA on a terminal, plain lines (every 5 %
//! of the steps or every 10 s, whichever comes first) when stderr is a file or pipe (CI logs,
//! `2> log`), nothing with `--quiet`. And the end-of-run summary table.

use std::io::{IsTerminal, Write};
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Where and how progress is shown.
pub enum ProgressMode {
    /// An indicatif bar on stderr.
    Bar,
    /// A line to `sink` whenever `every_fraction` more of the steps are done or `every` has passed.
    Lines { sink: Box<dyn Write + Send>, every_fraction: f64, every: Duration },
    /// Nothing.
    Quiet,
}

enum Display {
    Bar(ProgressBar),
    Lines {
        sink: Box<dyn Write + Send>,
        every_fraction: f64,
        every: Duration,
        next_fraction: f64,
        last_line: Instant,
        last_reported_step: Option<u64>,
    },
    Quiet,
}

/// Progress over a known number of steps.
pub struct Progress {
    display: Display,
    total_steps: u64,
    started: Instant,
    step: u64,
    sim_time_s: f64,
    finished: bool,
}

impl Progress {
    /// A bar when stderr is a terminal, plain lines on stderr otherwise, nothing when `quiet`.
    pub fn new(total_steps: u64, quiet: bool) -> Self {
        let mode = if quiet {
            ProgressMode::Quiet
        } else if std::io::stderr().is_terminal() {
            ProgressMode::Bar
        } else {
            ProgressMode::Lines {
                sink: Box::new(std::io::stderr()),
                every_fraction: 0.05,
                every: Duration::from_secs(10),
            }
        };
        Self::with_mode(total_steps, mode)
    }

    /// Progress shown as `mode` says.
    pub fn with_mode(total_steps: u64, mode: ProgressMode) -> Self {
        let now = Instant::now();
        let display = match mode {
            ProgressMode::Bar => {
                let bar = ProgressBar::with_draw_target(Some(total_steps), ProgressDrawTarget::stderr());
                // The template is a constant; it parses, or the fallback default bar is used.
                let style = ProgressStyle::with_template(
                    "{elapsed_precise} [{wide_bar}] {percent:>3}% step {pos}/{len} {msg} ETA {eta}",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> ");
                bar.set_style(style);
                Display::Bar(bar)
            }
            ProgressMode::Lines { sink, every_fraction, every } => Display::Lines {
                sink,
                every_fraction,
                every,
                next_fraction: every_fraction,
                last_line: now,
                last_reported_step: None,
            },
            ProgressMode::Quiet => Display::Quiet,
        };
        Self { display, total_steps, started: now, step: 0, sim_time_s: 0.0, finished: false }
    }

    /// Reports that `step` of the total steps are done, at simulated time `sim_time_s`.
    pub fn set(&mut self, step: u64, sim_time_s: f64) {
        self.step = step.min(self.total_steps);
        self.sim_time_s = sim_time_s;
        let fraction = self.fraction();
        let (started, step, total) = (self.started, self.step, self.total_steps);
        match &mut self.display {
            Display::Bar(bar) => {
                // indicatif redraws at most ~20 times a second; the message needs no more either.
                if bar.position() != step {
                    bar.set_position(step);
                    bar.set_message(format!("t = {sim_time_s:.3e} s"));
                }
            }
            Display::Lines { sink, every_fraction, every, next_fraction, last_line, last_reported_step } => {
                let now = Instant::now();
                if fraction + 1e-12 >= *next_fraction || now.duration_since(*last_line) >= *every {
                    // Progress lines are best effort: a closed stderr must not stop the run.
                    let _ = writeln!(sink, "{}", progress_line(started, step, total, sim_time_s));
                    *last_line = now;
                    *last_reported_step = Some(self.step);
                    while *next_fraction <= fraction + 1e-12 {
                        *next_fraction += *every_fraction;
                    }
                }
            }
            Display::Quiet => {}
        }
    }

    /// Ends the display (the bar is left at its final state; plain mode prints a last line unless
    /// the last report already said 100 %).
    pub fn finish(&mut self) {
        if self.finished {
            return;
        }
        self.finished = true;
        let elapsed = self.started.elapsed().as_secs_f64();
        let line = self.line();
        match &mut self.display {
            Display::Bar(bar) => bar.finish(),
            Display::Lines { sink, last_reported_step, .. } => {
                if self.step < self.total_steps {
                    let _ = writeln!(
                        sink,
                        "stopped at step {}/{} (t = {:.3e} s) after {elapsed:.1} s",
                        self.step, self.total_steps, self.sim_time_s
                    );
                } else if *last_reported_step != Some(self.step) {
                    let _ = writeln!(sink, "{line}");
                }
                let _ = sink.flush();
            }
            Display::Quiet => {}
        }
    }

    fn fraction(&self) -> f64 {
        if self.total_steps == 0 { 1.0 } else { self.step as f64 / self.total_steps as f64 }
    }

    fn line(&self) -> String {
        progress_line(self.started, self.step, self.total_steps, self.sim_time_s)
    }
}

/// `step 500/10000 (5%), t = 1.000e-1 s, elapsed 2.0 s, ETA 38 s`
fn progress_line(started: Instant, step: u64, total_steps: u64, sim_time_s: f64) -> String {
    let elapsed = started.elapsed().as_secs_f64();
    let fraction = if total_steps == 0 { 1.0 } else { step as f64 / total_steps as f64 };
    let eta = if step == 0 {
        "unknown".to_string()
    } else {
        format!("{:.0} s", elapsed * (total_steps - step) as f64 / step as f64)
    };
    format!(
        "step {step}/{total_steps} ({:.0}%), t = {sim_time_s:.3e} s, elapsed {elapsed:.1} s, ETA {eta}",
        100.0 * fraction
    )
}

impl Drop for Progress {
    fn drop(&mut self) {
        if let Display::Bar(bar) = &self.display
            && !self.finished
        {
            bar.abandon();
        }
    }
}

/// Widest rule drawn under the table's value column, characters.
const MAX_RULE: usize = 60;

/// Two aligned columns, a rule under a header: the end-of-run summary.
pub fn format_summary_table(rows: &[(&str, String)]) -> String {
    let key_width = rows.iter().map(|(k, _)| k.chars().count()).max().unwrap_or(0).max("quantity".len());
    // A long value (the trend line) runs past the rule rather than stretch it across the screen.
    let value_width = rows.iter().map(|(_, v)| v.chars().count()).max().unwrap_or(0).clamp("value".len(), MAX_RULE);
    let mut out = format!("{:<key_width$}  {:<value_width$}\n", "quantity", "value");
    out.push_str(&format!("{}  {}\n", "-".repeat(key_width), "-".repeat(value_width)));
    for (key, value) in rows {
        out.push_str(&format!("{key:<key_width$}  {value}\n"));
    }
    out
}

/// Prints [`format_summary_table`] on stdout.
pub fn print_summary_table(rows: &[(&str, String)]) {
    print!("{}", format_summary_table(rows));
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::{Arc, Mutex};

    /// A sink the test can read after the progress has written to it.
    #[derive(Clone, Default)]
    struct SharedBuffer(Arc<Mutex<Vec<u8>>>);

    impl Write for SharedBuffer {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.lock().unwrap().extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    fn lines_mode(buffer: &SharedBuffer) -> ProgressMode {
        ProgressMode::Lines { sink: Box::new(buffer.clone()), every_fraction: 0.05, every: Duration::from_secs(3600) }
    }

    #[test]
    fn plain_lines_come_every_five_percent_and_end_at_the_total() {
        let buffer = SharedBuffer::default();
        let mut progress = Progress::with_mode(1000, lines_mode(&buffer));
        for step in 1..=1000 {
            progress.set(step, step as f64 * 1e-3);
        }
        progress.finish();
        let text = String::from_utf8(buffer.0.lock().unwrap().clone()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 20, "{text}");
        assert!(lines[0].starts_with("step 50/1000 (5%)"), "{}", lines[0]);
        assert!(lines[19].starts_with("step 1000/1000 (100%)"), "{}", lines[19]);
    }

    #[test]
    fn a_run_stopped_early_says_where_it_stopped() {
        let buffer = SharedBuffer::default();
        let mut progress = Progress::with_mode(1000, lines_mode(&buffer));
        progress.set(120, 0.5);
        progress.finish();
        let text = String::from_utf8(buffer.0.lock().unwrap().clone()).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), 2, "{text}");
        assert!(lines[1].starts_with("stopped at step 120/1000"), "{}", lines[1]);
    }

    #[test]
    fn a_long_step_triggers_a_line_by_time() {
        let buffer = SharedBuffer::default();
        let mode = ProgressMode::Lines {
            sink: Box::new(buffer.clone()),
            every_fraction: 0.5,
            every: Duration::from_millis(1),
        };
        let mut progress = Progress::with_mode(1000, mode);
        std::thread::sleep(Duration::from_millis(5));
        progress.set(1, 1e-3);
        assert_eq!(buffer.0.lock().unwrap().iter().filter(|&&b| b == b'\n').count(), 1);
    }

    #[test]
    fn quiet_progress_writes_nothing_and_the_table_aligns() {
        let mut progress = Progress::with_mode(10, ProgressMode::Quiet);
        progress.set(10, 1.0);
        progress.finish();
        let table = format_summary_table(&[("aggregates", "12".to_string()), ("wall time", "1.5 s".to_string())]);
        let lines: Vec<&str> = table.lines().collect();
        assert_eq!(lines.len(), 4);
        let value_column = lines[0].find("value").unwrap();
        assert_eq!(lines[2].find("12"), Some(value_column));
        assert_eq!(lines[3].find("1.5 s"), Some(value_column));
        let long = "x".repeat(200);
        let table = format_summary_table(&[("trend", long.clone())]);
        assert_eq!(table.lines().nth(1).unwrap().chars().count(), "quantity".len() + 2 + MAX_RULE);
        assert!(table.lines().nth(2).unwrap().ends_with(&long));
    }
}
