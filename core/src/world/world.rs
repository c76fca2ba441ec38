//! The checked world: walls, obstacles, start pose, labelled regions and the spatial index.

use super::free_space::{FloodGrid, FreeSpace};
use super::spec::{PointSpec, RegionSpec, StartSpec, WorldSpec, SCHEMA_VERSION};
use crate::geom::{DVec2, Segment, SegmentIndex};
use crate::robot::Pose;
use std::sync::OnceLock;
use thiserror::Error;

/// Default body radius in cm (the free-space definition depends on it).
pub const DEFAULT_BODY_RADIUS_CM: f64 = 20.0;

/// What can be wrong with a world file. Every variant names where (a JSON path) and what was
/// expected.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum WorldError {
    /// Not JSON, or JSON of the wrong shape (a syntax error names its line and column, a type
    /// error the path of the bad value).
    #[error("{0}")]
    Json(#[from] crate::json::JsonError),
    #[error("schema_version: expected {expected}, found {found}")]
    SchemaVersion { expected: u32, found: u32 },
    #[error("units: expected \"cm\", found {found:?}")]
    Units { found: String },
    #[error("{path}: expected at least {min} points, found {found}")]
    TooFewPoints { path: String, min: u32, found: u32 },
    #[error("{path}: expected finite numbers")]
    NonFinite { path: String },
    #[error("walls/obstacles: expected at least one wall or obstacle")]
    Empty,
    #[error(
        "start: the pose ({x_cm}, {y_cm}) is not in free space (inside an obstacle, or nearest \
         edge {clearance_cm:.1} cm, body radius {radius_cm} cm)"
    )]
    StartNotFree {
        x_cm: f64,
        y_cm: f64,
        clearance_cm: f64,
        radius_cm: f64,
    },
    #[error("{path}: expected a non-empty label")]
    EmptyLabel { path: String },
    #[error("body radius: expected a finite positive number of cm, found {found}")]
    BadRadius { found: f64 },
    #[error(
        "walls/obstacles/start: the world spans {} x {} cm, which needs {} free-space cells of \
         {cell_cm} cm; expected at most {max_cells} (2^22, e.g. a 102 m square room)",
        short_number(*.width_cm),
        short_number(*.height_cm),
        short_number(*.cells)
    )]
    TooLarge {
        width_cm: f64,
        height_cm: f64,
        cell_cm: f64,
        cells: f64,
        max_cells: u64,
    },
}

/// A number as plain digits up to a billion, in exponent form beyond (`1e308`, not 309 digits),
/// and an overflow as what it is (`more than 1.8e308`, not `inf`).
fn short_number(v: f64) -> String {
    if v.is_infinite() {
        "more than 1.8e308".into()
    } else if v.abs() < 1e9 {
        format!("{}", (v * 10.0).round() / 10.0)
    } else {
        format!("{v:e}")
    }
}

/// A labelled ground-truth region.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub label: String,
    /// Closed polygon (the last point joins the first; not repeated).
    pub polygon: Vec<DVec2>,
}

impl Region {
    /// Whether `p` lies inside the polygon (even-odd rule).
    pub fn contains(&self, p: DVec2) -> bool {
        point_in_polygon(p, &self.polygon)
    }
}

/// A checked world: every coordinate finite, polygons with at least 3 points, the start pose in
/// free space. Built only through [`World::from_spec`] (or [`World::from_json`]).
#[derive(Debug, Clone)]
pub struct World {
    pub name: String,
    pub description: String,
    /// Polylines in cm (a closed one repeats its first point).
    pub walls: Vec<Vec<DVec2>>,
    /// Closed polygons in cm (without a repeated first point).
    pub obstacles: Vec<Vec<DVec2>>,
    pub start: Pose,
    pub regions: Vec<Region>,
    body_radius_cm: f64,
    index: SegmentIndex,
    /// The flood fill's grid, checked when the world was made.
    grid: FloodGrid,
    /// The free space, filled when first asked for: opening or editing a world in the page
    /// draws it without waiting for the fill.
    free: OnceLock<FreeSpace>,
}

