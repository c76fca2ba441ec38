//! The paper's figures from a dataset and its map (shared by `sonarmap report` and the browser):
//! Fig. 5 (cumulative contribution), Fig. 6 (component vectors as r × m maps), Fig. 7 (states on
//! the world, or their mean sonar rings without poses) and Fig. 8 (transition probabilities).

use crate::dataset::Dataset;
use crate::geom::DVec2;
use crate::learn::Map;
#[cfg(feature = "png")]
use crate::render::encode_png;
use crate::render::figures::{self, TransitionPanel};
use crate::render::scene;
use crate::render::{Pixmap, RenderError};
use crate::world::World;
use serde::Serialize;

/// How many states Fig. 7 and Fig. 8 show (the largest ones).
pub const STATES_SHOWN: usize = 6;

/// The paper's Fig. 6 shows the 1st, 3rd and 7th components (0-based picks).
pub const COMPONENT_PICKS: [usize; 3] = [0, 2, 6];

/// The four figures as PNG bytes.
#[derive(Debug, Clone)]
pub struct Figures {
    pub fig5: Vec<u8>,
    pub fig6: Vec<u8>,
    pub fig7: Vec<u8>,
    pub fig8: Vec<u8>,
}

/// The states shown in Fig. 7/8: the largest, ties by id.
pub fn shown_states(map: &Map, n: usize) -> Vec<u32> {
    let mut ids: Vec<(u32, u32)> = map.states.iter().map(|s| (s.members, s.id)).collect();
    crate::order::sort_by(&mut ids, |a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)));
    ids.into_iter().take(n).map(|x| x.1).collect()
}

/// The 80 % line of the page's Fig. 5 panel: the variance threshold, or the cumulative share of
/// a fixed k. (`fig5` draws 0.8 for a fixed k.)
pub fn variance_line(map: &Map) -> f64 {
    match map.settings.selection {
        crate::learn::ComponentSelection::Variance(t) => t,
        crate::learn::ComponentSelection::Fixed(k) => map
            .pca
            .cumulative
            .get((k as usize).saturating_sub(1))
            .copied()
            .unwrap_or(1.0),
    }
}

/// A state as the page's state list shows it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StateRow {
    pub id: u32,
    pub members: u32,
    pub spread: f64,
    pub exemplars: Vec<u32>,
}

/// The map's states, in map order (largest first).
pub fn state_rows(map: &Map) -> Vec<StateRow> {
    map.states
        .iter()
        .map(|s| StateRow {
            id: s.id,
            members: s.members,
            spread: s.spread,
            exemplars: s.exemplars.clone(),
        })
        .collect()
}

/// A transition of the map's graph.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EdgeRow {
    pub from: u32,
    pub action: u32,
    pub to: u32,
    pub count: u32,
    /// `Pr(to | from, action)`.
    pub p: f64,
}

/// Every transition with `Pr(s, a, s') >= min_p`, in `(from, action, to)` order.
pub fn edges(map: &Map, min_p: f64) -> Vec<EdgeRow> {
    let g = &map.graph;
    let mut out = Vec::new();
    for (s, a) in g.observed_rows() {
        for (to, p) in g.row(s, a).unwrap_or_default() {
            if p >= min_p {
                out.push(EdgeRow {
                    from: s,
                    action: a,
                    to,
                    count: g.count(s, a, to),
                    p,
                });
            }
        }
    }
    out
}

/// Fig. 5.
pub fn fig5(map: &Map) -> Result<Pixmap, RenderError> {
    let threshold = match map.settings.selection {
        crate::learn::ComponentSelection::Variance(v) => v,
        crate::learn::ComponentSelection::Fixed(_) => 0.8,
    };
    figures::fig5_cumulative(&map.pca.cumulative, threshold, map.pca.kept())
}

/// Fig. 6 for the given 0-based component picks.
pub fn fig6(map: &Map, picks: &[usize]) -> Result<Pixmap, RenderError> {
    let picks: Vec<usize> = picks
        .iter()
        .copied()
        .filter(|&p| p < map.pca.kept())
        .collect();
    let picks = if picks.is_empty() { vec![0] } else { picks };
    figures::fig6_components(
        &map.pca.components,
        &picks,
        map.layout.bearings_deg.len(),
        map.layout.steps as usize,
        &map.layout.bearings_deg,
    )
}

