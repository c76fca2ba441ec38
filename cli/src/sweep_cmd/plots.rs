//! The sweep's PNG plots: line panels, grouped bars, and one figure per experiment.

use anyhow::Result;
use serde_json::Value;
use sonarmap_core::nav::experiment::NavComparison;
use sonarmap_core::render::draw::{self, Marker, Pen};
use sonarmap_core::render::plot::{Axes, Axis, Canvas, Corner, LegendEntry, LegendSymbol, Ticks};
use sonarmap_core::render::{encode_png, PxRect, Rgba};

use super::{ci, rate, NoiseCell};

const W: u32 = 1200;

fn finite_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if lo > hi {
        (0.0, 1.0)
    } else if lo == hi {
        (lo - 1.0, hi + 1.0)
    } else {
        (lo, hi)
    }
}

struct Line<'a> {
    label: String,
    points: &'a [(f64, f64)],
    color: Rgba,
    dashed: bool,
}

#[allow(clippy::too_many_arguments)]
fn line_panel(
    c: &mut Canvas,
    area: PxRect,
    title: &str,
    x: Axis,
    y_label: &str,
    lines: &[Line<'_>],
    y_fixed: Option<(f64, f64)>,
    corner: Corner,
) {
    let inner = c.panel(area, title);
    let (lo, hi) = y_fixed
        .unwrap_or_else(|| finite_range(lines.iter().flat_map(|l| l.points.iter().map(|p| p.1))));
    let y = if y_fixed.is_some() {
        Axis::new(lo, hi, y_label)
    } else {
        Axis::nice(lo, hi, y_label)
    };
    let ax = Axes::new(c, inner, x, y);
    let mut legend = Vec::new();
    for l in lines {
        let pen = if l.dashed {
            Pen::dashed(l.color, 2.0)
        } else {
            Pen::solid(l.color, 2.0)
        };
        ax.line(c, l.points, pen);
        ax.scatter(c, l.points, Marker::circle(l.color, 7.0));
        legend.push(LegendEntry::new(
            &l.label,
            LegendSymbol::LineMarker(pen, Marker::circle(l.color, 7.0)),
        ));
    }
    ax.legend(c, corner, &legend);
}

pub(super) fn plot_steps(series: &[(&str, Vec<Value>)]) -> Result<Vec<u8>> {
    let mut c = Canvas::new(W, 820)?;
    let area = c.title(
        c.area().shrink(10.0),
        "Steps per sequence m (held-out episodes)",
    );
    let cells = sonarmap_core::render::plot::grid_cells(area, 4, 2, 12.0);
    let get = |rows: &[Value], key: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| Some((r["steps"].as_f64()?, r[key].as_f64()?)))
            .collect()
    };
    let nav = |rows: &[Value], who: &str| -> Vec<(f64, f64)> {
        rows.iter()
            .filter_map(|r| {
                Some((
                    r["steps"].as_f64()?,
                    r["navigation"][who]["success_rate"].as_f64()? * 100.0,
                ))
            })
            .collect()
    };
    let x = || {
        Axis::new(0.5, 8.5, "snapshots per sequence m")
            .with_ticks(Ticks::Step(1.0))
            .with_grid(false)
    };
    let colors = draw::SERIES;
    // One entry per panel: (title, y label, lines (label, points, colour, dashed), fixed range).
    type PanelLines = Vec<(String, Vec<(f64, f64)>, Rgba, bool)>;
    type Panel<'a> = (&'a str, &'a str, PanelLines, Option<(f64, f64)>);
    let mut panels: Vec<Panel<'_>> = vec![
        ("States (ISODATA defaults)", "states", Vec::new(), None),
        ("Components at 80 %", "components", Vec::new(), None),
        (
            "Held-out next-state log-likelihood",
            "nats per transition",
            Vec::new(),
            None,
        ),
        (
            "Navigation success (same 60 m of travel)",
            "success (%)",
            Vec::new(),
            Some((0.0, 100.0)),
        ),
    ];
    for (i, (name, rows)) in series.iter().enumerate() {
        let color = colors[i % colors.len()];
        panels[0]
            .2
            .push((name.to_string(), get(rows, "states"), color, false));
        panels[1]
            .2
            .push((name.to_string(), get(rows, "components"), color, false));
        panels[2].2.push((
            name.to_string(),
            get(rows, "heldout_next_state_ln"),
            color,
            false,
        ));
        panels[3]
            .2
            .push((format!("{name} map"), nav(rows, "map"), color, false));
        panels[3]
            .2
            .push((format!("{name} random"), nav(rows, "random"), color, true));
    }
    for (cell, (title, ylabel, ls, fixed)) in cells.iter().zip(panels.iter()) {
        let l: Vec<Line<'_>> = ls
            .iter()
            .map(|(label, p, color, dashed)| Line {
                label: label.clone(),
                points: p,
                color: *color,
                dashed: *dashed,
            })
            .collect();
        line_panel(
            &mut c,
            *cell,
            title,
            x(),
            ylabel,
            &l,
            *fixed,
            Corner::TopRight,
        );
    }
    Ok(encode_png(&c.into_pixmap())?)
}

