//! Figures 2 and 3 as PNG and SVG, drawn with plotters and a bundled font (no system fonts), and
//! what every study's figure draws with (each study's own figure is beside it: `learning/figure.rs`, …).

use std::path::Path;
use std::sync::Once;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use seeker_crf::path::Path as L1Path;
use seeker_features::{Family, FeatureSpace};

use crate::with_ext;

pub(crate) const SIZE: (u32, u32) = (1000, 650);
pub(crate) const FONT: &str = "sans-serif";

/// The bar charts' colours, one per method.
pub(crate) const PALETTE: [RGBColor; 13] = [
    RGBColor(140, 140, 140),
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
    RGBColor(0, 0, 0),
    RGBColor(255, 187, 120),
    RGBColor(152, 223, 138),
];

/// A bar chart's x label: category k's name under the middle of its slot [k, k + 1), nothing
/// elsewhere.
pub(crate) fn category_label(x: f64, names: &[String]) -> String {
    let k = (x - 0.5).round();
    if (x - 0.5 - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < names.len() {
        names[k as usize].clone()
    } else {
        String::new()
    }
}

pub(crate) fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // DejaVu Sans, bundled with its licence in fonts/.
        let _ = plotters::style::register_font(
            FONT,
            FontStyle::Normal,
            include_bytes!("../fonts/DejaVuSans.ttf"),
        );
    });
}

pub(crate) fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e:?}")
}

/// A figure that can be drawn on any backend.
pub(crate) trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()>;
}

/// Draws a figure both ways: `<stem>.png` and `<stem>.svg`.
pub(crate) fn both(stem: &Path, figure: &impl Figure) -> Result<()> {
    register_font();
    let png = with_ext(stem, "png");
    figure.draw(BitMapBackend::new(&png, SIZE).into_drawing_area())?;
    let svg = with_ext(stem, "svg");
    figure.draw(SVGBackend::new(&svg, SIZE).into_drawing_area())?;
    Ok(())
}

fn family_color(f: Family) -> RGBColor {
    match f {
        Family::Intercept => RGBColor(0, 0, 0),
        Family::Transition => RGBColor(120, 120, 120),
        Family::Raw => RGBColor(31, 119, 180),
        Family::Velocity => RGBColor(255, 127, 14),
        Family::Chasing => RGBColor(44, 160, 44),
        Family::VelocityCorrelation => RGBColor(214, 39, 40),
        Family::VelocityThreshold => RGBColor(148, 103, 189),
        Family::DistanceThreshold => RGBColor(140, 86, 75),
        Family::EkfVelocity => RGBColor(227, 119, 194),
        Family::Smoothed => RGBColor(188, 189, 34),
        Family::SmoothedThreshold => RGBColor(23, 190, 207),
        Family::Events => RGBColor(255, 187, 120),
    }
}

struct PathWeights<'a> {
    title: String,
    xs: Vec<f64>,
    dense: Vec<Vec<f64>>,
    ever: Vec<usize>,
    space: &'a FeatureSpace,
    x_max: f64,
    y_range: (f64, f64),
}

impl Figure for PathWeights<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()> {
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, (FONT, 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(0.0..self.x_max, self.y_range.0..self.y_range.1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("‖w_λ‖₁ / ‖w_unregularized‖₁")
            .y_desc("weight (standardized features)")
            .label_style((FONT, 14))
            .draw()
            .map_err(err)?;
        for &j in &self.ever {
            let color = self.space.feature_family(j).map_or(BLACK, family_color);
            let points: Vec<(f64, f64)> = self
                .xs
                .iter()
                .zip(&self.dense)
                .map(|(&x, w)| (x, w[j]))
                .collect();
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(1)))
                .map_err(err)?;
        }
        for f in Family::ALL {
            let color = family_color(f);
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(0.0, 0.0), (0.0, 0.0)],
                    color.stroke_width(3),
                )))
                .map_err(err)?
                .label(f.name())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(3))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font((FONT, 13))
            .position(SeriesLabelPosition::UpperLeft)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
        Ok(())
    }
}

/// Steps past λ* that Figure 2 still shows.
const PAST_BEST: usize = 10;

