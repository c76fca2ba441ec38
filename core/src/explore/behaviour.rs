//! The turn behaviours: random turn and sonar-only collision avoidance.
//!
//! This is the same code for the simulated and the real robot: it sees only the latest scan (one
//! range per sensor) and decides a turn.
//!
//! ## When is the way ahead clear?
//! Our sonar model (see [`crate::robot::sonar`]) returns an echo only from a surface the sensor
//! faces within the critical angle, at the distance of the nearest ray of its cone that hits it. So
//! a reading `r` from sensor `j` says: there is a surface roughly perpendicular to that sensor's
//! axis (its normal within `normal_tolerance_deg`) at least `r · cos(half beam)` from the sensor.
//! For a candidate heading, every such surface is treated as an infinite line, and the way is
//! clear when the body (radius + `margin_cm`) can travel the next sequence's path
//! (`(steps - 1) · step_cm + lookahead_cm`) along the heading without reaching any of them.
//! Readings at max range say nothing and are ignored. Treating surfaces as infinite lines is
//! conservative: it also catches a wall converging with the path at a shallow angle, which no
//! forward sensor can see (it is faced only by a side sensor).
//!
//! The behaviour remembers what it heard during the whole sequence and the turns after it
//! ([`Heard`]), not only the last snapshot: the robot drove straight `step_cm` between snapshots,
//! so a surface heard `s` cm ago along the way is now `s · cos(bearing)` nearer along that
//! sensor's axis, and a turn by θ moves every remembered bearing by −θ. This matters for corners and wall ends
//! (edge echoes): neighbouring cones start at different points of the body rim, so a narrow strip
//! between them (about 10 cm wide) is blind from any one pose, and moving usually brings a vertex
//! into a cone before the body reaches it. Not always: a few bumps remain with many random starts
//! (0-4 per 20,000 sequences in 60 episodes on the bundled worlds, `docs/experiments.md`); a bump
//! is then remembered as a surface touching the front of the body ([`Heard::add_contact`]).

use super::RobotConfig;
use serde::{Deserialize, Serialize};

/// Collision avoidance settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AvoidParams {
    /// Extra clearance kept between the body and any surface, cm. Default 8.
    pub margin_cm: f64,
    /// Distance looked ahead beyond the next sequence's path, cm. Default 10.
    pub lookahead_cm: f64,
    /// Assumed spread of a seen surface's orientation around the sensor axis, degrees. Default 10.
    /// A surface turned more than 15° (half the angle between neighbouring sensors) is faced
    /// better by the neighbour; 10 keeps zero bumps over 100,000 moves on every bundled world
    /// for seeds 1, 2, 3, 7 and 11, while 15 made the robot avoid after ~90 % of sequences in the
    /// 150 cm corridors (measured by exploring 33,334 sequences per world).
    pub normal_tolerance_deg: f64,
}

impl Default for AvoidParams {
    fn default() -> Self {
        Self {
            margin_cm: 8.0,
            lookahead_cm: 10.0,
            normal_tolerance_deg: 10.0,
        }
    }
}

/// Surfaces heard recently, in the robot frame: each is a line whose normal points along
/// `bearing_rad` (robot frame), `distance_cm` from the body centre, plus the latest scan.
/// Moving and turning update the lines by dead reckoning of the commanded motion.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Heard {
    lines: Vec<(f64, f64)>,
    /// `libm::cos` of each line's bearing (NaN until needed after a turn), so straight moves do
    /// not recompute it: the same value either way.
    cos_bearing: Vec<f64>,
    last_scan: Vec<f64>,
}

impl Heard {
    /// The lines heard in a scan at the current pose (added to what is remembered).
    pub fn add_scan(&mut self, behaviour: &Behaviour, scan: &[f64]) {
        for ((&b, &off), &r) in behaviour
            .bearings_rad
            .iter()
            .zip(&behaviour.offsets_cm)
            .zip(scan)
        {
            if r < behaviour.max_range_cm - 1e-9 {
                self.lines.push((b, off + r * behaviour.cos_half_beam));
                self.cos_bearing.push(f64::NAN);
            }
        }
        self.last_scan.clear();
        self.last_scan.extend_from_slice(scan);
    }

