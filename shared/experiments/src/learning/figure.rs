//! The learning curve's figure, as PNG and SVG.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::{FONT, Figure, both, err};

struct LearningCurve<'a> {
    curve: &'a crate::learning::Curve,
}

fn likelihood_color(model: &str, l: seeker_crf::Likelihood) -> RGBColor {
    match (model, l) {
        ("agent", seeker_crf::Likelihood::Joint) => RGBColor(44, 160, 44),
        ("agent", seeker_crf::Likelihood::Filter) => RGBColor(148, 103, 189),
        (_, seeker_crf::Likelihood::Joint) => RGBColor(31, 119, 180),
        (_, seeker_crf::Likelihood::Filter) => RGBColor(214, 39, 40),
    }
}

impl Figure for LearningCurve<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let points = &self.curve.points;
        let mut sources: Vec<&str> = points.iter().map(|p| p.source.as_str()).collect();
        sources.dedup();
        let panels = root.split_evenly((1, sources.len().max(1)));
        let lo = points
            .iter()
            .map(|p| p.minutes)
            .fold(f64::INFINITY, f64::min)
            * 0.8;
        let hi = points.iter().map(|p| p.minutes).fold(0.0, f64::max) * 1.25;
        for (panel, source) in panels.iter().zip(&sources) {
            let mine: Vec<_> = points.iter().filter(|p| p.source == *source).collect();
            let top = mine
                .iter()
                .map(|p| p.live.max(p.offline))
                .fold(0.0, f64::max)
                * 100.0
                * 1.15;
            let mut chart = ChartBuilder::on(panel)
                .caption(format!("{source}: test error"), (FONT, 20))
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(55)
                .build_cartesian_2d((lo..hi).log_scale(), 0.0..top.max(1.0))
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_labels(5)
                .x_label_formatter(&|m| format!("{m:.0}"))
                .x_desc("minutes of training game (log scale)")
                .y_desc("% of frames wrong")
                .label_style((FONT, 14))
                .draw()
                .map_err(err)?;
            for (model, likelihood) in ["paper", "agent"]
                .into_iter()
                .flat_map(|m| seeker_crf::Likelihood::ALL.map(|l| (m, l)))
            {
                let mut line: Vec<_> = mine
                    .iter()
                    .filter(|p| p.likelihood == likelihood && p.model == model)
                    .collect();
                if line.is_empty() {
                    continue;
                }
                line.sort_by(|a, b| a.minutes.total_cmp(&b.minutes));
                let color = likelihood_color(model, likelihood);
                chart
                    .draw_series(LineSeries::new(
                        line.iter().map(|p| (p.minutes, 100.0 * p.live)),
                        color.stroke_width(3),
                    ))
                    .map_err(err)?
                    .label(format!("{model}, {likelihood}: live (filter)"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                    });
                chart
                    .draw_series(
                        line.iter()
                            .map(|p| Circle::new((p.minutes, 100.0 * p.live), 4, color.filled())),
                    )
                    .map_err(err)?;
                chart
                    .draw_series(DashedLineSeries::new(
                        line.iter().map(|p| (p.minutes, 100.0 * p.offline)),
                        8,
                        5,
                        color.stroke_width(2),
                    ))
                    .map_err(err)?
                    .label(format!("{model}, {likelihood}: offline (Viterbi), dashed"))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
                    });
            }
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .label_font((FONT, 13))
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
        Ok(())
    }
}

/// The learning curve: live (solid) and offline (dashed) test error against minutes of
/// training game, one panel per source, one colour per likelihood.
pub fn learning_curve(stem: &Path, curve: &crate::learning::Curve) -> Result<()> {
    both(stem, &LearningCurve { curve })
}