impl World {
    /// Parse and check a world file with the default body radius.
    pub fn from_json(text: &str) -> Result<World, WorldError> {
        Self::from_json_with_radius(text, DEFAULT_BODY_RADIUS_CM)
    }

    /// Parse and check a world file for a robot of the given body radius.
    pub fn from_json_with_radius(text: &str, body_radius_cm: f64) -> Result<World, WorldError> {
        Self::from_spec(parse_spec(text)?, body_radius_cm)
    }

    /// The one constructor: turn a raw spec into a checked world.
    pub fn from_spec(spec: WorldSpec, body_radius_cm: f64) -> Result<World, WorldError> {
        if !(body_radius_cm.is_finite() && body_radius_cm > 0.0) {
            return Err(WorldError::BadRadius {
                found: body_radius_cm,
            });
        }
        if spec.schema_version != SCHEMA_VERSION {
            return Err(WorldError::SchemaVersion {
                expected: SCHEMA_VERSION,
                found: spec.schema_version,
            });
        }
        if spec.units != "cm" {
            return Err(WorldError::Units { found: spec.units });
        }
        let mut walls = Vec::with_capacity(spec.walls.len());
        for (i, line) in spec.walls.iter().enumerate() {
            walls.push(points(line, &format!("walls[{i}]"), 2)?);
        }
        let mut obstacles = Vec::with_capacity(spec.obstacles.len());
        for (i, poly) in spec.obstacles.iter().enumerate() {
            obstacles.push(closed_polygon(poly, &format!("obstacles[{i}]"))?);
        }
        if walls.is_empty() && obstacles.is_empty() {
            return Err(WorldError::Empty);
        }
        let mut regions = Vec::with_capacity(spec.regions.len());
        for (i, r) in spec.regions.iter().enumerate() {
            if r.label.trim().is_empty() {
                return Err(WorldError::EmptyLabel {
                    path: format!("regions[{i}].label"),
                });
            }
            regions.push(Region {
                label: r.label.clone(),
                polygon: closed_polygon(&r.polygon, &format!("regions[{i}].polygon"))?,
            });
        }
        let StartSpec {
            x_cm,
            y_cm,
            heading_deg,
        } = spec.start;
        for (v, key) in [(x_cm, "x_cm"), (y_cm, "y_cm"), (heading_deg, "heading_deg")] {
            if !v.is_finite() {
                return Err(WorldError::NonFinite {
                    path: format!("start.{key}"),
                });
            }
        }
        let start = Pose::new(x_cm, y_cm, heading_deg.to_radians());

        let segments = segments_of(&walls, &obstacles);
        // The extent is checked before the index is built, so that no size of world can make
        // either allocate more than their cell cap.
        let (lo, hi) = segment_bounds(&segments);
        FloodGrid::covering(lo, hi, start.position(), body_radius_cm)?;
        let index = SegmentIndex::new(segments);
        // The fill's grid, over the index's bounds.
        let (lo, hi) = index.bounds();
        let grid = FloodGrid::covering(lo, hi, start.position(), body_radius_cm)?;
        let clearance = index
            .nearest_distance(start.position(), f64::INFINITY)
            .unwrap_or(f64::INFINITY);
        let inside_obstacle = obstacles
            .iter()
            .any(|o| point_in_polygon(start.position(), o));
        if clearance < body_radius_cm || inside_obstacle {
            return Err(WorldError::StartNotFree {
                x_cm,
                y_cm,
                clearance_cm: clearance,
                radius_cm: body_radius_cm,
            });
        }
        Ok(World {
            name: spec.name,
            description: spec.description,
            walls,
            obstacles,
            start,
            regions,
            body_radius_cm,
            index,
            grid,
            free: OnceLock::new(),
        })
    }

