//! Progress of a long command (rendering, sweeps, regression runs) on stderr.
//!
//! On a terminal it is an `indicatif` bar with the count, the rate and the time left,
//! redrawn in place. When stderr is not a terminal (a log, a pipe, CI) it is a plain line
//! each time another tenth of the work is done, so logs stay short and readable:
//! `rendering: 40/100 frames (40%), 12.5 frames/s`.

use std::io::{IsTerminal, Write};
use std::time::Instant;

use indicatif::{ProgressBar, ProgressState, ProgressStyle};

/// Template of the terminal bar: label, bar, count and unit, rate, time left (`msg` is the
/// unit, `rate` the units per second to one decimal).
const BAR_TEMPLATE: &str = "{prefix} [{bar:30}] {pos}/{len} {msg}, {rate} {msg}/s, {eta} left";

/// Progress of `total` units of work, reported on stderr.
///
/// Report with [`Progress::inc`] or [`Progress::set_position`] and end with
/// [`Progress::finish`] (dropping it unfinished leaves a terminal bar where it stopped).
#[derive(Debug)]
pub struct Progress {
    output: Output,
}

#[derive(Debug)]
enum Output {
    /// stderr is a terminal: the bar draws itself (rate limited by indicatif).
    Bar(ProgressBar),
    /// stderr is not a terminal: occasional plain lines.
    Lines(Lines),
}

/// The state of the plain-line report.
#[derive(Debug)]
struct Lines {
    label: String,
    unit: String,
    total: usize,
    done: usize,
    start: Instant,
    /// The last tenth (0..=10) reported, `None` before the first line.
    last_tenth: Option<usize>,
}

impl Lines {
    /// The line to write now: `Some` when `done` has entered another tenth of `total`
    /// since the last line (and for the first report).
    fn due_line(&mut self) -> Option<String> {
        let done = self.done.min(self.total);
        let tenth = 10 * done / self.total.max(1);
        if self.last_tenth == Some(tenth) {
            return None;
        }
        self.last_tenth = Some(tenth);
        let rate = self.done as f64 / self.start.elapsed().as_secs_f64().max(1e-9);
        let percent = 100 * done / self.total.max(1);
        Some(format!(
            "{}: {}/{} {} ({percent}%), {rate:.1} {}/s",
            self.label, self.done, self.total, self.unit, self.unit
        ))
    }

    /// Writes the due line, if any, to stderr.
    fn report(&mut self) {
        if let Some(line) = self.due_line() {
            let _ = writeln!(std::io::stderr().lock(), "{line}");
        }
    }
}

fn to_u64(n: usize) -> u64 {
    u64::try_from(n).unwrap_or(u64::MAX)
}

impl Progress {
    /// Progress of `total` units of work called `label` (e.g. "rendering"); the unit is
    /// "items" until [`Progress::with_unit`] names it. A bar when stderr is a terminal,
    /// plain lines otherwise.
    pub fn new(total: usize, label: &str) -> Self {
        let unit = "items";
        let output = if std::io::stderr().is_terminal() {
            let style = ProgressStyle::with_template(BAR_TEMPLATE)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .with_key(
                    "rate",
                    |state: &ProgressState, w: &mut dyn std::fmt::Write| {
                        let _ = write!(w, "{:.1}", state.per_sec());
                    },
                )
                .progress_chars("#>-");
            let bar = ProgressBar::new(to_u64(total))
                .with_style(style)
                .with_prefix(label.to_string())
                .with_message(unit);
            Output::Bar(bar)
        } else {
            Output::Lines(Lines {
                label: label.to_string(),
                unit: unit.to_string(),
                total,
                done: 0,
                start: Instant::now(),
                last_tenth: None,
            })
        };
        Self { output }
    }

    /// Names the unit of work (e.g. "frames", "runs"), plural.
    pub fn with_unit(mut self, unit: &str) -> Self {
        match &mut self.output {
            Output::Bar(bar) => bar.set_message(unit.to_string()),
            Output::Lines(lines) => lines.unit = unit.to_string(),
        }
        self
    }

    /// `n` more units done.
    pub fn inc(&mut self, n: usize) {
        match &mut self.output {
            Output::Bar(bar) => bar.inc(to_u64(n)),
            Output::Lines(lines) => {
                lines.done = lines.done.saturating_add(n);
                lines.report();
            }
        }
    }

    /// `done` units done in all.
    pub fn set_position(&mut self, done: usize) {
        match &mut self.output {
            Output::Bar(bar) => bar.set_position(to_u64(done)),
            Output::Lines(lines) => {
                lines.done = done;
                lines.report();
            }
        }
    }

    /// Units done so far.
    pub fn position(&self) -> usize {
        match &self.output {
            Output::Bar(bar) => usize::try_from(bar.position()).unwrap_or(usize::MAX),
            Output::Lines(lines) => lines.done,
        }
    }

    /// Ends the report where it stands: the bar is left drawn (and the cursor moved to the
    /// next line); in plain mode a last line is written unless the current tenth has been.
    pub fn finish(self) {
        match self.output {
            Output::Bar(bar) => bar.abandon(),
            Output::Lines(mut lines) => lines.report(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lines(total: usize) -> Lines {
        Lines {
            label: "testing".into(),
            unit: "items".into(),
            total,
            done: 0,
            start: Instant::now(),
            last_tenth: None,
        }
    }

    #[test]
    fn plain_lines_once_per_tenth() {
        let mut l = lines(95);
        let mut reported = Vec::new();
        for done in 1..=95 {
            l.done = done;
            if let Some(line) = l.due_line() {
                reported.push(done);
                if done == 1 {
                    assert!(line.starts_with("testing: 1/95 items (1%), "), "{line}");
                    assert!(line.ends_with(" items/s"), "{line}");
                }
            }
        }
        // The first unit, then each tenth entered (10 × done ≥ k × 95), the last at the end.
        assert_eq!(reported, [1, 10, 19, 29, 38, 48, 57, 67, 76, 86, 95]);
        assert_eq!(l.due_line(), None);
    }

    #[test]
    fn an_empty_total_does_not_divide_by_zero() {
        let mut l = lines(0);
        assert!(l.due_line().is_some_and(|s| s.contains("0/0 items (0%)")));
    }
}
