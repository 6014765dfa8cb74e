use seeker_crf::inference::*;
fn main() {
    let n = 1000;
    let u: Vec<Unary> = (0..n)
        .map(|t| [(t as f64).sin(), (t as f64 * 0.3).cos(), 0.1])
        .collect();
    let p: Vec<Pair> = (0..n)
        .map(|t| {
            [
                [5.0, -3.0, -3.0 + (t as f64 * 0.01).sin()],
                [-3.0, 5.0, -3.0],
                [-3.0, -3.0, 5.0],
            ]
        })
        .collect();
    let mut fb = ForwardBackward::default();
    let st = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..36 {
        fb.run(&u, &p);
        for t in 1..n {
            acc += fb.marginal(t)[0] + fb.pair_marginal(t)[1][1];
        }
    }
    println!(
        "36 x FB(1000) + marginals: {:.2} ms ({acc})",
        st.elapsed().as_secs_f64() * 1e3
    );
}
