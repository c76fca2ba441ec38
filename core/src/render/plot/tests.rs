//! Tests of the plot primitives: ticks, axes, heat colours, heatmaps, ring axes and grids.

use super::*;

fn non_white(pm: &Pixmap) -> usize {
    pm.pixels()
        .iter()
        .filter(|p| p.red() < 245 || p.green() < 245 || p.blue() < 245)
        .count()
}

#[test]
fn nice_steps_and_ticks() {
    assert_eq!(nice_step(100.0, 5), 20.0);
    assert_eq!(nice_step(1.0, 4), 0.25);
    assert_eq!(nice_step(48.0, 5), 10.0);
    assert_eq!(
        nice_ticks(0.0, 100.0, 5),
        vec![0.0, 20.0, 40.0, 60.0, 80.0, 100.0]
    );
    assert_eq!(nice_ticks(-0.3, 0.3, 3), vec![-0.2, 0.0, 0.2]);
    assert!(ticks_with_step(0.0, 1.0, 0.0).is_empty());
    assert_eq!(format_number(0.25, 0.25), "0.25");
    assert_eq!(format_number(40.0, 20.0), "40");
    assert_eq!(format_number(-0.2, 0.1), "\u{2212}0.2");
    assert_eq!(format_number(-0.0001, 0.1), "0.0");
    assert_eq!(
        Ticks::Integer(5)
            .resolve(0.0, 3.0)
            .iter()
            .map(|t| t.0)
            .collect::<Vec<_>>(),
        vec![0.0, 1.0, 2.0, 3.0]
    );
}

#[test]
fn degenerate_axes_are_widened() {
    let a = Axis::new(5.0, 5.0, "");
    assert!(a.max > a.min);
    let b = Axis::new(f64::NAN, 1.0, "");
    assert_eq!((b.min, b.max), (0.0, 1.0));
    let c = Axis::nice(0.13, 0.91, "");
    assert_eq!((c.min, c.max), (0.0, 1.0));
}

#[test]
fn heat_colours_are_blue_white_red() {
    let s = ColorScale::Diverging { limit: 2.0 };
    let hot = s.color(2.0);
    let cold = s.color(-2.0);
    let mid = s.color(0.0);
    assert!(hot[0] > 150 && hot[2] < 80, "{hot:?}");
    assert!(cold[2] > 150 && cold[0] < 80, "{cold:?}");
    assert!(mid.iter().take(3).all(|&c| c > 240), "{mid:?}");
    assert_eq!(s.color(50.0), hot);
    let q = ColorScale::Sequential { max: 1.0 };
    assert!(draw::luma(q.color(1.0)) < 0.3 && draw::luma(q.color(0.0)) > 0.95);
}

#[test]
fn axes_map_data_to_the_plot_rect() -> Result<(), RenderError> {
    let mut c = Canvas::new(300, 200)?;
    let area = c.area();
    let ax = Axes::new(
        &mut c,
        area,
        Axis::new(0.0, 10.0, "x"),
        Axis::new(-1.0, 1.0, "y"),
    );
    let (x0, y0) = ax.px(0.0, -1.0);
    let (x1, y1) = ax.px(10.0, 1.0);
    assert!((x0 - ax.plot.x).abs() < 1e-3 && (y0 - ax.plot.bottom()).abs() < 1e-3);
    assert!((x1 - ax.plot.right()).abs() < 1e-3 && (y1 - ax.plot.y).abs() < 1e-3);
    assert!(ax.plot.x > 20.0 && ax.plot.bottom() < 180.0);
    let before = non_white(c.pixmap());
    ax.line(
        &mut c,
        &[(0.0, 0.0), (10.0, 0.5)],
        Pen::solid(draw::BLUE, 2.0),
    );
    assert!(non_white(c.pixmap()) > before + 100);
    Ok(())
}

#[test]
fn heatmap_cells_take_scale_colours() -> Result<(), RenderError> {
    let mut c = Canvas::new(200, 150)?;
    let values = vec![vec![Some(1.0), Some(-1.0)], vec![None, Some(0.0)]];
    let labels = vec!["a".to_string(), "b".to_string()];
    let area = c.area();
    let layout = heatmap(
        &mut c,
        area,
        &Heatmap {
            values: &values,
            scale: ColorScale::Diverging { limit: 1.0 },
            row_labels: &labels,
            col_labels: &labels,
            x_label: "col",
            y_label: "row",
            annotate: None,
            max_cell_px: None,
        },
    );
    let at = |r: usize, col: usize| {
        let (x, y) = layout.cell(r, col).center();
        c.pixmap()
            .pixel(x as u32, y as u32)
            .map(|p| [p.red(), p.green(), p.blue()])
    };
    let red = at(0, 0).unwrap_or_default();
    let blue = at(0, 1).unwrap_or_default();
    let grey = at(1, 0).unwrap_or_default();
    assert!(red[0] > 150 && red[2] < 80, "{red:?}");
    assert!(blue[2] > 150 && blue[0] < 80, "{blue:?}");
    assert!(grey[0] == grey[2] && grey[0] < 240, "{grey:?}");
    Ok(())
}

#[test]
fn ring_axes_put_bearing_zero_up_and_positive_left() -> Result<(), RenderError> {
    let mut c = Canvas::new(200, 200)?;
    let area = c.area();
    let ring = RingAxes::new(&mut c, area, 100.0, &[0.0, 1.0], 50.0);
    let (cx, cy) = ring.center;
    let (ux, uy) = ring.px(0.0, 100.0);
    assert!((ux - cx).abs() < 1e-3 && (cy - uy - ring.radius_px).abs() < 1e-3);
    let (lx, _) = ring.px(std::f64::consts::FRAC_PI_2, 100.0);
    assert!(lx < cx - 0.9 * ring.radius_px);
    assert_eq!(ring.px(0.0, 1e9), ring.px(0.0, 100.0));
    Ok(())
}

#[test]
fn grids_cover_the_area() {
    assert_eq!(grid_shape(0, 4), (0, 0));
    assert_eq!(grid_shape(3, 4), (1, 3));
    assert_eq!(grid_shape(4, 3), (2, 2));
    assert_eq!(grid_shape(10, 4), (3, 4));
    assert_eq!(grid_shape(7, 3), (3, 3));
    assert_eq!(grid_shape(5, 1), (5, 1));
    let cells = grid_cells(PxRect::new(0.0, 0.0, 100.0, 50.0), 4, 2, 10.0);
    assert_eq!(cells.len(), 4);
    assert_eq!(cells[3], PxRect::new(55.0, 30.0, 45.0, 20.0));
}
