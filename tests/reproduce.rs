//! `seeker reproduce --quick`, the smoke test of the paper's experiments: every table, figure
//! and model is written, the numbers are sane and consistent with each other.

use seeker_system::{failed, ok, seeker};

fn rate(v: &serde_json::Value) -> f64 {
    let r = v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"));
    assert!(
        (0.0..=1.0).contains(&r),
        "an error rate outside [0, 1]: {r}"
    );
    r
}

#[test]
fn quick_reproduce_writes_every_table_figure_and_model() {
    let dir = tempfile::tempdir().unwrap();
    let stdout = ok(&seeker(
        dir.path(),
        &["reproduce", "--quick", "--out", "out"],
    ));
    let out = dir.path().join("out");
    // stdout is tables.md.
    let md = std::fs::read_to_string(out.join("tables.md")).unwrap();
    assert_eq!(stdout, md);
    for table in ["Table I", "Table II", "Table III"] {
        assert!(md.contains(table), "tables.md lacks {table}");
    }

    let t: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("tables.json")).unwrap()).unwrap();
    assert_eq!(t["frames_per_dataset"], 7200);
    assert_eq!(t["total_features"], 1173);
    for source in ["sim", "vision"] {
        let row = &t["table_i"][source];
        let l1 = row["l1"]["active_features"].as_u64().unwrap();
        assert!(l1 > 0 && l1 < 1173, "{source}: ℓ1 keeps {l1} features");
        assert_eq!(row["l2"]["active_features"], 1173);
        for reg in ["none", "l1", "l2"] {
            rate(&row[reg]["test"]["offline"]);
            rate(&row[reg]["test"]["online"]);
        }
        // λ* is the path's best hold-out step, and the ℓ1 row is its model.
        let path = &t["paths"][source];
        assert_eq!(path["steps"], 30);
        assert_eq!(path["best_lambda"], row["l1"]["lambda"]);
        assert_eq!(path["best_active"], row["l1"]["active_features"]);
        // The causal filter at lag 0 is the online error of the ℓ1 model.
        let lags = t["lag_errors"][source].as_array().unwrap();
        assert_eq!(lags[0][0], 0);
        assert_eq!(lags[0][1], row["l1"]["test"]["online"]);
        for name in [
            format!("figure2-{source}.png"),
            format!("figure3-{source}.png"),
        ] {
            let bytes = std::fs::read(out.join(&name)).unwrap();
            assert!(bytes.starts_with(b"\x89PNG"), "{name} is not a PNG");
        }
        for name in [
            format!("figure2-{source}.svg"),
            format!("figure3-{source}.svg"),
        ] {
            let svg = std::fs::read_to_string(out.join(&name)).unwrap();
            assert!(svg.contains("<svg") && svg.contains("<text"), "{name}");
        }
        for reg in ["none", "l1", "l2"] {
            let model = out.join("models").join(format!("{source}-{reg}.model"));
            let shown = ok(&seeker(
                dir.path(),
                &["model", "show", "--json", model.to_str().unwrap()],
            ));
            let shown: serde_json::Value = serde_json::from_str(&shown).unwrap();
            assert_eq!(shown["training"]["regularizer"], reg);
        }
    }
    // Table II: the ℓ1 model of each source on each source's test data.
    let pairs = t["table_ii"].as_array().unwrap();
    assert_eq!(pairs.len(), 4);
    for p in pairs {
        rate(&p[2]["offline"]);
    }
    // Table III: both selections × both retraining sources × {none, ℓ2}.
    assert_eq!(t["table_iii"].as_array().unwrap().len(), 8);
}

#[test]
fn reproduce_needs_an_output_directory_it_can_write() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("taken"), "a file, not a directory").unwrap();
    let err = failed(&seeker(
        dir.path(),
        &["reproduce", "--quick", "--out", "taken"],
    ));
    assert!(err.contains("taken"), "{err}");
}
