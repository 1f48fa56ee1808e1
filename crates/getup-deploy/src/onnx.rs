//! The policy as an ONNX graph: written from plain weight matrices (tract's protobuf types),
//! run by tract. Observation in (raw, float32 [batch, obs]), action out (tanh of the Gaussian
//! mean, float32 [batch, act]); the standardisation is inside the graph as named constants.

use prost::Message;
use tract_onnx::pb;
use tract_onnx::prelude::*;
use tract_onnx::tract_hir::infer::Factoid;

/// One fully connected layer, `y = x W + b`, `W` row-major `inputs x outputs`.
#[derive(Debug, Clone, PartialEq)]
pub struct Dense {
    pub inputs: usize,
    pub outputs: usize,
    pub weight: Vec<f32>,
    pub bias: Vec<f32>,
}

/// What the graph is made of: `x -> clip((x - mean) * inv_std, -clip, clip) -> ReLU MLP -> tanh`.
#[derive(Debug, Clone, PartialEq)]
pub struct ActorNetwork {
    pub obs_mean: Vec<f32>,
    pub obs_inv_std: Vec<f32>,
    pub clip: f32,
    /// Hidden layers with ReLU after each, then the output layer (the mean only).
    pub layers: Vec<Dense>,
}

pub const INPUT: &str = "observation";
pub const OUTPUT: &str = "action";
/// ONNX opset the graph binds to (Clip takes its bounds as inputs from 11 on).
const OPSET: i64 = 13;
/// IR version 7 (ONNX 1.7): read by every current runtime.
const IR_VERSION: i64 = 7;

fn tensor(name: &str, dims: &[usize], values: &[f32]) -> pb::TensorProto {
    pb::TensorProto {
        name: name.into(),
        dims: dims.iter().map(|&d| d as i64).collect(),
        data_type: pb::tensor_proto::DataType::Float as i32,
        float_data: values.to_vec(),
        ..Default::default()
    }
}

fn node(op: &str, inputs: &[&str], output: &str) -> pb::NodeProto {
    pb::NodeProto {
        op_type: op.into(),
        name: output.into(),
        input: inputs.iter().map(|s| s.to_string()).collect(),
        output: vec![output.into()],
        ..Default::default()
    }
}

fn value_info(name: &str, width: usize) -> pb::ValueInfoProto {
    use pb::tensor_shape_proto::{Dimension, dimension::Value};
    let dims = vec![
        Dimension {
            value: Some(Value::DimParam("batch".into())),
            ..Default::default()
        },
        Dimension {
            value: Some(Value::DimValue(width as i64)),
            ..Default::default()
        },
    ];
    pb::ValueInfoProto {
        name: name.into(),
        r#type: Some(pb::TypeProto {
            value: Some(pb::type_proto::Value::TensorType(pb::type_proto::Tensor {
                elem_type: pb::tensor_proto::DataType::Float as i32,
                shape: Some(pb::TensorShapeProto { dim: dims }),
            })),
            ..Default::default()
        }),
        ..Default::default()
    }
}

impl ActorNetwork {
    pub fn obs_dim(&self) -> usize {
        self.obs_mean.len()
    }

    pub fn act_dim(&self) -> usize {
        self.layers.last().map_or(0, |l| l.outputs)
    }

    /// The graph as ONNX protobuf bytes; `doc` goes into the model's doc string.
    pub fn to_onnx(&self, producer_version: &str, doc: &str) -> Vec<u8> {
        let n = self.obs_dim();
        let mut init = vec![
            tensor("obs_mean", &[n], &self.obs_mean),
            tensor("obs_inv_std", &[n], &self.obs_inv_std),
            tensor("clip_min", &[], &[-self.clip]),
            tensor("clip_max", &[], &[self.clip]),
        ];
        let mut nodes = vec![
            node("Sub", &[INPUT, "obs_mean"], "centred"),
            node("Mul", &["centred", "obs_inv_std"], "scaled"),
            node("Clip", &["scaled", "clip_min", "clip_max"], "standardised"),
        ];
        let mut x = "standardised".to_string();
        let last = self.layers.len() - 1;
        for (i, l) in self.layers.iter().enumerate() {
            let (w, b) = (format!("layer{i}.weight"), format!("layer{i}.bias"));
            init.push(tensor(&w, &[l.inputs, l.outputs], &l.weight));
            init.push(tensor(&b, &[l.outputs], &l.bias));
            let (mm, out) = (format!("layer{i}.matmul"), format!("layer{i}.out"));
            nodes.push(node("MatMul", &[&x, &w], &mm));
            nodes.push(node("Add", &[&mm, &b], &out));
            x = if i < last {
                let relu = format!("layer{i}.relu");
                nodes.push(node("Relu", &[&out], &relu));
                relu
            } else {
                out
            };
        }
        nodes.push(node("Tanh", &[&x], OUTPUT));
        let graph = pb::GraphProto {
            name: "getup_actor".into(),
            node: nodes,
            initializer: init,
            input: vec![value_info(INPUT, n)],
            output: vec![value_info(OUTPUT, self.act_dim())],
            ..Default::default()
        };
        pb::ModelProto {
            ir_version: IR_VERSION,
            opset_import: vec![pb::OperatorSetIdProto {
                domain: String::new(),
                version: OPSET,
            }],
            producer_name: "getup".into(),
            producer_version: producer_version.into(),
            doc_string: doc.into(),
            graph: Some(graph),
            ..Default::default()
        }
        .encode_to_vec()
    }

