//! The turn behaviours: random turn and sonar-only collision avoidance.
//!
//! This is the same code for the simulated and the real robot: it sees only the scans of the
//! current sequence (one range per sensor) and decides a turn.
//!
//! ## What an echo says
//! Our sonar model (see [`crate::robot::sonar`]) returns an echo from a surface the sensor faces
//! within the critical angle (or from a wall end), at the distance of the nearest ray of its cone
//! that hits it. So a reading `r` from sensor `j` says: something lies on the arc of radius `r`
//! around the sensor that spans the cone (±half the beam width around the sensor's axis). The
//! behaviour remembers each echo as that **arc** (points at most [`POINT_SPACING_CM`] apart),
//! prolonged at both ends by `extension_cm` along the line perpendicular to the axis: a wall that
//! returned the echo usually goes on beyond the cone, and the prolongation also covers the narrow
//! blind strip between two neighbouring cones (their sensors sit at different points of the rim).
//! Readings at max range say nothing and are ignored.
//!
//! A far echo is remembered by a narrower arc: the part of the cone within `arc_spread_cm` (12 by
//! default) of the sensor axis, so beyond 46 cm the arc is narrower than the beam. The whole cone
//! at 90 cm spans ±23 cm across its axis, and a door jamb or a box corner heard from there would
//! close a passage the body fits through with 10 to 20 cm to spare. The narrowing only gives up
//! width far away: the surface is heard again, from nearer and with a wider share of the cone,
//! before the body gets there, because the rest of the path is re-checked before every step.
//!
//! ## When is a way clear?
//! For a candidate turn, the way is clear when the round body grown by `margin_cm` can travel the
//! next sequence's path (`(steps - 1) · step_cm + lookahead_cm`) along the new heading without
//! touching any remembered point (an exact disc-against-point sweep). A point already inside the
//! grown body blocks only the headings that move towards it.
//!
//! An arc model cannot see a wall that no sensor faces (beyond the critical angle) nor one in a
//! blind strip farther than the prolongation reaches, so the check is repeated **during motion**:
//! before every forward step of a sequence the rest of its path is checked against everything
//! heard so far, and a blocked one ends the sequence early. The controller then drops the partial
//! sequence and turns away (see [`super::controller`]; the rule for sequences ended early is in
//! `docs/formats.md`).
//!
//! The behaviour remembers what it heard during the whole sequence and the turns after it
//! ([`Heard`]), dead-reckoned in the robot frame: a forward drive of `s` cm moves every point by
//! `-s` along x, a turn by θ rotates every point by −θ. A bump is remembered as points across the
//! front of the body ([`Heard::add_contact`]).
//!
//! ## Which turn when the wanted one is blocked
//! Collision avoidance takes the clearing turn **nearest to the wanted one** among 0, ±30, ±60 and
//! ±90 (ties: towards the side with more room), so a blocked random turn still turns the robot as
//! far as the surroundings allow towards where it wanted to go. When none clears, it turns ±90° and
//! decides again after a fresh scan (chained avoidance).
//!
//! ## Exact geometry (simulator only)
//! [`FreeRuns`] lets the simulator replace what was heard by the true walls: the same margin, path
//! and decision rule, tested against the world itself. No robot can have it; it is the yardstick of
//! what any sonar-based avoidance could do (`sonarmap explore --avoidance exact`).

use super::RobotConfig;
use crate::geom::DVec2;
use serde::{Deserialize, Serialize};

/// Largest distance between two remembered points of one echo, cm. The grown body (radius plus
/// margin, 28 cm by default) cannot pass between points this close.
pub const POINT_SPACING_CM: f64 = 10.0;

/// Collision avoidance settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AvoidParams {
    /// Extra clearance kept between the body and any surface, cm. Default 8.
    pub margin_cm: f64,
    /// Distance looked ahead beyond the next sequence's path, cm. Default 10.
    pub lookahead_cm: f64,
    /// How far a heard surface is assumed to go on beyond the echo's cone, at each end, cm.
    /// Default 20 (two body radii cover a blind strip of 10 cm wide at every range).
    pub extension_cm: f64,
    /// Largest distance an echo's arc reaches across the sensor axis, cm: a far echo is
    /// remembered by the part of its cone within this of the axis. Default 12.
    pub arc_spread_cm: f64,
}

