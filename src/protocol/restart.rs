//! Restarts of stalled evolutions (`[restart]` in config.toml, `gpuevo
//! evolve --restart-stalled G`; absent: none, the paper's protocol). On the
//! high preset about one evolution in five settles in a patrol-and-flag
//! optimum within its first hundred generations: it passes within 6 m in
//! nearly every run (B1) and flags the pass with o4 (the I/H term), but
//! never stays (docs/GA_STUDY.md, "Stalls"). Such an evolution's best
//! individual ends within 6 m in few of its training runs generation after
//! generation; after every `every` generations up to half of the run, an
//! evolution whose best ended within 6 m in less than `below` of its runs
//! on average over the last `window` generations starts again from a
//! fresh random population (its recorded generations stay: post-evaluation
//! still sees every generation's best). The decision reads only the
//! evolution's own rows, so evolutions stay independent, and a resumed run
//! restarts exactly where an uninterrupted one does.

use serde::{Deserialize, Serialize};

/// The restart rule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restart {
    /// Check after every this many generations, up to half of the run.
    pub every: u32,
    /// Generations the share is averaged over (the last ones).
    pub window: u32,
    /// Restart when the best individual's share of training runs that
    /// ended within 6 m, averaged over the window, is below this.
    pub below: f64,
}

/// `--restart-stalled G` without the other restart flags.
pub const DEFAULT_WINDOW: u32 = 50;
pub const DEFAULT_BELOW: f64 = 0.3;

impl Restart {
    pub fn validate(&self, generations: usize) -> Result<(), String> {
        if self.every == 0 || self.window == 0 {
            return Err("--restart-stalled and --restart-window must be at least 1".into());
        }
        if self.window > self.every {
            return Err(format!(
                "the restart window ({}) is longer than the generations between checks ({})",
                self.window, self.every
            ));
        }
        if !(0.0..=1.0).contains(&self.below) {
            return Err(format!(
                "--restart-below must be a share in [0, 1], got {}",
                self.below
            ));
        }
        if self.every as usize * 2 > generations {
            return Err(format!(
                "--restart-stalled {} checks only up to half of the run, and {} generations have no check",
                self.every, generations
            ));
        }
        Ok(())
    }

    /// Whether the rule checks after generation `g` (0-based) of a run of
    /// `generations`.
    pub fn checks_after(&self, g: u32, generations: usize) -> bool {
        (g + 1).is_multiple_of(self.every) && ((g + 1) as usize) * 2 <= generations
    }

    /// Whether an evolution whose best individuals ended within 6 m in
    /// `ended` (one share per generation so far, oldest first) stalled.
    pub fn stalled(&self, ended: &[f64]) -> bool {
        let w = (self.window as usize).min(ended.len());
        if w == 0 {
            return false;
        }
        let tail = &ended[ended.len() - w..];
        tail.iter().sum::<f64>() / (w as f64) < self.below
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_up_to_half_of_the_run_and_reads_the_window() {
        let r = Restart {
            every: 100,
            window: 50,
            below: 0.3,
        };
        assert!(r.validate(400).is_ok());
        assert!(r.checks_after(99, 400) && r.checks_after(199, 400));
        assert!(!r.checks_after(299, 400) && !r.checks_after(100, 400));
        // the last 50 of 100 generations decide
        let mut ended = vec![0.9; 50]; // learning early, stalled late
        ended.extend(vec![0.1; 50]);
        assert!(r.stalled(&ended));
        assert!(!r.stalled(&[vec![0.0; 50], vec![0.5; 50]].concat()));
        assert!(!r.stalled(&[]));
        assert!(r.validate(150).is_err(), "no check before the middle");
        assert!(Restart { window: 200, ..r }.validate(400).is_err());
        assert!(Restart { below: 1.5, ..r }.validate(400).is_err());
    }
}
