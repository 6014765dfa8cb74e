//! The real data's figure: agreement per method, as PNG and SVG.

use std::path::Path;

use anyhow::Result;
use plotters::coord::Shift;
use plotters::prelude::*;

use crate::figures::{FONT, Figure, PALETTE, SIZE, both, category_label, err};

/// Real data: agreement per method (bars) by kind of frame, pooled over both halves' tests;
/// one panel per task.
pub fn real_agreement(stem: &Path, report: &crate::real::RealReport) -> Result<()> {
    both(stem, &RealAgreement { report })
}

struct RealAgreement<'a> {
    report: &'a crate::real::RealReport,
}

impl Figure for RealAgreement<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()> {
        use crate::real::{Breakdown, Rate, Task};
        root.fill(&WHITE).map_err(err)?;
        let (left, right) = root.split_horizontally(SIZE.0 / 2);
        type Of = fn(&Breakdown) -> Rate;
        let kinds: [(&str, Of); 5] = [
            ("all", |b| b.all),
            ("ball seen", |b| b.ball_seen),
            ("ball unseen", |b| b.ball_unseen),
            ("held, unseen", |b| b.held_ball_unseen),
            ("1 s after", |b| b.after_change),
        ];
        let palette = PALETTE;
        let kind_names: Vec<String> = kinds.iter().map(|(n, _)| n.to_string()).collect();
        for (area, task) in [(left, Task::Holder), (right, Task::Team)] {
            // SkillCorner's two tests (each half once), pooled per method.
            let mut methods: Vec<&str> = Vec::new();
            for r in &self.report.rows {
                if r.task == task && !methods.contains(&r.method.as_str()) {
                    methods.push(&r.method);
                }
            }
            let pooled = |method: &str, of: Of| {
                let (agree, frames) = self
                    .report
                    .rows
                    .iter()
                    .filter(|r| r.task == task && r.method == method)
                    .filter(|r| r.tested_on.starts_with("skillcorner"))
                    .fold((0, 0), |(a, n), r| {
                        (a + of(&r.test).agree, n + of(&r.test).frames)
                    });
                100.0 * agree as f64 / frames.max(1) as f64
            };
            let mut chart = ChartBuilder::on(&area)
                .caption(
                    format!("{} (SkillCorner, each half tested)", task.name()),
                    (FONT, 17),
                )
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..kinds.len() as f64, 0.0..175.0)
                .map_err(err)?;
            chart
                .configure_mesh()
                .disable_x_mesh()
                .x_labels(kinds.len() * 2 + 1)
                .x_label_formatter(&|x| category_label(*x, &kind_names))
                .y_labels(6)
                .y_label_formatter(&|y| {
                    if *y <= 100.0 {
                        format!("{y:.0}")
                    } else {
                        String::new()
                    }
                })
                .y_desc("agreement with the labels, %")
                .label_style((FONT, 12))
                .draw()
                .map_err(err)?;
            let width = 0.8 / methods.len().max(1) as f64;
            for (m, method) in methods.iter().enumerate() {
                let color = palette[m % palette.len()];
                let bars: Vec<_> = kinds
                    .iter()
                    .enumerate()
                    .map(|(k, (_, of))| {
                        let x0 = k as f64 + 0.1 + m as f64 * width;
                        Rectangle::new(
                            [(x0, 0.0), (x0 + width * 0.9, pooled(method, *of))],
                            color.filled(),
                        )
                    })
                    .collect();
                chart
                    .draw_series(bars)
                    .map_err(err)?
                    .label(method.to_string())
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
        }
        root.present().map_err(err)?;
        Ok(())
    }
}
