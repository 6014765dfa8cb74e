//! Proximal quasi-Newton for f + λ‖x‖₁ (Lee, Sun & Saunders 2014; the L-BFGS form is
//! Scheinberg & Tang's LHAC, 2016). Each iteration minimizes the L-BFGS quadratic model of f
//! plus the ℓ1 term itself, by coordinate descent over the working set (the nonzero weights
//! and the zeros whose gradient exceeds λ), then backtracks along that step to a sufficient
//! decrease. Unlike OWL-QN, whose step is a smooth quasi-Newton step clipped to an orthant,
//! the model's minimizer puts weights at zero and takes them off it by the penalty's own
//! rule, so a fit among thousands of correlated thresholds needs far fewer evaluations of f
//! (each a pass over every frame); the model costs O(k · memory) a sweep for k coordinates.

use super::{History, Outcome, Smooth, StopReason, Termination, inf_norm, pseudo_gradient};

/// Sufficient decrease: a share of the model's predicted decrease.
const SIGMA: f64 = 1e-4;
const MAX_BACKTRACKS: usize = 30;
/// Coordinate-descent sweeps of one model, at most.
const MAX_SWEEPS: usize = 50;
/// A model's sweeps end when no coordinate moved by more than this share of the step.
const SWEEP_TOLERANCE: f64 = 1e-3;

/// Minimizes f(x) + λ‖x‖₁ from `x0`, moving only the `free` coordinates, starting from (and
/// leaving in) `curvature`'s pairs, as [`super::owlqn_warm`] does.
pub fn proximal_qn(
    f: &mut dyn Smooth,
    x0: &[f64],
    lambda: f64,
    free: &[bool],
    curvature: &mut super::Curvature,
    stop: &Termination,
) -> Outcome {
    let history = &mut curvature.0;
    let n = x0.len();
    let l1 = |x: &[f64]| lambda * x.iter().map(|v| v.abs()).sum::<f64>();
    let mut x = x0.to_vec();
    let mut g = vec![0.0; n];
    let mut fx = f.eval(&x, &mut g) + l1(&x);
    let mut evaluations = 1;
    let mut pg = vec![0.0; n];
    pseudo_gradient(&x, &g, lambda, free, &mut pg);
    let mut values = vec![fx];
    let mut iterations = 0;
    let mut retried = false;
    loop {
        let optimality = inf_norm(&pg);
        if let Some(reason) = stop.check(&values, optimality, iterations) {
            return Outcome {
                x,
                objective: fx,
                iterations,
                evaluations,
                stop: reason,
                optimality,
            };
        }
        // The working set: where the subgradient condition fails or the weight is nonzero.
        let working: Vec<usize> = (0..n)
            .filter(|&j| free[j] && (x[j] != 0.0 || pg[j] != 0.0))
            .collect();
        let model = Model::new(history, &working, &pg);
        let d = model.minimize(&x, &g, lambda);
        // The model's predicted decrease of f + λ‖x‖₁ (Tseng & Yun's Δ): negative for descent.
        let predicted: f64 = working
            .iter()
            .map(|&j| g[j] * d[j] + lambda * ((x[j] + d[j]).abs() - x[j].abs()))
            .sum();
        let mut accepted = None;
        if predicted < 0.0 {
            let mut alpha = 1.0;
            for _ in 0..MAX_BACKTRACKS {
                let xn: Vec<f64> = x.iter().zip(&d).map(|(x, d)| x + alpha * d).collect();
                let mut gn = vec![0.0; n];
                let fn_ = f.eval(&xn, &mut gn) + l1(&xn);
                evaluations += 1;
                if fn_.is_finite() && fn_ <= fx + SIGMA * alpha * predicted {
                    accepted = Some((xn, gn, fn_));
                    break;
                }
                // A decrease below what f's rounding can show: optimal to working precision.
                if (alpha * predicted).abs() <= f64::EPSILON * fx.abs() {
                    break;
                }
                alpha *= 0.5;
            }
        }
        let Some((xn, gn, fn_)) = accepted else {
            // Stale curvature (a pair from far away, or a nonconvex stretch) can make a model
            // whose step does not descend: once, start the model over from the diagonal.
            if !retried && !history.is_empty() {
                history.clear();
                retried = true;
                continue;
            }
            return Outcome {
                x,
                objective: fx,
                iterations,
                evaluations,
                stop: StopReason::LineSearch,
                optimality,
            };
        };
        retried = false;
        let s: Vec<f64> = xn.iter().zip(&x).map(|(a, b)| a - b).collect();
        let y: Vec<f64> = gn.iter().zip(&g).map(|(a, b)| a - b).collect();
        history.push(s, y);
        x = xn;
        g = gn;
        fx = fn_;
        pseudo_gradient(&x, &g, lambda, free, &mut pg);
        iterations += 1;
        values.push(fx);
    }
}

