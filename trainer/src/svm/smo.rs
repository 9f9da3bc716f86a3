//! The C-SVC dual solver of libsvm (sequential minimal optimisation with second-order working-set
//! selection, Fan, Chen & Lin 2005) on a precomputed kernel matrix, and Platt scaling as libsvm
//! fits it (Lin, Lin & Weng 2007, on 5-fold cross-validated decision values, as scikit-learn's
//! `SVC(probability=True)` does).
//!
//! Why our own: an SVM's time goes into the kernel, not the solver, and here the Gram matrix comes
//! from one matrix product. linfa-svm 0.8 builds its kernel pair by pair and keeps its
//! precomputed-kernel entry points private; smartcore 0.7's SVC truncates features when N < D
//! and panics on prediction (the comparison: BENCHMARKS.md, *Which SVM*).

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
    let mut dual = Dual {
        gram,
        c,
        ys: y.iter().map(|&p| if p { 1.0 } else { -1.0 }).collect(),
        qd: (0..l).map(|i| gram.k(i, i)).collect(),
        alpha: vec![0.0f64; l],
        g: vec![-1.0f64; l],
        qi: vec![0.0f64; l],
        qj: vec![0.0f64; l],
    };
    let max_iter = (100 * l).max(10_000_000);
    let mut iter = 0;
    while iter < max_iter {
        let Some((i, gmax)) = dual.select_i() else {
            break;
        };
        dual.fill_row(i, Row::I);
        let (j, gmax2) = dual.select_j(i, gmax);
        let Some(j) = j.filter(|_| gmax + gmax2 >= eps) else {
            break;
        };
        iter += 1;
        dual.fill_row(j, Row::J);
        dual.update_pair(i, j);
    }
    let rho = dual.rho();
    DualSolution {
        coef: dual
            .alpha
            .iter()
            .zip(&dual.ys)
            .map(|(a, y)| a * y)
            .collect(),
        rho,
        iterations: iter,
    }
}

/// Which kernel row buffer a working-set member fills.
#[derive(Clone, Copy)]
enum Row {
    I,
    J,
}

/// The state of the dual's solve: the multipliers, the gradient, and the kernel rows of the
/// current working pair.
struct Dual<'g, 'a> {
    gram: &'g GramView<'a>,
    c: f64,
    /// Labels as ±1.
    ys: Vec<f64>,
    /// The kernel's diagonal.
    qd: Vec<f64>,
    alpha: Vec<f64>,
    /// Gradient of the dual objective.
    g: Vec<f64>,
    /// `y_i y_t K(i, t)` of the working pair's first member, then of its second.
    qi: Vec<f64>,
    qj: Vec<f64>,
}

impl Dual<'_, '_> {
    /// The first member of the working set: `i` maximising `−y G` over I_up, with that maximum;
    /// `None` when I_up is empty.
    fn select_i(&self) -> Option<(usize, f64)> {
        let mut gmax = f64::NEG_INFINITY;
        let mut best = None;
        for t in 0..self.ys.len() {
            let up = if self.ys[t] > 0.0 {
                self.alpha[t] < self.c
            } else {
                self.alpha[t] > 0.0
            };
            if up && -self.ys[t] * self.g[t] >= gmax {
                gmax = -self.ys[t] * self.g[t];
                best = Some(t);
            }
        }
        best.map(|i| (i, gmax))
    }

    /// Fills the row buffer of a working-set member with `y_m y_t K(m, t)`.
    fn fill_row(&mut self, m: usize, row: Row) {
        let (ys, gram) = (&self.ys, self.gram);
        let q = match row {
            Row::I => &mut self.qi,
            Row::J => &mut self.qj,
        };
        for (t, q) in q.iter_mut().enumerate() {
            *q = ys[m] * ys[t] * gram.k(m, t);
        }
    }

    /// The second member: `j` minimising the second-order gain over I_low (none when no
    /// candidate gains), with the maximum of `y G` over I_low for the stopping test.
    fn select_j(&self, i: usize, gmax: f64) -> (Option<usize>, f64) {
        let mut gmax2 = f64::NEG_INFINITY;
        let mut obj_min = f64::INFINITY;
        let mut best = None;
        for t in 0..self.ys.len() {
            let low = if self.ys[t] > 0.0 {
                self.alpha[t] > 0.0
            } else {
                self.alpha[t] < self.c
            };
            if !low {
                continue;
            }
            let yg = self.ys[t] * self.g[t];
            if yg >= gmax2 {
                gmax2 = yg;
            }
            let b = gmax + yg;
            if b > 0.0 {
                let a = self.qd[i] + self.qd[t] - 2.0 * self.ys[i] * self.qi[t];
                let a = if a > 0.0 { a } else { TAU };
                let obj = -(b * b) / a;
                if obj <= obj_min {
                    obj_min = obj;
                    best = Some(t);
                }
            }
        }
        (best, gmax2)
    }

    /// Solves the two-variable subproblem of `(i, j)` inside the box and updates the gradient.
    fn update_pair(&mut self, i: usize, j: usize) {
        let (c, qd, qi) = (self.c, &self.qd, &self.qi);
        let alpha = &mut self.alpha;
        let g = &self.g;
        let (old_i, old_j) = (alpha[i], alpha[j]);
        if self.ys[i] != self.ys[j] {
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
        for (t, g) in self.g.iter_mut().enumerate() {
            *g += self.qi[t] * di + self.qj[t] * dj;
        }
    }

    /// The bias: the mean `y G` of the free variables, or the middle of the feasible interval
    /// when none is free.
    fn rho(&self) -> f64 {
        let (mut ub, mut lb, mut sum_free, mut nr_free) =
            (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
        for t in 0..self.ys.len() {
            let yg = self.ys[t] * self.g[t];
            if self.alpha[t] >= self.c {
                if self.ys[t] < 0.0 {
                    ub = ub.min(yg)
                } else {
                    lb = lb.max(yg)
                }
            } else if self.alpha[t] <= 0.0 {
                if self.ys[t] > 0.0 {
                    ub = ub.min(yg)
                } else {
                    lb = lb.max(yg)
                }
            } else {
                nr_free += 1;
                sum_free += yg;
            }
        }
        if nr_free > 0 {
            sum_free / nr_free as f64
        } else {
            (ub + lb) / 2.0
        }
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
