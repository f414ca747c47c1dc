//! Progress of long loops, the same in every binary: on a terminal, indicatif bars with an
//! ETA (several at once: a sweep and its point); in a log (stderr not a terminal, e.g. under
//! nohup or Slurm), one line per bar every [`LOG_EVERY_S`] seconds. Notes (a point done, a
//! run skipped) go above the bars, or to stderr as lines. `quiet` silences both.
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::Instant;

/// Seconds between two log lines of one bar when stderr is not a terminal.
pub const LOG_EVERY_S: f64 = 10.0;

/// The progress display of one process.
pub struct Reporter {
    multi: MultiProgress,
    bars: bool,
    quiet: bool,
}

impl Reporter {
    /// Bars if stderr is a terminal and not `quiet`; log lines if it is not.
    pub fn new(quiet: bool) -> Self {
        Reporter {
            multi: MultiProgress::new(),
            bars: !quiet && std::io::stderr().is_terminal(),
            quiet,
        }
    }

    /// A line for the user: above the bars, or on stderr.
    pub fn note(&self, line: impl AsRef<str>) {
        if self.quiet {
            return;
        }
        if self.bars {
            let _ = self.multi.println(line.as_ref());
        } else {
            eprintln!("{}", line.as_ref());
        }
    }

    /// A bar for `total` units of work named `label` (its log lines start with it).
    pub fn bar(&self, label: impl Into<String>, total: u64) -> Bar {
        let label = label.into();
        let bar = self.multi.add(ProgressBar::new(total.max(1)));
        bar.set_style(
            ProgressStyle::with_template("{msg} {bar:30} {percent}%, elapsed {elapsed}, eta {eta}")
                .expect("progress template"),
        );
        bar.set_message(label.clone());
        if !self.bars {
            bar.set_draw_target(ProgressDrawTarget::hidden());
        }
        Bar {
            bar,
            label,
            total: total.max(1),
            log: !self.bars && !self.quiet,
            start: None,
            last_line: Instant::now(),
        }
    }
}

/// One loop's progress.
pub struct Bar {
    bar: ProgressBar,
    label: String,
    total: u64,
    log: bool,
    /// (units done, when) at the first update: a resumed loop's rate and ETA count only the
    /// work done since.
    start: Option<(u64, Instant)>,
    last_line: Instant,
}

impl Bar {
    /// `done` units of `total` are done; `detail` (called only when a log line is due) adds
    /// what the line says beyond the count, e.g. a simulated time.
    pub fn set(&mut self, done: u64, detail: impl FnOnce() -> String) {
        let done = done.min(self.total);
        let (done0, t0) = *self.start.get_or_insert((done, Instant::now()));
        self.bar.set_position(done);
        if self.log && self.last_line.elapsed().as_secs_f64() >= LOG_EVERY_S {
            self.last_line = Instant::now();
            let eta = eta_s(done0, done, self.total, t0.elapsed().as_secs_f64())
                .map_or("pending".to_string(), |s| format!("{s:.0} s"));
            let detail = detail();
            let sep = if detail.is_empty() { "" } else { ", " };
            eprintln!(
                "{}: {done}/{} ({:.1}%){sep}{detail}, eta {eta}",
                self.label,
                self.total,
                100.0 * done as f64 / self.total as f64
            );
        }
    }

    /// One more unit done (loops that finish units in any order, e.g. parallel runs).
    pub fn inc(&mut self, detail: impl FnOnce() -> String) {
        self.set(self.bar.position() + 1, detail);
    }

    /// No timed log lines for this bar: for loops that write a line of their own per unit
    /// of work (a gyration, a study's run); the terminal's bar stays.
    pub fn without_log_lines(mut self) -> Self {
        self.log = false;
        self
    }

    /// Remove the bar (its work is done or abandoned).
    pub fn finish(self) {
        self.bar.finish_and_clear();
    }
}

/// Seconds left at the rate since the first update; None until something was done.
pub fn eta_s(done0: u64, done: u64, total: u64, elapsed_s: f64) -> Option<f64> {
    (done > done0 && elapsed_s > 0.0)
        .then(|| elapsed_s * (total.saturating_sub(done)) as f64 / (done - done0) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eta_counts_only_the_work_since_the_first_update() {
        // Resumed at 40 of 100, 60 s for the next 20: 40 left at 3 s each.
        assert_eq!(eta_s(40, 60, 100, 60.0), Some(120.0));
        assert_eq!(eta_s(40, 40, 100, 60.0), None);
        assert_eq!(eta_s(0, 100, 100, 5.0), Some(0.0));
    }

    #[test]
    fn a_quiet_reporter_draws_and_logs_nothing() {
        let r = Reporter::new(true);
        let mut b = r.bar("x", 10);
        assert!(!b.log);
        b.set(5, || unreachable!("no log line is due when quiet"));
        b.finish();
    }
}
