//! The silkworm moth strategy (Russell et al. 2003, as paper section 2.5 and
//! Fig. 5 use it): two chemical sensors at +-30 degrees from the heading,
//! 0.75 m from the centre, and four parameters: surge time t_m in [0, 10] s,
//! speed v in [0, 1] m/s, detection threshold C_m in [0, 100] (on readings
//! that already have C_thr applied) and turn rate in [0, 72] deg/s. As in the
//! paper, the moth is given its own speed and turn rate (not the CTRNN
//! robot's 0.4 m/s and 0.5 rad/s limits).
//!
//! State machine ("on detection surge, then zigzag turning first toward the
//! stimulated side, then loop; a new detection restarts"):
//!
//! | state | motion | next |
//! |---|---|---|
//! | `Loop(dir)` (initial, dir = left) | v, turning toward dir at the turn rate | detection -> `Surge` |
//! | `Surge` | v straight ahead for t_m | then `Zigzag(0)` |
//! | `Zigzag(0)` | turn 90 deg toward the stimulated side | then `Zigzag(1)` |
//! | `Zigzag(1)` | turn 180 deg to the other side | then `Zigzag(2)` |
//! | `Zigzag(2)` | turn 180 deg back toward the stimulated side | then `Loop(stimulated side)` |
//!
//! A detection is either antenna reading >= C_m; the stimulated side is the
//! antenna with the higher reading (left on a tie). Any detection, in any
//! state, restarts the surge. With a turn rate of 0 the zigzags are skipped
//! (the moth then only surges and goes straight).

use serde::{Deserialize, Serialize};

use super::{Act, Controller, Obs};

/// The four parameters, with the paper's bounds.
#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
pub struct MothParams {
    /// Surge duration t_m (s), [0, 10].
    pub t_m: f32,
    /// Speed (m/s), [0, 1].
    pub v: f32,
    /// Detection threshold C_m, [0, 100].
    pub c_m: f32,
    /// Turn rate (deg/s), [0, 72].
    pub turn_deg_s: f32,
}

pub const BOUNDS: [(f32, f32); 4] = [(0.0, 10.0), (0.0, 1.0), (0.0, 100.0), (0.0, 72.0)];

impl MothParams {
    pub fn from_genes(g: &[f32]) -> MothParams {
        MothParams {
            t_m: g[0],
            v: g[1],
            c_m: g[2],
            turn_deg_s: g[3],
        }
    }
    pub fn genes(&self) -> Vec<f32> {
        vec![self.t_m, self.v, self.c_m, self.turn_deg_s]
    }
    pub fn validate(&self) -> std::result::Result<(), String> {
        for ((name, v), (lo, hi)) in ["t_m", "v", "c_m", "turn_deg_s"]
            .iter()
            .zip(self.genes())
            .zip(BOUNDS)
        {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return Err(format!(
                    "moth parameter {name} = {v} is outside [{lo}, {hi}]"
                ));
            }
        }
        Ok(())
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MothState {
    Loop {
        left: bool,
    },
    Surge {
        left: bool,
        remaining: f32,
    },
    Zigzag {
        stage: u8,
        left: bool,
        remaining: f32,
    },
}

pub struct Moth {
    pub p: MothParams,
    pub state: MothState,
}

impl Moth {
    pub fn new(p: MothParams) -> Self {
        Moth {
            p,
            state: MothState::Loop { left: true },
        }
    }

    fn omega(&self) -> f32 {
        self.p.turn_deg_s.to_radians()
    }

