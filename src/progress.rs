//! Progress of the long verbs (bench, record, report): a labelled count towards a known
//! total. The library reports through [`Progress`]; the command line draws it as a bar on
//! stderr ([`Bar`]), a program that does not want it passes [`Silent`].

/// Receives the progress of a verb.
pub trait Progress {
    /// A new phase `label` of `total` steps begins.
    fn start(&mut self, label: &str, total: u64);
    /// `done` steps of the current phase are complete.
    fn advance(&mut self, done: u64);
    /// The current phase is over.
    fn finish(&mut self);
}

/// Ignores every report.
#[derive(Debug, Default, Clone, Copy)]
pub struct Silent;

impl Progress for Silent {
    fn start(&mut self, _: &str, _: u64) {}
    fn advance(&mut self, _: u64) {}
    fn finish(&mut self) {}
}

/// A progress bar on stderr (indicatif; drawn only when stderr is a terminal).
#[derive(Debug, Default)]
pub struct Bar {
    bar: Option<indicatif::ProgressBar>,
}

impl Progress for Bar {
    fn start(&mut self, label: &str, total: u64) {
        self.finish();
        let bar = indicatif::ProgressBar::new(total);
        bar.set_style(
            indicatif::ProgressStyle::with_template("{prefix:>14} [{bar:40}] {pos}/{len} {elapsed}")
                .expect("static template")
                .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        self.bar = Some(bar);
    }

    fn advance(&mut self, done: u64) {
        if let Some(b) = &self.bar {
            b.set_position(done);
        }
    }

    fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}