    /// The robot drove `cm` straight ahead.
    pub fn moved_forward(&mut self, cm: f64) {
        for ((b, d), c) in self.lines.iter_mut().zip(&mut self.cos_bearing) {
            if c.is_nan() {
                *c = libm::cos(*b);
            }
            *d -= cm * *c;
        }
    }

    /// The body touched something while driving straight ahead: remember a surface right at the
    /// front of the body (a line facing bearing 0 at `radius_cm`), so every way within about
    /// ±90° of the current heading is blocked until the robot has turned away.
    pub fn add_contact(&mut self, radius_cm: f64) {
        self.lines.push((0.0, radius_cm));
        self.cos_bearing.push(1.0);
    }

    /// The robot turned in place by `angle_rad` (positive = left).
    pub fn turned(&mut self, angle_rad: f64) {
        for ((b, _), c) in self.lines.iter_mut().zip(&mut self.cos_bearing) {
            *b = crate::robot::normalize_angle_rad(*b - angle_rad);
            *c = f64::NAN;
        }
    }

    /// What a sequence heard: its snapshots, oldest first, `step_cm` apart along a straight line
    /// ending at the current pose.
    pub fn from_sequence(behaviour: &Behaviour, snapshots: &[&[f64]], step_cm: f64) -> Heard {
        let mut h = Heard::default();
        for (k, scan) in snapshots.iter().enumerate() {
            if k > 0 {
                h.moved_forward(step_cm);
            }
            h.add_scan(behaviour, scan);
        }
        h
    }

    /// The remembered lines `(bearing_rad, distance_cm)`.
    pub fn lines(&self) -> &[(f64, f64)] {
        &self.lines
    }
}

/// What to do after a sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurnDecision {
    /// Turn by this much and record the next sequence. `avoided` when the random choice was
    /// overridden.
    Go { turn_deg: i32, avoided: bool },
    /// Nothing within ±90° clears: turn by this (±90) first, scan again and decide again.
    Chain { turn_deg: i32 },
}

/// The behaviour, prepared from the robot's layout.
#[derive(Debug, Clone)]
pub struct Behaviour {
    bearings_rad: Vec<f64>,
    offsets_cm: Vec<f64>,
    max_range_cm: f64,
    cos_half_beam: f64,
    radius_cm: f64,
    path_cm: f64,
    lookahead_cm: f64,
    tolerance_rad: f64,
    margin_cm: f64,
    /// Candidate avoidance turns in the order tried: 0, ±30, ±60, ±90.
    magnitudes: [i32; 4],
}

impl Behaviour {
    pub fn new(
        config: &RobotConfig,
        steps: u32,
        step_cm: f64,
        _random_turns_deg: &[i32],
        avoid: AvoidParams,
    ) -> Behaviour {
        Behaviour {
            bearings_rad: config.ring.mounts.iter().map(|m| m.bearing_rad).collect(),
            offsets_cm: config.ring.mounts.iter().map(|m| m.offset_cm).collect(),
            max_range_cm: config.sonar.max_range_cm,
            cos_half_beam: libm::cos(0.5 * config.sonar.beam_width_deg.to_radians()),
            radius_cm: config.body_radius_cm,
            path_cm: (steps.saturating_sub(1)) as f64 * step_cm + avoid.lookahead_cm,
            lookahead_cm: avoid.lookahead_cm,
            tolerance_rad: avoid.normal_tolerance_deg.to_radians(),
            margin_cm: avoid.margin_cm,
            magnitudes: [0, 30, 60, 90],
        }
    }

    /// The body radius, cm.
    pub fn radius_cm(&self) -> f64 {
        self.radius_cm
    }

    /// The sonar's maximum range, cm (readings at it say nothing).
    pub fn max_range_cm(&self) -> f64 {
        self.max_range_cm
    }

    /// How far (cm) the body can go along `turn_deg` (robot frame) before it may reach a surface
    /// it has heard.
    pub fn free_run_cm(&self, heard: &Heard, turn_deg: i32) -> f64 {
        self.free_run_down_to(heard, turn_deg, f64::NEG_INFINITY)
    }

