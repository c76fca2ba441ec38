//! The paper's figures from plain data, each returned as a finished [`Pixmap`].
//!
//! | function | paper | shows |
//! |---|---|---|
//! | [`fig5_cumulative`] | Fig. 5 / 10 | cumulative contribution rate of the principal components, the threshold and the number kept |
//! | [`fig6_components`] | Fig. 6 / 11 | chosen principal component vectors as sensor × time-step heatmaps |
//! | [`super::scene::fig7_states`] | Fig. 7 / 12 | sequence start points and trajectories of several states in the world |
//! | [`ring_pattern`] | Fig. 7 without poses | each state's mean sonar pattern as polar rings, one per snapshot |
//! | [`fig8_transitions`] | Fig. 8 | transition probabilities by action for several states |
//!
//! Inputs are plain numbers so these functions do not depend on the learning types; bad or empty
//! input draws a figure that says so instead of failing. The only error is an impossible image
//! size ([`RenderError::CanvasSize`]).

use tiny_skia::Pixmap;

use super::draw::{self, Marker, MarkerShape, Pen};
use super::plot::{
    self, Axes, Axis, Canvas, ColorScale, Corner, Heatmap, LegendEntry, LegendSymbol, RingAxes,
    Ticks,
};
use super::text::{self, Anchor};
use super::{PxRect, RenderError, Rgba};

/// Outer margin of every figure, in pixels.
const MARGIN: f32 = 10.0;

/// A bearing in degrees as a label: whole degrees when close, a real minus sign.
pub fn format_bearing_deg(deg: f64) -> String {
    let r = libm::round(deg);
    let s = if (deg - r).abs() < 0.05 {
        format!("{r:.0}°")
    } else {
        format!("{deg:.1}°")
    };
    let s = if s == "-0°" { "0°".to_string() } else { s };
    s.replacen('-', "\u{2212}", 1)
}

/// Converts fractions to percent unless the values already look like percent (above 1.5).
fn as_percent(values: &[f64]) -> Vec<f64> {
    let max = values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, f64::max);
    let k = if max > 1.5 { 1.0 } else { 100.0 };
    values.iter().map(|v| v * k).collect()
}

/// Fig. 5: cumulative contribution rate against the number of components.
///
/// `cumulative[i]` is the share of variance explained by components `1..=i+1`, as a fraction
/// (0..=1; values above 1.5 are taken as percent already). `threshold` is the cut-off (0.8 in the
/// paper) and `kept` the number of components kept (`k`, 1-based count). Per-component shares are
/// drawn as light bars under the cumulative curve.
pub fn fig5_cumulative(
    cumulative: &[f64],
    threshold: f64,
    kept: usize,
) -> Result<Pixmap, RenderError> {
    let mut c = Canvas::new(760, 480)?;
    let area = c.title(
        c.area().shrink(MARGIN),
        "Cumulative contribution rate of the principal components",
    );
    let cum = as_percent(cumulative);
    let thr = as_percent(&[threshold]).first().copied().unwrap_or(80.0);
    let p = cum.len();
    let x = Axis::new(0.4, p.max(1) as f64 + 0.6, "number of principal components")
        .with_ticks(component_ticks(p))
        .with_grid(false);
    let y = Axis::new(0.0, 100.0, "cumulative contribution rate (%)").with_ticks(Ticks::Step(20.0));
    let ax = Axes::new(&mut c, area, x, y);
    if p == 0 {
        c.note(ax.plot, "no principal components");
        return Ok(c.into_pixmap());
    }
    let style = Fig5Style {
        bar: [174, 199, 232, 255],
        threshold: Pen::dashed(draw::RED, 1.5),
        line: Pen::solid(draw::BLUE, 2.0),
    };
    // Per-component shares as bars.
    let centers: Vec<f64> = (1..=p).map(|i| i as f64).collect();
    let shares: Vec<Vec<f64>> = cum
        .iter()
        .enumerate()
        .map(|(i, &v)| vec![v - if i == 0 { 0.0 } else { cum[i - 1] }])
        .collect();
    ax.bars(&mut c, &centers, &shares, 0.8, &[style.bar]);
    // Threshold and k.
    let thr_label = format!("threshold {} %", plot::format_number(thr, 1.0));
    ax.hline(&mut c, thr, style.threshold, "");
    ax.annotate(
        &mut c,
        0.4,
        thr,
        6.0,
        -3.0,
        &thr_label,
        draw::RED,
        Anchor::BottomLeft,
    );
    let k_valid = kept >= 1 && kept <= p;
    if k_valid {
        ax.vline(
            &mut c,
            kept as f64,
            Pen::dashed([110, 110, 110, 255], 1.2),
            "",
        );
    }
    fig5_curve(&mut c, &ax, &cum, kept, style.line);
    fig5_legend(&mut c, &ax, &style);
    Ok(c.into_pixmap())
}

