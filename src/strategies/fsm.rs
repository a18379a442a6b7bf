//! Finite state machines re-implementing the evolved behaviours.
//!
//! **FSM-low** (paper Fig. 11, isoline following). `Search`: hold a
//! cross-wind heading with upwind at the signed angle `search_deg` (positive:
//! upwind to the left). The paper's robot searches with the wind at about
//! -52 deg (upwind to its right): with the wind toward +x it heads
//! obliquely toward the bottom left and meets the plume from the top, which
//! is what makes the rules below follow the plume's top isoline. Odor (a
//! positive reading) switches to `Plume`: if the reading is above its
//! low-pass filtered value (concentration rising, as the CTRNN's s1 sees it)
//! steer right at `turn_right`, if below steer left at the larger
//! `turn_left`, else go straight; while the heading is more than
//! `downwind_deg` from upwind, turn left at `turn_max` until within
//! `upwind_deg` (the "turn left when heading downwind" rule). After `lost_s`
//! without odor, back to `Search`. O4 = reading >= `source_c`.
//!
//! **FSM-high** (paper Fig. 22, cross-wind search with loops). `Search`:
//! hold a heading `search_deg` from upwind on the search side. A hit (a
//! positive reading after a step without) switches to `Cross`: turn at
//! `turn_max` (the short way) until upwind lies at `cross_deg` on the
//! search side (`-search_deg`: "across wind in the opposite direction";
//! 90: pure cross-wind, the evolved robot's "first steers slightly to its
//! left", which puts the clockwise circles' centre upwind of the hit), then
//! `Circle`: `circles` (two, the paper's) clockwise circles. The circles
//! drift up-wind (paper 4.2: "two loops that move up-wind and end closely
//! downwind of the position of the odor detection"): the turn rate is
//! `circle_rate (1 - drift cos a)`, a the angle between heading and upwind,
//! so the robot turns more slowly while it heads upwind and each loop ends
//! upwind of where it began. Any hit during the crossing turn or the
//! circles restarts the manoeuvre ("If during this time the plume is
//! detected again the circular motion is restarted"): a hit during the
//! circles turns to the crossing heading again, then two new circles, so
//! each hit places the circles anew relative to the wind (with a crossing
//! heading near cross-wind, upwind of the hit: the loops move toward the
//! source, and keep coming back just downwind of it, where hits are
//! likely); a hit during the turn starts the circles at once. When the
//! circles end without a hit, back to `Search`. `search_side` (not a GA gene) picks the side:
//! `right` (the default, the paper's robot: upwind on its right, i.e. with
//! the wind toward +x it heads obliquely cross-wind toward the bottom left;
//! paper 4.2 measures a mean wind angle of -59 deg while searching), `left`,
//! or `alternate` (the side the crossing turned to). O4 = reading >=
//! `source_c`.
//!
//! Both are tuned with the GA on the preset's training scenarios (`gpuevo
//! fsm optimize`, objective: the paper's cost from random starts), never on
//! the test scenario; the defaults below say what they measured.

use serde::{Deserialize, Serialize};

use super::{Act, Controller, Obs};

fn wrap(a: f32) -> f32 {
    let mut a = a % std::f32::consts::TAU;
    if a > std::f32::consts::PI {
        a -= std::f32::consts::TAU;
    } else if a < -std::f32::consts::PI {
        a += std::f32::consts::TAU;
    }
    a
}