    /// [`Behaviour::free_run_cm`], except that it may stop early with any value `<= stop_cm`
    /// once the run is known to be that short (exact whenever the true run is above it).
    fn free_run_down_to(&self, heard: &Heard, turn_deg: i32, stop_cm: f64) -> f64 {
        let h = (turn_deg as f64).to_radians();
        let mut best = f64::INFINITY;
        for &(b, distance) in &heard.lines {
            let gap = distance - self.radius_cm - self.margin_cm;
            // A run is never shorter than its gap (it divides by a cosine <= 1), so a line
            // whose gap is already no nearer than the best cannot change the minimum.
            if gap >= best {
                continue;
            }
            let rel = crate::robot::normalize_angle_rad(b - h).abs();
            let approach = (rel - self.tolerance_rad).max(0.0);
            if approach >= std::f64::consts::FRAC_PI_2 {
                continue;
            }
            let run = if gap <= 0.0 {
                0.0
            } else if approach == 0.0 {
                gap // libm::cos(0) is exactly 1
            } else {
                gap / libm::cos(approach)
            };
            best = best.min(run);
            if best <= stop_cm {
                return best;
            }
        }
        best
    }

    /// Whether `cm` more of straight driving ahead (plus the lookahead) is clear.
    pub fn ahead_clear(&self, heard: &Heard, cm: f64) -> bool {
        let need = cm + self.lookahead_cm;
        self.free_run_down_to(heard, 0, need) > need
    }

    /// Whether the next sequence's path along `turn_deg` is clear.
    pub fn clears(&self, heard: &Heard, turn_deg: i32) -> bool {
        self.free_run_down_to(heard, turn_deg, self.path_cm) > self.path_cm
    }

    /// Sum of readings on the left (positive bearings) minus the right: > 0 means more room left.
    fn left_bias(&self, scan: &[f64]) -> f64 {
        let mut s = 0.0;
        for (&b, &r) in self.bearings_rad.iter().zip(scan) {
            let b = crate::robot::normalize_angle_rad(b);
            if b > 1e-9 && b < std::f64::consts::PI - 1e-9 {
                s += r;
            } else if b < -1e-9 && b > -std::f64::consts::PI + 1e-9 {
                s -= r;
            }
        }
        s
    }

    /// Decide the turn after a sequence. `wanted_deg` is the random choice; `chained` tells that
    /// avoidance already turned the robot, so the random choice no longer applies.
    pub fn decide(&self, heard: &Heard, wanted_deg: i32, chained: bool) -> TurnDecision {
        if !chained && self.clears(heard, wanted_deg) {
            return TurnDecision::Go {
                turn_deg: wanted_deg,
                avoided: false,
            };
        }
        let left_first = self.left_bias(&heard.last_scan) >= 0.0;
        for &m in &self.magnitudes {
            let order = if m == 0 {
                [0, 0]
            } else if left_first {
                [m, -m]
            } else {
                [-m, m]
            };
            for t in order {
                if self.clears(heard, t) {
                    return TurnDecision::Go {
                        turn_deg: t,
                        avoided: true,
                    };
                }
            }
        }
        TurnDecision::Chain {
            turn_deg: if left_first { 90 } else { -90 },
        }
    }