/// Figure 2: the weights along the ℓ1 path against ‖w_λ‖₁ / ‖w_unregularized‖₁ — as the
/// paper, a portion: from the empty model to a little past λ*.
pub fn path_weights(
    stem: &Path,
    path: &L1Path,
    unregularized_l1: f64,
    space: &FeatureSpace,
    source: &str,
) -> Result<()> {
    let n = space.num_features();
    let scale = unregularized_l1.max(1e-12);
    let shown = &path.steps[..(path.best + PAST_BEST + 1).min(path.steps.len())];
    let xs: Vec<f64> = shown.iter().map(|s| s.l1_norm / scale).collect();
    let dense: Vec<Vec<f64>> = shown.iter().map(|s| s.dense_weights(n)).collect();
    let ever: Vec<usize> = (0..n)
        .filter(|&j| dense.iter().any(|w| w[j] != 0.0))
        .collect();
    let (lo, hi) = dense
        .iter()
        .flatten()
        .fold((0.0f64, 0.0f64), |(a, b), &v| (a.min(v), b.max(v)));
    let pad = 0.05 * (hi - lo).max(1e-9);
    let figure = PathWeights {
        title: format!(
            "Figure 2 ({source}): the ℓ1 path from λ₀ to {PAST_BEST} steps past λ*, {} features",
            ever.len()
        ),
        x_max: xs.iter().copied().fold(0.0, f64::max).max(1e-9) * 1.02,
        xs,
        dense,
        ever,
        space,
        y_range: (lo - pad, hi + pad),
    };
    both(stem, &figure)
}

struct HoldoutError<'a> {
    title: String,
    path: &'a L1Path,
    x_range: (f64, f64),
    max_active: usize,
    max_error: f64,
}

impl Figure for HoldoutError<'_> {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()> {
        let (lo, hi) = self.x_range;
        let best = &self.path.steps[self.path.best];
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(&self.title, (FONT, 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .right_y_label_area_size(65)
            .build_cartesian_2d(
                (lo..hi).log_scale(),
                0..(self.max_active + self.max_active / 10),
            )
            .map_err(err)?
            .set_secondary_coord((lo..hi).log_scale(), 0.0..self.max_error);
        chart
            .configure_mesh()
            .x_labels(6)
            .x_desc("λ (log scale)")
            .y_desc("features with non-zero weight (solid)")
            .label_style((FONT, 14))
            .draw()
            .map_err(err)?;
        chart
            .configure_secondary_axes()
            .y_desc("hold-out error, % (dashed)")
            .label_style((FONT, 14))
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                self.path.steps.iter().map(|s| (s.lambda, s.active)),
                BLUE.stroke_width(2),
            ))
            .map_err(err)?;
        chart
            .draw_secondary_series(DashedLineSeries::new(
                self.path
                    .steps
                    .iter()
                    .map(|s| (s.lambda, 100.0 * s.holdout_error)),
                8,
                5,
                RED.stroke_width(2),
            ))
            .map_err(err)?;
        chart
            .draw_secondary_series(DashedLineSeries::new(
                vec![(best.lambda, 0.0), (best.lambda, self.max_error)],
                2,
                4,
                BLACK.stroke_width(1),
            ))
            .map_err(err)?;
        root.present().map_err(err)?;
        Ok(())
    }
}

/// Figure 3: hold-out error and active features against λ, λ* marked.
pub fn holdout_error(
    stem: &Path,
    path: &L1Path,
    total_features: usize,
    source: &str,
) -> Result<()> {
    let lambdas: Vec<f64> = path.steps.iter().map(|s| s.lambda).collect();
    let best = &path.steps[path.best];
    let figure = HoldoutError {
        title: format!(
            "Figure 3 ({source}): λ* = {:.3}, {} of {total_features} features, hold-out error {:.2} %",
            best.lambda,
            best.active,
            100.0 * best.holdout_error
        ),
        path,
        x_range: (
            lambdas.iter().copied().fold(f64::INFINITY, f64::min) * 0.8,
            lambdas.iter().copied().fold(0.0, f64::max) * 1.25,
        ),
        max_active: path
            .steps
            .iter()
            .map(|s| s.active)
            .max()
            .unwrap_or(0)
            .max(10),
        max_error: path
            .steps
            .iter()
            .map(|s| s.holdout_error)
            .fold(0.0, f64::max)
            .max(0.01)
            * 100.0
            * 1.1,
    };
    both(stem, &figure)
}