impl Default for AvoidParams {
    fn default() -> Self {
        Self {
            margin_cm: 8.0,
            lookahead_cm: 10.0,
            extension_cm: 20.0,
            arc_spread_cm: 12.0,
        }
    }
}

/// The turns a free-run table holds: every multiple of 30° in (-180, 180], in this order.
pub const CANDIDATE_TURNS_DEG: [i32; 12] =
    [0, 30, -30, 60, -60, 90, -90, 120, -120, 150, -150, 180];

/// Free runs (cm) of the grown body along each of [`CANDIDATE_TURNS_DEG`] from the current pose,
/// computed by the simulator from the true walls (exact-geometry avoidance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeRuns(pub [f64; 12]);

impl FreeRuns {
    /// The run along `turn_deg` (a multiple of 30; others give 0, i.e. blocked).
    pub fn get(&self, turn_deg: i32) -> f64 {
        let t = turn_deg.rem_euclid(360);
        let t = if t > 180 { t - 360 } else { t };
        CANDIDATE_TURNS_DEG
            .iter()
            .position(|&c| c == t)
            .map_or(0.0, |i| self.0[i])
    }
}

/// Surfaces heard recently, as points in the robot frame (x forward, y left, cm from the body
/// centre), plus the latest scan. Moving and turning update them by dead reckoning of the
/// commanded motion.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Heard {
    points: Vec<DVec2>,
    /// Points of bumps ([`Heard::add_contact`]): also in `points`; kept across sequences.
    contacts: Vec<DVec2>,
    /// Index of the first point heard since the last forward move.
    here_from: usize,
    /// Index of the first point of each scan taken since the last forward move.
    scans_here: Vec<usize>,
    last_scan: Vec<f64>,
}

/// How many scans taken at one place (since the last forward move) a new sequence carries: four
/// chained quarter turns look all around, and older scans at the same place only repeat them
/// (without a cap, a robot that never drives forward, at one step per sequence, would carry
/// every scan of its episode).
pub const MAX_SCANS_AT_PLACE: usize = 4;

impl Heard {
    /// The echoes of a scan at the current pose (added to what is remembered).
    pub fn add_scan(&mut self, behaviour: &Behaviour, scan: &[f64]) {
        self.scans_here.push(self.points.len());
        for (sensor, &r) in behaviour.sensors.iter().zip(scan) {
            if r < behaviour.max_range_cm - 1e-9 {
                sensor.echo_points(r, behaviour, &mut self.points);
            }
        }
        self.last_scan.clear();
        self.last_scan.extend_from_slice(scan);
    }

    /// The robot drove `cm` straight ahead.
    pub fn moved_forward(&mut self, cm: f64) {
        for p in self.points.iter_mut().chain(&mut self.contacts) {
            p.x -= cm;
        }
        self.here_from = self.points.len();
        self.scans_here.clear();
    }

    /// What a new sequence starts from: the points heard at the current place (since the last
    /// forward move, at most the last [`MAX_SCANS_AT_PLACE`] scans: a corner heard in one of
    /// these scans may lie in the blind strip between two cones of the next one) and the
    /// remembered contacts within `reach_cm` of the body centre.
    pub fn carried(&self, reach_cm: f64) -> Heard {
        let r2 = reach_cm * reach_cm;
        let contacts: Vec<DVec2> = self
            .contacts
            .iter()
            .copied()
            .filter(|p| p.length_squared() <= r2)
            .collect();
        let oldest_kept = self
            .scans_here
            .len()
            .checked_sub(MAX_SCANS_AT_PLACE)
            .map_or(self.here_from, |k| self.scans_here[k].max(self.here_from));
        let from = oldest_kept.min(self.points.len());
        let mut points = self.points[from..].to_vec();
        let scans_here = (self.scans_here.iter())
            .filter(|&&s| s >= from)
            .map(|&s| s - from)
            .collect();
        points.extend_from_slice(&contacts);
        Heard {
            points,
            contacts,
            here_from: 0,
            scans_here,
            last_scan: Vec::new(),
        }
    }

