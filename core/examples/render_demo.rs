//! Draws every figure of `sonarmap_core::render` from synthetic data into `/tmp/render_demo/`
//! (or the folder given as the first argument), to look at them.
//!
//! ```sh
//! cargo run -p sonarmap-core --example render_demo
//! ```

use std::error::Error;
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use sonarmap_core::geom::DVec2;
use sonarmap_core::render::figures::{self, TransitionPanel};
use sonarmap_core::render::{encode_png, new_pixmap, scene, Pixmap};
use sonarmap_core::rng::SimRng;

const SENSORS: usize = 12;
const STEPS: usize = 4;
const MAX_RANGE_CM: f64 = 250.0;

fn save(dir: &Path, name: &str, pixmap: &Pixmap) -> Result<(), Box<dyn Error>> {
    let path = dir.join(name);
    std::fs::write(&path, encode_png(pixmap)?)?;
    println!(
        "{} ({}×{})",
        path.display(),
        pixmap.width(),
        pixmap.height()
    );
    Ok(())
}

fn bearings_deg() -> Vec<f64> {
    (0..SENSORS).map(|s| 30.0 * s as f64).collect()
}

/// A world shaped like the paper's Fig. 4: a room with a T-shaped corridor and a box in it.
fn world() -> (Vec<Vec<DVec2>>, Vec<Vec<DVec2>>) {
    let v = |x: f64, y: f64| DVec2::new(x, y);
    let outer = vec![
        v(0.0, 0.0),
        v(900.0, 0.0),
        v(900.0, 600.0),
        v(0.0, 600.0),
        v(0.0, 0.0),
    ];
    let inner_left = vec![v(0.0, 250.0), v(350.0, 250.0), v(350.0, 420.0)];
    let inner_right = vec![v(900.0, 250.0), v(550.0, 250.0), v(550.0, 420.0)];
    let obstacle = vec![
        v(180.0, 80.0),
        v(300.0, 80.0),
        v(300.0, 160.0),
        v(180.0, 160.0),
    ];
    let pillar = vec![
        v(700.0, 450.0),
        v(760.0, 450.0),
        v(760.0, 510.0),
        v(700.0, 510.0),
    ];
    (vec![outer, inner_left, inner_right], vec![obstacle, pillar])
}

/// All wall and obstacle edges as segments.
fn segments(walls: &[Vec<DVec2>], obstacles: &[Vec<DVec2>]) -> Vec<(DVec2, DVec2)> {
    let mut segs = Vec::new();
    for w in walls {
        segs.extend(w.windows(2).map(|p| (p[0], p[1])));
    }
    for o in obstacles {
        for i in 0..o.len() {
            segs.push((o[i], o[(i + 1) % o.len()]));
        }
    }
    segs
}

/// Distance along a ray to the nearest segment, capped at `max`.
fn cast(origin: DVec2, dir: DVec2, segs: &[(DVec2, DVec2)], max: f64) -> f64 {
    let mut best = max;
    for &(a, b) in segs {
        let e = b - a;
        let denom = dir.perp_dot(e);
        if denom.abs() < 1e-12 {
            continue;
        }
        let t = (a - origin).perp_dot(e) / denom;
        let u = (a - origin).perp_dot(dir) / denom;
        if t > 0.0 && (0.0..=1.0).contains(&u) {
            best = best.min(t);
        }
    }
    best
}

