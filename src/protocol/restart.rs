//! Restarts of stalled evolutions (`restart_every` in config.toml, `gpuevo
//! evolve --restart-stalled G`; `RunConfig::restart`).
//! On the high preset about one evolution in six settles, within its first
//! hundred generations, in a patrol-and-flag optimum: it passes within 6 m
//! in nearly every run (B1) and flags the pass with o4 (the I/H term), but
//! never stays (docs/GA_STUDY.md, "Stalls"). After every `every`
//! generations up to half of the run, each evolution's best individual
//! (the pygmo variant's best ever; the paper-text variant's last
//! generation's best) runs on `runs` fresh training runs of its own; when
//! it ends within 6 m in less than `below` of them, the evolution starts
//! again from a fresh random population (its recorded generations stay:
//! post-evaluation still sees every generation's best). The decision reads
//! only the evolution's own genome and runs, so evolutions stay
//! independent, and a resumed run restarts exactly where an uninterrupted
//! one does. (A generation's own rows cannot tell: its best is the luckiest
//! of 30 on 6 runs, and reads 2 of 6 runs ended when it never stays.)

use serde::{Deserialize, Serialize};

/// The restart rule.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Restart {
    /// Check after every this many generations, up to half of the run.
    pub every: u32,
    /// Fresh training runs of the best individual at a check.
    pub runs: u32,
    /// Restart when the best ends within 6 m in less than this share of them.
    pub below: f64,
}

/// `--restart-stalled G` without the other restart flags.
pub const DEFAULT_RUNS: u32 = 60;
pub const DEFAULT_BELOW: f64 = 0.2;

impl Restart {
    pub fn validate(&self, generations: usize) -> Result<(), String> {
        if self.runs == 0 {
            return Err("--restart-runs must be at least 1".into());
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

    /// Whether a best individual that ended within 6 m in `ended` of the
    /// check's runs stalled.
    pub fn stalled(&self, ended: usize) -> bool {
        (ended as f64) < self.below * self.runs as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn checks_up_to_half_of_the_run() {
        let r = Restart {
            every: 100,
            runs: 60,
            below: 0.2,
        };
        assert!(r.validate(400).is_ok());
        assert!(r.checks_after(99, 400) && r.checks_after(199, 400));
        assert!(!r.checks_after(299, 400) && !r.checks_after(100, 400));
        assert!(r.stalled(11) && !r.stalled(12));
        assert!(r.validate(150).is_err(), "no check before the middle");
        assert!(Restart { runs: 0, ..r }.validate(400).is_err());
        assert!(Restart { below: 1.5, ..r }.validate(400).is_err());
    }
}
