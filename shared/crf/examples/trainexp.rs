use seeker_crf::*;
use seeker_features::*;
fn main() {
    let kind = if std::env::args().nth(1).as_deref() == Some("vision") {
        seeker_stages::SourceKind::Vision
    } else {
        seeker_stages::SourceKind::Sim
    };
    let frac: f64 = std::env::args()
        .nth(2)
        .map(|s| s.parse().unwrap())
        .unwrap_or(0.1);
    let space = FeatureSpace::new(Layout::Full);
    let (f, _) =
        seeker_stages::dataset::generate(&seeker_stages::SourceConfig::new(kind), 1, 36_000)
            .unwrap();
    let (h, _) =
        seeker_stages::dataset::generate(&seeker_stages::SourceConfig::new(kind), 2, 36_000)
            .unwrap();
    let t = ObservationTable::new(&space, &f).unwrap();
    let s = Standardization::from_table(&space, &t);
    let ht = ObservationTable::new(&space, &h).unwrap();
    let o = Objective::new(&space, &t, &s, 1000);
    let ho = Objective::new(&space, &ht, &s, 36_000);
    let free = s.live_features(&space);
    let lmax = lambda_max(&o, &free);
    println!(
        "lambda_max {lmax:.1}, dead features {}",
        free.iter().filter(|f| !**f).count()
    );
    let term = optim::Termination::for_frames(36_000);
    let holdout = |w: &[f64]| {
        let (u, p) = ho.potentials(w, 0..36_000);
        error_rate(&decode_potentials(&u, &p, Decoder::Viterbi), &ht.labels)
    };
    let zero = vec![0.0; space.num_features()];
    for opt in [L1Optimizer::Owlqn, L1Optimizer::Pcg] {
        let fit = fit(
            &o,
            Regularizer::L1 {
                lambda: lmax * frac,
            },
            opt,
            &zero,
            &free,
            &term,
        );
        println!(
            "l1 {:?} λ={:.1}: obj {:.6} nll {:.2} iters {} evals {} {:?} opt {:.3e} {:.2}s active {} holdout {:.4}",
            opt,
            lmax * frac,
            fit.objective,
            fit.nll,
            fit.iterations,
            fit.evaluations,
            fit.stop,
            fit.optimality,
            fit.seconds,
            fit.weights.iter().filter(|w| **w != 0.0).count(),
            holdout(&fit.weights)
        );
    }
    let fit2 = fit(
        &o,
        Regularizer::L2 { lambda: 1.0 },
        L1Optimizer::Pcg,
        &zero,
        &free,
        &term,
    );
    println!(
        "l2 λ=1: obj {:.3} iters {} evals {} {:?} {:.2}s holdout {:.4}",
        fit2.objective,
        fit2.iterations,
        fit2.evaluations,
        fit2.stop,
        fit2.seconds,
        holdout(&fit2.weights)
    );
    let fit0 = fit(&o, Regularizer::None, L1Optimizer::Pcg, &zero, &free, &term);
    println!(
        "none: obj {:.3} iters {} evals {} {:?} {:.2}s holdout {:.4} |w|max {:.1}",
        fit0.objective,
        fit0.iterations,
        fit0.evaluations,
        fit0.stop,
        fit0.seconds,
        holdout(&fit0.weights),
        fit0.weights.iter().fold(0.0f64, |m, w| m.max(w.abs()))
    );
}
