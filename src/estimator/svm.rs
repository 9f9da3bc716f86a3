//! SE-SVM at inference: standard scaling, an RBF kernel against the support vectors, the SVC
//! decision value and Platt's sigmoid to P(unsafe); this is what a bundle loads.
//!
//! Training is apart, in the trainer (`trainer::svm`: the scaler, the SMO solver on a
//! precomputed Gram matrix, Platt's fit), which builds its Gram matrix with [`rbf_kernel`].

use burn::module::Param;
use burn::prelude::*;

/// A fitted RBF SVC with its scaler, as burn tensors so that it saves and loads with the same
/// record stores as the networks.
#[derive(Module, Debug)]
pub struct SvmModel {
    /// Feature means of the training set, `[F]`.
    pub mean: Param<Tensor<1>>,
    /// Reciprocal feature standard deviations (1 where a feature is constant), `[F]`.
    pub inv_std: Param<Tensor<1>>,
    /// Scaled support vectors, `[S, F]`.
    pub support: Param<Tensor<2>>,
    /// `α_i·y_i` per support vector (y = +1 unsafe), `[S]`.
    pub coef: Param<Tensor<1>>,
}

/// The scalars of a fitted SVC, kept in `estimator.toml`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SvmScalars {
    /// RBF width γ in `exp(−γ‖x − x'‖²)` (1 / n_features).
    pub gamma: f64,
    /// Bias: decision = Σ coef_i K(x, s_i) − rho.
    pub rho: f64,

    /// Platt's sigmoid P(unsafe) = 1 / (1 + exp(a·decision + b)).
    pub platt_a: f64,
    /// See `platt_a`.
    pub platt_b: f64,
}

impl SvmModel {
    /// A zero model of the given shape, to load a record into.
    pub fn zeros(feature_len: usize, support_len: usize, device: &Device) -> Self {
        Self {
            mean: Param::from_tensor(Tensor::zeros([feature_len], device)),
            inv_std: Param::from_tensor(Tensor::ones([feature_len], device)),
            support: Param::from_tensor(Tensor::zeros([support_len.max(1), feature_len], device)),
            coef: Param::from_tensor(Tensor::zeros([support_len.max(1)], device)),
        }
    }

    /// Input width.
    pub fn feature_len(&self) -> usize {
        self.mean.dims()[0]
    }

    /// Number of support vectors.
    pub fn support_len(&self) -> usize {
        self.coef.dims()[0]
    }

    /// Standard-scales raw features.
    ///
    /// # Shapes
    /// `[B, F]` → `[B, F]`
    pub fn scale(&self, x: Tensor<2>) -> Tensor<2> {
        (x - self.mean.val().unsqueeze::<2>()) * self.inv_std.val().unsqueeze::<2>()
    }

    /// SVC decision values of raw (unscaled) features; positive means unsafe.
    ///
    /// # Shapes
    /// `[B, F]` → `B` values
    pub fn decision(&self, x: Tensor<2>, s: &SvmScalars) -> Vec<f64> {
        let k = rbf_kernel(self.scale(x), self.support.val(), s.gamma);
        let dec = k.matmul(self.coef.val().unsqueeze_dim::<2>(1)); // [B, 1]
        dec.into_data()
            .try_to_vec::<f32>()
            .expect("f32 decisions")
            .into_iter()
            .map(|d| d as f64 - s.rho)
            .collect()
    }

    /// P(unsafe) of raw features through Platt's sigmoid.
    pub fn unsafe_probability(&self, x: Tensor<2>, s: &SvmScalars) -> Vec<f32> {
        self.decision(x, s)
            .into_iter()
            .map(|d| platt_probability(d, s.platt_a, s.platt_b) as f32)
            .collect()
    }
}

/// The RBF kernel `exp(−γ‖a_i − b_j‖²)` between two row sets by one matrix product
/// (`‖a‖² + ‖b‖² − 2 a·b`, clamped at 0).
///
/// # Shapes
/// `[A, F]`, `[B, F]` → `[A, B]`
pub fn rbf_kernel(a: Tensor<2>, b: Tensor<2>, gamma: f64) -> Tensor<2> {
    let aa = a.clone().powi_scalar(2).sum_dim(1);
    let bb = b.clone().powi_scalar(2).sum_dim(1).transpose();
    let d2 = (aa + bb - a.matmul(b.transpose()) * 2.0).clamp_min(0.0);
    (d2 * (-gamma)).exp()
}

/// Platt's sigmoid `1 / (1 + exp(a·d + b))`, computed without overflow.
pub fn platt_probability(decision: f64, a: f64, b: f64) -> f64 {
    let f = a * decision + b;
    if f >= 0.0 {
        (-f).exp() / (1.0 + (-f).exp())
    } else {
        1.0 / (1.0 + f.exp())
    }
}
