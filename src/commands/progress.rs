//! Progress display for long work: an indicatif bar with ETA on a terminal, plain lines otherwise (CI, logs),
//! since indicatif hides its bar when stderr is not a terminal.

use crate::study::ProgressState;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// A progress reporter over a fraction 0…1 (or a count), labelled by stage.
pub struct Progress {
    bar: Option<ProgressBar>,
    start: Instant,
    last_line: Instant,
    label: String,
    /// The first position reported and when: a run resumed from a checkpoint starts part done, and its ETA
    /// comes from the progress made since.
    first: Option<(Instant, f64)>,
}

impl Progress {
    /// A bar of `total` units (use 1000 for fractions).
    pub fn new(label: &str, total: u64) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = ProgressBar::new(total);
            b.set_style(
                ProgressStyle::with_template(
                    "{msg:32} [{bar:40}] {percent:>3}% {elapsed_precise} ETA {eta_precise}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b.set_message(label.to_string());
            b.enable_steady_tick(Duration::from_millis(500));
            b
        });
        Progress {
            bar,
            start: Instant::now(),
            last_line: Instant::now() - Duration::from_secs(3600),
            label: label.to_string(),
            first: None,
        }
    }

    /// Set the position (`pos` of `total`) and the stage message.
    pub fn set(&mut self, msg: &str, pos: u64, total: u64) {
        let frac = pos as f64 / total.max(1) as f64;
        let first = *self.first.get_or_insert((Instant::now(), frac));
        if let Some(b) = &self.bar {
            b.set_length(total);
            b.set_position(pos);
            if first.1 == frac && frac > 0.0 {
                // A resumed run's first position is not progress made at this rate.
                b.reset_eta();
            }
            if b.message() != msg {
                b.set_message(msg.to_string());
            }
        } else if self.last_line.elapsed() > Duration::from_secs(10) || pos == total {
            // Plain line at most every 10 s.
            self.last_line = Instant::now();
            let el = self.start.elapsed().as_secs_f64();
            let eta = eta_s(first.0.elapsed().as_secs_f64(), first.1, frac)
                .map_or("–".to_string(), |s| format!("{s:.0} s"));
            eprintln!(
                "[{}] {msg}: {:5.1} %  elapsed {el:.0} s  ETA {eta}",
                self.label,
                100.0 * frac
            );
        }
    }

    /// Set a fraction 0…1 of the current stage.
    pub fn fraction(&mut self, msg: &str, f: f64) {
        self.set(msg, (f.clamp(0.0, 1.0) * 1000.0) as u64, 1000);
    }

    /// Finish and clear the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

/// Seconds left at the rate of this process's progress: `since_s` seconds ago the fraction done was `from`, now
/// it is `now`. `None` before any progress.
fn eta_s(since_s: f64, from: f64, now: f64) -> Option<f64> {
    (now > from).then(|| since_s * (1.0 - now) / (now - from))
}

/// Runs `label` work with a progress bar of `total` evaluations.
pub fn with_progress<T>(
    label: &str,
    total: usize,
    f: impl FnOnce(&(dyn Fn(&ProgressState) + Sync)) -> T,
) -> T {
    let mut first = Progress::new(label, total as u64);
    // Show at once that work started: the first evaluation also prepares the shared bed (minutes).
    first.set(
        "evaluating the anchors (the first also settles the bed)",
        0,
        total as u64,
    );
    let bar = Mutex::new(first);
    let cb = |s: &ProgressState| {
        if let Ok(mut b) = bar.lock() {
            let best = s.best.map_or("–".to_string(), |b| format!("{b:.4}"));
            let stale = if s.stale > 0 {
                format!(", {} recomputed: cached by another engine", s.stale)
            } else {
                String::new()
            };
            let msg = format!("eval {} ({} cached{stale}) best {best}", s.done, s.cached);
            b.set(&msg, s.done.min(total) as u64, total as u64);
        }
    };
    let r = f(&cb);
    if let Ok(b) = bar.lock() {
        b.finish();
    }
    r
}

#[cfg(test)]
mod tests {
    use super::eta_s;

    #[test]
    fn eta_counts_only_the_progress_made_in_this_process() {
        // Fresh run: 25 % in 100 s leaves 300 s.
        assert_eq!(eta_s(100.0, 0.0, 0.25), Some(300.0));
        // Resumed at 60 % from a checkpoint, 70 % after 100 s: 300 s more, not the 43 s that elapsed / done
        // would give.
        let e = eta_s(100.0, 0.6, 0.7).unwrap();
        assert!((e - 300.0).abs() < 1e-9, "{e}");
        assert_eq!(eta_s(100.0, 0.6, 0.6), None);
    }
}