/// Grouped bars with optional 95 % whiskers.
#[allow(clippy::too_many_arguments)]
fn bar_panel(
    c: &mut Canvas,
    area: PxRect,
    title: &str,
    y_label: &str,
    groups: &[String],
    series: &[&str],
    values: &[Vec<f64>],
    whiskers: Option<&[Vec<(f64, f64)>]>,
    y_fixed: Option<(f64, f64)>,
) -> Axes {
    let inner = c.panel(area, title);
    let (lo, hi) = y_fixed.unwrap_or_else(|| {
        let (lo, hi) = finite_range(values.iter().flatten().copied());
        (lo.min(0.0), hi.max(0.0))
    });
    let ticks = Ticks::Custom(
        groups
            .iter()
            .enumerate()
            .map(|(i, g)| (i as f64, g.clone()))
            .collect(),
    );
    let x = Axis::new(-0.6, groups.len() as f64 - 0.4, "")
        .with_ticks(ticks)
        .with_grid(false);
    let y = if y_fixed.is_some() {
        Axis::new(lo, hi, y_label)
    } else {
        Axis::nice(lo, hi, y_label)
    };
    let ax = Axes::new(c, inner, x, y);
    let centers: Vec<f64> = (0..groups.len()).map(|i| i as f64).collect();
    let colors: Vec<Rgba> = draw::SERIES.to_vec();
    let width = 0.8;
    ax.bars(c, &centers, values, width, &colors);
    if let Some(w) = whiskers {
        for (g, group) in w.iter().enumerate() {
            let n = group.len().max(1) as f64;
            for (s, &(lo, hi)) in group.iter().enumerate() {
                let xm = g as f64 - 0.5 * width + (s as f64 + 0.5) * width / n;
                ax.line(c, &[(xm, lo), (xm, hi)], Pen::solid(draw::BLACK, 1.2));
            }
        }
    }
    let legend: Vec<LegendEntry> = series
        .iter()
        .enumerate()
        .map(|(i, s)| LegendEntry::new(s, LegendSymbol::Swatch(colors[i % colors.len()])))
        .collect();
    ax.legend(c, Corner::TopRight, &legend);
    ax
}

/// A world's validation points (states, criterion) and the winner's state count.
type Candidates<'a> = (&'a str, Vec<(f64, f64)>, Option<f64>);

type IsoBars<'a> = [(&'a str, Vec<(f64, f64, f64)>)];