fn main() -> Result<(), Box<dyn Error>> {
    let dir = std::env::args()
        .nth(1)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("/tmp/render_demo"));
    std::fs::create_dir_all(&dir)?;
    // One generator for every figure, drawn from in this order.
    let mut rng = SimRng::seed_from_u64(5);

    let cumulative = demo_cumulative(&mut rng);
    let kept = cumulative
        .iter()
        .position(|&c| c >= 0.8)
        .map_or(0, |i| i + 1);
    save(
        &dir,
        "fig5_cumulative.png",
        &figures::fig5_cumulative(&cumulative, 0.8, kept)?,
    )?;
    let components = demo_components();
    save(
        &dir,
        "fig6_components.png",
        &figures::fig6_components(&components, &[0, 2, 6], SENSORS, STEPS, &bearings_deg())?,
    )?;
    let (walls, obstacles) = world();
    let fig7_panels = demo_fig7_panels(&mut rng);
    save(
        &dir,
        "fig7_states.png",
        &scene::fig7_states(&walls, &obstacles, &fig7_panels, 80.0)?,
    )?;
    let ring_panels = demo_ring_panels();
    save(
        &dir,
        "ring_pattern.png",
        &figures::ring_pattern(&ring_panels, &bearings_deg(), MAX_RANGE_CM)?,
    )?;
    let actions: Vec<String> = ["−90°", "−60°", "−30°", "0°", "+30°", "+60°", "+90°"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    save(
        &dir,
        "fig8_transitions.png",
        &figures::fig8_transitions(&demo_fig8_panels(&mut rng, &actions))?,
    )?;
    let scene = demo_scene(&mut rng, &walls, &obstacles, &fig7_panels[1].1)?;
    save(&dir, "scene.png", &scene)?;

    // Bigger inputs, to check that layouts scale: few components, many panels, many next states.
    save(
        &dir,
        "fig5_few.png",
        &figures::fig5_cumulative(&[0.41, 0.63, 0.77, 0.86, 0.92, 0.96, 0.99, 1.0], 0.8, 4)?,
    )?;
    let many_picks: Vec<usize> = (0..6).collect();
    save(
        &dir,
        "fig6_many.png",
        &figures::fig6_components(&components, &many_picks, SENSORS, STEPS, &bearings_deg())?,
    )?;
    let wide = wide_fig8_panels(&mut rng, &actions);
    save(&dir, "fig8_wide.png", &figures::fig8_transitions(&wide)?)?;
    let sixteen: Vec<(String, Vec<Vec<f64>>)> = (0..16)
        .map(|k| {
            let (name, r) = &ring_panels[k % ring_panels.len()];
            (format!("{name} #{k}"), r.clone())
        })
        .collect();
    save(
        &dir,
        "ring_pattern_16.png",
        &figures::ring_pattern(&sixteen, &bearings_deg(), MAX_RANGE_CM)?,
    )?;
    let nine: Vec<(String, Vec<(DVec2, f64)>)> = (0..9)
        .map(|k| {
            (
                format!("State {}", k + 1),
                fig7_panels[k % fig7_panels.len()].1.clone(),
            )
        })
        .collect();
    save(
        &dir,
        "fig7_nine.png",
        &scene::fig7_states(&walls, &obstacles, &nine, 80.0)?,
    )?;
    Ok(())
}

/// Fig. 5's input: cumulative shares of eigenvalues that decay like a real sonar PCA's, 48 of
/// them.
fn demo_cumulative(rng: &mut SimRng) -> Vec<f64> {
    let eig: Vec<f64> = (0..SENSORS * STEPS)
        .map(|i| libm::exp(-(i as f64) / 5.5) + 0.02 + 0.01 * rng.uniform())
        .collect();
    let total: f64 = eig.iter().sum();
    let mut acc = 0.0;
    eig.iter()
        .map(|e| {
            acc += e / total;
            acc
        })
        .collect()
}

/// Fig. 6's input: unit components with structure over bearing and time.
fn demo_components() -> Vec<Vec<f64>> {
    (0..10)
        .map(|j| {
            let mut v: Vec<f64> = (0..SENSORS * STEPS)
                .map(|i| {
                    let (t, s) = ((i / SENSORS) as f64, (i % SENSORS) as f64);
                    let b = s * PI / 6.0;
                    match j {
                        0 => libm::cos(b) + 0.05 * t,
                        2 => libm::cos(2.0 * b) * (1.0 - 0.15 * t),
                        6 => libm::sin(b) * (t - 1.5),
                        _ => libm::sin((j as f64 + 1.0) * b + t),
                    }
                })
                .collect();
            let norm = libm::sqrt(v.iter().map(|x| x * x).sum::<f64>());
            v.iter_mut().for_each(|x| *x /= norm);
            v
        })
        .collect()
}