/// The x ticks of Fig. 5 for `p` components: every component up to 16, else nice steps and 1.
fn component_ticks(p: usize) -> Ticks {
    if p <= 16 {
        Ticks::Step(1.0)
    } else {
        let step = plot::nice_step(p as f64, 10).max(1.0);
        let mut list = vec![(1.0, "1".to_string())];
        for t in plot::ticks_with_step(step, p as f64, step) {
            list.push((t, plot::format_number(t, 1.0)));
        }
        Ticks::Custom(list)
    }
}

/// The colours and pens of Fig. 5 that its legend repeats.
struct Fig5Style {
    bar: Rgba,
    threshold: Pen,
    line: Pen,
}

/// Fig. 5's cumulative curve (percent, `cum[i]` for `i + 1` components): kept components
/// filled, the rest hollow, and the `k` kept marked and labelled.
fn fig5_curve(c: &mut Canvas, ax: &Axes, cum: &[f64], kept: usize, line_pen: Pen) {
    let p = cum.len();
    let k_valid = kept >= 1 && kept <= p;
    let points: Vec<(f64, f64)> = cum
        .iter()
        .enumerate()
        .map(|(i, &v)| ((i + 1) as f64, v))
        .collect();
    ax.line(c, &points, line_pen);
    let size = if p > 30 { 5.5 } else { 7.5 };
    for (i, &pt) in points.iter().enumerate() {
        let m = if k_valid && i < kept {
            Marker::circle(draw::BLUE, size)
        } else {
            Marker {
                shape: MarkerShape::Circle,
                size_px: size,
                fill: draw::WHITE,
                outline: draw::BLUE,
            }
        };
        ax.scatter(c, &[pt], m);
    }
    if k_valid {
        let v = cum[kept - 1];
        ax.scatter(
            c,
            &[(kept as f64, v)],
            Marker {
                shape: MarkerShape::Diamond,
                size_px: 13.0,
                fill: draw::RED,
                outline: draw::WHITE,
            },
        );
        let label = format!("k = {kept}: {:.1} %", v);
        let right_side = (kept as f64) < 0.7 * p as f64;
        let (dx, anchor) = if right_side {
            (10.0, Anchor::TopLeft)
        } else {
            (-10.0, Anchor::TopRight)
        };
        ax.annotate(c, kept as f64, v, dx, 6.0, &label, draw::TEXT, anchor);
    }
}

fn fig5_legend(c: &mut Canvas, ax: &Axes, style: &Fig5Style) {
    ax.legend(
        c,
        Corner::BottomRight,
        &[
            LegendEntry::new(
                "cumulative",
                LegendSymbol::LineMarker(style.line, Marker::circle(draw::BLUE, 7.0)),
            ),
            LegendEntry::new("per component", LegendSymbol::Swatch(style.bar)),
            LegendEntry::new("threshold", LegendSymbol::Line(style.threshold)),
            LegendEntry::new(
                "components kept (k)",
                LegendSymbol::Marker(Marker {
                    shape: MarkerShape::Diamond,
                    size_px: 11.0,
                    fill: draw::RED,
                    outline: draw::WHITE,
                }),
            ),
        ],
    );
}

