//! Box plots of planning time and path length per planner, like the paper's figure.

use plotters::prelude::*;

use super::Report;

/// Draws `report` as an SVG with two panels: planning time (log scale) and length.
pub fn plot_svg(report: &Report) -> Result<String, String> {
    let mut svg = String::new();
    draw(report, &mut svg).map_err(|e| format!("cannot draw the box plots: {e}"))?;
    Ok(svg)
}

/// A planner's name under its box (plotters would print it with its Debug quotes).
fn label(value: &SegmentValue<&String>) -> String {
    match value {
        SegmentValue::CenterOf(name) | SegmentValue::Exact(name) => (*name).clone(),
        SegmentValue::Last => String::new(),
    }
}

fn draw(report: &Report, svg: &mut String) -> Result<(), Box<dyn std::error::Error>> {
    let root = SVGBackend::with_string(svg, (1100, 500)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 2));
    // Each box says how many values it is of: the planners ran on different numbers of
    // queries (hybrid-astar on the first ones), and a length box is of the plans found.
    let times: Vec<Vec<f64>> =
        report.planners.iter().map(|p| p.times_us.iter().map(|t| t.max(1e-3)).collect()).collect();
    let names: Vec<String> =
        report.planners.iter().map(|p| format!("{} n={}", p.planner, p.times_us.len())).collect();
    // A planner that planned almost nothing gets no length box: it would describe only the
    // few easy queries it solved.
    let lengths: Vec<Vec<f64>> = report
        .planners
        .iter()
        .map(|p| {
            if p.success_rate < super::MIN_COMPARED_SHARE {
                Vec::new()
            } else {
                p.lengths_m.iter().flatten().copied().collect()
            }
        })
        .collect();
    let length_names: Vec<String> = report
        .planners
        .iter()
        .zip(&lengths)
        .map(|(p, l)| {
            let found = p.lengths_m.iter().flatten().count();
            if l.is_empty() && found > 0 {
                format!("{} n={found}, too few", p.planner)
            } else {
                format!("{} n={found}", p.planner)
            }
        })
        .collect();

    let t_max = times.iter().flatten().copied().fold(1.0, f64::max) * 2.0;
    let t_min = times.iter().flatten().copied().fold(f64::INFINITY, f64::min).min(1.0) / 2.0;
    let mut chart = ChartBuilder::on(&panels[0])
        .caption(
            format!("planning time on {} (n queries per planner)", report.field),
            ("sans-serif", 18),
        )
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(names[..].into_segmented(), (t_min as f32..t_max as f32).log_scale())?;
    chart
        .configure_mesh()
        .y_desc("microseconds (log)")
        .x_label_formatter(&label)
        .light_line_style(WHITE)
        .draw()?;
    chart.draw_series(names.iter().zip(&times).filter(|(_, v)| !v.is_empty()).map(
        |(name, v)| {
            Boxplot::new_vertical(SegmentValue::CenterOf(name), &Quartiles::new(v)).width(40)
        },
    ))?;

    let l_max = lengths.iter().flatten().copied().fold(1.0, f64::max) * 1.05;
    let mut chart = ChartBuilder::on(&panels[1])
        .caption("path length (n plans found)", ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(length_names[..].into_segmented(), 0f32..l_max as f32)?;
    chart
        .configure_mesh()
        .y_desc("metres")
        .x_label_formatter(&label)
        .light_line_style(WHITE)
        .draw()?;
    chart.draw_series(length_names.iter().zip(&lengths).filter(|(_, v)| !v.is_empty()).map(
        |(name, v)| {
            Boxplot::new_vertical(SegmentValue::CenterOf(name), &Quartiles::new(v)).width(40)
        },
    ))?;
    root.present()?;
    Ok(())
}
