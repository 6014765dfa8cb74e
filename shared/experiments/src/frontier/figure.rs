//! The cost–error front's figure, as PNG and SVG.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::{FONT, Figure, err, register_font};
use crate::with_ext;

/// Which test error of a front point a panel shows.
type ErrorOf = fn(&crate::frontier::FrontPoint) -> f64;

struct CostFront<'a> {
    front: &'a crate::frontier::Front,
}

fn penalty_color(p: crate::training::Penalty) -> RGBColor {
    match p {
        crate::training::Penalty::L1 => RGBColor(31, 119, 180),
        crate::training::Penalty::GroupL1 => RGBColor(44, 160, 44),
        crate::training::Penalty::CostGroupL1 => RGBColor(214, 39, 40),
    }
}

impl Figure for CostFront<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let runs = &self.front.runs;
        let mut sources: Vec<&str> = runs.iter().map(|r| r.source.as_str()).collect();
        sources.dedup();
        let decoders: [(&str, ErrorOf); 3] = [
            ("live (filter)", |p| p.live),
            ("lag 30", |p| p.lagged),
            ("offline (Viterbi)", |p| p.offline),
        ];
        let full = &self.front.paper_full;
        let lo = runs
            .iter()
            .flat_map(|r| r.points.iter().map(|p| p.instructions))
            .fold(full.instructions, f64::min)
            * 0.8;
        let hi = runs
            .iter()
            .flat_map(|r| r.points.iter().map(|p| p.instructions))
            .fold(full.instructions, f64::max)
            * 1.25;
        let panels = root.split_evenly((decoders.len(), sources.len().max(1)));
        for (row, (decoder, value)) in decoders.iter().enumerate() {
            for (col, source) in sources.iter().enumerate() {
                let panel = &panels[row * sources.len() + col];
                let mine: Vec<_> = runs.iter().filter(|r| r.source == *source).collect();
                // Errors from a fraction of a percent to the empty model's two thirds: a log
                // scale shows both ends.
                let best = mine
                    .iter()
                    .flat_map(|r| r.points.iter().map(value))
                    .fold(f64::INFINITY, f64::min);
                let (bottom, top) = ((best * 100.0 * 0.8).max(0.01), 100.0);
                let mut chart = ChartBuilder::on(panel)
                    .caption(format!("{source}: {decoder} test error"), (FONT, 18))
                    .margin(10)
                    .x_label_area_size(40)
                    .y_label_area_size(50)
                    .build_cartesian_2d((lo..hi).log_scale(), (bottom..top).log_scale())
                    .map_err(err)?;
                chart
                    .configure_mesh()
                    .x_labels(6)
                    .x_label_formatter(&|x| format!("{x:.0}"))
                    .x_desc("instructions per frame (log scale)")
                    .y_desc("% of frames wrong (log scale)")
                    .y_label_formatter(&|y| format!("{y:.1}"))
                    .label_style((FONT, 12))
                    .draw()
                    .map_err(err)?;
                chart
                    .draw_series(LineSeries::new(
                        vec![(full.instructions, bottom), (full.instructions, top)],
                        BLACK.mix(0.4).stroke_width(2),
                    ))
                    .map_err(err)?
                    .label("the paper's full set")
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], BLACK.mix(0.4).stroke_width(2))
                    });
                for r in &mine {
                    let color = penalty_color(r.penalty);
                    let width = if r.catalog == "extended" { 3 } else { 1 };
                    let mut pts: Vec<(f64, f64)> = r
                        .points
                        .iter()
                        .map(|p| (p.instructions, (100.0 * value(p)).clamp(bottom, top)))
                        .collect();
                    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                    let label = format!(
                        "{}, {} catalog{}",
                        r.penalty.name(),
                        r.catalog,
                        if r.likelihood == seeker_crf::Likelihood::Joint {
                            ", joint (dashed)"
                        } else {
                            ", filter"
                        }
                    );
                    let style = color.stroke_width(width);
                    let series = if r.likelihood == seeker_crf::Likelihood::Joint {
                        chart
                            .draw_series(DashedLineSeries::new(pts, 6, 4, style))
                            .map_err(err)?
                    } else {
                        chart
                            .draw_series(LineSeries::new(pts, style))
                            .map_err(err)?
                    };
                    if row == 0 && col == 0 {
                        series.label(label).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], style)
                        });
                    }
                    let p = r.chosen();
                    chart
                        .draw_series(std::iter::once(Circle::new(
                            (p.instructions, (100.0 * value(p)).clamp(bottom, top)),
                            4,
                            color.filled(),
                        )))
                        .map_err(err)?;
                    // The paper's λ*: its catalog, its likelihood, its penalty.
                    if r.catalog == "paper"
                        && r.likelihood == seeker_crf::Likelihood::Joint
                        && r.penalty == crate::training::Penalty::L1
                    {
                        chart
                            .draw_series(std::iter::once(Cross::new(
                                (p.instructions, (100.0 * value(p)).clamp(bottom, top)),
                                9,
                                BLACK.stroke_width(3),
                            )))
                            .map_err(err)?;
                    }
                }
                if row == 0 {
                    let pareto: Vec<(f64, f64)> = crate::frontier::pareto(self.front, source)
                        .iter()
                        .map(|(_, p)| (p.instructions, (100.0 * p.live).clamp(bottom, top)))
                        .collect();
                    chart
                        .draw_series(LineSeries::new(pareto, BLACK.stroke_width(1)))
                        .map_err(err)?;
                }
                if row == 0 && col == 0 {
                    chart
                        .configure_series_labels()
                        .background_style(WHITE.mix(0.85))
                        .border_style(BLACK)
                        .label_font((FONT, 11))
                        .position(SeriesLabelPosition::UpperRight)
                        .draw()
                        .map_err(err)?;
                }
            }
        }
        root.present().map_err(err)?;
        Ok(())
    }
}

/// The cost–error front: test error against instructions per frame, a row per decoder and a
/// column per source; a line per path (colour: penalty; thick: extended catalog; dashed:
/// joint likelihood), its λ* a dot, the paper's λ* a cross, the paper's full set a grey line,
/// and the front of the live error in black.
pub fn front(stem: &Path, front: &crate::frontier::Front) -> Result<()> {
    register_font();
    let size = (1400, 1500);
    let figure = CostFront { front };
    figure.draw(BitMapBackend::new(&with_ext(stem, "png"), size).into_drawing_area())?;
    figure.draw(SVGBackend::new(&with_ext(stem, "svg"), size).into_drawing_area())?;
    Ok(())
}