    /// The body touched something while driving straight ahead: remember points across the
    /// front of the body (on its rim, from -90° to +90°), so every way within about ±90° of the
    /// current heading is blocked until the robot has turned away.
    pub fn add_contact(&mut self, radius_cm: f64) {
        for k in -6..=6 {
            let a = f64::from(k) * 15f64.to_radians();
            let p = DVec2::new(radius_cm * libm::cos(a), radius_cm * libm::sin(a));
            self.points.push(p);
            self.contacts.push(p);
        }
    }

    /// The robot turned in place by `angle_rad` (positive = left).
    pub fn turned(&mut self, angle_rad: f64) {
        let (s, c) = (libm::sin(angle_rad), libm::cos(angle_rad));
        for p in self.points.iter_mut().chain(&mut self.contacts) {
            *p = DVec2::new(c * p.x + s * p.y, -s * p.x + c * p.y);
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

    /// The remembered points, robot frame, cm.
    pub fn points(&self) -> &[DVec2] {
        &self.points
    }
}

/// One sensor's mount, prepared for turning readings into points.
#[derive(Debug, Clone, Copy)]
struct Sensor {
    /// Sensor position on the rim, robot frame.
    at: DVec2,
    /// Axis bearing, robot frame.
    bearing_rad: f64,
}

impl Sensor {
    /// The echo of a reading `r_cm` as points: the arc of the cone at `r_cm`, then the
    /// prolongations beyond its two ends along the line perpendicular to the axis.
    fn echo_points(&self, r_cm: f64, b: &Behaviour, out: &mut Vec<DVec2>) {
        let r = r_cm.max(0.0);
        let half = if r > b.arc_spread_cm {
            b.half_beam_rad.min(libm::asin(b.arc_spread_cm / r))
        } else {
            b.half_beam_rad
        };
        let n = ((2.0 * half * r / POINT_SPACING_CM).ceil() as usize).max(2);
        for i in 0..=n {
            let phi = -half + 2.0 * half * i as f64 / n as f64;
            let a = self.bearing_rad + phi;
            out.push(self.at + r * DVec2::new(libm::cos(a), libm::sin(a)));
        }
        if b.extension_cm <= 0.0 {
            return;
        }
        let steps = (b.extension_cm / POINT_SPACING_CM).ceil() as usize;
        let normal = DVec2::new(libm::cos(self.bearing_rad), libm::sin(self.bearing_rad));
        let across = DVec2::new(-normal.y, normal.x);
        for side in [-1.0, 1.0] {
            let a = self.bearing_rad + side * half;
            let end = self.at + r * DVec2::new(libm::cos(a), libm::sin(a));
            for k in 1..=steps {
                let d = (k as f64 * POINT_SPACING_CM).min(b.extension_cm);
                out.push(end + across * (side * d));
            }
        }
    }
}

/// What to do after a sequence.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurnDecision {
    /// Turn by this much and record the next sequence. `avoided` when the wanted turn was
    /// overridden.
    Go { turn_deg: i32, avoided: bool },
    /// Nothing within ±90° clears: turn by this (±90) first, scan again and decide again.
    Chain { turn_deg: i32 },
}

/// The behaviour, prepared from the robot's layout.
#[derive(Debug, Clone)]
pub struct Behaviour {
    sensors: Vec<Sensor>,
    bearings_rad: Vec<f64>,
    max_range_cm: f64,
    half_beam_rad: f64,
    radius_cm: f64,
    path_cm: f64,
    lookahead_cm: f64,
    margin_cm: f64,
    extension_cm: f64,
    arc_spread_cm: f64,
}

impl Behaviour {
    pub fn new(
        config: &RobotConfig,
        steps: u32,
        step_cm: f64,
        _random_turns_deg: &[i32],
        avoid: AvoidParams,
    ) -> Behaviour {
        let sensors = config
            .ring
            .mounts
            .iter()
            .map(|m| Sensor {
                at: m.offset_cm * DVec2::new(libm::cos(m.bearing_rad), libm::sin(m.bearing_rad)),
                bearing_rad: m.bearing_rad,
            })
            .collect();
        Behaviour {
            sensors,
            bearings_rad: config.ring.mounts.iter().map(|m| m.bearing_rad).collect(),
            max_range_cm: config.sonar.max_range_cm,
            half_beam_rad: 0.5 * config.sonar.beam_width_deg.to_radians(),
            radius_cm: config.body_radius_cm,
            path_cm: (steps.saturating_sub(1)) as f64 * step_cm + avoid.lookahead_cm,
            lookahead_cm: avoid.lookahead_cm,
            margin_cm: avoid.margin_cm,
            extension_cm: avoid.extension_cm.max(0.0),
            arc_spread_cm: avoid.arc_spread_cm.max(0.0),
        }
    }