    /// The same computation in plain Rust (f32), the reference the ONNX runtimes are held to.
    pub fn forward(&self, obs: &[f32]) -> Vec<f32> {
        let mut x: Vec<f32> = obs
            .iter()
            .zip(self.obs_mean.iter().zip(&self.obs_inv_std))
            .map(|(&v, (&m, &s))| ((v - m) * s).clamp(-self.clip, self.clip))
            .collect();
        let last = self.layers.len() - 1;
        for (i, l) in self.layers.iter().enumerate() {
            let mut y = l.bias.clone();
            for (r, &xi) in x.iter().enumerate() {
                let row = &l.weight[r * l.outputs..(r + 1) * l.outputs];
                for (yj, &w) in y.iter_mut().zip(row) {
                    *yj += xi * w;
                }
            }
            if i < last {
                y.iter_mut().for_each(|v| *v = v.max(0.0));
            }
            x = y;
        }
        x.iter().map(|v| v.tanh()).collect()
    }
}

/// An exported policy loaded into tract, for one observation at a time.
pub struct OnnxPolicy {
    plan: std::sync::Arc<TypedRunnableModel>,
    obs_dim: usize,
    act_dim: usize,
}

#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct OnnxError {
    pub path: String,
    pub message: String,
}

impl OnnxPolicy {
    pub fn load(path: &std::path::Path) -> Result<OnnxPolicy, OnnxError> {
        let err = |e: &dyn std::fmt::Display| OnnxError {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let model = tract_onnx::onnx()
            .model_for_path(path)
            .map_err(|e| err(&e))?;
        let shape_error = || err(&"the graph's input must be [batch, n] with n fixed");
        let obs_dim = model
            .input_fact(0)
            .map_err(|e| err(&e))?
            .shape
            .dim(1)
            .and_then(|d| d.concretize())
            .and_then(|d| d.as_i64())
            .and_then(|d| usize::try_from(d).ok())
            .ok_or_else(shape_error)?;
        let typed = model
            .with_input_fact(0, f32::fact([1, obs_dim]).into())
            .and_then(|m| m.into_optimized())
            .map_err(|e| err(&e))?;
        let act_dim = typed
            .output_fact(0)
            .map_err(|e| err(&e))?
            .shape
            .as_concrete()
            .and_then(|s| s.get(1).copied())
            .ok_or_else(|| err(&"the graph's output must be [batch, n] with n fixed"))?;
        let plan = typed.into_runnable().map_err(|e| err(&e))?;
        Ok(OnnxPolicy {
            plan,
            obs_dim,
            act_dim,
        })
    }

    pub fn obs_dim(&self) -> usize {
        self.obs_dim
    }

    pub fn act_dim(&self) -> usize {
        self.act_dim
    }

    /// The action for one raw observation.
    pub fn act(&self, obs: &[f32]) -> Vec<f32> {
        assert_eq!(obs.len(), self.obs_dim, "observation size");
        let input = Tensor::from_shape(&[1, self.obs_dim], obs).expect("shape matches");
        let out = self
            .plan
            .run(tvec!(input.into_tvalue()))
            .expect("a checked graph runs");
        out[0]
            .to_plain_array_view::<f32>()
            .expect("float32 output")
            .iter()
            .copied()
            .collect()
    }
}