/// Fig. 6: principal component vectors as heatmaps, rows = sensors (labelled by bearing),
/// columns = time steps.
///
/// `components[j]` is the j-th component vector, length `sensors * steps`, laid out
/// snapshot-major (`index = step * sensors + sensor`). `picks` are 0-based indices into
/// `components` (out-of-range picks are skipped); panels are titled "PC {pick + 1}". All panels
/// share one symmetric blue-white-red scale.
pub fn fig6_components(
    components: &[Vec<f64>],
    picks: &[usize],
    sensors: usize,
    steps: usize,
    bearings_deg: &[f64],
) -> Result<Pixmap, RenderError> {
    let chosen: Vec<usize> = picks
        .iter()
        .copied()
        .filter(|&j| j < components.len())
        .collect();
    let n = chosen.len();
    let (rows, cols) = plot::grid_shape(n.max(1), 4);
    let limit = chosen
        .iter()
        .flat_map(|&j| components[j].iter())
        .copied()
        .filter(|v| v.is_finite())
        .fold(0.0, |m: f64, v| m.max(v.abs()));
    let scale = ColorScale::Diverging {
        limit: if limit > 0.0 { limit } else { 1.0 },
    };
    let cb_label = "component loading";
    let cb_w = plot::colorbar_width(scale, cb_label);
    let cell_h = if sensors > 24 { 12.0 } else { 22.0 };
    let panel_w = (120.0 + 38.0 * steps.clamp(1, 12) as f32).max(220.0);
    let panel_h = 34.0 + cell_h * sensors.max(1) as f32 + 52.0;
    let width = 2.0 * MARGIN + cols as f32 * panel_w + 14.0 * (cols - 1) as f32 + cb_w + 12.0;
    let height = 2.0 * MARGIN + 40.0 + rows as f32 * panel_h + 14.0 * (rows - 1) as f32;
    let mut c = Canvas::new(width.ceil() as u32, height.ceil() as u32)?;
    let area = c.title(c.area().shrink(MARGIN), "Principal component vectors");
    let (panels_area, cb_area) = area.split_right(cb_w + 12.0);
    if n == 0 {
        c.note(panels_area, "no principal components to show");
        return Ok(c.into_pixmap());
    }
    let row_labels: Vec<String> = (0..sensors)
        .map(|s| match bearings_deg.get(s) {
            Some(&d) if bearings_deg.len() == sensors => format_bearing_deg(d),
            _ => format!("s{}", s + 1),
        })
        .collect();
    let col_labels: Vec<String> = (1..=steps).map(|t| t.to_string()).collect();
    let cells = plot::grid_cells(panels_area, n, cols, 14.0);
    let mut first_cells = None;
    for (&j, rect) in chosen.iter().zip(cells) {
        let (head, content) = rect.split_top(Canvas::panel_title_height());
        let comp = &components[j];
        let values: Vec<Vec<Option<f64>>> = (0..sensors)
            .map(|s| {
                (0..steps)
                    .map(|t| comp.get(t * sensors + s).copied().filter(|v| v.is_finite()))
                    .collect()
            })
            .collect();
        let layout = plot::heatmap(
            &mut c,
            content,
            &Heatmap {
                values: &values,
                scale,
                row_labels: &row_labels,
                col_labels: &col_labels,
                x_label: "time step",
                y_label: "sensor bearing",
                annotate: None,
                max_cell_px: Some((44.0, cell_h)),
            },
        );
        c.panel_title_over(head, layout.cells, &format!("PC {}", j + 1));
        first_cells.get_or_insert(layout.cells);
    }
    let bar_area = match first_cells {
        Some(cells) => PxRect::new(
            cb_area.x + 6.0,
            cells.y - 8.0,
            cb_area.w - 6.0,
            cells.h + 16.0,
        ),
        None => cb_area,
    };
    plot::colorbar(&mut c, bar_area, scale, cb_label);
    Ok(c.into_pixmap())
}