/// The L-BFGS Hessian B = B₀ − W M Wᵀ in compact form (Byrd, Nocedal & Schnabel 1994, thm.
/// 2.3) on the working set's rows: W = [B₀S  Y], M = [[SᵀB₀S, L], [Lᵀ, −D]]⁻¹, with L the
/// strictly lower part of SᵀY and D its diagonal. B₀ is the inverse of the two-loop
/// recursion's initial matrix, so B is the inverse of [`History::direction`]'s H.
struct Model {
    working: Vec<usize>,
    /// B₀'s diagonal on the working set.
    b0: Vec<f64>,
    /// W's rows on the working set, 2m each.
    w: Vec<Vec<f64>>,
    /// M wⱼ for each working row.
    mw: Vec<Vec<f64>>,
}

impl Model {
    fn new(history: &History, working: &[usize], pg: &[f64]) -> Self {
        let m = history.s.len();
        let shape = |j: usize| history.scale.as_ref().map_or(1.0, |s| s[j]);
        // B₀ = diag(1 / (γ · shape)); with no curvature yet, γ makes the largest plain step one
        // long, as OWL-QN's first step is.
        let gamma = if m == 0 {
            1.0 / working
                .iter()
                .map(|&i| pg[i].abs() * shape(i))
                .fold(0.0, f64::max)
                .max(1e-300)
        } else {
            history.initial_gamma()
        };
        let b0_full = |j: usize| 1.0 / (gamma * shape(j));
        let b0: Vec<f64> = working.iter().map(|&j| b0_full(j)).collect();
        if m == 0 {
            return Self {
                working: working.to_vec(),
                b0,
                w: vec![Vec::new(); working.len()],
                mw: vec![Vec::new(); working.len()],
            };
        }
        // SᵀB₀S and SᵀY, summed over the coordinates some pair moved (a fit moves a few
        // hundred of thousands).
        let n = history.s[0].len();
        let moved: Vec<usize> = (0..n)
            .filter(|&j| history.s.iter().any(|s| s[j] != 0.0))
            .collect();
        let b0_moved: Vec<f64> = moved.iter().map(|&j| b0_full(j)).collect();
        let over_moved = |u: &[f64], v: &[f64], weight: Option<&[f64]>| -> f64 {
            match weight {
                Some(c) => moved.iter().zip(c).map(|(&j, c)| u[j] * c * v[j]).sum(),
                None => moved.iter().map(|&j| u[j] * v[j]).sum(),
            }
        };
        let mut middle = vec![0.0; 4 * m * m];
        let size = 2 * m;
        for a in 0..m {
            for b in 0..m {
                middle[a * size + b] = over_moved(&history.s[a], &history.s[b], Some(&b0_moved));
                let sy = over_moved(&history.s[a], &history.y[b], None);
                if a > b {
                    // L in the lower left block, Lᵀ in the upper right.
                    middle[(m + b) * size + a] = sy;
                    middle[a * size + m + b] = sy;
                } else if a == b {
                    middle[(m + a) * size + m + a] = -sy;
                }
            }
        }
        let inverse = invert(&middle, size);
        let w: Vec<Vec<f64>> = working
            .iter()
            .zip(&b0)
            .map(|(&j, &b)| {
                (0..m)
                    .map(|i| b * history.s[i][j])
                    .chain((0..m).map(|i| history.y[i][j]))
                    .collect()
            })
            .collect();
        let mw = match inverse {
            Some(inv) => w
                .iter()
                .map(|row| {
                    (0..size)
                        .map(|r| (0..size).map(|c| inv[r * size + c] * row[c]).sum())
                        .collect()
                })
                .collect(),
            // A singular middle matrix (pairs that repeat to rounding): the diagonal alone.
            None => vec![vec![0.0; size]; working.len()],
        };
        Self {
            working: working.to_vec(),
            b0,
            w,
            mw,
        }
    }

