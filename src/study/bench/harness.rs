//! The timing harness: how often a measurement repeats ([`Repeat`]), what is kept of its runs
//! ([`Timing`]: every run, the fastest, the median) and the loop that times it.

use serde::Serialize;
use std::time::Instant;

/// Most runs of one measurement that `min_seconds` can ask for.
pub const MAX_RUNS: u32 = 100;

/// Wall times of the repeated runs of one measurement, in seconds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Timing {
    /// Every run, in order.
    pub runs: Vec<f64>,
    /// The fastest run (the headline figure).
    pub best: f64,
    /// The median run.
    pub median: f64,
}

impl Timing {
    /// From the runs (at least one).
    pub fn from_runs(runs: Vec<f64>) -> Timing {
        let mut s = runs.clone();
        s.sort_by(f64::total_cmp);
        let n = s.len();
        let median = if n == 0 {
            f64::NAN
        } else if n % 2 == 1 {
            s[n / 2]
        } else {
            0.5 * (s[n / 2 - 1] + s[n / 2])
        };
        Timing {
            best: s.first().copied().unwrap_or(f64::NAN),
            median,
            runs,
        }
    }
}

/// How often to repeat a measurement: at least `repeats` runs, and more (up to [`MAX_RUNS`])
/// until the runs add up to `min_seconds`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Repeat {
    /// Fewest runs.
    pub repeats: u32,
    /// Least total time of the runs, in seconds.
    pub min_seconds: f64,
}

impl Repeat {
    /// Exactly `repeats` runs.
    pub fn times(repeats: u32) -> Repeat {
        Repeat {
            repeats,
            min_seconds: 0.0,
        }
    }

    /// Whether to run again after `runs` runs taking `total` seconds.
    pub(super) fn more(&self, runs: u32, total: f64) -> bool {
        runs < self.repeats.max(1) || (total < self.min_seconds && runs < MAX_RUNS)
    }
}

/// Time `f` as often as `rep` asks; returns the timing and the last run's output.
pub(super) fn measure<T, E>(
    rep: Repeat,
    mut f: impl FnMut(u32) -> Result<T, E>,
) -> Result<(Timing, T), E> {
    let mut runs = Vec::new();
    let mut last = None;
    while rep.more(runs.len() as u32, runs.iter().sum()) {
        let t = Instant::now();
        let out = f(runs.len() as u32)?;
        runs.push(t.elapsed().as_secs_f64());
        last = Some(std::hint::black_box(out));
    }
    Ok((Timing::from_runs(runs), last.expect("at least one run")))
}