    /// The spec this world was made from (for saving an edited world).
    pub fn to_spec(&self) -> WorldSpec {
        let pts = |v: &[DVec2]| v.iter().map(|p| PointSpec([p.x, p.y])).collect::<Vec<_>>();
        WorldSpec {
            schema_version: SCHEMA_VERSION,
            name: self.name.clone(),
            description: self.description.clone(),
            units: "cm".into(),
            walls: self.walls.iter().map(|w| pts(w)).collect(),
            obstacles: self.obstacles.iter().map(|o| pts(o)).collect(),
            start: StartSpec {
                x_cm: self.start.x_cm,
                y_cm: self.start.y_cm,
                heading_deg: self.start.heading_rad.to_degrees(),
            },
            regions: self
                .regions
                .iter()
                .map(|r| RegionSpec {
                    label: r.label.clone(),
                    polygon: pts(&r.polygon),
                })
                .collect(),
        }
    }

    /// Pretty JSON in the world-file schema.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.to_spec()).unwrap_or_default()
    }

    /// The spatial index over every wall and obstacle edge.
    pub fn index(&self) -> &SegmentIndex {
        &self.index
    }

    /// The free space (reachable from the start, at least the body radius from every edge).
    pub fn free_space(&self) -> &FreeSpace {
        self.free.get_or_init(|| {
            FreeSpace::fill(
                self.grid,
                &self.index,
                self.start.position(),
                self.body_radius_cm,
            )
        })
    }

    pub fn body_radius_cm(&self) -> f64 {
        self.body_radius_cm
    }

    /// Bounding box of all geometry (min, max) in cm.
    pub fn bounds(&self) -> (DVec2, DVec2) {
        self.index.bounds()
    }

    /// The label of the first region containing `p`, if any.
    pub fn region_at(&self, p: DVec2) -> Option<&str> {
        self.regions
            .iter()
            .find(|r| r.contains(p))
            .map(|r| r.label.as_str())
    }

    /// Distinct region labels, sorted.
    pub fn region_labels(&self) -> Vec<String> {
        let mut v: Vec<String> = self.regions.iter().map(|r| r.label.clone()).collect();
        crate::order::sort(&mut v);
        v.dedup();
        v
    }
}

/// Parse the JSON into the raw spec, naming the JSON path of any error.
pub fn parse_spec(text: &str) -> Result<WorldSpec, WorldError> {
    Ok(crate::json::from_text(text)?)
}

fn points(v: &[PointSpec], path: &str, min: usize) -> Result<Vec<DVec2>, WorldError> {
    if v.len() < min {
        return Err(WorldError::TooFewPoints {
            path: path.to_string(),
            min: min as u32,
            found: v.len() as u32,
        });
    }
    v.iter()
        .enumerate()
        .map(|(j, p)| {
            if p.0.iter().all(|c| c.is_finite()) {
                Ok(DVec2::new(p.0[0], p.0[1]))
            } else {
                Err(WorldError::NonFinite {
                    path: format!("{path}[{j}]"),
                })
            }
        })
        .collect()
}

/// A closed polygon: at least 3 distinct points; a repeated first point is tolerated and dropped.
fn closed_polygon(v: &[PointSpec], path: &str) -> Result<Vec<DVec2>, WorldError> {
    let mut pts = points(v, path, 0)?;
    if pts.len() > 1 && pts.first() == pts.last() {
        pts.pop();
    }
    if pts.len() < 3 {
        return Err(WorldError::TooFewPoints {
            path: path.to_string(),
            min: 3,
            found: pts.len() as u32,
        });
    }
    Ok(pts)
}

/// Every wall segment and obstacle edge.
pub fn segments_of(walls: &[Vec<DVec2>], obstacles: &[Vec<DVec2>]) -> Vec<Segment> {
    let mut segs = Vec::new();
    for w in walls {
        for pair in w.windows(2) {
            if pair[0] != pair[1] {
                segs.push(Segment {
                    a: pair[0],
                    b: pair[1],
                });
            }
        }
    }
    for o in obstacles {
        for i in 0..o.len() {
            let (a, b) = (o[i], o[(i + 1) % o.len()]);
            if a != b {
                segs.push(Segment { a, b });
            }
        }
    }
    segs
}

