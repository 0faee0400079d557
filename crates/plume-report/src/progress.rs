//! Where a report says how far it got ([`Progress`]), and the [`Tracker`] that turns
//! its step counts into those reports.

use indicatif::{ProgressBar, ProgressStyle};
use std::fmt;
use std::sync::Arc;

/// Where a sweep reports its progress.
#[derive(Clone, Default)]
pub enum Progress {
    /// Nowhere (the default).
    #[default]
    Hidden,
    /// An indicatif progress bar on stderr (hidden when stderr is not a terminal).
    Bar,
    /// Call this after each piece of work. It is never called inside a timed run.
    Callback(Arc<dyn Fn(&ProgressUpdate) + Send + Sync>),
}

impl fmt::Debug for Progress {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Progress::Hidden => f.write_str("Hidden"),
            Progress::Bar => f.write_str("Bar"),
            Progress::Callback(_) => f.write_str("Callback(..)"),
        }
    }
}

/// One progress report: work is counted in simulation steps.
#[derive(Clone, Debug, PartialEq)]
pub struct ProgressUpdate {
    /// Steps done so far (skipped work counts as done).
    pub done: u64,
    /// Steps the whole sweep will take.
    pub total: u64,
    /// What is running, e.g. `rk4 dt = 1/60: energy`.
    pub stage: String,
}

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