    /// The candidate turn (multiple of 30 in (-180, 180]) with the longest free run.
    pub fn most_open_turn(&self, heard: &Heard) -> i32 {
        let mut best = (f64::NEG_INFINITY, 0);
        for t in [0, 30, -30, 60, -60, 90, -90, 120, -120, 150, -150, 180] {
            let run = self.free_run_cm(heard, t);
            if run > best.0 {
                best = (run, t);
            }
        }
        best.1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn heard(b: &Behaviour, scan: &[f64]) -> Heard {
        let mut h = Heard::default();
        h.add_scan(b, scan);
        h
    }

    #[test]
    fn remembered_lines_follow_the_motion() {
        let b = behaviour();
        let mut scan = vec![250.0; 12];
        scan[3] = 80.0; // a wall on the left
        let mut h = heard(&b, &scan);
        assert!(b.clears(&h, 0));
        assert!(!b.clears(&h, 90), "turning towards the wall is blocked");
        // Turn left 90°: the wall is now ahead, and straight on is blocked.
        h.turned(std::f64::consts::FRAC_PI_2);
        assert!(!b.clears(&h, 0));
        assert!(b.clears(&h, -90));
        // Drive 30 cm towards it: 30 cm nearer.
        let before = b.free_run_cm(&h, 0);
        h.moved_forward(30.0);
        assert!((before - b.free_run_cm(&h, 0) - 30.0).abs() < 1e-9);
    }

    fn behaviour() -> Behaviour {
        Behaviour::new(
            &RobotConfig::default(),
            4,
            20.0,
            &[0, 30, -30, 60, -60, 90, -90],
            AvoidParams::default(),
        )
    }

    #[test]
    fn open_space_keeps_the_random_turn() {
        let b = behaviour();
        let scan = vec![250.0; 12];
        assert_eq!(
            b.decide(&heard(&b, &scan), 60, false),
            TurnDecision::Go {
                turn_deg: 60,
                avoided: false
            }
        );
    }

    #[test]
    fn wall_ahead_is_avoided_by_the_smallest_clearing_turn() {
        let b = behaviour();
        // A wall 40 cm ahead: sensor 0 (forward) sees it; everything else open.
        let mut scan = vec![250.0; 12];
        scan[0] = 40.0;
        assert!(!b.clears(&heard(&b, &scan), 0));
        // ±30 still approaches the wall at cos(15°); ±60 does not reach it within the path.
        let d = b.decide(&heard(&b, &scan), 0, false);
        match d {
            TurnDecision::Go { turn_deg, avoided } => {
                assert!(avoided);
                assert!(turn_deg.abs() <= 90 && turn_deg != 0, "{d:?}");
                assert!(b.clears(&heard(&b, &scan), turn_deg));
                // nothing smaller clears
                for smaller in [0i32, 30, -30, 60, -60, 90, -90] {
                    if smaller.abs() < turn_deg.abs() {
                        assert!(
                            !b.clears(&heard(&b, &scan), smaller),
                            "{smaller} would clear"
                        );
                    }
                }
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn dead_end_chains_ninety_degree_turns() {
        let b = behaviour();
        // Close walls ahead, left and right (sensors 0..=3 and 9..=11), open behind.
        let mut scan = vec![250.0; 12];
        for i in [0, 1, 2, 3, 9, 10, 11] {
            scan[i] = 35.0;
        }
        scan[3] = 30.0; // left a bit closer -> more room to the right
        match b.decide(&heard(&b, &scan), 0, false) {
            TurnDecision::Chain { turn_deg } => assert_eq!(turn_deg, -90),
            other => panic!("{other:?}"),
        }
        assert_eq!(b.most_open_turn(&heard(&b, &scan)), 180);
    }

    #[test]
    fn a_corner_heard_earlier_in_the_sequence_still_blocks() {
        let b = behaviour();
        // Three snapshots ago (60 cm back) sensor 1 (+30°) heard an edge at 100 cm; now nothing.
        let mut old = [250.0; 12];
        old[1] = 100.0;
        let now = [250.0; 12];
        let scans = [&old[..], &now[..], &now[..], &now[..]];
        let history = Heard::from_sequence(&b, &scans, 20.0);
        // Along +30° the remembered surface is 20 + 96.6 - 60·cos 30° = 64.6 cm away: blocked.
        assert!(!b.clears(&history, 30));
        assert!(b.clears(&heard(&b, &now), 30));
        // Straight ahead, approaching it at 15° (after the tolerance), it is still reached.
        assert!(b.free_run_cm(&history, 0) < b.free_run_cm(&heard(&b, &now), 0));
    }

    #[test]
    fn side_wall_at_safe_distance_does_not_block() {
        let b = behaviour();
        let mut scan = vec![250.0; 12];
        scan[3] = 70.0; // left wall, 70 cm
        scan[9] = 70.0; // right wall
        assert!(b.clears(&heard(&b, &scan), 0));
        scan[9] = 30.0; // right wall close: a heading toward it is blocked
        assert!(!b.clears(&heard(&b, &scan), -30));
    }
}