/// The bounding box (min, max) of the segments' end points (zero when there are none).
fn segment_bounds(segments: &[Segment]) -> (DVec2, DVec2) {
    if segments.is_empty() {
        return (DVec2::ZERO, DVec2::ZERO);
    }
    segments.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), s| (lo.min(s.a).min(s.b), hi.max(s.a).max(s.b)),
    )
}

/// Even-odd point in polygon test.
pub fn point_in_polygon(p: DVec2, poly: &[DVec2]) -> bool {
    let mut inside = false;
    let n = poly.len();
    if n < 3 {
        return false;
    }
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (poly[i], poly[j]);
        if (a.y > p.y) != (b.y > p.y) {
            let x = a.x + (p.y - a.y) * (b.x - a.x) / (b.y - a.y);
            if p.x < x {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    const ROOM: &str = r#"{ "schema_version": 1, "name": "room", "description": "a room", "units": "cm",
      "walls": [ [[0,0],[500,0],[500,400],[0,400],[0,0]] ],
      "obstacles": [ [[200,150],[300,150],[300,250],[200,250]] ],
      "start": { "x_cm": 100, "y_cm": 100, "heading_deg": 0 },
      "regions": [ { "label": "corner", "polygon": [[0,0],[100,0],[100,100],[0,100]] } ] }"#;

    fn err(text: &str) -> String {
        match World::from_json(text) {
            Ok(_) => panic!("expected an error for {text}"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn parses_the_issue_example() {
        let w = World::from_json(ROOM).expect("valid world");
        assert_eq!(w.name, "room");
        assert_eq!(w.walls[0].len(), 5);
        assert_eq!(w.obstacles[0].len(), 4);
        assert_eq!(w.index().segments().len(), 8);
        assert_eq!(w.region_at(DVec2::new(50.0, 50.0)), Some("corner"));
        assert_eq!(w.region_at(DVec2::new(450.0, 350.0)), None);
        assert!(w.free_space().contains(DVec2::new(100.0, 100.0)));
        // inside the obstacle: not free
        assert!(!w.free_space().contains(DVec2::new(250.0, 200.0)));
        // too close to a wall
        assert!(!w.free_space().contains(DVec2::new(10.0, 200.0)));
    }

    #[test]
    fn json_round_trip_keeps_the_world() {
        let w = World::from_json(ROOM).expect("valid world");
        let again = World::from_json(&w.to_json()).expect("round trip");
        assert_eq!(w.to_spec(), again.to_spec());
    }

    #[test]
    fn malformed_point_names_its_path() {
        let bad = ROOM.replace("[500,400]", "[500,\"x\"]");
        let e = err(&bad);
        assert!(e.starts_with("walls[0][2]: "), "{e}");
        assert!(e.contains("expected [x, y] numbers"), "{e}");
        let bad = ROOM.replace("[500,400]", "[500]");
        assert!(err(&bad).starts_with("walls[0][2]: "));
    }

    #[test]
    fn unknown_key_is_rejected_by_name() {
        let bad = ROOM.replace("\"units\"", "\"colour\": 3, \"units\"");
        let e = err(&bad);
        assert!(e.contains("unknown field `colour`"), "{e}");
    }

    #[test]
    fn checks_start_polygons_and_units() {
        let e = err(&ROOM.replace(
            "\"x_cm\": 100, \"y_cm\": 100",
            "\"x_cm\": 250, \"y_cm\": 200",
        ));
        assert!(
            e.starts_with("start: the pose (250, 200) is not in free space"),
            "{e}"
        );
        let e = err(&ROOM.replace("\"x_cm\": 100", "\"x_cm\": 10"));
        assert!(e.contains("nearest edge 10.0 cm"), "{e}");
        let e = err(&ROOM.replace(
            "[[200,150],[300,150],[300,250],[200,250]]",
            "[[200,150],[300,150],[200,150]]",
        ));
        assert_eq!(e, "obstacles[0]: expected at least 3 points, found 2");
        let e = err(&ROOM.replace("\"cm\"", "\"mm\""));
        assert_eq!(e, "units: expected \"cm\", found \"mm\"");
        let e = err(&ROOM.replace("\"schema_version\": 1", "\"schema_version\": 2"));
        assert_eq!(e, "schema_version: expected 1, found 2");
        let e = err(&ROOM.replace("\"x_cm\": 100", "\"x_cm\": 1e999"));
        assert_eq!(e, "not valid JSON: number out of range (line 4, column 30)");
    }

    #[test]
    fn optional_keys_may_be_missing() {
        let minimal = r#"{"schema_version":1,"name":"m","units":"cm",
          "walls":[[[0,0],[300,0],[300,300],[0,300],[0,0]]],
          "start":{"x_cm":150,"y_cm":150,"heading_deg":90}}"#;
        let w = World::from_json(minimal).expect("minimal world");
        assert!(w.obstacles.is_empty() && w.regions.is_empty());
        assert!((w.start.heading_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
    }

    /// A square room of `side_cm` with the start in its middle, as in a file (about 200 bytes).
    fn square_room(side_cm: f64) -> String {
        format!(
            r#"{{"schema_version":1,"name":"big","units":"cm",
              "walls":[[[0,0],[{side_cm},0],[{side_cm},{side_cm}],[0,{side_cm}],[0,0]]],
              "start":{{"x_cm":{h},"y_cm":{h},"heading_deg":0}}}}"#,
            h = side_cm / 2.0
        )
    }

    #[test]
    fn a_world_too_large_for_the_free_space_grid_is_refused_by_its_extent() {
        // 10 km square: 4e10 cells of 5 cm, refused before any grid is allocated.
        let text = square_room(1e6);
        assert!(text.len() < 350, "{}", text.len());
        match World::from_json(&text) {
            Err(WorldError::TooLarge {
                width_cm,
                height_cm,
                cell_cm,
                cells,
                max_cells,
            }) => {
                assert_eq!((width_cm, height_cm, cell_cm), (1e6, 1e6, 5.0));
                assert_eq!(cells, 200_002.0 * 200_002.0);
                assert_eq!(max_cells, 1 << 22);
            }
            other => panic!("expected TooLarge, got {other:?}"),
        }
        assert_eq!(
            err(&text),
            "walls/obstacles/start: the world spans 1000000 x 1000000 cm, which needs \
             4.0000800004e10 free-space cells of 5 cm; expected at most 4194304 (2^22, e.g. a \
             102 m square room)"
        );
        // The largest square room that fits: 102 m is 2042 x 2042 cells with the margin; 103 m
        // is 2062 x 2062, over 2^22.
        let w = World::from_json(&square_room(10_200.0)).expect("102 m fits");
        assert!(
            w.free_space().cell_count() > 4_000_000,
            "{}",
            w.free_space().cell_count()
        );
        assert!(matches!(
            World::from_json(&square_room(10_300.0)),
            Err(WorldError::TooLarge { .. })
        ));
        // A smaller body radius means smaller cells: the same room is refused at 1 cm.
        assert!(matches!(
            World::from_json_with_radius(&square_room(5_000.0), 1.0),
            Err(WorldError::TooLarge { cell_cm, .. }) if cell_cm == 1.0
        ));
    }

    #[test]
    fn a_wall_to_1e308_is_refused_not_an_overflow() {
        for far in ["[1e308,0]", "[-1e308,0]", "[0,1.7976931348623157e308]"] {
            let text = ROOM.replace("[500,0]", far);
            let e = err(&text);
            assert!(
                e.starts_with("walls/obstacles/start: the world spans ")
                    && e.contains("expected at most 4194304"),
                "{far}: {e}"
            );
        }
        // From -1e308 to 1e308 the span itself overflows to infinity.
        let text = ROOM.replace("[0,0],[500,0]", "[-1e308,0],[1e308,0]");
        assert_eq!(
            err(&text),
            "walls/obstacles/start: the world spans more than 1.8e308 x 400 cm, which needs more \
             than 1.8e308 free-space cells of 5 cm; expected at most 4194304 (2^22, e.g. a 102 m \
             square room)"
        );
    }
}
