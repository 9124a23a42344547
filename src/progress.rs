//! What a long command shows while it works (README, "Progress"): one `indicatif` bar on
//! stderr when stderr is a terminal, and nothing at all otherwise, so that a pipe, a log file
//! or CI keeps only the command's own summary line and `--quiet` keeps nothing. `render`,
//! `demo` and `batch` count frames, `bench` its cells, `rig` its stages; every one goes
//! through [`Progress`].
//!
//! The bar is redrawn at most 20 times a second (indicatif's default), so drawing it costs a
//! frame loop nothing measurable, and it is cleared when the work ends, finished or not, so
//! the summary or the error that follows starts on a clean line.

use std::borrow::Cow;
use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressFinish, ProgressStyle};

/// Whether a command draws progress: stderr is a terminal and `--quiet` was not given.
pub fn drawn(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// The bar on stderr, or nowhere.
fn target(drawn: bool) -> ProgressDrawTarget {
    if drawn {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    }
}

/// `===>   12/240 frames  41.3/s  5s left`: the rate with one decimal (a width on `per_sec`
/// is its precision).
fn counting_template(unit: &str) -> String {
    format!("{{wide_bar}} {{pos}}/{{len}} {unit}  {{per_sec:1}}  {{eta}} left  {{msg}}")
}

/// `⠋ rig [2/5] 3s  search`.
fn stages_template(name: &str) -> String {
    format!("{{spinner}} {name} [{{pos}}/{{len}}] {{elapsed}}  {{msg}}")
}

/// A bar (or a hidden stand-in when it is not drawn) over a known number of steps.
pub struct Progress {
    bar: ProgressBar,
    drawn: bool,
}

impl Progress {
    /// `total` steps of `unit` ("frames", "cells"): the bar, done/total, the rate and the time
    /// left.
    pub fn counting(total: u64, unit: &'static str, drawn: bool) -> Progress {
        Progress::with(total, &counting_template(unit), target(drawn), drawn)
    }

    /// `total` named stages of `name` (`rig`): a spinner, the stage reached, the time so far.
    /// The spinner turns on its own, since one stage can take seconds.
    pub fn stages(total: u64, name: &'static str, drawn: bool) -> Progress {
        let progress = Progress::with(total, &stages_template(name), target(drawn), drawn);
        if drawn {
            progress.bar.enable_steady_tick(Duration::from_millis(100));
        }
        progress
    }

    fn with(total: u64, template: &str, target: ProgressDrawTarget, drawn: bool) -> Progress {
        // The template is ours and fixed; a bad one is a bug that falls back to the default
        // look rather than stopping a render.
        let style = ProgressStyle::with_template(template)
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> ");
        let bar = ProgressBar::with_draw_target(Some(total), target)
            .with_style(style)
            .with_finish(ProgressFinish::AndClear);
        Progress { bar, drawn }
    }

    /// One more step done.
    pub fn step(&self) {
        self.bar.inc(1);
    }

    /// `done` steps done in all.
    pub fn set_done(&self, done: u64) {
        self.bar.set_position(done);
    }

    /// What the bar says after its counts (the stage under way, the cell just measured).
    pub fn say(&self, message: impl Into<Cow<'static, str>>) {
        self.bar.set_message(message);
    }

    /// A line of the command's own output on stderr, printed whether or not the bar is drawn;
    /// on a terminal it goes above the bar, which is redrawn below it.
    pub fn line(&self, text: &str) {
        if self.drawn {
            self.bar.suspend(|| eprintln!("{text}"));
        } else {
            eprintln!("{text}");
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        // Cleared on every path out (done, error, interrupt): the next line starts clean.
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use std::io;
    use std::sync::{Arc, Mutex};

    use indicatif::TermLike;

    use super::*;

    /// A terminal 80 columns wide that keeps what is written to it.
    #[derive(Debug, Clone, Default)]
    struct Screen(Arc<Mutex<String>>);

    impl Screen {
        fn text(&self) -> String {
            self.0.lock().map(|s| s.clone()).unwrap_or_default()
        }
        fn push(&self, text: &str) -> io::Result<()> {
            if let Ok(mut s) = self.0.lock() {
                s.push_str(text);
            }
            Ok(())
        }
    }

    impl TermLike for Screen {
        fn width(&self) -> u16 {
            80
        }
        fn move_cursor_up(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn move_cursor_down(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn move_cursor_right(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn move_cursor_left(&self, _: usize) -> io::Result<()> {
            Ok(())
        }
        fn write_line(&self, s: &str) -> io::Result<()> {
            self.push(s)?;
            self.push("\n")
        }
        fn write_str(&self, s: &str) -> io::Result<()> {
            self.push(s)
        }
        fn clear_line(&self) -> io::Result<()> {
            self.push("\r")
        }
        fn flush(&self) -> io::Result<()> {
            Ok(())
        }
    }

    fn on(screen: &Screen, total: u64, template: &str) -> Progress {
        let target = ProgressDrawTarget::term_like(Box::new(screen.clone()));
        Progress::with(total, template, target, true)
    }

    #[test]
    fn a_drawn_count_shows_done_rate_and_time_left() {
        let screen = Screen::default();
        let progress = on(&screen, 240, &counting_template("frames"));
        for _ in 0..12 {
            progress.step();
        }
        progress.bar.force_draw();
        let text = screen.text();
        assert!(text.contains(" 12/240 frames  "), "{text:?}");
        assert!(text.contains("/s  "), "no rate in {text:?}");
        assert!(text.contains(" left"), "no time left in {text:?}");
        // At most one decimal on the rate, not indicatif's default four (the rate is wall
        // clock: twelve steps in microseconds read in the hundred thousands per second, which
        // indicatif writes with separators and no decimal at all).
        let last = text
            .rsplit('\r')
            .find(|l| !l.is_empty())
            .unwrap_or_default();
        let rate = last.split("/s").next().unwrap_or_default();
        let rate = rate.rsplit(' ').next().unwrap_or_default();
        let decimals = rate.split('.').nth(1).map(str::len);
        assert!(matches!(decimals, None | Some(1)), "{last:?}");
    }

    #[test]
    fn a_drawn_bar_is_cleared_when_dropped() {
        let screen = Screen::default();
        let progress = on(&screen, 3, &counting_template("cells"));
        progress.set_done(2);
        progress.bar.force_draw();
        drop(progress);
        let text = screen.text();
        assert!(text.contains("2/3 cells"), "{text:?}");
        assert!(text.ends_with('\r'), "the bar stays on screen: {text:?}");
    }

    #[test]
    fn stages_name_the_stage_under_way() {
        let screen = Screen::default();
        let progress = on(&screen, 5, &stages_template("rig"));
        progress.step();
        progress.say("sphere graph");
        progress.bar.force_draw();
        let text = screen.text();
        assert!(text.contains("rig [1/5]"), "{text:?}");
        assert!(text.contains("sphere graph"), "{text:?}");
    }

    #[test]
    fn an_undrawn_bar_draws_nothing() {
        let progress = Progress::counting(10, "frames", false);
        assert!(progress.bar.is_hidden());
        progress.step();
        progress.say("anything");
    }
}