/// Turn rate that brings the signed upwind angle `a` to `target` (rad),
/// proportional with gain `k`, saturated at `max`.
fn steer_to(a: f32, target: f32, k: f32, max: f32) -> f32 {
    // psi_dot > 0 turns left, which decreases the angle to upwind measured
    // leftward (da/dt = -psi_dot), so turn at k (a - target)
    (k * wrap(a - target)).clamp(-max, max)
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FsmLowParams {
    pub v: f32,
    pub search_deg: f32,
    pub turn_right: f32,
    pub turn_left: f32,
    pub turn_max: f32,
    pub downwind_deg: f32,
    pub upwind_deg: f32,
    pub lost_s: f32,
    pub source_c: f32,
    /// Low-pass factor of the concentration the reading is compared with
    /// (as the CTRNN's c_f): cf <- alpha cf + (1 - alpha) c.
    pub cf_alpha: f32,
    /// Relative margin: rising if c > cf (1 + margin), falling if c < cf (1 - margin).
    pub margin: f32,
}

impl Default for FsmLowParams {
    /// Tuned with the GA on the low training scenarios (seeds 101-103) of
    /// the field-model preset, for P(d_T <= 6 m) from random starts:
    /// `gpuevo fsm optimize --preset low --runs 30 --post-runs 300` (400
    /// generations, seed 1; post-evaluation P 0.99), rounded.
    /// docs/CALIBRATION.md has what it measures on other scenarios.
    fn default() -> Self {
        FsmLowParams {
            v: 0.399,
            search_deg: -82.7,
            turn_right: 0.174,
            turn_left: 0.5,
            turn_max: 0.5,
            downwind_deg: 90.6,
            upwind_deg: 13.4,
            lost_s: 8.05,
            source_c: 250.0,
            cf_alpha: 0.881,
            margin: 0.43,
        }
    }
}

impl FsmLowParams {
    /// Gene order for the GA: v, search_deg, turn_right, turn_left,
    /// downwind_deg, upwind_deg, lost_s, cf_alpha, margin (turn_max and
    /// source_c stay fixed). Bounds keep the robot's limits (0.4 m/s, 0.5
    /// rad/s) and the paper's search: "across wind", on the side of the
    /// evolved robot (upwind on the right, -51.9 deg): -100 to -30 deg. Left
    /// free (bounds -150..150, or -150..-30), the GA finds that heading
    /// obliquely downwind (upwind at +150 or -143 deg) wins on the training
    /// scenarios: the random toroid brings the robot in upwind of the source,
    /// from where it runs down into the plume. That is not the strategy the
    /// paper's FSM re-implements, nor one its evolved robots found.
    pub const NAMES: [&'static str; 9] = [
        "v",
        "search_deg",
        "turn_right",
        "turn_left",
        "downwind_deg",
        "upwind_deg",
        "lost_s",
        "cf_alpha",
        "margin",
    ];
    pub const BOUNDS: [(f32, f32); 9] = [
        (0.1, 0.4),
        (-100.0, -30.0),
        (0.0, 0.5),
        (0.0, 0.5),
        (60.0, 180.0),
        (0.0, 90.0),
        (0.0, 120.0),
        (0.0, 0.99),
        (0.0, 0.5),
    ];
    pub fn from_genes(g: &[f32]) -> Self {
        FsmLowParams {
            v: g[0],
            search_deg: g[1],
            turn_right: g[2],
            turn_left: g[3],
            downwind_deg: g[4],
            upwind_deg: g[5],
            lost_s: g[6],
            cf_alpha: g[7],
            margin: g[8],
            ..Default::default()
        }
    }
    pub fn genes(&self) -> Vec<f32> {
        vec![
            self.v,
            self.search_deg,
            self.turn_right,
            self.turn_left,
            self.downwind_deg,
            self.upwind_deg,
            self.lost_s,
            self.cf_alpha,
            self.margin,
        ]
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LowState {
    Search,
    Plume { last_seen: f32 },
    Recover { last_seen: f32 },
}

pub struct FsmLow {
    pub p: FsmLowParams,
    pub state: LowState,
    cf: f32,
}

impl FsmLow {
    pub fn new(p: FsmLowParams) -> Self {
        FsmLow {
            p,
            state: LowState::Search,
            cf: 0.0,
        }
    }
}

impl Controller for FsmLow {
    fn step(&mut self, o: &Obs, _dt: f32) -> Act {
        let p = self.p;
        let a = o.upwind_angle();
        let seen = o.c > 0.0;
        let last_seen = match self.state {
            LowState::Search => None,
            LowState::Plume { last_seen } | LowState::Recover { last_seen } => Some(last_seen),
        };
        let last = if seen { Some(o.t) } else { last_seen };
        // transitions
        self.state = match (self.state, last) {
            (_, None) => LowState::Search,
            (_, Some(l)) if o.t - l > p.lost_s => LowState::Search,
            (LowState::Recover { .. }, Some(l)) if a.abs() > p.upwind_deg.to_radians() => {
                LowState::Recover { last_seen: l }
            }
            (_, Some(l)) if a.abs() > p.downwind_deg.to_radians() => {
                LowState::Recover { last_seen: l }
            }
            (_, Some(l)) => LowState::Plume { last_seen: l },
        };
        let psi_dot = match self.state {
            LowState::Search => steer_to(a, p.search_deg.to_radians(), 1.0, p.turn_max),
            LowState::Recover { .. } => p.turn_max,
            LowState::Plume { .. } => {
                if o.c > self.cf * (1.0 + p.margin) {
                    -p.turn_right
                } else if o.c < self.cf * (1.0 - p.margin) {
                    p.turn_left
                } else {
                    0.0
                }
            }
        };
        self.cf = p.cf_alpha * self.cf + (1.0 - p.cf_alpha) * o.c;
        Act {
            v: p.v,
            psi_dot,
            o4: o.c >= p.source_c,
        }
    }
}

/// Where FSM-high searches (see the module docs).
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize, PartialEq, Eq, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum SearchSide {
    /// Upwind on the right (the paper's: toward the bottom left for wind toward +x).
    #[default]
    Right,
    /// Upwind on the left.
    Left,
    /// The side the last crossing turned to.
    Alternate,
}

#[derive(Clone, Copy, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct FsmHighParams {
    pub v: f32,
    pub search_deg: f32,
    /// Heading the crossing turn ends on: upwind at `cross_deg` on the
    /// search side (negative: on the other side); `-search_deg` is "across
    /// wind in the opposite direction", 90 the evolved robot's turn toward
    /// pure cross-wind (paper 4.2: "first steers slightly to its left"),
    /// which puts the clockwise circles' centre upwind of the detection.
    pub cross_deg: f32,
    pub turn_max: f32,
    /// Mean turn rate of the circles (rad/s).
    pub circle_rate: f32,
    /// Full circles after each hit (the paper's: two).
    pub circles: f32,
    /// Up-wind drift of the circles: turn rate circle_rate (1 - drift cos a).
    pub drift: f32,
    pub source_c: f32,
    pub search_side: SearchSide,
}

impl Default for FsmHighParams {
    /// The paper's search side (toward the bottom left) and its two
    /// circles; the rest tuned on the high training scenarios (seeds
    /// 201-203) of the re-calibrated field preset (2 m/s wind), for
    /// P(d_T <= 6 m) from random starts, by coordinate search from the
    /// previous preset's parameters (3000 runs per candidate, the step
    /// halved when no coordinate improved; training P 0.789), rounded;
    /// drift > 0 measured worse (0.28 at 0.05). docs/CALIBRATION.md has
    /// what it measures on other scenarios and the search.
    fn default() -> Self {
        FsmHighParams {
            v: 0.351,
            search_deg: 100.0,
            cross_deg: 47.2,
            turn_max: 0.5,
            circle_rate: 0.131,
            circles: 2.0,
            drift: 0.0,
            source_c: 250.0,
            search_side: SearchSide::Right,
        }
    }
}

impl FsmHighParams {
    /// Gene order for the GA: v, search_deg, cross_deg, circle_rate, drift
    /// (the two circles, turn_max and source_c stay fixed). The search stays
    /// across wind, 30 to 100 deg from upwind (the paper's robot: 59): left
    /// free up to 150 deg the GA heads obliquely downwind, for the random
    /// toroid to bring the robot in upwind of the source (see FSM-low).
    pub const NAMES: [&'static str; 5] = ["v", "search_deg", "cross_deg", "circle_rate", "drift"];
    pub const BOUNDS: [(f32, f32); 5] = [
        (0.1, 0.4),
        (30.0, 100.0),
        (-150.0, 150.0),
        (0.03, 0.5),
        (0.0, 0.9),
    ];
    pub fn from_genes(g: &[f32]) -> Self {
        FsmHighParams {
            v: g[0],
            search_deg: g[1],
            cross_deg: g[2],
            circle_rate: g[3],
            drift: g[4],
            ..Default::default()
        }
    }
    pub fn genes(&self) -> Vec<f32> {
        vec![
            self.v,
            self.search_deg,
            self.cross_deg,
            self.circle_rate,
            self.drift,
        ]
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HighState {
    /// Cross-wind search with upwind on the left (`left`) or right.
    Search { left: bool },
    /// After a hit while searching on side `left`: turning until upwind is
    /// at `cross_deg` on that side.
    Cross { left: bool },
    /// Clockwise circles; `turned` radians so far (`left`: the search side).
    Circle { left: bool, turned: f32 },
}

pub struct FsmHigh {
    pub p: FsmHighParams,
    pub state: HighState,
    prev_c: f32,
}

impl FsmHigh {
    pub fn new(p: FsmHighParams) -> Self {
        FsmHigh {
            p,
            state: HighState::Search {
                left: p.search_side != SearchSide::Right,
            },
            prev_c: 0.0,
        }
    }
}

impl Controller for FsmHigh {
    fn step(&mut self, o: &Obs, dt: f32) -> Act {
        let p = self.p;
        let a = o.upwind_angle();
        let hit = o.c > 0.0 && self.prev_c <= 0.0;
        self.prev_c = o.c;
        let side = |left: bool, deg: f32| {
            if left {
                deg.to_radians()
            } else {
                -deg.to_radians()
            }
        };
        let target = |left: bool| side(left, p.search_deg);
        self.state = match self.state {
            HighState::Search { left } if hit => HighState::Cross { left },
            // a hit during the crossing turn or the circles restarts the circles
            // a hit restarts the manoeuvre: during the circles, the turn to
            // the crossing heading again (so the new circles sit where the
            // wind and the new hit put them); during the turn, the circles
            // from here
            HighState::Circle { left, .. } if hit => HighState::Cross { left },
            HighState::Cross { left } if hit => HighState::Circle { left, turned: 0.0 },
            HighState::Cross { left }
                if wrap(side(left, p.cross_deg) - a).abs() < 10f32.to_radians() =>
            {
                HighState::Circle { left, turned: 0.0 }
            }
            HighState::Circle { left, turned } if turned >= p.circles * std::f32::consts::TAU => {
                HighState::Search {
                    left: match p.search_side {
                        SearchSide::Right => false,
                        SearchSide::Left => true,
                        // the side the crossing turned to
                        SearchSide::Alternate => (p.cross_deg >= 0.0) == left,
                    },
                }
            }
            s => s,
        };
        let psi_dot = match &mut self.state {
            HighState::Search { left } => steer_to(a, target(*left), 1.0, p.turn_max),
            HighState::Cross { left } => {
                // turn the short way round toward the crossing heading
                if wrap(side(*left, p.cross_deg) - a) > 0.0 {
                    -p.turn_max
                } else {
                    p.turn_max
                }
            }
            HighState::Circle { turned, .. } => {
                let rate = (p.circle_rate * (1.0 - p.drift * a.cos())).min(p.turn_max);
                *turned += rate * dt;
                -rate
            }
        };
        Act {
            v: p.v,
            psi_dot,
            o4: o.c >= p.source_c,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// FSM-high with the paper's search angle, crossing across wind the
    /// other way, independent of the tuned defaults.
    fn paper_high() -> FsmHighParams {
        FsmHighParams {
            v: 0.4,
            search_deg: 59.0,
            cross_deg: -59.0,
            circle_rate: 0.3,
            drift: 0.3,
            ..FsmHighParams::default()
        }
    }

    /// Observation with heading angle `psi` and wind toward +x (upwind = -x).
    fn obs(t: f32, c: f32, psi: f32) -> Obs {
        Obs {
            t,
            c,
            up: [-1.0, 0.0],
            hx: psi.cos(),
            hy: psi.sin(),
            ..Default::default()
        }
    }

    #[test]
    fn upwind_angle_convention() {
        // heading +y (north): upwind (-x, west) is 90 deg to the left
        assert!(
            (obs(0.0, 0.0, std::f32::consts::FRAC_PI_2).upwind_angle()
                - std::f32::consts::FRAC_PI_2)
                .abs()
                < 1e-6
        );
        // heading -y: upwind to the right
        assert!(
            (obs(0.0, 0.0, -std::f32::consts::FRAC_PI_2).upwind_angle()
                + std::f32::consts::FRAC_PI_2)
                .abs()
                < 1e-6
        );
    }

    #[test]
    fn fsm_low_transitions() {
        // explicit parameters, independent of the tuned defaults
        let p = FsmLowParams {
            v: 0.4,
            search_deg: 90.0,
            turn_right: 0.25,
            turn_left: 0.5,
            turn_max: 0.5,
            downwind_deg: 100.0,
            upwind_deg: 30.0,
            lost_s: 30.0,
            source_c: 250.0,
            cf_alpha: 0.8,
            margin: 0.5,
        };
        let mut f = FsmLow::new(p);
        // search: heading north = upwind at +90 deg = target, so straight
        let a = f.step(&obs(0.0, 0.0, std::f32::consts::FRAC_PI_2), 0.5);
        assert_eq!(f.state, LowState::Search);
        assert!(a.psi_dot.abs() < 1e-5);
        // heading upwind (west, psi = pi): angle 0, steer right toward +90 deg
        let a = f.step(&obs(0.5, 0.0, std::f32::consts::PI), 0.5);
        assert!(
            a.psi_dot < 0.0,
            "search turns to put upwind on the left: {a:?}"
        );
        // odor above its filtered value (0): plume state, steer right; filtered value -> 2
        let a = f.step(&obs(1.0, 10.0, std::f32::consts::PI), 0.5);
        assert!(matches!(f.state, LowState::Plume { .. }));
        assert_eq!(a.psi_dot, -p.turn_right);
        // 0.5 < 2 (1 - 0.5): falling, steer left harder; filtered value -> 1.7
        let a = f.step(&obs(1.5, 0.5, std::f32::consts::PI), 0.5);
        assert_eq!(a.psi_dot, p.turn_left);
        // within the margin of the filtered value: straight
        let a = f.step(&obs(2.0, 1.7, std::f32::consts::PI), 0.5);
        assert_eq!(a.psi_dot, 0.0);
        // heading downwind (east): recover by turning left until facing upwind
        let a = f.step(&obs(2.5, 1.7, 0.0), 0.5);
        assert!(matches!(f.state, LowState::Recover { .. }));
        assert_eq!(a.psi_dot, p.turn_max);
        let a = f.step(&obs(3.0, 0.0, 1.2), 0.5); // still > upwind_deg from upwind
        assert_eq!(a.psi_dot, p.turn_max);
        f.step(&obs(3.5, 0.0, std::f32::consts::PI - 0.1), 0.5); // facing upwind again
        assert!(matches!(f.state, LowState::Plume { .. }));
        // lost for longer than lost_s: search again
        f.step(&obs(3.5 + p.lost_s + 1.0, 0.0, std::f32::consts::PI), 0.5);
        assert_eq!(f.state, LowState::Search);
        assert!(f.step(&obs(40.0, 251.0, 1.0), 0.5).o4);
    }

    /// The default searches on one side: upwind on the right, i.e. toward
    /// the bottom left for wind toward +x (paper 4.2), and comes back to it
    /// after the crossing and the circles.
    #[test]
    fn fsm_high_searches_on_one_side() {
        let p = paper_high();
        assert_eq!(p.search_side, SearchSide::Right);
        let mut f = FsmHigh::new(p);
        // heading west (upwind): search steers left, toward the south-west
        let a = f.step(&obs(0.0, 0.0, std::f32::consts::PI), 0.5);
        assert_eq!(f.state, HighState::Search { left: false });
        assert!(a.psi_dot > 0.0, "{a:?}");
        // on the search heading: bottom left, upwind search_deg to the right
        let psi = -std::f32::consts::PI + p.search_deg.to_radians();
        let a = f.step(&obs(0.5, 0.0, psi), 0.5);
        assert!(a.psi_dot.abs() < 1e-4 && psi.cos() < 0.0 && psi.sin() < 0.0);
        // hit: cross to the other side, circle, then back to the same side
        f.step(&obs(1.0, 30.0, psi), 0.5);
        assert_eq!(f.state, HighState::Cross { left: false });
        // the default crossing: across wind the other way (upwind on the left)
        let psi2 = std::f32::consts::PI - p.search_deg.to_radians();
        f.step(&obs(1.5, 0.0, psi2), 0.5);
        assert!(matches!(f.state, HighState::Circle { left: false, .. }));
        for i in 0..400 {
            f.step(&obs(2.0 + i as f32, 0.0, psi2), 0.5);
        }
        assert_eq!(f.state, HighState::Search { left: false });
    }

    #[test]
    fn fsm_high_transitions() {
        let p = FsmHighParams {
            search_deg: 80.0,
            cross_deg: -80.0,
            search_side: SearchSide::Alternate,
            drift: 0.0,
            ..paper_high()
        };
        let mut f = FsmHigh::new(p);
        let north = std::f32::consts::FRAC_PI_2;
        f.step(&obs(0.0, 0.0, north), 0.5);
        assert_eq!(f.state, HighState::Search { left: true });
        // a hit while searching on the left: cross-wind the other way (upwind on the right)
        f.step(&obs(0.5, 30.0, north), 0.5);
        assert_eq!(f.state, HighState::Cross { left: true });
        // a continuing reading is not a new hit
        f.step(&obs(1.0, 30.0, north), 0.5);
        assert_eq!(f.state, HighState::Cross { left: true });
        // heading south: cross-wind the other way reached -> clockwise circles
        let target = -p.search_deg.to_radians();
        let psi = std::f32::consts::PI - target; // upwind angle = target
        let a = f.step(&obs(1.5, 0.0, psi), 0.5);
        assert!(matches!(f.state, HighState::Circle { left: true, .. }));
        assert_eq!(a.psi_dot, -p.circle_rate);
        // circles run for 2 full turns: 4 pi / (rate dt) steps
        let steps = (p.circles * std::f32::consts::TAU / (p.circle_rate * 0.5)).ceil() as usize;
        for i in 0..steps - 3 {
            f.step(&obs(2.0 + i as f32, 0.0, psi), 0.5);
        }
        assert!(matches!(f.state, HighState::Circle { .. }));
        // a new hit restarts the manoeuvre: the crossing turn, then new circles
        f.step(&obs(500.0, 5.0, psi), 0.5);
        assert_eq!(f.state, HighState::Cross { left: true });
        f.step(&obs(500.5, 0.0, psi), 0.5);
        assert!(
            matches!(f.state, HighState::Circle { turned, .. } if turned <= p.circle_rate * 0.5 + 1e-6)
        );
        for i in 0..steps + 2 {
            f.step(&obs(501.0 + i as f32, 0.0, psi), 0.5);
        }
        assert_eq!(f.state, HighState::Search { left: false });
    }

    /// A hit during the crossing turn restarts the circles at once (the
    /// paper: "If during this time the plume is detected again the circular
    /// motion is restarted"), and so does one during the circles.
    #[test]
    fn fsm_high_restarts_circles_on_a_hit_during_the_turn() {
        let p = paper_high();
        let mut f = FsmHigh::new(p);
        let psi = -std::f32::consts::PI + p.search_deg.to_radians();
        f.step(&obs(0.0, 0.0, psi), 0.5);
        f.step(&obs(0.5, 30.0, psi), 0.5);
        assert_eq!(f.state, HighState::Cross { left: false });
        // still turning (heading unchanged in this scripted test), odor gone
        f.step(&obs(1.0, 0.0, psi), 0.5);
        assert_eq!(f.state, HighState::Cross { left: false });
        // a new hit during the turn: circles from here
        let a = f.step(&obs(1.5, 25.0, psi), 0.5);
        assert!(
            matches!(f.state, HighState::Circle { left: false, turned } if turned < 0.5),
            "{:?}",
            f.state
        );
        assert!(a.psi_dot < 0.0, "circles are clockwise: {a:?}");
        for i in 0..20 {
            f.step(&obs(2.0 + i as f32 * 0.5, 0.0, psi), 0.5);
        }
        let HighState::Circle { turned: before, .. } = f.state else {
            panic!("still circling expected: {:?}", f.state)
        };
        assert!(before > 1.0);
        // a hit during the circles: the turn again, then circles counted anew
        f.step(&obs(20.0, 40.0, psi), 0.5);
        assert_eq!(f.state, HighState::Cross { left: false });
        // reaching the crossing heading (the default: upwind 59 deg on the left)
        let psi2 = std::f32::consts::PI - p.search_deg.to_radians();
        f.step(&obs(20.5, 0.0, psi2), 0.5);
        assert!(matches!(f.state, HighState::Circle { turned, .. } if turned < 0.5));
    }

    /// With drift, the two circles after a hit move up-wind: run the FSM in
    /// a uniform wind toward +x with one hit and no odor after it, and the
    /// robot ends the circles up-wind (smaller x) of where it began them;
    /// without drift it comes back to the same place.
    #[test]
    fn fsm_high_circles_drift_upwind() {
        let run = |drift: f32| -> (f32, f32) {
            let p = FsmHighParams {
                drift,
                ..paper_high()
            };
            let mut f = FsmHigh::new(p);
            let (mut x, mut y, mut psi) = (0f32, 0f32, -2.0f32);
            let mut start = None;
            for k in 0..600 {
                let c = if k == 10 { 30.0 } else { 0.0 };
                let a = f.step(&obs(k as f32 * 0.5, c, psi), 0.5);
                if start.is_none() && matches!(f.state, HighState::Circle { .. }) {
                    start = Some(x);
                }
                if let (Some(s0), HighState::Search { .. }) = (start, &f.state) {
                    return (s0, x);
                }
                x += a.v * 0.5 * psi.cos();
                y += a.v * 0.5 * psi.sin();
                psi += a.psi_dot * 0.5;
            }
            let _ = y;
            panic!("the circles never ended")
        };
        let (x0, x1) = run(0.6);
        assert!(x1 < x0 - 2.0, "drifting circles end up-wind: {x0} -> {x1}");
        let (x0, x1) = run(0.0);
        assert!((x1 - x0).abs() < 1.0, "plain circles close: {x0} -> {x1}");
    }
}
