//! The C-SVC dual solver of libsvm (sequential minimal optimisation with second-order working-set
//! selection, Fan, Chen & Lin 2005) on a precomputed kernel matrix, and Platt scaling as libsvm
//! fits it (Lin, Lin & Weng 2007, on 5-fold cross-validated decision values, as scikit-learn's
//! `SVC(probability=True)` does).
//!
//! Why our own: scikit-learn's SE-SVM spends its time in the kernel, not the solver; with the Gram
//! matrix from one matrix product the solve is seconds. linfa-svm 0.8 only builds its kernel with a
//! per-pair loop (hours at 9,660 × 32,768) and keeps its precomputed-kernel entry points private;
//! smartcore 0.7's SVC truncates features when N < D and panics on prediction (BENCHMARKS.md, *Which SVM*).

use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

const TAU: f64 = 1e-12;

/// A kernel matrix restricted to some of its rows/columns.
pub struct GramView<'a> {
    /// Row-major `n × n` kernel values.
    pub data: &'a [f32],
    /// Its side.
    pub n: usize,
    /// The indices in play.
    pub idx: &'a [usize],
}

impl GramView<'_> {
    #[inline]
    fn k(&self, a: usize, b: usize) -> f64 {
        self.data[self.idx[a] * self.n + self.idx[b]] as f64
    }
}

/// A solved dual: `decision(x) = Σ coef_i K(x_i, x) − rho`.
#[derive(Debug, Clone)]
pub struct DualSolution {
    /// `α_i y_i` per training point (0 for non-support vectors).
    pub coef: Vec<f64>,
    /// Bias.
    pub rho: f64,
    /// Iterations used.
    pub iterations: usize,
}

