//! The silkworm moth strategy (Russell et al. 2003, as paper section 2.5 and
//! Fig. 5 use it): two chemical sensors at +-30 degrees from the heading,
//! 0.75 m from the centre, a wind-direction sensor (the paper: moth strategies
//! "use two chemical sensors and a wind sensor"; Fig. 5 takes "the wind
//! angle"), and four parameters: surge time t_m in [0, 10] s, speed v in
//! [0, 1] m/s, detection threshold C_m in [0, 100] (on readings that already
//! have C_thr applied) and turn rate in [0, 72] deg/s. As in the paper, the
//! moth is given its own speed and turn rate (not the CTRNN robot's 0.4 m/s
//! and 0.5 rad/s limits).
//!
//! State machine ("on detection surge upwind, then zigzag across the wind
//! turning first toward the stimulated side, then loop; a new detection
//! restarts"). Angles are relative to the wind the sensor reads *now*
//! (upwind = atan2(-u_y, -u_x)), so the pattern follows a veering wind:
//!
//! | state | motion | next |
//! |---|---|---|
//! | `Loop(dir)` (initial, dir = left) | v, turning toward dir at the turn rate (circles) | detection -> `Surge` |
//! | `Surge` | turn on the spot to face upwind, then v straight upwind (re-aimed every step) for t_m | then `Zigzag(0)` |
//! | `Zigzag(0)` | v, turning toward the stimulated side until heading 90 deg from upwind on that side | then `Zigzag(1)` |
//! | `Zigzag(1)` | v, turning the other way until 90 deg from upwind on the other side | then `Zigzag(2)` |
//! | `Zigzag(2)` | v, turning back until 90 deg from upwind on the stimulated side | then `Loop(stimulated side)` |
//!
//! A detection is either antenna reading >= C_m (a reading of 0 never
//! detects); the stimulated side is the antenna with the higher reading
//! (left on a tie). Any detection, in any state, restarts the surge with a
//! full t_m. The surge's alignment with the wind is a turn of up to 180 deg
//! in one step (`psi_dot * dt` = the signed angle to upwind). The moth
//! turns before it moves within a step (`Controller::turns_first`; the
//! runner rotates exactly, then moves), so the alignment happens on the spot
//! and the step of a detection already moves upwind. A zigzag stage ends on the
//! step that reaches its heading (the last turn is cut to land on it), or
//! when a veer of the wind put the target just behind (within
//! `ZIGZAG_SLACK_RAD`). With a turn rate of 0 the zigzags are skipped and
//! the moth goes straight on after the surge.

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
        self.gene_array().to_vec()
    }
    /// [`MothParams::genes`] without the allocation.
    pub fn gene_array(&self) -> [f32; 4] {
        [self.t_m, self.v, self.c_m, self.turn_deg_s]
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

/// A zigzag stage also ends when its target heading lies less than this
/// behind the moth (rad): the wind veered past it.
pub const ZIGZAG_SLACK_RAD: f32 = 0.35;

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MothState {
    Loop { left: bool },
    Surge { left: bool, remaining: f32 },
    Zigzag { stage: u8, left: bool },
}

pub struct Moth {
    pub p: MothParams,
    pub state: MothState,
}

/// `a` wrapped to [0, 2 pi).
fn wrap_pos(a: f32) -> f32 {
    let r = a.rem_euclid(std::f32::consts::TAU);
    if r >= std::f32::consts::TAU {
        0.0
    } else {
        r
    }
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

    /// Zigzag stage `stage` turns left (toward the stimulated side `left`
    /// in stages 0 and 2, away from it in stage 1).
    fn stage_turns_left(stage: u8, left: bool) -> bool {
        if stage == 1 {
            !left
        } else {
            left
        }
    }

    /// Rotation (rad, >= 0) still needed in the stage's direction to head 90
    /// degrees from upwind on the side it turns to; `a` is the signed angle
    /// from the heading to upwind (positive: upwind on the left).
    fn stage_remaining(turn_left: bool, a: f32) -> f32 {
        let quarter = std::f32::consts::FRAC_PI_2;
        // heading 90 deg left of upwind <=> upwind 90 deg to the right (a = -90 deg);
        // turning left decreases a, turning right increases it
        if turn_left {
            wrap_pos(a + quarter)
        } else {
            wrap_pos(quarter - a)
        }
    }
}

impl Controller for Moth {
    fn needs_sides(&self) -> bool {
        true
    }

    fn turns_first(&self) -> bool {
        true
    }

    fn fresh_moth(&self) -> Option<[f32; 4]> {
        (self.state == MothState::Loop { left: true }).then(|| self.p.gene_array())
    }

    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        let thr = self.p.c_m.max(f32::MIN_POSITIVE);
        if o.c_left >= thr || o.c_right >= thr {
            self.state = MothState::Surge {
                left: o.c_left >= o.c_right,
                remaining: self.p.t_m,
            };
        }
        let w = self.omega();
        // (the angle to upwind only where it is used; the shared
        // approximation, as the moth's SIMD lanes compute it)
        let a = || o.upwind_angle_approx();
        let (psi_dot, next) = match self.state {
            MothState::Loop { left } => (if left { w } else { -w }, self.state),
            MothState::Surge { left, remaining } => {
                let r = remaining - dt;
                let next = if r > 0.0 {
                    MothState::Surge { left, remaining: r }
                } else if w > 0.0 {
                    MothState::Zigzag { stage: 0, left }
                } else {
                    MothState::Loop { left }
                };
                // face upwind: turn by the whole angle to upwind this step
                (a() / dt, next)
            }
            MothState::Zigzag { stage, left } => {
                let tl = Self::stage_turns_left(stage, left);
                let rem = Self::stage_remaining(tl, a());
                let step = w * dt;
                // (a small tolerance, so rounding never leaves a sliver of a turn)
                let lands = rem <= step * (1.0 + 1e-3) + 1e-6;
                let reached = lands || rem >= std::f32::consts::TAU - ZIGZAG_SLACK_RAD.max(step);
                let turn = if lands {
                    rem
                } else if reached {
                    0.0
                } else {
                    step
                };
                let next = if !reached {
                    self.state
                } else if stage < 2 {
                    MothState::Zigzag {
                        stage: stage + 1,
                        left,
                    }
                } else {
                    MothState::Loop { left }
                };
                (if tl { turn / dt } else { -turn / dt }, next)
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
    use std::f32::consts::{FRAC_PI_2, PI};

    fn wrap(a: f32) -> f32 {
        let r = wrap_pos(a + PI) - PI;
        if r < -PI {
            r + std::f32::consts::TAU
        } else {
            r
        }
    }

    /// Observation at heading `psi` with upwind direction `up` (angle, rad).
    fn obs_at(psi: f32, up: f32, l: f32, r: f32) -> Obs {
        Obs {
            c_left: l,
            c_right: r,
            hx: psi.cos(),
            hy: psi.sin(),
            up: [up.cos(), up.sin()],
            ..Default::default()
        }
    }

    fn params(t_m: f32, turn_deg_s: f32) -> MothParams {
        MothParams {
            t_m,
            v: 0.5,
            c_m: 10.0,
            turn_deg_s,
        }
    }

    /// A scripted world: heading and position integrated as `run_one` does
    /// for the moth (turn, then move).
    struct Pose {
        x: f32,
        y: f32,
        psi: f32,
    }

    impl Pose {
        fn apply(&mut self, a: Act, dt: f32) -> (f32, f32) {
            self.psi += a.psi_dot * dt;
            let d = (a.v * self.psi.cos() * dt, a.v * self.psi.sin() * dt);
            self.x += d.0;
            self.y += d.1;
            d
        }
    }

    /// The surge heads upwind whatever the heading at detection, the state
    /// detection interrupts and the wind direction.
    #[test]
    fn surge_heads_upwind_whatever_the_heading() {
        let dt = 0.5;
        for up in [PI, FRAC_PI_2, -0.9, 2.5] {
            for k in 0..36 {
                let psi0 = -PI + k as f32 * 10f32.to_radians();
                for warm_up in [0usize, 3, 9] {
                    let mut m = Moth::new(params(2.0, 30.0));
                    let mut pose = Pose {
                        x: 0.0,
                        y: 0.0,
                        psi: psi0,
                    };
                    // some steps of looping / zigzagging before the detection
                    for _ in 0..warm_up {
                        let a = m.step(&obs_at(pose.psi, up, 0.0, 0.0), dt);
                        pose.apply(a, dt);
                    }
                    if warm_up == 9 {
                        // a detection 2 steps into a zigzag
                        let a = m.step(&obs_at(pose.psi, up, 0.0, 50.0), dt);
                        pose.apply(a, dt);
                        for _ in 0..6 {
                            let a = m.step(&obs_at(pose.psi, up, 0.0, 0.0), dt);
                            pose.apply(a, dt);
                        }
                        assert!(matches!(m.state, MothState::Zigzag { .. }), "{:?}", m.state);
                    }
                    // detection (left antenna): this step already moves upwind
                    let (x0, y0) = (pose.x, pose.y);
                    let a = m.step(&obs_at(pose.psi, up, 30.0, 0.0), dt);
                    assert!(matches!(m.state, MothState::Surge { left: true, .. }));
                    pose.apply(a, dt);
                    assert!(
                        wrap(pose.psi - up).abs() < 1e-4,
                        "heading {} after detection at heading {psi0}, upwind {up}",
                        pose.psi
                    );
                    // the rest of the surge (t_m = 2 s: 4 steps in all) goes straight upwind
                    for _ in 0..3 {
                        let a = m.step(&obs_at(pose.psi, up, 0.0, 0.0), dt);
                        assert!(a.psi_dot.abs() < 1e-3, "{a:?}");
                        pose.apply(a, dt);
                    }
                    let (dx, dy) = (pose.x - x0, pose.y - y0);
                    let along = dx * up.cos() + dy * up.sin();
                    assert!(
                        (along - 4.0 * 0.5 * dt).abs() < 1e-3,
                        "moved {along} m upwind"
                    );
                    assert!(matches!(m.state, MothState::Zigzag { stage: 0, .. }));
                }
            }
        }
    }

    #[test]
    fn surge_zigzag_loop_sequence_relative_to_the_wind() {
        // turn rate 90 deg/s at dt 0.5: 45 deg a step
        let dt = 0.5;
        let w = 90f32.to_radians();
        let mut m = Moth::new(params(1.0, 90.0));
        // no odor: loop left
        assert_eq!(
            m.step(&obs_at(0.3, PI, 0.0, 0.0), dt),
            Act {
                v: 0.5,
                psi_dot: w,
                o4: false
            }
        );
        // wind toward +y (upwind = -y); right antenna detects while heading +x
        let up = -FRAC_PI_2;
        let mut pose = Pose {
            x: 0.0,
            y: 0.0,
            psi: 0.0,
        };
        let a = m.step(&obs_at(pose.psi, up, 5.0, 30.0), dt);
        assert!(matches!(m.state, MothState::Surge { left: false, .. }));
        pose.apply(a, dt);
        let a = m.step(&obs_at(pose.psi, up, 0.0, 0.0), dt);
        pose.apply(a, dt);
        // zigzag 0: right until 90 deg right of upwind (heading -x), then
        // left until 90 deg left of upwind (+x), then right again to -x
        let mut seq = Vec::new();
        let mut headings = Vec::new();
        for _ in 0..10 {
            let a = m.step(&obs_at(pose.psi, up, 0.0, 0.0), dt);
            seq.push((a.psi_dot / w * 1000.0).round() / 1000.0);
            pose.apply(a, dt);
            headings.push(pose.psi);
        }
        assert_eq!(
            seq,
            vec![-1.0, -1.0, 1.0, 1.0, 1.0, 1.0, -1.0, -1.0, -1.0, -1.0]
        );
        assert!(wrap(headings[1] - PI).abs() < 1e-4);
        assert!(wrap(headings[5]).abs() < 1e-4);
        assert!(wrap(headings[9] - PI).abs() < 1e-4);
        // then loop toward the stimulated side (right)
        assert!(matches!(m.state, MothState::Loop { left: false }));
        assert_eq!(m.step(&obs_at(pose.psi, up, 0.0, 0.0), dt).psi_dot, -w);
        // a new detection (left) restarts the surge, at any stage
        m.step(&obs_at(pose.psi, up, 40.0, 0.0), dt);
        assert!(matches!(m.state, MothState::Surge { left: true, .. }));
    }

    /// The zigzag's turning points follow the wind the sensor reads now.
    #[test]
    fn zigzag_follows_a_veering_wind() {
        let dt = 0.5;
        let mut m = Moth::new(params(0.5, 20.0));
        let mut pose = Pose {
            x: 0.0,
            y: 0.0,
            psi: 1.0,
        };
        let a = m.step(&obs_at(pose.psi, PI, 20.0, 10.0), dt);
        pose.apply(a, dt);
        assert!(matches!(
            m.state,
            MothState::Zigzag {
                stage: 0,
                left: true
            }
        ));
        // the wind veers by 30 degrees: stage 0 ends 90 deg left of the new upwind
        let up = PI - 30f32.to_radians();
        for _ in 0..100 {
            let a = m.step(&obs_at(pose.psi, up, 0.0, 0.0), dt);
            pose.apply(a, dt);
            if matches!(m.state, MothState::Zigzag { stage: 1, .. }) {
                break;
            }
        }
        assert!(matches!(m.state, MothState::Zigzag { stage: 1, .. }));
        assert!(
            wrap(pose.psi - (up + FRAC_PI_2)).abs() < 1e-3,
            "stage 0 ended at {} (want {})",
            pose.psi,
            up + FRAC_PI_2
        );
    }

    #[test]
    fn no_turn_rate_means_surge_then_straight() {
        let mut m = Moth::new(params(0.5, 0.0));
        let a = m.step(&obs_at(0.0, PI, 20.0, 0.0), 0.5);
        assert!(((a.psi_dot * 0.5).abs() - PI).abs() < 1e-5);
        assert!(matches!(m.state, MothState::Loop { left: true }));
        assert_eq!(m.step(&obs_at(PI, PI, 0.0, 0.0), 0.5).psi_dot, 0.0);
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
        m.step(&obs_at(0.0, PI, 49.0, 49.0), 0.5);
        assert!(matches!(m.state, MothState::Loop { left: true }));
        // C_m = 0 still needs a non-zero reading
        let mut m0 = Moth::new(MothParams { c_m: 0.0, ..p });
        m0.step(&obs_at(0.0, PI, 0.0, 0.0), 0.5);
        assert!(matches!(m0.state, MothState::Loop { left: true }));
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
