//! Whether a large crowd fill runs on one thread or on all of the crowd's, chosen by timing the
//! fills themselves (docs/profiling.md, "FK for crowds").
//!
//! On a machine of its own, two threads halve the fill. On this 2-core machine shared with
//! other work, a spawned thread often waits for a core, and the scope must still join it, so
//! under load two threads measured slower than one. The output is the same bit for bit either
//! way (`Crowd::fill_on`), so the choice can follow the measurements: try each, keep the one
//! whose recent fills took less per matrix, and every `EXPLORE_EVERY`th fill try the other
//! again, since the load changes.

/// One fill in this many tries the option not currently preferred.
pub const EXPLORE_EVERY: usize = 8;

/// The weight of the newest fill in an option's running average.
const NEWEST_WEIGHT: f64 = 0.25;

/// The two ways to run a large fill.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Split {
    OneThread,
    AllThreads,
}

impl Split {
    fn index(self) -> usize {
        match self {
            Split::OneThread => 0,
            Split::AllThreads => 1,
        }
    }

    fn other(self) -> Split {
        match self {
            Split::OneThread => Split::AllThreads,
            Split::AllThreads => Split::OneThread,
        }
    }
}

/// The running averages of seconds per matrix of each way, and how many fills were chosen.
#[derive(Clone, Debug, Default)]
pub struct ThreadChoice {
    recent: [Option<f64>; 2],
    fills: usize,
}

impl ThreadChoice {
    /// The way to run the next large fill: each once first, then the faster one, and every
    /// `EXPLORE_EVERY`th fill the other.
    pub fn choose(&mut self) -> Split {
        self.fills += 1;
        let best = match self.recent {
            [None, _] => return Split::OneThread,
            [_, None] => return Split::AllThreads,
            [Some(one), Some(all)] if all < one => Split::AllThreads,
            _ => Split::OneThread,
        };
        if self.fills.is_multiple_of(EXPLORE_EVERY) {
            best.other()
        } else {
            best
        }
    }

    /// Records that a fill run `split`'s way took `seconds_per_matrix`.
    pub fn record(&mut self, split: Split, seconds_per_matrix: f64) {
        let slot = &mut self.recent[split.index()];
        *slot = Some(match *slot {
            None => seconds_per_matrix,
            Some(old) => old + NEWEST_WEIGHT * (seconds_per_matrix - old),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_way_is_tried_once_then_the_faster_kept() {
        let mut choice = ThreadChoice::default();
        assert_eq!(choice.choose(), Split::OneThread);
        choice.record(Split::OneThread, 10e-9);
        assert_eq!(choice.choose(), Split::AllThreads);
        choice.record(Split::AllThreads, 5e-9);
        // Fills 3 to 7 keep the faster way; the 8th tries the other.
        let picks: Vec<Split> = (3..=EXPLORE_EVERY).map(|_| choice.choose()).collect();
        assert!(
            picks[..picks.len() - 1]
                .iter()
                .all(|&s| s == Split::AllThreads)
        );
        assert_eq!(picks.last(), Some(&Split::OneThread));
    }

    #[test]
    fn a_way_that_slows_down_loses_its_place() {
        let mut choice = ThreadChoice::default();
        choice.record(Split::OneThread, 10e-9);
        choice.record(Split::AllThreads, 5e-9);
        // 20 ns a matrix, three times: 5 -> 8.75 -> 11.56 -> 13.67 (averages with weight 1/4),
        // past one thread's 10 from the second.
        for _ in 0..3 {
            choice.record(Split::AllThreads, 20e-9);
        }
        choice.fills = 1;
        assert_eq!(choice.choose(), Split::OneThread);
    }
}
