//! Progress on the console for `armbench batch`: one line per entry on stderr, under an
//! indicatif progress bar when stderr is a terminal (plain lines for logs and pipes).
//!
//! A line quotes the entry (its name, team, reasons), which an [`EntryReport`](crate::EntryReport)
//! holds sanitised already; the whole line is [sanitised](armbench_results::sanitise::one_line)
//! once more as it is printed, so that nothing an entry wrote can start another line or reach
//! the terminal as an escape sequence, whoever made the report.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::Progress;
use armbench_results::sanitise;

/// Longest progress line, in characters: a label and a reason, with room to spare.
pub const MAX_LINE_CHARS: usize = 2 * sanitise::MAX_NAME_CHARS + 2 * sanitise::MAX_REASON_CHARS;

/// The line printed for `progress`.
pub fn line(progress: Progress<'_>) -> String {
    sanitise::one_line(&progress.to_string(), MAX_LINE_CHARS)
}

pub struct ConsoleProgress {
    bar: Option<ProgressBar>,
}

impl ConsoleProgress {
    /// `interactive`: draw a bar (pass whether stderr is a terminal).
    pub fn new(interactive: bool) -> Self {
        let bar = interactive.then(|| {
            let bar = ProgressBar::with_draw_target(Some(0), ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template(
                    "{bar:40} {pos}/{len} entries, {elapsed} elapsed, about {eta} to go",
                )
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
            );
            bar
        });
        ConsoleProgress { bar }
    }

    pub fn report(&self, progress: Progress<'_>) {
        match (&self.bar, progress) {
            (Some(bar), Progress::Started { total }) => bar.set_length(total as u64),
            (Some(bar), Progress::Entry { done, .. }) => {
                bar.println(line(progress));
                bar.set_position(done as u64);
            }
            (None, _) => eprintln!("{}", line(progress)),
        }
    }

    /// Removes the bar (the lines stay).
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