/// Fig. 7: each shown state's sequences on the world (start points and trajectories), or, when
/// the data has no poses or no world is given, each state's mean sonar ring.
pub fn fig7(
    dataset: &Dataset,
    assignments: &[u32],
    world: Option<&World>,
    states: &[u32],
) -> Result<Pixmap, RenderError> {
    let has_poses = dataset.meta().iter().all(|m| m.start_pose.is_some());
    match world.filter(|_| has_poses) {
        Some(w) => {
            let panels: Vec<(String, Vec<(DVec2, f64)>)> = states
                .iter()
                .map(|&s| {
                    let starts: Vec<(DVec2, f64)> = dataset
                        .meta()
                        .iter()
                        .zip(assignments)
                        .filter(|(_, &a)| a == s)
                        .filter_map(|(m, _)| m.start_pose.map(|p| (p.position(), p.heading_rad)))
                        .collect();
                    (format!("State {s} ({} seq.)", starts.len()), starts)
                })
                .collect();
            let length = (dataset.steps.saturating_sub(1)) as f64 * dataset.step_cm;
            scene::fig7_states(&w.walls, &w.obstacles, &panels, length)
        }
        None => {
            let r = dataset.sensors();
            let m = dataset.steps as usize;
            let panels: Vec<(String, Vec<Vec<f64>>)> = states
                .iter()
                .map(|&s| {
                    let mut sum = vec![vec![0.0; r]; m];
                    let mut n = 0usize;
                    for (i, &a) in assignments.iter().enumerate() {
                        if a == s {
                            n += 1;
                            for (t, snap) in dataset.sequence(i).chunks(r).enumerate() {
                                for (acc, v) in sum[t].iter_mut().zip(snap) {
                                    *acc += v;
                                }
                            }
                        }
                    }
                    let d = n.max(1) as f64;
                    for snap in &mut sum {
                        for v in snap.iter_mut() {
                            *v /= d;
                        }
                    }
                    (format!("State {s} ({n} seq.)"), sum)
                })
                .collect();
            figures::ring_pattern(&panels, &dataset.bearings_deg, dataset.max_range_cm)
        }
    }
}

/// Fig. 7 of exemplars: for each chosen state, its exemplar sequences on the world (states
/// outside the map are left out; exemplars without a start pose too).
pub fn fig7_exemplars(
    map: &Map,
    dataset: &Dataset,
    world: &World,
    states: &[u32],
) -> Result<Pixmap, RenderError> {
    let panels: Vec<(String, Vec<(DVec2, f64)>)> = states
        .iter()
        .filter_map(|&s| map.states.get(s as usize))
        .map(|st| {
            let starts = dataset.start_rays(&st.exemplars);
            (
                format!("State {} ({} exemplars)", st.id, starts.len()),
                starts,
            )
        })
        .collect();
    scene::fig7_states(
        &world.walls,
        &world.obstacles,
        &panels,
        dataset.sequence_length_cm(),
    )
}

/// The transition panel of one state: rows = the actions of the action table that occur in the
/// graph at all, columns = the next states reached from this state.
pub fn transition_panel(map: &Map, state: u32) -> TransitionPanel {
    let g = &map.graph;
    let used: Vec<u32> = (0..g.n_actions())
        .filter(|&a| (0..g.n_states()).any(|s| g.observations(s, a) > 0))
        .collect();
    let mut next: Vec<u32> = used
        .iter()
        .filter_map(|&a| g.row(state, a))
        .flatten()
        .map(|(to, _)| to)
        .collect();
    crate::order::sort(&mut next);
    next.dedup();
    let probs = used
        .iter()
        .map(|&a| match g.row(state, a) {
            None => vec![None; next.len()],
            Some(row) => next
                .iter()
                .map(|n| Some(row.iter().find(|(to, _)| to == n).map_or(0.0, |x| x.1)))
                .collect(),
        })
        .collect();
    let label = |a: u32| {
        map.layout
            .actions
            .iter()
            .find(|x| x.id == a)
            .map_or_else(|| format!("a{a}"), |x| x.label.clone())
    };
    TransitionPanel {
        state,
        action_labels: used.iter().map(|&a| label(a)).collect(),
        next_states: next,
        probs,
    }
}

/// Fig. 8 for the given states.
pub fn fig8(map: &Map, states: &[u32]) -> Result<Pixmap, RenderError> {
    let panels: Vec<TransitionPanel> = states.iter().map(|&s| transition_panel(map, s)).collect();
    figures::fig8_transitions(&panels)
}

/// All four figures, PNG-encoded (the `png` feature).
#[cfg(feature = "png")]
pub fn figures(
    dataset: &Dataset,
    map: &Map,
    assignments: &[u32],
    world: Option<&World>,
) -> Result<Figures, RenderError> {
    let states = shown_states(map, STATES_SHOWN);
    Ok(Figures {
        fig5: encode_png(&fig5(map)?)?,
        fig6: encode_png(&fig6(map, &COMPONENT_PICKS)?)?,
        fig7: encode_png(&fig7(dataset, assignments, world, &states)?)?,
        fig8: encode_png(&fig8(map, &states)?)?,
    })
}