pub(super) fn plot_isodata(candidates: &[Candidates<'_>], bars: &IsoBars<'_>) -> Result<Vec<u8>> {
    let mut c = Canvas::new(W, 820)?;
    let area = c.title(
        c.area().shrink(10.0),
        "ISODATA parameters chosen by held-out predictive likelihood",
    );
    let cells = sonarmap_core::render::plot::grid_cells(area, 4, 2, 12.0);
    // Validation criterion against the number of states, one colour per world.
    {
        let inner = c.panel(
            cells[0],
            "Validation: one-step log-density of the next sequence",
        );
        let (x0, x1) = finite_range(candidates.iter().flat_map(|p| p.1.iter().map(|q| q.0)));
        let (y0, y1) = finite_range(candidates.iter().flat_map(|p| p.1.iter().map(|q| q.1)));
        let ax = Axes::new(
            &mut c,
            inner,
            Axis::nice(0.0, x1.max(x0), "states"),
            Axis::nice(y0, y1, "nats per transition"),
        );
        let mut legend = Vec::new();
        for (i, (name, pts, winner)) in candidates.iter().enumerate() {
            let color = draw::SERIES[i % 10];
            ax.scatter(&mut c, pts, Marker::circle(color, 6.0));
            if let Some(wx) = winner {
                if let Some(p) = pts.iter().find(|p| p.0 == *wx) {
                    ax.scatter(
                        &mut c,
                        &[*p],
                        Marker {
                            shape: draw::MarkerShape::Diamond,
                            size_px: 13.0,
                            fill: color,
                            outline: draw::BLACK,
                        },
                    );
                }
            }
            legend.push(LegendEntry::new(
                name,
                LegendSymbol::Marker(Marker::circle(color, 7.0)),
            ));
        }
        ax.legend(&mut c, Corner::BottomRight, &legend);
    }
    let groups: Vec<String> = bars.iter().map(|b| b.0.to_string()).collect();
    let pick = |f: &dyn Fn(&(f64, f64, f64)) -> f64| -> Vec<Vec<f64>> {
        bars.iter().map(|b| b.1.iter().map(f).collect()).collect()
    };
    bar_panel(
        &mut c,
        cells[1],
        "Test episodes: one-step log-density",
        "nats per transition",
        &groups,
        &["defaults", "auto"],
        &pick(&|m| m.0),
        None,
        None,
    );
    bar_panel(
        &mut c,
        cells[2],
        "Test episodes: HMM forward log-likelihood",
        "nats per sequence",
        &groups,
        &["defaults", "auto"],
        &pick(&|m| m.1),
        None,
        None,
    );
    bar_panel(
        &mut c,
        cells[3],
        "Navigation success",
        "success (%)",
        &groups,
        &["defaults", "auto"],
        &pick(&|m| m.2 * 100.0),
        None,
        Some((0.0, 100.0)),
    );
    Ok(encode_png(&c.into_pixmap())?)
}

type AliasBars<'a> = [(&'a str, [f64; 2], [f64; 2], [f64; 3])];

pub(super) fn plot_aliasing(bars: &AliasBars<'_>) -> Result<Vec<u8>> {
    let mut c = Canvas::new(W, 440)?;
    let area = c.title(
        c.area().shrink(10.0),
        "Perceptual aliasing: plain map vs Baum-Welch refined transitions",
    );
    let cells = sonarmap_core::render::plot::grid_cells(area, 3, 3, 12.0);
    let groups: Vec<String> = bars.iter().map(|b| b.0.to_string()).collect();
    let multi: Vec<Vec<f64>> = bars
        .iter()
        .map(|b| b.1.iter().map(|v| v * 100.0).collect())
        .collect();
    let fwd: Vec<Vec<f64>> = bars.iter().map(|b| b.2.to_vec()).collect();
    let nav: Vec<Vec<f64>> = bars
        .iter()
        .map(|b| b.3.iter().map(|v| v * 100.0).collect())
        .collect();
    bar_panel(
        &mut c,
        cells[0],
        "Multi-peaked (s, a) rows",
        "rows (%)",
        &groups,
        &["plain", "Baum-Welch"],
        &multi,
        None,
        None,
    );
    bar_panel(
        &mut c,
        cells[1],
        "Test HMM log-likelihood",
        "nats per sequence",
        &groups,
        &["plain", "Baum-Welch"],
        &fwd,
        None,
        None,
    );
    bar_panel(
        &mut c,
        cells[2],
        "Navigation success",
        "success (%)",
        &groups,
        &["plain", "Baum-Welch", "random"],
        &nav,
        None,
        Some((0.0, 100.0)),
    );
    Ok(encode_png(&c.into_pixmap())?)
}

/// Success (%) and its Wilson interval (%) of each of `names` in each comparison: one group of
/// bars per comparison.
type Bars = (Vec<Vec<f64>>, Vec<Vec<(f64, f64)>>);
fn success_bars<'a>(groups: impl Iterator<Item = &'a NavComparison>, names: &[&str]) -> Bars {
    groups
        .map(|c| {
            let values = names.iter().map(|n| rate(c, n) * 100.0).collect();
            let whiskers = names
                .iter()
                .map(|n| {
                    let (lo, hi) = ci(c, n);
                    (lo * 100.0, hi * 100.0)
                })
                .collect();
            (values, whiskers)
        })
        .unzip()
}

