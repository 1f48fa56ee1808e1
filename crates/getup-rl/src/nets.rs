//! The networks of III.C: MLPs with two hidden ReLU layers of 256 (sizes from the config).

use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;

#[derive(Module, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
}

impl Mlp {
    pub fn new(input: usize, hidden: &[usize], output: usize, device: &Device) -> Mlp {
        let mut sizes = vec![input];
        sizes.extend_from_slice(hidden);
        sizes.push(output);
        let layers = sizes
            .windows(2)
            .map(|w| LinearConfig::new(w[0], w[1]).init(device))
            .collect();
        Mlp { layers }
    }

    /// Each layer as (inputs, outputs, weight row-major inputs x outputs, bias): `y = x W + b`.
    pub fn dense_layers(&self) -> Vec<(usize, usize, Vec<f32>, Vec<f32>)> {
        self.layers
            .iter()
            .map(|l| {
                let w = l.weight.val();
                let [inputs, outputs] = w.dims();
                let weight = w.into_data().try_to_vec::<f32>().expect("f32 weights");
                let bias = l
                    .bias
                    .as_ref()
                    .map(|b| b.val().into_data().try_to_vec::<f32>().expect("f32 bias"))
                    .unwrap_or_else(|| vec![0.0; outputs]);
                (inputs, outputs, weight, bias)
            })
            .collect()
    }

    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        for (i, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if i < last {
                x = relu(x);
            }
        }
        x
    }
}

/// Gaussian policy head: outputs the mean and log-std of u; the action is tanh(u).
#[derive(Module, Debug)]
pub struct Actor {
    net: Mlp,
    act_dim: usize,
}

impl Actor {
    pub fn new(obs_dim: usize, act_dim: usize, hidden: &[usize], device: &Device) -> Actor {
        Actor {
            net: Mlp::new(obs_dim, hidden, 2 * act_dim, device),
            act_dim,
        }
    }

    /// The layers of the deterministic action's path, as [`Mlp::dense_layers`]: the output
    /// layer keeps only its mean half (the action is tanh of the last layer's output).
    pub fn mean_layers(&self) -> Vec<(usize, usize, Vec<f32>, Vec<f32>)> {
        let mut layers = self.net.dense_layers();
        let a = self.act_dim;
        if let Some((inputs, outputs, weight, bias)) = layers.last_mut() {
            *weight = weight
                .chunks(*outputs)
                .flat_map(|row| row[..a].to_vec())
                .collect();
            bias.truncate(a);
            debug_assert_eq!(weight.len(), *inputs * a);
            *outputs = a;
        }
        layers
    }

    /// (mean, raw log-std), each `batch x act_dim`.
    pub fn forward(&self, obs: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let out = self.net.forward(obs);
        let a = self.act_dim;
        (out.clone().narrow(1, 0, a), out.narrow(1, a, a))
    }
}

/// Twin Q critics Q1, Q2 on (observation, action).
#[derive(Module, Debug)]
pub struct Critic {
    q1: Mlp,
    q2: Mlp,
}

impl Critic {
    pub fn new(obs_dim: usize, act_dim: usize, hidden: &[usize], device: &Device) -> Critic {
        Critic {
            q1: Mlp::new(obs_dim + act_dim, hidden, 1, device),
            q2: Mlp::new(obs_dim + act_dim, hidden, 1, device),
        }
    }

    pub fn forward(&self, obs: Tensor<2>, act: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let x = Tensor::cat(vec![obs, act], 1);
        (self.q1.forward(x.clone()), self.q2.forward(x))
    }

    /// Elementwise min of the twins (the clipped double-Q estimate).
    pub fn min_q(&self, obs: Tensor<2>, act: Tensor<2>) -> Tensor<2> {
        let (a, b) = self.forward(obs, act);
        a.min_pair(b)
    }
}
