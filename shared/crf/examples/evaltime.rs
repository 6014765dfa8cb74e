fn main() {
    let space = seeker_features::FeatureSpace::new(seeker_features::Layout::Full);
    let (f, _) = seeker_stages::dataset::generate(
        &seeker_stages::SourceConfig::new(seeker_stages::SourceKind::Vision),
        1,
        36_000,
    )
    .unwrap();
    let t = seeker_features::ObservationTable::new(&space, &f).unwrap();
    let s = seeker_features::Standardization::from_table(&space, &t);
    let o = seeker_crf::Objective::new(&space, &t, &s, 1000);
    let w: Vec<f64> = (0..space.num_features())
        .map(|i| ((i * 7919) % 13) as f64 * 0.01 - 0.06)
        .collect();
    let mut g = vec![0.0; w.len()];
    let mut times = vec![];
    for _ in 0..50 {
        let st = std::time::Instant::now();
        std::hint::black_box(o.value_and_gradient(&w, &mut g));
        times.push(st.elapsed().as_secs_f64() * 1e3);
    }
    times.sort_by(f64::total_cmp);
    println!(
        "eval ms: min {:.2} median {:.2} max {:.2}",
        times[0], times[25], times[49]
    );
}