pub(super) fn plot_navigation(bars: &[(String, NavComparison)]) -> Result<Vec<u8>> {
    let names = ["qmdp", "nearest", "straight", "oracle_1m", "random"];
    let mut c = Canvas::new(W, 520)?;
    let area = c.title(
        c.area().shrink(10.0),
        "Navigation success with 95 % intervals (Wilson)",
    );
    let groups: Vec<String> = bars.iter().map(|b| b.0.clone()).collect();
    let (values, whiskers) = success_bars(bars.iter().map(|b| &b.1), &names);
    bar_panel(
        &mut c,
        area,
        "",
        "success (%)",
        &groups,
        &[
            "map (QMDP)",
            "map (nearest state)",
            "straight ahead",
            "oracle (true 1 m cell)",
            "random turns",
        ],
        &values,
        Some(&whiskers),
        Some((0.0, 125.0)),
    );
    Ok(encode_png(&c.into_pixmap())?)
}

/// The noise plot: components, states, held-out next-state log-likelihood and the map's success
/// per setting (one bar per world), then one panel per world with the map, random turns and the
/// oracle, Wilson 95 % whiskers and a line 10 points below the map's success at the defaults.
pub(super) fn plot_noise(labels: &[&str], worlds: &[(&str, Vec<NoiseCell>)]) -> Result<Vec<u8>> {
    let panels = 4 + worlds.len();
    let rows = panels.div_ceil(2);
    let mut c = Canvas::new(W, 40 + 330 * rows as u32)?;
    let area = c.title(
        c.area().shrink(10.0),
        "Sensor noise, one factor at a time (m = 4, held-out episodes; whiskers: Wilson 95 %)",
    );
    let cells = sonarmap_core::render::plot::grid_cells(area, panels, 2, 12.0);
    let groups: Vec<String> = labels.iter().map(|l| l.to_string()).collect();
    let names: Vec<&str> = worlds.iter().map(|w| w.0).collect();
    // values[setting][world]
    let by_setting = |f: &dyn Fn(&NoiseCell) -> f64| -> Vec<Vec<f64>> {
        (0..labels.len())
            .map(|s| worlds.iter().map(|w| f(&w.1[s])).collect())
            .collect()
    };
    let titles = [
        ("Components at 80 %", "components"),
        ("States (ISODATA defaults)", "states"),
        ("Held-out next-state log-likelihood", "nats per transition"),
    ];
    for (i, (title, y)) in titles.iter().enumerate() {
        let values = by_setting(&|cell| cell.0[i]);
        // Headroom above the bars (or above 0 for the negative log-likelihoods) for the legend.
        let (lo, hi) = finite_range(values.iter().flatten().copied());
        let range = if hi <= 0.0 {
            let bottom = Axis::nice(lo, 0.0, "").min;
            (bottom, -0.45 * bottom)
        } else {
            (0.0, Axis::nice(0.0, 1.45 * hi, "").max)
        };
        bar_panel(
            &mut c,
            cells[i],
            title,
            y,
            &groups,
            &names,
            &values,
            None,
            Some(range),
        );
    }
    let percent = |lo: f64, hi: f64| (lo * 100.0, hi * 100.0);
    let whiskers_of = |who: &str| -> Vec<Vec<(f64, f64)>> {
        (0..labels.len())
            .map(|s| {
                worlds
                    .iter()
                    .map(|w| {
                        let (lo, hi) = ci(&w.1[s].1, who);
                        percent(lo, hi)
                    })
                    .collect()
            })
            .collect()
    };
    bar_panel(
        &mut c,
        cells[3],
        "Navigation success of the map",
        "success (%)",
        &groups,
        &names,
        &by_setting(&|cell| rate(&cell.1, "map") * 100.0),
        Some(&whiskers_of("map")),
        Some((0.0, 140.0)),
    );
    for (i, (name, row)) in worlds.iter().enumerate() {
        noise_world_panel(&mut c, cells[4 + i], name, &groups, row);
    }
    Ok(encode_png(&c.into_pixmap())?)
}

/// One world's panel of the noise plot: the map, random turns and the oracle per setting, with
/// whiskers and a dashed line 10 points below the map's success at the defaults (the first cell).
fn noise_world_panel(
    c: &mut Canvas,
    area: PxRect,
    name: &str,
    groups: &[String],
    row: &[NoiseCell],
) {
    let controllers = ["map", "random", "oracle_1m"];
    let (values, whiskers) = success_bars(row.iter().map(|cell| &cell.1), &controllers);
    let ax = bar_panel(
        c,
        area,
        &format!("{name}: navigation success (dashed: map at the defaults − 10)"),
        "success (%)",
        groups,
        &["map", "random turns", "oracle (true 1 m cell)"],
        &values,
        Some(&whiskers),
        Some((0.0, 140.0)),
    );
    if let Some(first) = row.first() {
        let bar = rate(&first.1, "map") * 100.0 - 10.0;
        if bar.is_finite() {
            ax.hline(c, bar, Pen::dashed(draw::BLACK, 1.2), "");
        }
    }
}