    /// argmin over d (zero off the working set) of gᵀd + ½ dᵀBd + λ‖x + d‖₁, by cyclic
    /// coordinate descent, each coordinate's minimizer a soft threshold.
    fn minimize(&self, x: &[f64], g: &[f64], lambda: f64) -> Vec<f64> {
        let mut d = vec![0.0; x.len()];
        let size = self.w.first().map_or(0, |r| r.len());
        // Wᵀd, kept as d changes: (Bd)ⱼ = b₀ⱼ dⱼ − (M wⱼ) · Wᵀd.
        let mut wd = vec![0.0; size];
        let diagonal: Vec<f64> = (0..self.working.len())
            .map(|k| {
                let low_rank: f64 = self.w[k].iter().zip(&self.mw[k]).map(|(a, b)| a * b).sum();
                let bjj = self.b0[k] - low_rank;
                // B is positive definite, so bⱼⱼ > 0; rounding aside.
                if bjj > 1e-12 * self.b0[k] {
                    bjj
                } else {
                    self.b0[k]
                }
            })
            .collect();
        for _ in 0..MAX_SWEEPS {
            let mut largest_move = 0.0f64;
            for (k, &j) in self.working.iter().enumerate() {
                let bd =
                    self.b0[k] * d[j] - self.mw[k].iter().zip(&wd).map(|(a, b)| a * b).sum::<f64>();
                let a = diagonal[k];
                let now = x[j] + d[j];
                let target = soft_threshold(now - (g[j] + bd) / a, lambda / a);
                let z = target - now;
                if z != 0.0 {
                    d[j] += z;
                    for (v, wk) in wd.iter_mut().zip(&self.w[k]) {
                        *v += z * wk;
                    }
                    largest_move = largest_move.max(z.abs());
                }
            }
            if largest_move <= SWEEP_TOLERANCE * inf_norm(&d).max(1e-300) {
                break;
            }
        }
        d
    }
}

fn soft_threshold(v: f64, t: f64) -> f64 {
    if v > t {
        v - t
    } else if v < -t {
        v + t
    } else {
        0.0
    }
}