/// Solves the C-SVC dual for labels `y` (true = positive) on `gram`, with box constraint `c` and
/// stopping tolerance `eps` (libsvm's defaults: 1.0 and 1e-3).
pub fn solve_csvc(gram: &GramView<'_>, y: &[bool], c: f64, eps: f64) -> DualSolution {
    let l = y.len();
    assert_eq!(gram.idx.len(), l);
    let ys: Vec<f64> = y.iter().map(|&p| if p { 1.0 } else { -1.0 }).collect();
    let qd: Vec<f64> = (0..l).map(|i| gram.k(i, i)).collect();
    let mut alpha = vec![0.0f64; l];
    let mut g = vec![-1.0f64; l];
    let max_iter = (100 * l).max(10_000_000);
    let mut iter = 0;
    let mut qi = vec![0.0f64; l];
    let mut qj = vec![0.0f64; l];
    while iter < max_iter {
        // Working set: i maximises −y G over I_up; j minimises the second-order gain over I_low.
        let mut gmax = f64::NEG_INFINITY;
        let mut i_sel = usize::MAX;
        for t in 0..l {
            let up = if ys[t] > 0.0 {
                alpha[t] < c
            } else {
                alpha[t] > 0.0
            };
            if up && -ys[t] * g[t] >= gmax {
                gmax = -ys[t] * g[t];
                i_sel = t;
            }
        }
        if i_sel == usize::MAX {
            break;
        }
        let i = i_sel;
        for t in 0..l {
            qi[t] = ys[i] * ys[t] * gram.k(i, t);
        }
        let mut gmax2 = f64::NEG_INFINITY;
        let mut obj_min = f64::INFINITY;
        let mut j_sel = usize::MAX;
        for t in 0..l {
            let low = if ys[t] > 0.0 {
                alpha[t] > 0.0
            } else {
                alpha[t] < c
            };
            if !low {
                continue;
            }
            let yg = ys[t] * g[t];
            if yg >= gmax2 {
                gmax2 = yg;
            }
            let b = gmax + yg;
            if b > 0.0 {
                let a = qd[i] + qd[t] - 2.0 * ys[i] * qi[t];
                let a = if a > 0.0 { a } else { TAU };
                let obj = -(b * b) / a;
                if obj <= obj_min {
                    obj_min = obj;
                    j_sel = t;
                }
            }
        }
        if gmax + gmax2 < eps || j_sel == usize::MAX {
            break;
        }
        let j = j_sel;
        iter += 1;
        for t in 0..l {
            qj[t] = ys[j] * ys[t] * gram.k(j, t);
        }
        let (old_i, old_j) = (alpha[i], alpha[j]);
        if ys[i] != ys[j] {
            let quad = (qd[i] + qd[j] + 2.0 * qi[j]).max(TAU);
            let delta = (-g[i] - g[j]) / quad;
            let diff = alpha[i] - alpha[j];
            alpha[i] += delta;
            alpha[j] += delta;
            if diff > 0.0 {
                if alpha[j] < 0.0 {
                    alpha[j] = 0.0;
                    alpha[i] = diff;
                }
            } else if alpha[i] < 0.0 {
                alpha[i] = 0.0;
                alpha[j] = -diff;
            }
            if diff > 0.0 {
                if alpha[i] > c {
                    alpha[i] = c;
                    alpha[j] = c - diff;
                }
            } else if alpha[j] > c {
                alpha[j] = c;
                alpha[i] = c + diff;
            }
        } else {
            let quad = (qd[i] + qd[j] - 2.0 * qi[j]).max(TAU);
            let delta = (g[i] - g[j]) / quad;
            let sum = alpha[i] + alpha[j];
            alpha[i] -= delta;
            alpha[j] += delta;
            if sum > c {
                if alpha[i] > c {
                    alpha[i] = c;
                    alpha[j] = sum - c;
                }
            } else if alpha[j] < 0.0 {
                alpha[j] = 0.0;
                alpha[i] = sum;
            }
            if sum > c {
                if alpha[j] > c {
                    alpha[j] = c;
                    alpha[i] = sum - c;
                }
            } else if alpha[i] < 0.0 {
                alpha[i] = 0.0;
                alpha[j] = sum;
            }
        }
        let (di, dj) = (alpha[i] - old_i, alpha[j] - old_j);
        for t in 0..l {
            g[t] += qi[t] * di + qj[t] * dj;
        }
    }
    // Bias from the free variables (or the middle of the feasible interval).
    let (mut ub, mut lb, mut sum_free, mut nr_free) =
        (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
    for t in 0..l {
        let yg = ys[t] * g[t];
        if alpha[t] >= c {
            if ys[t] < 0.0 {
                ub = ub.min(yg)
            } else {
                lb = lb.max(yg)
            }
        } else if alpha[t] <= 0.0 {
            if ys[t] > 0.0 {
                ub = ub.min(yg)
            } else {
                lb = lb.max(yg)
            }
        } else {
            nr_free += 1;
            sum_free += yg;
        }
    }
    let rho = if nr_free > 0 {
        sum_free / nr_free as f64
    } else {
        (ub + lb) / 2.0
    };
    DualSolution {
        coef: alpha.iter().zip(&ys).map(|(a, y)| a * y).collect(),
        rho,
        iterations: iter,
    }
}

/// Decision values of the points `eval` (indices into the same Gram matrix) under a solution
/// trained on `train`.
pub fn decisions(
    data: &[f32],
    n: usize,
    train: &[usize],
    sol: &DualSolution,
    eval: &[usize],
) -> Vec<f64> {
    eval.iter()
        .map(|&e| {
            train
                .iter()
                .zip(&sol.coef)
                .filter(|(_, c)| **c != 0.0)
                .map(|(&t, c)| c * data[e * n + t] as f64)
                .sum::<f64>()
                - sol.rho
        })
        .collect()
}

/// Fits Platt's sigmoid `P(positive | f) = 1 / (1 + exp(A f + B))` to decision values (libsvm's
/// `sigmoid_train`). Returns `(A, B)`.
pub fn sigmoid_train(dec: &[f64], y: &[bool]) -> (f64, f64) {
    let prior1 = y.iter().filter(|&&p| p).count() as f64;
    let prior0 = y.len() as f64 - prior1;
    let (max_iter, min_step, sigma, eps) = (100, 1e-10, 1e-12, 1e-5);
    let hi = (prior1 + 1.0) / (prior1 + 2.0);
    let lo = 1.0 / (prior0 + 2.0);
    let t: Vec<f64> = y.iter().map(|&p| if p { hi } else { lo }).collect();
    let mut a = 0.0;
    let mut b = ((prior0 + 1.0) / (prior1 + 1.0)).ln();
    let objective = |a: f64, b: f64| -> f64 {
        dec.iter()
            .zip(&t)
            .map(|(f, t)| {
                let fab = f * a + b;
                if fab >= 0.0 {
                    t * fab + (1.0 + (-fab).exp()).ln()
                } else {
                    (t - 1.0) * fab + (1.0 + fab.exp()).ln()
                }
            })
            .sum()
    };
    let mut fval = objective(a, b);
    for _ in 0..max_iter {
        let (mut h11, mut h22, mut h21, mut g1, mut g2) = (sigma, sigma, 0.0, 0.0, 0.0);
        for (f, t) in dec.iter().zip(&t) {
            let fab = f * a + b;
            let (p, q) = if fab >= 0.0 {
                let e = (-fab).exp();
                (e / (1.0 + e), 1.0 / (1.0 + e))
            } else {
                let e = fab.exp();
                (1.0 / (1.0 + e), e / (1.0 + e))
            };
            let d2 = p * q;
            h11 += f * f * d2;
            h22 += d2;
            h21 += f * d2;
            let d1 = t - p;
            g1 += f * d1;
            g2 += d1;
        }
        if g1.abs() < eps && g2.abs() < eps {
            break;
        }
        let det = h11 * h22 - h21 * h21;
        let da = -(h22 * g1 - h21 * g2) / det;
        let db = -(-h21 * g1 + h11 * g2) / det;
        let gd = g1 * da + g2 * db;
        let mut step = 1.0;
        while step >= min_step {
            let (na, nb) = (a + step * da, b + step * db);
            let nf = objective(na, nb);
            if nf < fval + 0.0001 * step * gd {
                a = na;
                b = nb;
                fval = nf;
                break;
            }
            step /= 2.0;
        }
        if step < min_step {
            break;
        }
    }
    (a, b)
}

/// Platt parameters from 5-fold cross-validated decision values on `train` (libsvm's
/// `svm_binary_svc_probability`), folds drawn with `seed`.
pub fn platt_cv(
    data: &[f32],
    n: usize,
    train: &[usize],
    y: &[bool],
    c: f64,
    eps: f64,
    seed: u64,
) -> (f64, f64) {
    let folds = 5.min(train.len());
    let mut perm: Vec<usize> = (0..train.len()).collect();
    perm.shuffle(&mut ChaCha8Rng::seed_from_u64(seed));
    let mut dec = vec![0.0; train.len()];
    for f in 0..folds {
        let (start, end) = (f * train.len() / folds, (f + 1) * train.len() / folds);
        let held: Vec<usize> = perm[start..end].to_vec();
        let rest: Vec<usize> = perm[..start].iter().chain(&perm[end..]).copied().collect();
        let rest_idx: Vec<usize> = rest.iter().map(|&p| train[p]).collect();
        let rest_y: Vec<bool> = rest.iter().map(|&p| y[p]).collect();
        let (pos, neg) = (
            rest_y.iter().filter(|&&b| b).count(),
            rest_y.iter().filter(|&&b| !b).count(),
        );
        let held_idx: Vec<usize> = held.iter().map(|&p| train[p]).collect();
        let d = if pos == 0 || neg == 0 {
            // libsvm: a one-class fold predicts that class with certainty.
            vec![if pos > 0 { 1.0 } else { -1.0 }; held.len()]
        } else {
            let sol = solve_csvc(
                &GramView {
                    data,
                    n,
                    idx: &rest_idx,
                },
                &rest_y,
                c,
                eps,
            );
            decisions(data, n, &rest_idx, &sol, &held_idx)
        };
        for (k, &p) in held.iter().enumerate() {
            dec[p] = d[k];
        }
    }
    sigmoid_train(&dec, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two separable clusters in 1-D with a linear kernel: the solution separates them at 0.
    #[test]
    fn separates_two_clusters() {
        let xs = [-2.0f32, -1.5, -1.0, 1.0, 1.5, 2.0];
        let y = [false, false, false, true, true, true];
        let n = xs.len();
        let data: Vec<f32> = (0..n * n).map(|k| xs[k / n] * xs[k % n]).collect();
        let idx: Vec<usize> = (0..n).collect();
        let sol = solve_csvc(
            &GramView {
                data: &data,
                n,
                idx: &idx,
            },
            &y,
            10.0,
            1e-6,
        );
        let d = decisions(&data, n, &idx, &sol, &idx);
        for (v, &p) in d.iter().zip(&y) {
            assert_eq!(*v > 0.0, p, "{d:?}");
        }
        // The margin sits at ±1 for the closest points, the bias at 0.
        assert!(
            (d[2] + 1.0).abs() < 1e-3 && (d[3] - 1.0).abs() < 1e-3,
            "{d:?}"
        );
        assert!(sol.rho.abs() < 1e-3);
    }

    #[test]
    fn platt_is_monotone_increasing_in_the_decision() {
        let dec = [-2.0, -1.0, -0.5, 0.2, 0.8, 1.5, -0.1, 0.3];
        let y = [false, false, false, true, true, true, true, false];
        let (a, _) = sigmoid_train(&dec, &y);
        assert!(a < 0.0, "A = {a}");
    }
}
