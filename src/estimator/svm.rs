//! SE-SVM at inference: standard scaling, an RBF kernel against the support vectors, the SVC
//! decision value and Platt's sigmoid to P(unsafe); this is what a bundle loads.
//!
//! Training is apart, in the trainer (`trainer::svm`: the scaler, the SMO solver on a
//! precomputed Gram matrix, Platt's fit), which builds its Gram matrix with [`rbf_kernel`].

use burn::module::Param;
use burn::prelude::*;
use burn::tensor::quantization::{QuantScheme, QuantStore, QuantValue, ScaleDtype};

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

    /// The model with its support vectors (its bulk) in 8 bits: symmetric integers, each block of
    /// [`support_block`] values along a vector sharing one f32 scale — about a quarter of f32's
    /// bytes in a record. Everything else is unchanged. [`Self::widened`] undoes the storage, not
    /// the rounding.
    pub fn with_support_q8(self) -> Self {
        let block = support_block(self.feature_len());
        let scheme = QuantScheme::default()
            .with_value(QuantValue::Q8S)
            .with_store(QuantStore::Native)
            .per_block([block], ScaleDtype::F32);
        Self {
            support: Param::from_tensor(self.support.val().quantize_dynamic(&scheme)),
            ..self
        }
    }

    /// The model with 8-bit support vectors (a record written by [`Self::with_support_q8`])
    /// widened to f32 once, so that every kernel evaluation runs in f32; others are returned as
    /// they are.
    pub fn widened(self) -> Self {
        if !matches!(self.support.val().dtype(), burn::tensor::DType::QFloat(_)) {
            return self;
        }
        Self {
            support: Param::from_tensor(self.support.val().dequantize()),
            ..self
        }
    }
}

/// Values sharing one scale in 8-bit support vectors: the largest divisor of the vector length
/// `len` not above 255 (a block size is a byte and must divide the vector), so that a head input
/// of 2,048 features and the merge direction's two columns (2,050) quantizes in blocks of 205.
pub fn support_block(len: usize) -> u8 {
    (1..=255u8)
        .rev()
        .find(|&b| len.is_multiple_of(b as usize))
        .unwrap_or(1)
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

#[cfg(test)]
mod tests {
    use super::*;

    fn random_model(feature_len: usize, support_len: usize, device: &Device) -> SvmModel {
        use burn::tensor::Distribution;
        SvmModel {
            mean: Param::from_tensor(Tensor::random(
                [feature_len],
                Distribution::Normal(0.0, 1.0),
                device,
            )),
            inv_std: Param::from_tensor(Tensor::ones([feature_len], device)),
            support: Param::from_tensor(Tensor::random(
                [support_len, feature_len],
                Distribution::Normal(0.0, 1.0),
                device,
            )),
            coef: Param::from_tensor(Tensor::random(
                [support_len],
                Distribution::Uniform(-1.0, 1.0),
                device,
            )),
        }
    }

    #[test]
    fn a_block_divides_the_vector_and_fits_a_byte() {
        assert_eq!(support_block(2050), 205);
        assert_eq!(support_block(2048), 128);
        assert_eq!(support_block(512), 128);
        assert_eq!(support_block(257), 1);
        for len in 1..3000 {
            let b = support_block(len) as usize;
            assert!(b >= 1 && len % b == 0, "{len}: {b}");
        }
    }

    #[test]
    fn support_vectors_in_8_bits_round_trip_a_record_and_keep_the_decisions() {
        use burn::store::{BurnpackStore, FloatCastAdapter, ModuleSnapshot};
        let device = Device::default();
        let (f, s) = (2050, 40);
        let exact = random_model(f, s, &device);
        let scalars = SvmScalars {
            gamma: 1.0 / f as f64,
            rho: 0.1,
            platt_a: -2.0,
            platt_b: 0.2,
        };
        let dir = tempfile::tempdir().unwrap();
        let (full, small) = (dir.path().join("f32.bpk"), dir.path().join("q8.bpk"));
        exact
            .clone()
            .save_into(&mut BurnpackStore::from_file(&full))
            .unwrap();
        exact
            .clone()
            .with_support_q8()
            .save_into(&mut BurnpackStore::from_file(&small))
            .unwrap();
        let bytes = |p: &std::path::Path| std::fs::metadata(p).unwrap().len() as f64;
        // The support vectors take a byte a value and an f32 scale a block of 205, not 4 bytes.
        let values = (s * f) as f64;
        let support_bytes = bytes(&small) - (bytes(&full) - 4.0 * values);
        assert!(
            support_bytes <= values * (1.0 + 4.0 / 205.0) + 64.0,
            "{support_bytes} bytes for {values} values"
        );

        let mut loaded = SvmModel::zeros(f, s, &device);
        let mut store = BurnpackStore::from_file(&small)
            .with_from_adapter(FloatCastAdapter::to(burn::tensor::DType::F32))
            .allow_partial(false);
        loaded.load_from(&mut store).unwrap();
        let loaded = loaded.widened();
        assert_eq!(loaded.support.val().dtype(), burn::tensor::DType::F32);
        let x: Tensor<2> = Tensor::random(
            [16, f],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            &device,
        );
        let (a, b) = (
            exact.unsafe_probability(x.clone(), &scalars),
            loaded.unsafe_probability(x, &scalars),
        );
        let worst = a
            .iter()
            .zip(&b)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0f32, f32::max);
        assert!(worst < 2e-3, "P(unsafe) moves by {worst}");
        assert!(a != b, "the support vectors were rounded");
        // Widening a model that was never quantized changes nothing.
        let same = exact.clone().widened();
        assert_eq!(
            same.support.val().into_data(),
            exact.support.val().into_data()
        );
    }
}
