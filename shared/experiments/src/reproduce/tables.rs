//! The paper's figures, and ours beside them.

use std::fmt::Write;

use crate::Results;

/// Table I: (source, regularizer, features, error %).
pub const PAPER_TABLE_I: [(&str, &str, usize, f64); 6] = [
    ("sim", "none", 1156, 27.9),
    ("sim", "l1", 58, 1.15),
    ("sim", "l2", 1156, 1.15),
    ("vision", "none", 1174, 30.7),
    ("vision", "l1", 82, 6.27),
    ("vision", "l2", 1174, 7.42),
];

/// Table II: (training source, test source, error %). The paper's "Real Robots" is our
/// `vision`, its "Simulation" our `sim`.
pub const PAPER_TABLE_II: [(&str, &str, f64); 4] = [
    ("vision", "vision", 6.27),
    ("vision", "sim", 1.10),
    ("sim", "sim", 1.15),
    ("sim", "vision", 6.36),
];

/// Table III: (selection source, retraining source, regularizer, error %).
pub const PAPER_TABLE_III: [(&str, &str, &str, f64); 8] = [
    ("vision", "vision", "none", 9.55),
    ("vision", "vision", "l2", 6.88),
    ("sim", "vision", "none", 10.8),
    ("sim", "vision", "l2", 5.83),
    ("sim", "sim", "none", 5.15),
    ("sim", "sim", "l2", 1.21),
    ("vision", "sim", "none", 4.17),
    ("vision", "sim", "l2", 1.27),
];

pub fn paper_json() -> serde_json::Value {
    serde_json::json!({
        "table_i": PAPER_TABLE_I.iter().map(|(s, r, f, e)| serde_json::json!({"source": s, "regularizer": r, "features": f, "error_percent": e})).collect::<Vec<_>>(),
        "table_ii": PAPER_TABLE_II.iter().map(|(a, b, e)| serde_json::json!({"training": a, "test": b, "error_percent": e})).collect::<Vec<_>>(),
        "table_iii": PAPER_TABLE_III.iter().map(|(a, b, r, e)| serde_json::json!({"selection": a, "retraining": b, "regularizer": r, "error_percent": e})).collect::<Vec<_>>(),
    })
}

fn source_name(s: &str) -> &'static str {
    match s {
        "sim" => "Simulation (`sim`)",
        _ => "Real Robots (`vision`)",
    }
}

fn reg_name(r: &str) -> &'static str {
    match r {
        "none" => "None",
        "l1" => "ℓ1",
        _ => "ℓ2",
    }
}

fn pct(v: f64) -> String {
    format!("{:.2}", 100.0 * v)
}

pub fn markdown(r: &Results) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# Results against the paper\n");
    let _ = writeln!(
        s,
        "{} frames per dataset; seeds (train, hold-out, test): sim {:?}, vision {:?}; {} features; {:.0} s in all.\n",
        r.frames_per_dataset, r.seeds["sim"], r.seeds["vision"], r.total_features, r.seconds
    );
    let _ = writeln!(
        s,
        "Errors are on the test recording, in percent: *offline* is Viterbi over the whole recording (the paper's measure), *online* the causal filter the live classifier runs.\n"
    );

    let _ = writeln!(s, "## Table I: error rates with different regularizers\n");
    let _ = writeln!(
        s,
        "| source | regularizer | features (paper) | features (ours) | error % (paper) | error % offline (ours) | error % online (ours) | λ |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for (src, reg, pf, pe) in PAPER_TABLE_I {
        let f = &r.table_i[src][reg];
        let _ = writeln!(
            s,
            "| {} | {} | {pf} | {} | {pe} | {} | {} | {:.4} |",
            source_name(src),
            reg_name(reg),
            f.active_features,
            pct(f.test.offline),
            pct(f.test.online),
            f.lambda
        );
    }

    let _ = writeln!(
        s,
        "\n## Table II: generalization between the sources (ℓ1 models)\n"
    );
    let _ = writeln!(
        s,
        "| training data | test data | error % (paper) | error % offline (ours) | error % online (ours) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|");
    for (a, b, pe) in PAPER_TABLE_II {
        let e = r
            .table_ii
            .iter()
            .find(|(x, y, _)| x == a && y == b)
            .map(|t| &t.2)
            .expect("every pairing");
        let _ = writeln!(
            s,
            "| {} | {} | {pe} | {} | {} |",
            source_name(a),
            source_name(b),
            pct(e.offline),
            pct(e.online)
        );
    }

    let _ = writeln!(
        s,
        "\n## Table III: retraining on only the selected features\n"
    );
    let _ = writeln!(
        s,
        "| selection data | retraining data | regularizer | features | error % (paper) | error % offline (ours) | error % online (ours) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (a, b, reg, pe) in PAPER_TABLE_III {
        let row = r
            .table_iii
            .iter()
            .find(|t| t.selection == a && t.retraining == b && t.regularizer == reg)
            .expect("every row");
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {pe} | {} | {} |",
            source_name(a),
            source_name(b),
            reg_name(reg),
            row.features,
            pct(row.test.offline),
            pct(row.test.online)
        );
    }

    let _ = writeln!(s, "\n## The ℓ1 paths\n");
    let _ = writeln!(
        s,
        "| source | λ values | λ₀ | λ* (step) | active at λ* | hold-out error % at λ* | most active | ℓ1 path s | ℓ2 grid s |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|");
    for (src, p) in &r.paths {
        let _ = writeln!(
            s,
            "| {src} | {} | {:.1} | {:.4} ({}) | {} | {} | {} | {:.1} | {:.1} |",
            p.steps,
            p.lambda_max,
            p.best_lambda,
            p.best_step,
            p.best_active,
            pct(p.best_holdout_error),
            p.max_active,
            p.seconds,
            p.l2_seconds
        );
    }

    let _ = writeln!(
        s,
        "\n## Error against lag (ℓ1 models; lag 0 is the causal filter)\n"
    );
    let lags: Vec<usize> = r
        .lag_errors
        .values()
        .next()
        .map(|v| v.iter().map(|(l, _)| *l).collect())
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "| source | {} |",
        lags.iter()
            .map(|l| format!("lag {l}"))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    let _ = writeln!(s, "|---|{}", "---|".repeat(lags.len()));
    for (src, v) in &r.lag_errors {
        let _ = writeln!(
            s,
            "| {src} | {} |",
            v.iter()
                .map(|(_, e)| pct(*e))
                .collect::<Vec<_>>()
                .join(" | ")
        );
    }

    let _ = writeln!(s, "\n## The datasets\n");
    let _ = writeln!(
        s,
        "| dataset | seed | tags per minute | frames as seeker | EKF position RMSE / raw (mm) | velocity RMSE (mm/s) | mean NIS |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (name, d) in &r.datasets {
        let ekf = match &d.tracking {
            Some(t) => format!(
                "{:.2} / {:.2} | {:.1} | {:.2}",
                t.position_rmse_mm, t.raw_rmse_mm, t.velocity_rmse_mm_s, t.mean_nis
            ),
            None => "— (true positions) | — | —".to_string(),
        };
        let _ = writeln!(
            s,
            "| {name} | {} | {:.2} | {:?} | {ekf} |",
            d.seed, d.tags_per_minute, d.label_counts
        );
    }
    let _ = writeln!(
        s,
        "\nFigures: `figure2-sim`, `figure2-vision` (each weight along the path against ‖w_λ‖₁ / ‖w_unregularized‖₁) and `figure3-sim`, `figure3-vision` (hold-out error and active features against λ, λ* dotted), as PNG and SVG."
    );
    s
}
