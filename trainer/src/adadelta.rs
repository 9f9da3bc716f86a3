//! Adadelta (Zeiler 2012) as PyTorch implements it — the optimizer the authors trained SE-ANN with
//! (lr 0.05): `v ← ρv + (1−ρ)g²`, `Δ = √(u+ε)/√(v+ε)·g`, `u ← ρu + (1−ρ)Δ²`, `θ ← θ − lr·Δ`,
//! with PyTorch's defaults ρ = 0.9, ε = 1e-6. burn 0.22 has no Adadelta; this plugs into its
//! module optimizer, as one fused pass per parameter on the host (the parameter and its gradient
//! come out of the backend, are updated in place on all cores, and go back).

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
/// (`acc_delta`), kept in host memory beside the parameter's shape: the step updates them in
/// place.
#[derive(Clone)]
pub struct AdadeltaState<const D: usize> {
    shape: Shape,
    square_avg: Vec<f32>,
    acc_delta: Vec<f32>,
}

impl<const D: usize> RecordState for AdadeltaState<D> {
    fn state_flatten(&self, prefix: &str, out: &mut StateSink) {
        for (name, v) in [
            ("square_avg", &self.square_avg),
            ("acc_delta", &self.acc_delta),
        ] {
            out.push_tensor(prefix, name, TensorData::new(v.clone(), self.shape.clone()));
        }
    }

    fn state_unflatten(prefix: &str, src: &mut StateSource, _device: &Device) -> Option<Self> {
        let square_avg = src.take_tensor(prefix, "square_avg")?;
        let acc_delta = src.take_tensor(prefix, "acc_delta")?;
        if square_avg.shape() != acc_delta.shape() {
            return None;
        }
        Some(Self {
            shape: square_avg.shape().clone(),
            square_avg: square_avg.try_into_vec::<f32>().ok()?,
            acc_delta: acc_delta.try_into_vec::<f32>().ok()?,
        })
    }
}

/// Elements per parallel task of the fused step.
const CHUNK: usize = 1 << 16;

impl Adadelta {
    /// One fused pass over a parameter: reads θ, g, v, u once and writes θ, v, u once (the seven
    /// tensor operations of the textbook form each make a pass over all 33.5 M weights of SE-ANN's
    /// first layer; this step is bound by that memory traffic alone).
    fn fused_step(&self, lr: f32, w: &mut [f32], g: &[f32], v: &mut [f32], u: &mut [f32]) {
        use rayon::prelude::*;
        let (rho, eps) = (self.rho as f32, self.epsilon as f32);
        w.par_chunks_mut(CHUNK)
            .zip(v.par_chunks_mut(CHUNK))
            .zip(u.par_chunks_mut(CHUNK))
            .zip(g.par_chunks(CHUNK))
            .for_each(|(((w, v), u), g)| {
                for i in 0..w.len() {
                    let gi = g[i];
                    let vi = rho * v[i] + (1.0 - rho) * gi * gi;
                    let delta = ((u[i] + eps).sqrt() / (vi + eps).sqrt()) * gi;
                    u[i] = rho * u[i] + (1.0 - rho) * delta * delta;
                    v[i] = vi;
                    w[i] -= lr * delta;
                }
            });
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
        let (shape, device) = (tensor.shape(), tensor.device());
        let mut w: Vec<f32> = tensor
            .into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .expect("f32 parameters");
        let g: Vec<f32> = grad
            .into_data()
            .convert::<f32>()
            .try_into_vec::<f32>()
            .expect("f32 gradients");
        let mut state = match state {
            Some(s) if s.square_avg.len() == w.len() => s,
            _ => AdadeltaState {
                shape: shape.clone(),
                square_avg: vec![0.0; w.len()],
                acc_delta: vec![0.0; w.len()],
            },
        };
        self.fused_step(
            lr as f32,
            &mut w,
            &g,
            &mut state.square_avg,
            &mut state.acc_delta,
        );
        (
            Tensor::from_data(TensorData::new(w, shape), &device),
            Some(state),
        )
    }

    fn to_device<const D: usize>(state: Self::State<D>, _device: &Device) -> Self::State<D> {
        state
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