    /// The body radius, cm.
    pub fn radius_cm(&self) -> f64 {
        self.radius_cm
    }

    /// The radius of the grown body the paths are checked with: body plus margin, cm.
    pub fn clearance_cm(&self) -> f64 {
        self.radius_cm + self.margin_cm
    }

    /// The sonar's maximum range, cm (readings at it say nothing).
    pub fn max_range_cm(&self) -> f64 {
        self.max_range_cm
    }

    /// The length checked for the next sequence's path (its moves plus the lookahead), cm.
    pub fn path_cm(&self) -> f64 {
        self.path_cm
    }

    /// How far (cm) the grown body can go along `turn_deg` (robot frame) before it may touch a
    /// point it has heard.
    pub fn free_run_cm(&self, heard: &Heard, turn_deg: i32) -> f64 {
        let h = f64::from(turn_deg).to_radians();
        let u = DVec2::new(libm::cos(h), libm::sin(h));
        let r = self.clearance_cm();
        let r2 = r * r;
        let mut best = f64::INFINITY;
        for p in &heard.points {
            let along = p.dot(u);
            if along <= 1e-9 || along - r >= best {
                // Behind or beside (moving away), or no nearer than the best.
                continue;
            }
            let lateral = p.perp_dot(u);
            let l2 = lateral * lateral;
            if l2 >= r2 {
                continue;
            }
            let run = (along - (r2 - l2).sqrt()).max(0.0);
            if run < best {
                best = run;
            }
        }
        best
    }

    /// The free run along `turn_deg` from `exact` when given (the simulator's true walls), else
    /// from what was heard.
    fn run(&self, heard: &Heard, exact: Option<&FreeRuns>, turn_deg: i32) -> f64 {
        match exact {
            Some(runs) => runs.get(turn_deg),
            None => self.free_run_cm(heard, turn_deg),
        }
    }

    /// Whether `cm` more of straight driving ahead (plus the lookahead) is clear.
    pub fn ahead_clear(&self, heard: &Heard, exact: Option<&FreeRuns>, cm: f64) -> bool {
        self.run(heard, exact, 0) > cm + self.lookahead_cm
    }

