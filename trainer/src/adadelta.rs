//! Adadelta (Zeiler 2012) as PyTorch implements it — the optimizer the authors trained SE-ANN with
//! (lr 0.05): `v ← ρv + (1−ρ)g²`, `Δ = √(u+ε)/√(v+ε)·g`, `u ← ρu + (1−ρ)Δ²`, `θ ← θ − lr·Δ`,
//! with PyTorch's defaults ρ = 0.9, ε = 1e-6. burn 0.22 has no Adadelta; this plugs into its
//! module optimizer.

use burn::config::Config;
use burn::optim::{LearningRate, ModuleOptimizer, Optimizer, RecordState, StateSink, StateSource};
use burn::prelude::*;

/// Adadelta's settings.
#[derive(Config, Debug)]
pub struct AdadeltaConfig {
    /// Decay of the running averages.
    #[config(default = 0.9)]
    pub rho: f64,
    /// Added under the square roots.
    #[config(default = 1e-6)]
    pub epsilon: f64,
}

/// The optimizer.
#[derive(Clone, Debug)]
pub struct Adadelta {
    rho: f64,
    epsilon: f64,
}

/// Per-parameter running averages of squared gradients (`square_avg`) and squared updates
/// (`acc_delta`).
#[derive(Clone)]
pub struct AdadeltaState<const D: usize> {
    square_avg: Tensor<D>,
    acc_delta: Tensor<D>,
}

impl<const D: usize> RecordState for AdadeltaState<D> {
    fn state_flatten(&self, prefix: &str, out: &mut StateSink) {
        out.push_tensor(prefix, "square_avg", self.square_avg.to_data());
        out.push_tensor(prefix, "acc_delta", self.acc_delta.to_data());
    }

    fn state_unflatten(prefix: &str, src: &mut StateSource, device: &Device) -> Option<Self> {
        Some(Self {
            square_avg: Tensor::from_data(src.take_tensor(prefix, "square_avg")?, device),
            acc_delta: Tensor::from_data(src.take_tensor(prefix, "acc_delta")?, device),
        })
    }
}

impl Optimizer for Adadelta {
    type State<const D: usize> = AdadeltaState<D>;

    fn step<const D: usize>(
        &self,
        lr: LearningRate,
        tensor: Tensor<D>,
        grad: Tensor<D>,
        state: Option<Self::State<D>>,
    ) -> (Tensor<D>, Option<Self::State<D>>) {
        let (square_avg, acc_delta) = match state {
            Some(s) => (s.square_avg, s.acc_delta),
            None => (grad.zeros_like(), grad.zeros_like()),
        };
        let square_avg = square_avg * self.rho + grad.clone().powi_scalar(2) * (1.0 - self.rho);
        let delta = (acc_delta.clone().add_scalar(self.epsilon).sqrt()
            / square_avg.clone().add_scalar(self.epsilon).sqrt())
            * grad;
        let acc_delta = acc_delta * self.rho + delta.clone().powi_scalar(2) * (1.0 - self.rho);
        (
            tensor - delta * lr,
            Some(AdadeltaState {
                square_avg,
                acc_delta,
            }),
        )
    }

    fn to_device<const D: usize>(state: Self::State<D>, device: &Device) -> Self::State<D> {
        AdadeltaState {
            square_avg: state.square_avg.to_device(device),
            acc_delta: state.acc_delta.to_device(device),
        }
    }
}

impl AdadeltaConfig {
    /// A module optimizer running Adadelta.
    pub fn init(&self) -> ModuleOptimizer {
        ModuleOptimizer::from(Adadelta {
            rho: self.rho,
            epsilon: self.epsilon,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::LinearConfig;
    use burn::optim::GradientsParams;

    /// One step on a 1×1 linear layer against PyTorch's formula worked by hand: with g the gradient,
    /// v = 0.1 g², Δ = √1e-6 / √(0.1 g² + 1e-6) · g.
    #[test]
    fn one_step_matches_pytorch() {
        let device = Device::flex().autodiff();
        let layer = LinearConfig::new(1, 1).with_bias(false).init(&device);
        let w0 = layer.weight.val().into_data().try_to_vec::<f32>().unwrap()[0] as f64;
        let x = Tensor::<2>::from_floats([[2.0]], &device);
        let loss = layer.forward(x).sum(); // d/dw = 2
        let grads = GradientsParams::from_grads(loss.backward(), &layer);
        let mut opt = AdadeltaConfig::new().init();
        let layer = opt.step(0.05, layer, grads);
        let w1 = layer.weight.val().into_data().try_to_vec::<f32>().unwrap()[0] as f64;
        let g = 2.0f64;
        let delta = (1e-6f64).sqrt() / (0.1 * g * g + 1e-6).sqrt() * g;
        assert!(
            ((w0 - w1) - 0.05 * delta).abs() < 1e-7,
            "{} vs {}",
            w0 - w1,
            0.05 * delta
        );
    }
}
