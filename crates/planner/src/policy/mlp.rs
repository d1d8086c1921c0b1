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

/// One dense layer `y = act(W·x + b)`, `W` row major `[outputs, inputs]`.
#[derive(Debug, Clone)]
pub(super) struct Dense {
    pub(super) weight: Vec<f32>,
    pub(super) bias: Vec<f32>,
    pub(super) inputs: usize,
    pub(super) outputs: usize,
    pub(super) activation: Activation,
}

impl Dense {
    fn forward(&self, x: &[f32], y: &mut [f32]) {
        for (o, y_o) in y[..self.outputs].iter_mut().enumerate() {
            let row = &self.weight[o * self.inputs..(o + 1) * self.inputs];
            let dot: f32 = row.iter().zip(x).map(|(w, x)| w * x).sum();
            *y_o = self.activation.apply(dot + self.bias[o]);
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