/// Fill of an unknown (never tried) state-action row in [`fig8_transitions`].
pub const UNKNOWN_FILL: Rgba = [205, 205, 205, 255];

/// One state's transition probabilities for [`fig8_transitions`].
#[derive(Debug, Clone, PartialEq)]
pub struct TransitionPanel {
    /// The current state `s`.
    pub state: u32,
    /// One label per action (for example "−90°", ..., "+90°").
    pub action_labels: Vec<String>,
    /// The next states shown as columns, in this order.
    pub next_states: Vec<u32>,
    /// `probs[action][next]` = Pr(s, a, next). A row that is empty or all `None` is an unknown
    /// state-action pair (never tried); it is greyed and labelled "unknown".
    pub probs: Vec<Vec<Option<f64>>>,
}

/// Fig. 8: for each state, a heatmap of transition probabilities (rows = actions, columns = next
/// states, values printed in the cells); unknown state-action pairs are grey rows.
pub fn fig8_transitions(panels: &[TransitionPanel]) -> Result<Pixmap, RenderError> {
    let n = panels.len();
    let max_next = panels
        .iter()
        .map(|p| p.next_states.len())
        .max()
        .unwrap_or(0)
        .max(1);
    let max_actions = panels
        .iter()
        .map(|p| p.action_labels.len().max(p.probs.len()))
        .max()
        .unwrap_or(0)
        .max(1);
    let cell = (38.0f32, 24.0f32);
    let label_w = panels
        .iter()
        .flat_map(|p| p.action_labels.iter())
        .map(|s| text::text_width(s, plot::TICK_PX))
        .fold(0.0f32, f32::max);
    let panel_w = (label_w + 40.0 + cell.0 * max_next as f32).max(240.0);
    let panel_h = 30.0 + cell.1 * max_actions as f32 + 50.0;
    let (rows, cols) = plot::grid_shape(n.max(1), ((1500.0 / panel_w) as usize).clamp(1, 3));
    let scale = ColorScale::Sequential { max: 1.0 };
    let cb_label = "transition probability";
    let cb_w = plot::colorbar_width(scale, cb_label);
    let width = 2.0 * MARGIN + cols as f32 * panel_w + 18.0 * (cols - 1) as f32 + cb_w + 12.0;
    let height = 2.0 * MARGIN + 40.0 + rows as f32 * panel_h + 16.0 * (rows - 1) as f32;
    let mut c = Canvas::new(width.ceil() as u32, height.ceil() as u32)?;
    let area = c.title(
        c.area().shrink(MARGIN),
        "State transition probabilities by action",
    );
    let (panels_area, cb_area) = area.split_right(cb_w + 12.0);
    if n == 0 {
        c.note(panels_area, "no states to show");
        return Ok(c.into_pixmap());
    }
    let cells = plot::grid_cells(panels_area, n, cols, 18.0);
    for (panel, rect) in panels.iter().zip(cells) {
        fig8_panel(&mut c, panel, rect, scale, cell);
    }
    let bar_area = PxRect::new(
        cb_area.x + 6.0,
        panels_area.y + 30.0,
        cb_area.w - 6.0,
        (panel_h - 80.0).max(80.0),
    );
    plot::colorbar(&mut c, bar_area, scale, cb_label);
    Ok(c.into_pixmap())
}

