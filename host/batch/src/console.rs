//! Progress on the console for `armbench batch`: one line per entry on stderr, under an
//! indicatif progress bar when stderr is a terminal (plain lines for logs and pipes).

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use super::Progress;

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
                bar.println(progress.to_string());
                bar.set_position(done as u64);
            }
            (None, _) => eprintln!("{progress}"),
        }
    }

    /// Removes the bar (the lines stay).
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
