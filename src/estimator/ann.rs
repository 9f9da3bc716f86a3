//! SE-ANN, the safety head Θ of GLAD: `Linear(F, 1024) → ReLU → Dropout(0.5) → Linear(1024, 2) →
//! log_softmax` over the encoder's features (not normalised). Class 1 is "unsafe".

use burn::nn::{Dropout, DropoutConfig, Linear, LinearConfig, Relu};
use burn::prelude::*;
use burn::tensor::activation::log_softmax;

/// Hidden units of SE-ANN.
pub const HIDDEN_UNITS: usize = 1024;
/// Dropout probability between the two layers.
pub const DROPOUT: f64 = 0.5;

/// The SE-ANN classifier.
#[derive(Module, Debug)]
pub struct SeAnn {
    /// `F → 1024`.
    pub fc1: Linear,
    /// `1024 → 2`.
    pub fc2: Linear,
    dropout: Dropout,
    relu: Relu,
}

impl SeAnn {
    /// A randomly initialised head over `feature_len` inputs with `hidden` units (1024 in the paper;
    /// tests use fewer).
    pub fn new(feature_len: usize, hidden: usize, device: &Device) -> Self {
        Self {
            fc1: LinearConfig::new(feature_len, hidden).init(device),
            fc2: LinearConfig::new(hidden, 2).init(device),
            dropout: DropoutConfig::new(DROPOUT).init(),
            relu: Relu::new(),
        }
    }

    /// Input width.
    pub fn feature_len(&self) -> usize {
        self.fc1.weight.dims()[0]
    }

    /// Log-probabilities of (safe, unsafe).
    ///
    /// # Shapes
    /// `[B, F]` → `[B, 2]`
    pub fn forward(&self, features: Tensor<2>) -> Tensor<2> {
        let h = self
            .dropout
            .forward(self.relu.forward(self.fc1.forward(features)));
        log_softmax(self.fc2.forward(h), 1)
    }

    /// P(unsafe) per row, in inference mode.
    ///
    /// # Shapes
    /// `[B, F]` → `B` probabilities
    pub fn unsafe_probability(&self, features: Tensor<2>) -> Vec<f32> {
        let lp = self.forward(features);
        let [b, _] = lp.dims();
        lp.slice([0..b, 1..2])
            .exp()
            .into_data()
            .try_to_vec::<f32>()
            .expect("f32 probabilities")
    }
}
