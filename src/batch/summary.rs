//! The end of a batch run: units rendered, skipped and failed, frames and frames/s for this
//! task, and each failure with its error.

use std::fmt;

/// What happened to one unit.
#[derive(Clone, Debug)]
pub enum Outcome {
    Rendered {
        frames: usize,
        seconds: f64,
    },
    /// Its `done.json` matched.
    Skipped,
    Failed(String),
}

/// The run's outcomes, by unit label.
#[derive(Clone, Debug, Default)]
pub struct Summary {
    pub outcomes: Vec<(usize, String, Outcome)>,
    /// Wall-clock seconds of the whole run.
    pub seconds: f64,
}

impl Summary {
    pub fn failures(&self) -> usize {
        self.outcomes
            .iter()
            .filter(|(_, _, o)| matches!(o, Outcome::Failed(_)))
            .count()
    }

    fn rendered(&self) -> (usize, usize, f64) {
        let mut units = 0;
        let mut frames = 0;
        let mut seconds = 0.0;
        for (_, _, outcome) in &self.outcomes {
            if let Outcome::Rendered {
                frames: f,
                seconds: s,
            } = outcome
            {
                units += 1;
                frames += f;
                seconds += s;
            }
        }
        (units, frames, seconds)
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let (rendered, frames, seconds) = self.rendered();
        let skipped = self
            .outcomes
            .iter()
            .filter(|(_, _, o)| matches!(o, Outcome::Skipped))
            .count();
        writeln!(
            f,
            "batch: {} job(s): {rendered} rendered, {skipped} skipped (done), {} failed",
            self.outcomes.len(),
            self.failures()
        )?;
        let per_second = if seconds > 0.0 {
            frames as f64 / seconds
        } else {
            0.0
        };
        write!(
            f,
            "batch: {frames} frames in {seconds:.2} s of rendering ({per_second:.1} frames/s for this task), {:.2} s in all",
            self.seconds
        )?;
        for (index, label, outcome) in &self.outcomes {
            if let Outcome::Failed(error) = outcome {
                write!(f, "\nfailed: {index} {label}: {error}")?;
            }
        }
        Ok(())
    }
}
