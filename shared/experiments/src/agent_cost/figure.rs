//! The figure of cost against the number of agents, as PNG and SVG.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::{FONT, Figure, SIZE, both, err};

/// Cost against the number of agents, log–log: instructions per frame of each stage (left),
/// end-to-end latency p50 and p99 at 60 Hz (right).
pub fn cost_against_agents(stem: &Path, report: &crate::agent_cost::CostReport) -> Result<()> {
    both(stem, &AgentCost { report })
}

struct AgentCost<'a> {
    report: &'a crate::agent_cost::CostReport,
}

impl Figure for AgentCost<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let rows = &self.report.rows;
        let (left, right) = root.split_horizontally(SIZE.0 / 2);
        let n_lo = rows.iter().map(|r| r.robots).min().unwrap_or(3) as f64 * 0.9;
        let n_hi = rows.iter().map(|r| r.robots).max().unwrap_or(32) as f64 * 1.1;
        type Of = fn(&crate::agent_cost::CostRow) -> f64;
        let stages: [(&str, f64, Of, RGBColor); 3] = [
            (
                "tracker",
                self.report.tracker_exponent,
                |r| r.tracker_instructions,
                RGBColor(31, 119, 180),
            ),
            (
                "features",
                self.report.features_exponent,
                |r| r.features_instructions,
                RGBColor(44, 160, 44),
            ),
            (
                "classifier",
                self.report.classifier_exponent,
                |r| r.classifier_instructions,
                RGBColor(214, 39, 40),
            ),
        ];
        let all: Vec<f64> = rows
            .iter()
            .flat_map(|r| stages.iter().map(move |s| (s.2)(r)))
            .filter(|v| *v > 0.0)
            .collect();
        let lo = all.iter().copied().fold(f64::INFINITY, f64::min).max(1.0) * 0.7;
        let hi = all.iter().copied().fold(1.0, f64::max) * 1.5;
        let mut chart = ChartBuilder::on(&left)
            .caption("instructions per frame, per stage", (FONT, 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((n_lo..n_hi).log_scale(), (lo..hi).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("robots (log scale)")
            .y_desc("instructions (log scale)")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .y_label_formatter(&|y| format!("{y:.0}"))
            .label_style((FONT, 12))
            .draw()
            .map_err(err)?;
        for (name, exponent, of, color) in stages {
            let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.robots as f64, of(r))).collect();
            dotted_line(
                &mut chart,
                points,
                format!("{name} (N^{exponent:.2})"),
                color,
            )?;
        }
        legend_upper_left(&mut chart)?;
        let top = rows.iter().map(|r| r.end_to_end_p99_us).fold(1.0, f64::max) * 1.3;
        let mut chart = ChartBuilder::on(&right)
            // benches/agents.sh runs the pipeline at the simulator's rate.
            .caption(
                format!(
                    "end to end at {} Hz, live pipeline",
                    seeker_frames::FrameRate::SIMULATOR
                ),
                (FONT, 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d((n_lo..n_hi).log_scale(), 0.0..top)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("robots (log scale)")
            .y_desc("µs")
            .x_label_formatter(&|x| format!("{x:.0}"))
            .label_style((FONT, 12))
            .draw()
            .map_err(err)?;
        let lines: [(&str, Of, RGBColor); 2] = [
            ("p50", |r| r.end_to_end_p50_us, RGBColor(31, 119, 180)),
            ("p99", |r| r.end_to_end_p99_us, RGBColor(214, 39, 40)),
        ];
        for (name, of, color) in lines {
            let points: Vec<(f64, f64)> = rows.iter().map(|r| (r.robots as f64, of(r))).collect();
            dotted_line(&mut chart, points, name.to_string(), color)?;
        }
        legend_upper_left(&mut chart)?;
        root.present().map_err(err)?;
        Ok(())
    }
}

/// A line through `points` with a dot at each, labelled for the legend.
fn dotted_line<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
    points: Vec<(f64, f64)>,
    label: String,
    color: RGBColor,
) -> Result<()>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .draw_series(LineSeries::new(points.clone(), color.stroke_width(2)))
        .map_err(err)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    chart
        .draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))
        .map_err(err)?;
    Ok(())
}

fn legend_upper_left<'a, DB: DrawingBackend + 'a, X, Y>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<X, Y>>,
) -> Result<()>
where
    X: Ranged<ValueType = f64>,
    Y: Ranged<ValueType = f64>,
{
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .label_font((FONT, 13))
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(err)
}