    /// Whether the next sequence's path along `turn_deg` is clear.
    pub fn clears(&self, heard: &Heard, exact: Option<&FreeRuns>, turn_deg: i32) -> bool {
        self.run(heard, exact, turn_deg) > self.path_cm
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
    /// avoidance already turned the robot, so the random choice no longer applies (the smallest
    /// clearing turn is taken). `exact` replaces what was heard by the true free runs.
    pub fn decide(
        &self,
        heard: &Heard,
        exact: Option<&FreeRuns>,
        wanted_deg: i32,
        chained: bool,
    ) -> TurnDecision {
        if !chained && self.clears(heard, exact, wanted_deg) {
            return TurnDecision::Go {
                turn_deg: wanted_deg,
                avoided: false,
            };
        }
        let left_first = self.left_bias(&heard.last_scan) >= 0.0;
        let target = if chained {
            0
        } else {
            wanted_deg.clamp(-90, 90)
        };
        let mut order = [0, 30, -30, 60, -60, 90, -90];
        // Nearest to the target first; ties towards the side with more room.
        crate::order::sort_by_key(&mut order, |&t| {
            let side = if (t > target) == left_first { 0 } else { 1 };
            ((t - target).abs(), side)
        });
        for t in order {
            if (t != wanted_deg || chained) && self.clears(heard, exact, t) {
                return TurnDecision::Go {
                    turn_deg: t,
                    avoided: true,
                };
            }
        }
        TurnDecision::Chain {
            turn_deg: if left_first { 90 } else { -90 },
        }
    }

    /// The candidate turn (multiple of 30 in (-180, 180]) with the longest free run.
    pub fn most_open_turn(&self, heard: &Heard, exact: Option<&FreeRuns>) -> i32 {
        let mut best = (f64::NEG_INFINITY, 0);
        for t in CANDIDATE_TURNS_DEG {
            let run = self.run(heard, exact, t);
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
    fn remembered_points_follow_the_motion() {
        let b = behaviour();
        let mut scan = vec![250.0; 12];
        scan[3] = 60.0; // a wall on the left, 80 cm from the centre
        let mut h = heard(&b, &scan);
        assert!(b.clears(&h, None, 0));
        assert!(
            !b.clears(&h, None, 90),
            "turning towards the wall is blocked"
        );
        // Turn left 90°: the wall is now ahead, and straight on is blocked.
        h.turned(std::f64::consts::FRAC_PI_2);
        assert!(!b.clears(&h, None, 0));
        assert!(b.clears(&h, None, -90));
        // Drive 30 cm towards it: 30 cm nearer.
        let before = b.free_run_cm(&h, 0);
        h.moved_forward(30.0);
        assert!((before - b.free_run_cm(&h, 0) - 30.0).abs() < 1e-9);
    }

    #[test]
    fn a_point_straight_ahead_gives_the_exact_sweep_distance() {
        let b = behaviour();
        let h = Heard {
            points: vec![DVec2::new(100.0, 0.0), DVec2::new(60.0, 27.0)],
            ..Heard::default()
        };
        // (60, 27): lateral 27 < 28, along 60: contact after 60 - sqrt(28² - 27²).
        let expected = 60.0 - (28.0f64 * 28.0 - 27.0 * 27.0).sqrt();
        assert!((b.free_run_cm(&h, 0) - expected).abs() < 1e-12);
        // Points behind or far to the side never block.
        let h = Heard {
            points: vec![DVec2::new(-30.0, 0.0), DVec2::new(50.0, 40.0)],
            ..Heard::default()
        };
        assert_eq!(b.free_run_cm(&h, 0), f64::INFINITY);
        // A point inside the grown body blocks the headings towards it only.
        let h = Heard {
            points: vec![DVec2::new(22.0, 0.0)],
            ..Heard::default()
        };
        assert_eq!(b.free_run_cm(&h, 0), 0.0);
        assert_eq!(b.free_run_cm(&h, 180), f64::INFINITY);
        assert_eq!(b.free_run_cm(&h, 90), f64::INFINITY);
    }

    #[test]
    fn echoes_are_arcs_with_short_prolongations_not_infinite_walls() {
        let b = behaviour();
        // The +90° sensor hears a wall 55 cm away (75 cm from the centre): the wall of a 150 cm
        // corridor. Its arc spans the part of the cone within 12 cm of the axis (at 55 cm,
        // narrower than the beam's 14 cm) plus 20 cm each side, so it does not block a turn
        // into an opening that starts about a metre ahead.
        let mut scan = vec![250.0; 12];
        scan[3] = 55.0;
        let h = heard(&b, &scan);
        let xs: Vec<f64> = h.points().iter().map(|p| p.x).collect();
        let reach = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        let half_width = 12.0;
        assert!(55.0 * (15f64).to_radians().sin() > half_width);
        assert!((reach - (half_width + 20.0)).abs() < 1e-9, "{reach}");
        // A near echo keeps its whole cone: at 40 cm it spans 10.4 cm each side.
        scan[3] = 40.0;
        let near = heard(&b, &scan);
        let reach = near
            .points()
            .iter()
            .map(|p| p.x)
            .fold(f64::NEG_INFINITY, f64::max);
        let half_width = 40.0 * (15f64).to_radians().sin();
        assert!((reach - (half_width + 20.0)).abs() < 1e-9, "{reach}");
        scan[3] = 55.0;
        let mut later = h.clone();
        later.moved_forward(100.0);
        assert!(
            b.clears(&later, None, 90),
            "the wall heard a metre back is behind now"
        );
        assert!(!b.clears(&h, None, 90));
    }

    #[test]
    fn open_space_keeps_the_random_turn() {
        let b = behaviour();
        let scan = vec![250.0; 12];
        assert_eq!(
            b.decide(&heard(&b, &scan), None, 60, false),
            TurnDecision::Go {
                turn_deg: 60,
                avoided: false
            }
        );
    }

    #[test]
    fn a_blocked_turn_is_replaced_by_the_clearing_turn_nearest_to_it() {
        let b = behaviour();
        // A wall on the left, 40 cm from the sensor: +90 and +60 blocked, +30 clears.
        let mut scan = vec![250.0; 12];
        scan[3] = 40.0;
        let h = heard(&b, &scan);
        assert!(!b.clears(&h, None, 90));
        let d = b.decide(&h, None, 90, false);
        let TurnDecision::Go { turn_deg, avoided } = d else {
            panic!("{d:?}")
        };
        assert!(avoided);
        assert!(b.clears(&h, None, turn_deg));
        assert!(turn_deg > 0, "stays on the wanted side: {d:?}");
        for nearer in (turn_deg + 30..=90).step_by(30) {
            assert!(!b.clears(&h, None, nearer), "{nearer} would clear");
        }
    }

    #[test]
    fn exact_free_runs_replace_what_was_heard() {
        let b = behaviour();
        let scan = vec![250.0; 12];
        let mut runs = [500.0; 12];
        runs[0] = 10.0; // straight ahead blocked by a wall nobody heard
        runs[5] = 10.0; // so is +90
        let exact = FreeRuns(runs);
        assert_eq!(exact.get(90), 10.0);
        assert_eq!(exact.get(-270), 10.0);
        assert_eq!(
            b.decide(&heard(&b, &scan), Some(&exact), 90, false),
            TurnDecision::Go {
                turn_deg: 60,
                avoided: true
            }
        );
        assert!(!b.ahead_clear(&heard(&b, &scan), Some(&exact), 20.0));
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
        match b.decide(&heard(&b, &scan), None, 0, false) {
            TurnDecision::Chain { turn_deg } => assert_eq!(turn_deg, -90),
            other => panic!("{other:?}"),
        }
        assert!(b.most_open_turn(&heard(&b, &scan), None).abs() >= 150);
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
        assert!(!b.clears(&history, None, 30));
        assert!(b.clears(&heard(&b, &now), None, 30));
        assert!(b.free_run_cm(&history, 30) < 50.0);
    }

    #[test]
    fn a_new_sequence_carries_the_last_scans_at_the_place_only() {
        let b = behaviour();
        let mut scan = vec![250.0; 12];
        scan[0] = 100.0; // one echo per scan: its points are one block
        let per_scan = heard(&b, &scan).points().len();
        let mut h = Heard::default();
        h.add_scan(&b, &scan);
        h.moved_forward(20.0);
        // Ten scans at one place, a 30° turn between each.
        for _ in 0..10 {
            h.add_scan(&b, &scan);
            h.turned(30f64.to_radians());
        }
        let c = h.carried(b.clearance_cm());
        assert_eq!(c.points().len(), MAX_SCANS_AT_PLACE * per_scan);
        // They are the newest: the last scan, turned by 30°, is the last block.
        let last = &h.points()[h.points().len() - per_scan..];
        assert_eq!(&c.points()[c.points().len() - per_scan..], last);
        // Carried again without new scans, nothing more is lost; two scans are kept whole.
        assert_eq!(c.carried(b.clearance_cm()).points().len(), c.points().len());
        let mut two = Heard::default();
        two.add_scan(&b, &scan);
        two.turned(1.0);
        two.add_scan(&b, &scan);
        assert_eq!(two.carried(b.clearance_cm()).points().len(), 2 * per_scan);
    }

    #[test]
    fn side_wall_at_safe_distance_does_not_block() {
        let b = behaviour();
        let mut scan = vec![250.0; 12];
        scan[3] = 70.0; // left wall, 70 cm
        scan[9] = 70.0; // right wall
        assert!(b.clears(&heard(&b, &scan), None, 0));
        scan[9] = 20.0; // right wall close: a heading toward it is blocked
        assert!(!b.clears(&heard(&b, &scan), None, -30));
    }
}