/// One world's states-experiment points: (training sequences, components, states with the
/// default ISODATA parameters, states with K and θ_N scaled with the data).
pub(super) type StatesPoints<'a> = (&'a str, Vec<StatesPoint>);

/// (training sequences, components, states (defaults), states (scaled)).
pub(super) type StatesPoint = (f64, f64, f64, f64);

/// The lines of one world per panel.
type WorldLines = Vec<Vec<(f64, f64)>>;

/// The states plot: states against training sequences at fixed ISODATA parameters and with K and
/// θ_N scaled with the data (the same y range), components, and sequences per state.
pub(super) fn plot_states(worlds: &[StatesPoints<'_>]) -> Result<Vec<u8>> {
    let mut c = Canvas::new(W, 820)?;
    let area = c.title(
        c.area().shrink(10.0),
        "Where the state count comes from: states against data and world (m = 4)",
    );
    let cells = sonarmap_core::render::plot::grid_cells(area, 4, 2, 12.0);
    let counts: Vec<f64> = worlds
        .first()
        .map(|w| w.1.iter().map(|p| p.0).collect())
        .unwrap_or_default();
    let lo = counts.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = counts.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let x = || {
        let ticks = counts
            .iter()
            .map(|&n| (n.log10(), format!("{n}")))
            .collect();
        Axis::new(
            (lo * 0.7).log10(),
            (hi * 1.4).log10(),
            "training sequences n (log scale)",
        )
        .with_ticks(Ticks::Custom(ticks))
        .with_grid(false)
    };
    let series = |f: &dyn Fn(&StatesPoint) -> f64| -> WorldLines {
        worlds
            .iter()
            .map(|w| w.1.iter().map(|p| (p.0.log10(), f(p))).collect())
            .collect()
    };
    let fixed = series(&|p| p.2);
    let scaled = series(&|p| p.3);
    let components = series(&|p| p.1);
    let per_state = series(&|p| p.0 / p.2);
    let (_, top) = finite_range(fixed.iter().chain(&scaled).flatten().map(|p| p.1));
    let states_range = Some((0.0, Axis::nice(0.0, top, "").max));
    // Room above the lines for the legend.
    let (_, most) = finite_range(components.iter().flatten().map(|p| p.1));
    let components_range = Some((0.0, Axis::nice(0.0, 1.6 * most, "").max));
    // (title, y label, lines, fixed y range, dashed)
    type StatesPanel<'a> = (&'a str, &'a str, &'a WorldLines, Option<(f64, f64)>, bool);
    let panels: [StatesPanel<'_>; 4] = [
        (
            "States, ISODATA defaults fixed (K 60, θ_N 8, θ_S 0.6, θ_C 1)",
            "states",
            &fixed,
            states_range,
            false,
        ),
        (
            "States, K and θ_N scaled with n (K = 60 n/3000, θ_N = 8 n/3000)",
            "states",
            &scaled,
            states_range,
            true,
        ),
        (
            "Components at 80 %",
            "components",
            &components,
            components_range,
            false,
        ),
        (
            "Training sequences per state (defaults fixed)",
            "sequences per state",
            &per_state,
            None,
            false,
        ),
    ];
    for (k, (cell, (title, y, points, range, dashed))) in
        cells.iter().zip(panels.iter()).enumerate()
    {
        let lines: Vec<Line<'_>> = worlds
            .iter()
            .zip(points.iter())
            .enumerate()
            .map(|(i, (w, p))| Line {
                label: w.0.to_string(),
                points: p,
                color: draw::SERIES[i % draw::SERIES.len()],
                dashed: *dashed,
            })
            .collect();
        line_panel(
            &mut c,
            *cell,
            title,
            x(),
            y,
            &lines,
            *range,
            // The components lie in the upper half of their panel.
            if k == 2 {
                Corner::BottomRight
            } else {
                Corner::TopLeft
            },
        );
    }
    Ok(encode_png(&c.into_pixmap())?)
}
