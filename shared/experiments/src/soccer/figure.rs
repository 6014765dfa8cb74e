//! The soccer benchmark's figure: each method's F1 per activity class, as PNG and SVG.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use super::SoccerReport;
use crate::figures::{FONT, Figure, PALETTE, both, category_label, err};

/// F1 per class (bars), one colour per method.
pub fn per_class_f1(stem: &Path, report: &SoccerReport) -> Result<()> {
    both(stem, &PerClass { report })
}

struct PerClass<'a> {
    report: &'a SoccerReport,
}

impl Figure for PerClass<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let classes: Vec<String> = super::activity_model::class_names();
        let palette = PALETTE;
        let labels: Vec<String> = classes.iter().map(|c| c.replace('_', " ")).collect();
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Division {} ({} robots), unseen games {:?}: F1 per activity",
                    self.report.division.to_uppercase(),
                    self.report.robots,
                    self.report.seeds
                ),
                (FONT, 17),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..classes.len() as f64, 0.0..1.45)
            .map_err(err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(classes.len() * 2 + 1)
            .x_label_formatter(&|x| category_label(*x, &labels))
            .y_labels(8)
            .y_label_formatter(&|y| {
                if *y <= 1.0 {
                    format!("{y:.1}")
                } else {
                    String::new()
                }
            })
            .y_desc("F1")
            .label_style((FONT, 11))
            .draw()
            .map_err(err)?;
        // A method whose classes are an earlier one's (the same filter, its targets decided
        // otherwise) draws no bars of its own.
        let all = &self.report.methods;
        let methods: Vec<_> = all
            .iter()
            .enumerate()
            .filter(|(m, method)| all[..*m].iter().all(|e| e.scores != method.scores))
            .map(|(_, method)| method)
            .collect();
        let width = 0.8 / methods.len().max(1) as f64;
        for (m, method) in methods.iter().enumerate() {
            let color = palette[m % palette.len()];
            let bars: Vec<_> = classes
                .iter()
                .enumerate()
                .map(|(k, class)| {
                    let f1 = method
                        .scores
                        .classes
                        .iter()
                        .find(|c| &c.class == class)
                        .map_or(0.0, |c| c.f1);
                    let x0 = k as f64 + 0.1 + m as f64 * width;
                    Rectangle::new([(x0, 0.0), (x0 + width * 0.9, f1)], color.filled())
                })
                .collect();
            chart
                .draw_series(bars)
                .map_err(err)?
                .label(format!(
                    "{} (macro-F1 {:.3})",
                    method.method, method.scores.macro_f1
                ))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 14, y + 5)], color.filled())
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .label_font((FONT, 12))
            .position(SeriesLabelPosition::UpperMiddle)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
        Ok(())
    }
}
