//! Turns the sweep's step counts into [`Progress`] reports.

use crate::options::{Progress, ProgressUpdate};
use indicatif::{ProgressBar, ProgressStyle};

/// Counts steps done against the total and tells the chosen [`Progress`] sink.
pub(crate) struct Tracker {
    progress: Progress,
    bar: Option<ProgressBar>,
    done: u64,
    total: u64,
}

impl Tracker {
    pub fn new(progress: &Progress, total: u64) -> Self {
        let bar = matches!(progress, Progress::Bar).then(|| {
            let bar = ProgressBar::new(total);
            let style = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {percent:>3}% eta {eta} {msg}",
            )
            .expect("the template is valid")
            .progress_chars("=> ");
            bar.set_style(style);
            bar
        });
        Self {
            progress: progress.clone(),
            bar,
            done: 0,
            total,
        }
    }

    /// Record `steps` more steps done, now at `stage`.
    pub fn advance(&mut self, steps: u64, stage: &str) {
        self.done = (self.done + steps).min(self.total);
        match &self.progress {
            Progress::Hidden => {}
            Progress::Bar => {
                if let Some(bar) = &self.bar {
                    bar.set_position(self.done);
                    bar.set_message(stage.to_owned());
                }
            }
            Progress::Callback(f) => f(&ProgressUpdate {
                done: self.done,
                total: self.total,
                stage: stage.to_owned(),
            }),
        }
    }

    /// Clear the bar, if any.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