/// Fig. 7's input: sequence starts of four "states" in the world.
fn demo_fig7_panels(rng: &mut SimRng) -> Vec<(String, Vec<(DVec2, f64)>)> {
    let mut starts_near = |center: DVec2, heading: f64, n: usize| -> Vec<(DVec2, f64)> {
        (0..n)
            .map(|_| {
                let p = center
                    + DVec2::new(
                        rng.uniform_range(-40.0, 40.0),
                        rng.uniform_range(-40.0, 40.0),
                    );
                (p, heading + rng.uniform_range(-0.2, 0.2))
            })
            .collect()
    };
    vec![
        ("State 3: approaching a corner".to_string(), {
            let mut s = starts_near(DVec2::new(780.0, 120.0), -0.6, 12);
            s.extend(starts_near(DVec2::new(120.0, 480.0), 2.4, 9));
            s
        }),
        (
            "State 4: corridor, heading east".to_string(),
            starts_near(DVec2::new(450.0, 520.0), 0.0, 18),
        ),
        (
            "State 10: T-junction".to_string(),
            starts_near(DVec2::new(450.0, 330.0), -PI / 2.0, 14),
        ),
        (
            "State 12: open space".to_string(),
            starts_near(DVec2::new(520.0, 120.0), 2.0, 16),
        ),
    ]
}

/// Fig. 7 without poses: mean sonar rings of four made-up states.
fn demo_ring_panels() -> Vec<(String, Vec<Vec<f64>>)> {
    let ring = |f: &dyn Fn(f64, usize) -> f64| -> Vec<Vec<f64>> {
        (0..STEPS)
            .map(|t| {
                (0..SENSORS)
                    .map(|s| f(s as f64 * PI / 6.0, t).clamp(15.0, MAX_RANGE_CM))
                    .collect()
            })
            .collect()
    };
    let side = |b: f64, d: f64| d / libm::fabs(libm::sin(b)).max(1e-3);
    vec![
        ("State 1: corridor".to_string(), ring(&|b, _| side(b, 60.0))),
        (
            "State 2: approaching a wall".to_string(),
            ring(&|b, t| (200.0 - 40.0 * t as f64) / libm::cos(b).max(1e-3)),
        ),
        (
            "State 5: corner on the left".to_string(),
            ring(&|b, t| {
                let front = (180.0 - 35.0 * t as f64) / libm::cos(b).max(1e-3);
                let left = 50.0 / libm::sin(b).max(1e-3);
                front.min(left)
            }),
        ),
        (
            "State 7: wall on the right".to_string(),
            ring(&|b, _| 70.0 / (-libm::sin(b)).max(1e-3)),
        ),
    ]
}