/// One state's panel of Fig. 8 in `rect`, cells at most `cell` pixels (width, height).
fn fig8_panel(
    c: &mut Canvas,
    panel: &TransitionPanel,
    rect: PxRect,
    scale: ColorScale,
    cell: (f32, f32),
) {
    let title = format!("State {}", panel.state);
    let (head, content) = rect.split_top(Canvas::panel_title_height());
    if panel.next_states.is_empty() && panel.probs.iter().all(|r| r.iter().all(Option::is_none)) {
        c.panel_title_over(head, content, &title);
        c.note(content, "no transitions observed");
        return;
    }
    let actions = panel.action_labels.len().max(panel.probs.len());
    let cols_n = panel.next_states.len();
    let unknown: Vec<bool> = (0..actions)
        .map(|a| {
            panel
                .probs
                .get(a)
                .is_none_or(|row| row.iter().all(Option::is_none))
        })
        .collect();
    let values: Vec<Vec<Option<f64>>> = (0..actions)
        .map(|a| {
            (0..cols_n)
                .map(|k| {
                    panel
                        .probs
                        .get(a)
                        .and_then(|row| row.get(k))
                        .copied()
                        .flatten()
                })
                .collect()
        })
        .collect();
    let row_labels: Vec<String> = (0..actions)
        .map(|a| {
            panel
                .action_labels
                .get(a)
                .cloned()
                .unwrap_or_else(|| format!("a{a}"))
        })
        .collect();
    let col_labels: Vec<String> = panel.next_states.iter().map(u32::to_string).collect();
    let layout = plot::heatmap(
        c,
        content,
        &Heatmap {
            values: &values,
            scale,
            row_labels: &row_labels,
            col_labels: &col_labels,
            x_label: "next state",
            y_label: "action (turn)",
            annotate: Some(2),
            max_cell_px: Some(cell),
        },
    );
    let pm = c.pixmap_mut();
    for (a, _) in unknown.iter().enumerate().filter(|(_, u)| **u) {
        let r = layout.row(a);
        draw::fill_rect_crisp(pm, r, UNKNOWN_FILL);
        let size = text::fit_size("unknown", plot::NOTE_PX, r.w - 4.0, 6.0);
        let (cx, cy) = r.center();
        text::draw_text(
            pm,
            "unknown",
            cx,
            cy,
            size,
            draw::TEXT_MUTED,
            Anchor::Center,
        );
    }
    draw::stroke_rect(
        pm,
        plot::snap(layout.cells),
        Pen::solid([150, 150, 150, 255], 1.0),
    );
    c.panel_title_over(head, layout.cells, &title);
}

/// A polar ring plot of each state's mean sonar pattern (Fig. 7 when there are no poses, e.g.
/// for real robot logs).
///
/// `panels[i] = (title, snapshots)` with `snapshots[t][sensor]` the mean range in cm of snapshot
/// `t` of the state's sequences; sensor `s` is at `bearings_deg[s]` (robot frame: 0 = forward, up
/// in the plot; positive = counter-clockwise, to the left). Earlier snapshots are drawn fainter,
/// the last one strongest.
pub fn ring_pattern(
    panels: &[(String, Vec<Vec<f64>>)],
    bearings_deg: &[f64],
    max_range_cm: f64,
) -> Result<Pixmap, RenderError> {
    let n = panels.len();
    let (rows, cols) = plot::grid_shape(n.max(1), 4);
    let panel = 250.0f32;
    let legend_h = 34.0;
    let width = 2.0 * MARGIN + cols as f32 * panel + 12.0 * (cols - 1) as f32;
    let height =
        2.0 * MARGIN + 40.0 + rows as f32 * (panel + 20.0) + 12.0 * (rows - 1) as f32 + legend_h;
    let mut c = Canvas::new(width.ceil() as u32, height.ceil() as u32)?;
    let area = c.title(c.area().shrink(MARGIN), "Mean sonar pattern of each state");
    let (grid_area, legend_area) = area.split_bottom(legend_h);
    if n == 0 {
        c.note(grid_area, "no states to show");
        return Ok(c.into_pixmap());
    }
    let bearings_rad: Vec<f64> = bearings_deg.iter().map(|d| d.to_radians()).collect();
    let max_range = if max_range_cm.is_finite() && max_range_cm > 0.0 {
        max_range_cm
    } else {
        panels
            .iter()
            .flat_map(|(_, s)| s.iter().flatten())
            .copied()
            .filter(|v| v.is_finite())
            .fold(1.0, f64::max)
    };
    let circle_step = plot::nice_step(max_range, 4);
    let steps = panels.iter().map(|(_, s)| s.len()).max().unwrap_or(0);
    for ((title, snapshots), rect) in panels
        .iter()
        .zip(plot::grid_cells(grid_area, n, cols, 12.0))
    {
        let content = c.panel(rect, title);
        let ring = RingAxes::new(&mut c, content, max_range, &bearings_rad, circle_step);
        let m = snapshots.len();
        for (t, ranges) in snapshots.iter().enumerate() {
            let (pen, fill) = snapshot_style(t, m);
            ring.ring(&mut c, &bearings_rad, ranges, pen, Some(fill));
        }
        ring.finish(&mut c);
        if m == 0 {
            c.note(content, "no data");
        }
    }
    // Shared legend for the snapshots, centred under the grid.
    if steps > 0 {
        snapshot_legend(&mut c, legend_area, steps, circle_step);
    }
    Ok(c.into_pixmap())
}

