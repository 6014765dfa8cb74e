use seeker_crf::*;
use seeker_features::*;
fn main() {
    let kind = if std::env::args().nth(1).as_deref() == Some("vision") {
        seeker_stages::SourceKind::Vision
    } else {
        seeker_stages::SourceKind::Sim
    };
    let optimizer = if std::env::args().nth(2).as_deref() == Some("owlqn") {
        L1Optimizer::Owlqn
    } else {
        L1Optimizer::Pcg
    };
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
    let holdout = |w: &[f64]| {
        let (u, p) = ho.potentials(w, 0..36_000);
        error_rate(&decode_potentials(&u, &p, Decoder::Viterbi), &ht.labels)
    };
    let mut opts = path::PathOptions::new(36_000);
    opts.optimizer = optimizer;
    if let Ok(d) = std::env::var("DELTA") {
        opts.termination.relative_decrease = d.parse().unwrap();
    }
    opts.max_steps = 100;
    let p = path::l1_path(&o, &holdout, &free, &opts, &mut |s| {
        if s.step % 10 == 0 {
            println!(
                "step {:3} λ {:10.2} active {:4} err {:.4} iters {:4} evals {:4} {:.2}s screened {} readmitted {}",
                s.step,
                s.lambda,
                s.active,
                s.holdout_error,
                s.iterations,
                s.evaluations,
                s.seconds,
                s.screened,
                s.readmitted
            );
        }
    });
    let b = &p.steps[p.best];
    println!(
        "total {:.1}s, {} steps, best step {} λ {:.2} active {} err {:.4}; evals {}",
        p.seconds,
        p.steps.len(),
        b.step,
        b.lambda,
        b.active,
        b.holdout_error,
        p.steps.iter().map(|s| s.evaluations).sum::<usize>()
    );
}
