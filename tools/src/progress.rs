//! Progress on stderr: an indicatif bar on a terminal; elsewhere (a log file, a Slurm job) a
//! plain line at most every [`LINE_EVERY`], so that a long run shows it is alive.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};

/// The shortest time between two plain progress lines.
pub const LINE_EVERY: Duration = Duration::from_secs(10);

/// A bar counting `unit`s (hidden when `quiet`).
pub fn bar(total: u64, unit: &str, quiet: bool) -> ProgressBar {
    if quiet {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {unit}  {{msg}}"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar
}

/// A long job's progress: the bar on a terminal, throttled plain lines elsewhere, nothing when
/// quiet.
#[derive(Debug)]
pub struct Progress {
    bar: ProgressBar,
    /// Plain lines (stderr is no terminal), and when the last one was printed.
    plain: Option<std::cell::Cell<Option<Instant>>>,
    total: u64,
    unit: String,
}

impl Progress {
    /// Progress over `total` `unit`s.
    pub fn new(total: u64, unit: &str, quiet: bool) -> Self {
        let terminal = std::io::IsTerminal::is_terminal(&std::io::stderr());
        Self {
            bar: bar(total, unit, quiet || !terminal),
            plain: (!quiet && !terminal).then(|| std::cell::Cell::new(None)),
            total,
            unit: unit.to_owned(),
        }
    }

    /// At `pos` of the total, with `msg`.
    pub fn update(&self, pos: u64, msg: impl FnOnce() -> String) {
        if let Some(last) = &self.plain {
            let now = Instant::now();
            if last.get().is_none_or(|t| now - t >= LINE_EVERY) {
                last.set(Some(now));
                eprintln!("{pos}/{} {}  {}", self.total, self.unit, msg());
            }
        } else if !self.bar.is_hidden() {
            self.bar.set_position(pos);
            self.bar.set_message(msg());
        }
    }

    /// A phase after the counted work (figures, the int8 form): shown as the bar's message, or
    /// as a plain line.
    pub fn phase(&self, what: &str) {
        if self.plain.is_some() {
            eprintln!("{what}");
        } else {
            self.bar.set_message(what.to_owned());
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