/// Fig. 8's input: three states' transition probabilities, some actions never tried.
fn demo_fig8_panels(rng: &mut SimRng, actions: &[String]) -> Vec<TransitionPanel> {
    let mut panel = |state: u32, next: Vec<u32>, unknown: &[usize]| {
        let probs = (0..actions.len())
            .map(|a| {
                if unknown.contains(&a) {
                    return vec![None; next.len()];
                }
                let w: Vec<f64> = (0..next.len())
                    .map(|k| {
                        let peak = (a + k) % next.len() == 0;
                        if peak {
                            3.0
                        } else if rng.chance(0.5) {
                            rng.uniform()
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let sum: f64 = w.iter().sum();
                w.iter().map(|x| Some(x / sum)).collect()
            })
            .collect();
        TransitionPanel {
            state,
            action_labels: actions.to_vec(),
            next_states: next,
            probs,
        }
    };
    vec![
        panel(3, vec![1, 3, 4, 8, 10], &[]),
        panel(4, vec![2, 4, 7, 10, 12, 15], &[0, 6]),
        panel(10, vec![3, 5, 10], &[5]),
    ]
}

/// The world view as the browser draws it: regions, walls, a wandering trajectory coloured by
/// state, the robot with its sonar at the end, and the sequences of `starts`.
fn demo_scene(
    rng: &mut SimRng,
    walls: &[Vec<DVec2>],
    obstacles: &[Vec<DVec2>],
    starts: &[(DVec2, f64)],
) -> Result<Pixmap, Box<dyn Error>> {
    let (w, h) = (900, 620);
    let mut pm = new_pixmap(w, h, [255, 255, 255, 255])?;
    let view = scene::View::fit(DVec2::new(0.0, 0.0), DVec2::new(900.0, 600.0), w, h, 30.0);
    let regions = vec![
        (
            "west wing".to_string(),
            vec![
                DVec2::new(0.0, 250.0),
                DVec2::new(350.0, 250.0),
                DVec2::new(350.0, 600.0),
                DVec2::new(0.0, 600.0),
            ],
        ),
        (
            "hall".to_string(),
            vec![
                DVec2::new(0.0, 0.0),
                DVec2::new(900.0, 0.0),
                DVec2::new(900.0, 250.0),
                DVec2::new(0.0, 250.0),
            ],
        ),
    ];
    scene::draw_regions(&mut pm, &view, &regions);
    scene::draw_walls(&mut pm, &view, walls, obstacles);
    let segs = segments(walls, obstacles);
    let (traj, colors, (p, heading)) = wander(rng, &segs);
    scene::draw_trajectory(&mut pm, &view, &traj, Some(&colors));
    let bearings_rad: Vec<f64> = bearings_deg().iter().map(|d| d.to_radians()).collect();
    let readings: Vec<f64> = bearings_rad
        .iter()
        .map(|b| {
            cast(
                p,
                DVec2::new(libm::cos(heading + b), libm::sin(heading + b)),
                &segs,
                MAX_RANGE_CM,
            )
        })
        .collect();
    scene::draw_sonar(
        &mut pm,
        &view,
        (p, heading),
        &bearings_rad,
        &readings,
        0.45,
        MAX_RANGE_CM,
    );
    scene::draw_robot(&mut pm, &view, (p, heading), 20.0);
    scene::draw_sequences(&mut pm, &view, starts, 80.0, [214, 39, 40, 255]);
    scene::draw_scale_bar(&mut pm, &view);
    Ok(pm)
}

/// 120 steps of a random walk among `segs` that turns away from walls: the points, a colour per
/// step (one state every 4 steps) and the final pose.
fn wander(rng: &mut SimRng, segs: &[(DVec2, DVec2)]) -> (Vec<DVec2>, Vec<[u8; 4]>, (DVec2, f64)) {
    let mut p = DVec2::new(450.0, 180.0);
    let mut heading = 2.6f64;
    let mut traj = vec![p];
    let mut colors = Vec::new();
    let palette = scene::state_palette(6);
    for i in 0..120 {
        let ahead = cast(
            p,
            DVec2::new(libm::cos(heading), libm::sin(heading)),
            segs,
            MAX_RANGE_CM,
        );
        if ahead < 50.0 {
            heading += if rng.chance(0.5) { PI / 2.0 } else { -PI / 2.0 };
            continue;
        }
        if i % 4 == 0 {
            heading += [-PI / 6.0, 0.0, PI / 6.0][rng.below(3) as usize];
        }
        p += 20.0 * DVec2::new(libm::cos(heading), libm::sin(heading));
        traj.push(p);
        colors.push(palette[(i / 4) % palette.len()]);
    }
    (traj, colors, (p, heading))
}

/// Five states with 14 next states each (every fifth action never tried), for a wide Fig. 8.
fn wide_fig8_panels(rng: &mut SimRng, actions: &[String]) -> Vec<TransitionPanel> {
    let mut wide = Vec::new();
    for s in 0..5u32 {
        let next: Vec<u32> = (0..14).map(|k| (s * 7 + k * 3) % 40).collect();
        let probs = (0..7)
            .map(|a| {
                if (a + s as usize) % 5 == 0 {
                    return vec![None; next.len()];
                }
                let w: Vec<f64> = (0..next.len())
                    .map(|k| {
                        if (k + a) % 6 == 0 {
                            1.0 + rng.uniform()
                        } else {
                            0.0
                        }
                    })
                    .collect();
                let sum: f64 = w.iter().sum();
                w.iter().map(|x| Some(x / sum)).collect()
            })
            .collect();
        wide.push(TransitionPanel {
            state: s * 11 + 2,
            action_labels: actions.to_vec(),
            next_states: next,
            probs,
        });
    }
    wide
}
