//! The policy networks: dense layers `y = act(W·x + b)` (PyTorch `nn.Linear` layout, `W` row
//! major `[outputs, inputs]`) chained into a multilayer perceptron, evaluated without
//! allocating into caller-owned scratch buffers.

use super::PolicyError;

/// Element-wise activation of a dense layer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Activation {
    /// `max(x, 0)`.
    Relu,
    /// `tanh(x)`.
    Tanh,
    /// `x`.
    Identity,
}

impl Activation {
    pub(super) fn parse(name: &str) -> Result<Self, PolicyError> {
        match name {
            "relu" => Ok(Self::Relu),
            "tanh" => Ok(Self::Tanh),
            "identity" | "linear" | "none" => Ok(Self::Identity),
            other => Err(PolicyError::Structure(format!(
                "unknown activation {other:?}"
            ))),
        }
    }

    #[inline]
    fn apply(self, x: f32) -> f32 {
        match self {
            Self::Relu => x.max(0.0),
            Self::Tanh => x.tanh(),
            Self::Identity => x,
        }
    }
}

/// One dense layer `y = act(W·x + b)`, `W` of shape `[outputs, inputs]`, stored column by
/// column (`weight_t[i·outputs + o] = W[o][i]`) so that the products of one input with every
/// output are adjacent.
#[derive(Debug, Clone)]
pub(super) struct Dense {
    weight_t: Vec<f32>,
    pub(super) bias: Vec<f32>,
    pub(super) inputs: usize,
    pub(super) outputs: usize,
    pub(super) activation: Activation,
}

impl Dense {
    /// A layer from PyTorch's `nn.Linear` layout: `weight` row major `[outputs, inputs]`.
    pub(super) fn new(
        weight: &[f32],
        bias: Vec<f32>,
        inputs: usize,
        outputs: usize,
        activation: Activation,
    ) -> Self {
        let mut weight_t = vec![0.0; inputs * outputs];
        for o in 0..outputs {
            for i in 0..inputs {
                weight_t[i * outputs + o] = weight[o * inputs + i];
            }
        }
        Self {
            weight_t,
            bias,
            inputs,
            outputs,
            activation,
        }
    }

    /// `y = act(W·x + b)`. Each `Σᵢ W[o][i]·x[i]` is added in the order `i = 0, 1, …` from
    /// the start value of `Iterator::sum`, as a dot product `row · x` summed by iterator would
    /// be — bit for bit the same result — but all outputs at once, which vectorises.
    fn forward(&self, x: &[f32], y: &mut [f32]) {
        let y = &mut y[..self.outputs];
        let start: f32 = std::iter::empty::<f32>().sum();
        y.fill(start);
        for (i, &xi) in x[..self.inputs].iter().enumerate() {
            let column = &self.weight_t[i * self.outputs..(i + 1) * self.outputs];
            for (acc, &w) in y.iter_mut().zip(column) {
                *acc += w * xi;
            }
        }
        for (y_o, &b) in y.iter_mut().zip(&self.bias) {
            *y_o = self.activation.apply(*y_o + b);
        }
    }
}

/// A multilayer perceptron: dense layers applied in order.
#[derive(Debug, Clone)]
pub struct Mlp {
    pub(super) layers: Vec<Dense>,
}

impl Mlp {
    /// Number of inputs of the first layer.
    pub fn input_dim(&self) -> usize {
        self.layers[0].inputs
    }

    /// Number of outputs of the last layer.
    pub fn output_dim(&self) -> usize {
        self.layers[self.layers.len() - 1].outputs
    }

    pub(super) fn max_width(&self) -> usize {
        self.layers
            .iter()
            .map(|l| l.outputs.max(l.inputs))
            .max()
            .unwrap_or(0)
    }

    /// Forward pass using two scratch buffers of at least [`Self::max_width`] values; the
    /// result is the first `output_dim()` values of the returned slice.
    pub(super) fn forward<'a>(&self, x: &[f32], a: &'a mut [f32], b: &'a mut [f32]) -> &'a [f32] {
        a[..x.len()].copy_from_slice(x);
        let mut input_in_a = true;
        for layer in &self.layers {
            if input_in_a {
                layer.forward(&a[..layer.inputs], b);
            } else {
                layer.forward(&b[..layer.inputs], a);
            }
            input_in_a = !input_in_a;
        }
        if input_in_a {
            &a[..self.output_dim()]
        } else {
            &b[..self.output_dim()]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Activation, Dense};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The column-wise evaluation against the plain row-by-row dot product summed by
    /// iterator (`act(Σ w·x + b)`), bit for bit, on random layers and inputs with zeros,
    /// negative zeros and signs mixed.
    #[test]
    fn dense_forward_is_bit_identical_to_the_row_dot_product() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for &(inputs, outputs) in &[(42, 64), (64, 64), (64, 3), (45, 64), (64, 1), (1, 5)] {
            for act in [Activation::Relu, Activation::Tanh, Activation::Identity] {
                let mut draw = |n: usize| -> Vec<f32> {
                    (0..n)
                        .map(|_| match rng.random_range(0..10) {
                            0 => 0.0,
                            1 => -0.0,
                            _ => rng.random_range(-2.0f32..2.0),
                        })
                        .collect()
                };
                let w = draw(inputs * outputs);
                let b = draw(outputs);
                let layer = Dense::new(&w, b.clone(), inputs, outputs, act);
                for _ in 0..20 {
                    let x = draw(inputs);
                    let mut y = vec![0.0f32; outputs];
                    layer.forward(&x, &mut y);
                    for o in 0..outputs {
                        let row = &w[o * inputs..(o + 1) * inputs];
                        let dot: f32 = row.iter().zip(&x).map(|(w, x)| w * x).sum();
                        let want = act.apply(dot + b[o]);
                        assert_eq!(y[o].to_bits(), want.to_bits(), "{inputs}x{outputs} o={o}");
                    }
                }
            }
        }
    }
}
