//! Figures 2 and 3 as PNG and SVG, drawn with plotters and a bundled font (no system fonts).

use std::path::Path;
use std::sync::Once;

use anyhow::{Result, anyhow};
use plotters::coord::Shift;
use plotters::prelude::*;

use seeker_crf::path::Path as L1Path;
use seeker_features::{Family, FeatureSpace};

use crate::with_ext;

const SIZE: (u32, u32) = (1000, 650);
const FONT: &str = "sans-serif";

fn register_font() {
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

fn err<E: std::fmt::Debug>(e: E) -> anyhow::Error {
    anyhow!("drawing: {e:?}")
}

/// A figure that can be drawn on any backend.
trait Figure {
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> Result<()>;
}

/// Draws a figure both ways: `<stem>.png` and `<stem>.svg`.
fn both(stem: &Path, figure: &impl Figure) -> Result<()> {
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
        let palette = [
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
                .x_label_formatter(&|x| {
                    let k = (x - 0.5).round();
                    if (x - 0.5 - k).abs() < 1e-6 && k >= 0.0 && (k as usize) < kinds.len() {
                        kinds[k as usize].0.to_string()
                    } else {
                        String::new()
                    }
                })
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