/// The pen and fill of snapshot `t` of `m` in [`ring_pattern`]: earlier snapshots fainter, the
/// last one strongest.
fn snapshot_style(t: usize, m: usize) -> (Pen, Rgba) {
    let f = if m <= 1 {
        1.0
    } else {
        t as f64 / (m - 1) as f64
    };
    let color = draw::mix([170, 196, 226, 255], [16, 63, 140, 255], f);
    let width = if t + 1 == m { 2.2 } else { 1.4 };
    (
        Pen::solid(color, width),
        draw::with_alpha(color, (14.0 + 26.0 * f) as u8),
    )
}

/// The legend of [`ring_pattern`]'s `steps` snapshots and its range circles, centred in
/// `legend_area`.
fn snapshot_legend(c: &mut Canvas, legend_area: PxRect, steps: usize, circle_step: f64) {
    let entries: Vec<LegendEntry> = (0..steps)
        .map(|t| {
            let (pen, _) = snapshot_style(t, steps);
            LegendEntry::new(&format!("snapshot {}", t + 1), LegendSymbol::Line(pen))
        })
        .collect();
    let label_w: f32 = entries
        .iter()
        .map(|e| text::text_width(&e.label, plot::NOTE_PX) + 46.0)
        .sum();
    let scale_note = format!(
        "range circles every {} cm",
        plot::format_number(circle_step, circle_step)
    );
    let note_w = text::text_width(&scale_note, plot::NOTE_PX) + 20.0;
    let mut x = legend_area.x + 0.5 * (legend_area.w - label_w - note_w).max(0.0);
    let cy = legend_area.y + 0.5 * legend_area.h;
    let pm = c.pixmap_mut();
    for e in &entries {
        if let LegendSymbol::Line(pen) = e.symbol {
            draw::line(pm, x, cy, x + 24.0, cy, pen);
        }
        let b = text::draw_text(
            pm,
            &e.label,
            x + 30.0,
            cy,
            plot::NOTE_PX,
            draw::TEXT,
            Anchor::Left,
        );
        x = b.right() + 16.0;
    }
    text::draw_text(
        pm,
        &scale_note,
        x + 4.0,
        cy,
        plot::NOTE_PX,
        draw::TEXT_MUTED,
        Anchor::Left,
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    fn non_white(pm: &Pixmap) -> usize {
        pm.pixels()
            .iter()
            .filter(|p| p.red() < 245 || p.green() < 245 || p.blue() < 245)
            .count()
    }

    fn has_reddish(pm: &Pixmap) -> bool {
        pm.pixels()
            .iter()
            .any(|p| p.red() > 150 && p.green() < 90 && p.blue() < 90)
    }

    fn has_bluish(pm: &Pixmap) -> bool {
        pm.pixels()
            .iter()
            .any(|p| p.blue() > 150 && p.red() < 90 && p.green() < 140)
    }

    #[test]
    fn bearing_labels() {
        assert_eq!(format_bearing_deg(30.0), "30°");
        assert_eq!(format_bearing_deg(-90.0), "\u{2212}90°");
        assert_eq!(format_bearing_deg(-0.01), "0°");
        assert_eq!(format_bearing_deg(22.5), "22.5°");
    }

    #[test]
    fn fig5_is_drawn_at_its_size() -> Result<(), RenderError> {
        let cum: Vec<f64> = (1..=48).map(|i| 1.0 - 0.9f64.powi(i)).collect();
        let pm = fig5_cumulative(&cum, 0.8, 16)?;
        assert_eq!((pm.width(), pm.height()), (760, 480));
        assert!(non_white(&pm) > 10_000, "{}", non_white(&pm));
        assert!(has_reddish(&pm) && has_bluish(&pm));
        // Empty and odd input still draws.
        let empty = fig5_cumulative(&[], 0.8, 3)?;
        assert!(non_white(&empty) > 2_000);
        fig5_cumulative(&[f64::NAN, 0.5], 80.0, 9)?;
        Ok(())
    }

    #[test]
    fn fig6_heatmaps_use_the_diverging_scale() -> Result<(), RenderError> {
        let sensors = 12;
        let steps = 4;
        let comps: Vec<Vec<f64>> = (0..8)
            .map(|j| {
                (0..sensors * steps)
                    .map(|i| ((i + j) as f64 * 0.7).sin())
                    .collect()
            })
            .collect();
        let bearings: Vec<f64> = (0..sensors).map(|s| 30.0 * s as f64).collect();
        let pm = fig6_components(&comps, &[0, 2, 6, 99], sensors, steps, &bearings)?;
        assert!(pm.width() > 600 && pm.height() > 300);
        assert!(non_white(&pm) > 20_000);
        assert!(has_reddish(&pm) && has_bluish(&pm));
        fig6_components(&[], &[0], 12, 4, &[])?;
        Ok(())
    }

    #[test]
    fn fig8_draws_known_and_unknown_rows() -> Result<(), RenderError> {
        let labels: Vec<String> = ["−90°", "−60°", "−30°", "0°", "+30°", "+60°", "+90°"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let panel = TransitionPanel {
            state: 3,
            action_labels: labels.clone(),
            next_states: vec![1, 3, 4, 10],
            probs: (0..7)
                .map(|a| {
                    if a == 2 {
                        vec![None; 4]
                    } else {
                        vec![Some(0.1), Some(0.6), Some(0.0), Some(0.3)]
                    }
                })
                .collect(),
        };
        let empty = TransitionPanel {
            state: 9,
            action_labels: labels,
            next_states: vec![],
            probs: vec![],
        };
        let pm = fig8_transitions(&[panel.clone(), panel, empty])?;
        assert!(non_white(&pm) > 20_000);
        assert!(has_bluish(&pm));
        // Some grey "unknown" rows exist.
        let grey = pm
            .pixels()
            .iter()
            .filter(|p| [p.red(), p.green(), p.blue(), 255] == UNKNOWN_FILL)
            .count();
        assert!(grey > 1000, "{grey}");
        fig8_transitions(&[])?;
        Ok(())
    }

    #[test]
    fn ring_pattern_draws_every_panel() -> Result<(), RenderError> {
        let bearings: Vec<f64> = (0..12).map(|s| 30.0 * s as f64).collect();
        let snap: Vec<f64> = (0..12).map(|s| 60.0 + 10.0 * s as f64).collect();
        let panels = vec![
            ("State 1".to_string(), vec![snap.clone(), snap.clone()]),
            ("State 2".to_string(), vec![snap]),
            ("State 3".to_string(), vec![]),
        ];
        let pm = ring_pattern(&panels, &bearings, 250.0)?;
        assert!(non_white(&pm) > 10_000);
        assert!(has_bluish(&pm));
        ring_pattern(&[], &bearings, 0.0)?;
        Ok(())
    }
}