    /// Duration of zigzag stage `stage` (90, 180, 180 degrees).
    fn stage_time(&self, stage: u8) -> f32 {
        let angle = if stage == 0 {
            std::f32::consts::FRAC_PI_2
        } else {
            std::f32::consts::PI
        };
        angle / self.omega()
    }
}

impl Controller for Moth {
    fn needs_sides(&self) -> bool {
        true
    }

    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        let detect = o.c_left >= self.p.c_m.max(f32::MIN_POSITIVE)
            || o.c_right >= self.p.c_m.max(f32::MIN_POSITIVE);
        if detect {
            self.state = MothState::Surge {
                left: o.c_left >= o.c_right,
                remaining: self.p.t_m,
            };
        }
        let w = self.omega();
        let turn = |left: bool| if left { w } else { -w };
        // the action of the current state for this step, then its timer
        let (psi_dot, next) = match self.state {
            MothState::Loop { left } => (turn(left), self.state),
            MothState::Surge { left, remaining } => {
                let r = remaining - dt;
                let next = if r > 0.0 {
                    MothState::Surge { left, remaining: r }
                } else if w > 0.0 {
                    MothState::Zigzag {
                        stage: 0,
                        left,
                        remaining: self.stage_time(0),
                    }
                } else {
                    MothState::Loop { left }
                };
                (0.0, next)
            }
            MothState::Zigzag {
                stage,
                left,
                remaining,
            } => {
                let side = if stage == 1 { !left } else { left };
                let r = remaining - dt;
                let next = if r > 0.0 {
                    MothState::Zigzag {
                        stage,
                        left,
                        remaining: r,
                    }
                } else if stage < 2 {
                    MothState::Zigzag {
                        stage: stage + 1,
                        left,
                        remaining: self.stage_time(stage + 1),
                    }
                } else {
                    MothState::Loop { left }
                };
                (turn(side), next)
            }
        };
        self.state = next;
        Act {
            v: self.p.v,
            psi_dot,
            o4: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn obs(l: f32, r: f32) -> Obs {
        Obs {
            c_left: l,
            c_right: r,
            hx: 1.0,
            up: [-1.0, 0.0],
            ..Default::default()
        }
    }

    #[test]
    fn surge_zigzag_loop_sequence() {
        // turn rate 90 deg/s: the 90-degree stage lasts 1 s, the 180-degree stages 2 s
        let p = MothParams {
            t_m: 1.0,
            v: 0.5,
            c_m: 10.0,
            turn_deg_s: 90.0,
        };
        let mut m = Moth::new(p);
        let w = 90f32.to_radians();
        // no odor: loop left
        assert_eq!(
            m.step(&obs(0.0, 0.0), 0.5),
            Act {
                v: 0.5,
                psi_dot: w,
                o4: false
            }
        );
        // right antenna detects: surge straight for t_m = 1 s (2 steps)
        let a = m.step(&obs(5.0, 30.0), 0.5);
        assert_eq!(a.psi_dot, 0.0);
        assert!(matches!(m.state, MothState::Surge { left: false, .. }));
        assert_eq!(m.step(&obs(0.0, 0.0), 0.5).psi_dot, 0.0);
        // zigzag 0: toward the stimulated side (right) for 1 s
        let seq: Vec<f32> = (0..10)
            .map(|_| m.step(&obs(0.0, 0.0), 0.5).psi_dot)
            .collect();
        assert_eq!(seq, vec![-w, -w, w, w, w, w, -w, -w, -w, -w]);
        // then loop toward the stimulated side (right)
        assert!(matches!(m.state, MothState::Loop { left: false }));
        assert_eq!(m.step(&obs(0.0, 0.0), 0.5).psi_dot, -w);
        // a new detection (left) restarts the surge, at any stage
        assert_eq!(m.step(&obs(40.0, 0.0), 0.5).psi_dot, 0.0);
        assert!(matches!(m.state, MothState::Surge { left: true, .. }));
    }

    #[test]
    fn below_threshold_is_no_detection_and_bounds_checked() {
        let p = MothParams {
            t_m: 2.0,
            v: 0.3,
            c_m: 50.0,
            turn_deg_s: 30.0,
        };
        let mut m = Moth::new(p);
        m.step(&obs(49.0, 49.0), 0.5);
        assert!(matches!(m.state, MothState::Loop { left: true }));
        assert!(MothParams { v: 1.5, ..p }
            .validate()
            .unwrap_err()
            .contains("v = 1.5"));
        assert!(MothParams {
            turn_deg_s: f32::NAN,
            ..p
        }
        .validate()
        .is_err());
    }
}