/// The inverse of the `size` × `size` row-major matrix `a` by Gauss–Jordan elimination with
/// partial pivoting; `None` if it is singular to working precision.
fn invert(a: &[f64], size: usize) -> Option<Vec<f64>> {
    let mut a = a.to_vec();
    let mut inv = vec![0.0; size * size];
    for i in 0..size {
        inv[i * size + i] = 1.0;
    }
    let scale = inf_norm(&a).max(1e-300);
    for col in 0..size {
        let pivot = (col..size)
            .max_by(|&p, &q| a[p * size + col].abs().total_cmp(&a[q * size + col].abs()))?;
        if a[pivot * size + col].abs() <= 1e-14 * scale {
            return None;
        }
        for c in 0..size {
            a.swap(pivot * size + c, col * size + c);
            inv.swap(pivot * size + c, col * size + c);
        }
        let p = a[col * size + col];
        for c in 0..size {
            a[col * size + c] /= p;
            inv[col * size + c] /= p;
        }
        for row in 0..size {
            if row == col {
                continue;
            }
            let factor = a[row * size + col];
            if factor == 0.0 {
                continue;
            }
            for c in 0..size {
                a[row * size + c] -= factor * a[col * size + c];
                inv[row * size + c] -= factor * inv[col * size + c];
            }
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optim::Curvature;
    use crate::optim::test_problems::{Quadratic, check_soft_thresholding};

    fn tight() -> Termination {
        Termination {
            gradient_tolerance: 1e-10,
            relative_decrease: 0.0,
            ..Termination::for_frames(1)
        }
    }

    /// ½ Σ cᵢ(xᵢ − aᵢ)² + λ|x|₁, uncoupled from index 2 on: soft thresholding.
    #[test]
    fn recovers_soft_thresholding() {
        let (out, want) = check_soft_thresholding(
            |q, x0, lambda| {
                let free = vec![true; x0.len()];
                proximal_qn(q, x0, lambda, &free, &mut Curvature::new(10), &tight())
            },
            1e-8,
        );
        // Near 1e-8 the remaining decrease is below f's rounding: the line search may stop it.
        assert!(out.optimality < 1e-7, "{out:?}");
        for (i, w) in want {
            // The penalty's zeros are exact, not small.
            assert_eq!(out.x[i] == 0.0, w == 0.0, "x[{i}] = {}", out.x[i]);
        }
    }

    /// B v on the working set (v indexed by coordinate).
    fn apply(model: &Model, v: &[f64]) -> Vec<f64> {
        let size = model.w.first().map_or(0, |r| r.len());
        let wv: Vec<f64> = (0..size)
            .map(|c| {
                model
                    .working
                    .iter()
                    .enumerate()
                    .map(|(k, &j)| model.w[k][c] * v[j])
                    .sum()
            })
            .collect();
        model
            .working
            .iter()
            .enumerate()
            .map(|(k, &j)| {
                model.b0[k] * v[j] - model.mw[k].iter().zip(&wv).map(|(a, b)| a * b).sum::<f64>()
            })
            .collect()
    }

    /// Curvature pairs of a convex quadratic with a dense Hessian: y = A s.
    fn learnt(n: usize, pairs: usize, shaped: bool) -> History {
        let mut history = History::new(4);
        if shaped {
            history = history.with_scale((0..n).map(|j| 0.5 + j as f64 * 0.3).collect());
        }
        let v: Vec<f64> = (0..n).map(|j| (j as f64 * 0.9).cos()).collect();
        for p in 0..pairs {
            let s: Vec<f64> = (0..n).map(|j| ((p * n + j) as f64 * 1.3).sin()).collect();
            let vs: f64 = v.iter().zip(&s).map(|(a, b)| a * b).sum();
            let y = (0..n)
                .map(|j| (2.0 + j as f64) * s[j] + vs * v[j])
                .collect();
            history.push(s, y);
        }
        history
    }

    /// The compact form is the inverse of the two-loop recursion's H: B (H g) = g, with the
    /// identity and with a shaped initial matrix, the memory full and not.
    #[test]
    fn the_compact_hessian_inverts_the_two_loop_recursion() {
        let n = 7;
        for (pairs, shaped) in [(2, false), (6, false), (3, true), (6, true)] {
            let history = learnt(n, pairs, shaped);
            let g: Vec<f64> = (0..n).map(|j| (j as f64 * 2.1).sin() + 0.2).collect();
            let hg: Vec<f64> = history.direction(&g).iter().map(|v| -v).collect();
            let model = Model::new(&history, &(0..n).collect::<Vec<_>>(), &g);
            let bhg = apply(&model, &hg);
            for j in 0..n {
                assert!(
                    (bhg[j] - g[j]).abs() < 1e-9 * g[j].abs().max(1.0),
                    "{pairs} pairs, shaped {shaped}, row {j}: {} vs {}",
                    bhg[j],
                    g[j]
                );
            }
        }
    }

    /// With λ = 0 the model's minimizer solves B d = −g; with λ > 0 it meets the model's own
    /// optimality conditions: (g + Bd)ⱼ = −λ sign(dⱼ) off zero, |(g + Bd)ⱼ| ≤ λ at zero.
    #[test]
    fn the_coordinate_descent_minimizes_the_model() {
        let n = 6;
        let history = learnt(n, 4, true);
        let x = vec![0.0; n];
        let g: Vec<f64> = (0..n).map(|j| 1.0 - j as f64 * 0.4).collect();
        let working: Vec<usize> = (0..n).collect();
        let model = Model::new(&history, &working, &g);
        for lambda in [0.0, 0.3] {
            let d = model.minimize(&x, &g, lambda);
            let bd = apply(&model, &d);
            for j in 0..n {
                let r = g[j] + bd[j];
                if d[j] != 0.0 {
                    assert!(
                        (r + lambda * d[j].signum()).abs() < 1e-3,
                        "λ {lambda}, {j}: {r}"
                    );
                } else {
                    assert!(r.abs() <= lambda + 1e-3, "λ {lambda}, {j}: {r}");
                }
            }
            if lambda > 0.0 {
                assert!(d.contains(&0.0), "some zeros at λ {lambda}: {d:?}");
            }
        }
    }

    #[test]
    fn fixed_coordinates_do_not_move() {
        let mut q = Quadratic {
            c: vec![1.0; 4],
            a: vec![1.0, 2.0, 3.0, 4.0],
            evals: 0,
        };
        let free = [true, true, false, true];
        let out = proximal_qn(
            &mut q,
            &[0.0; 4],
            0.5,
            &free,
            &mut Curvature::new(10),
            &tight(),
        );
        assert_eq!(out.x[2], 0.0);
        assert!((out.x[3] - 3.5).abs() < 1e-8, "{out:?}");
    }

    #[test]
    fn inverts_a_matrix_and_refuses_a_singular_one() {
        let a = [4.0, 1.0, 2.0, 1.0, 3.0, 0.0, 2.0, 0.0, 5.0];
        let inv = invert(&a, 3).unwrap();
        for r in 0..3 {
            for c in 0..3 {
                let v: f64 = (0..3).map(|k| a[r * 3 + k] * inv[k * 3 + c]).sum();
                assert!((v - f64::from(u8::from(r == c))).abs() < 1e-12);
            }
        }
        assert!(invert(&[1.0, 2.0, 2.0, 4.0], 2).is_none());
    }
}
