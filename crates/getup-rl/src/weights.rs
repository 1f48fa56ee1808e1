//! Network parameters on disk: safetensors files with a weight (inputs x outputs) and a bias per
//! layer, named `<net>.layers.<l>.weight` / `.bias` as burn's modules named them when they held
//! the parameters (`net` for the actor, `q1` and `q2` for the twin critics), so that every policy
//! written by an earlier getup reads the same.

use crate::kernel::MlpLayout;
use safetensors::{Dtype, SafeTensors, tensor::TensorView};
use std::collections::HashMap;
use std::path::Path;

/// The actor's network name, and the twin critics' (their flat vector holds q1 then q2).
pub const ACTOR: &str = "net";
pub const CRITICS: [&str; 2] = ["q1", "q2"];

/// The tensors of `nets` (name, layout, flat parameters), in file order.
fn tensors<'a>(nets: &[(&str, &MlpLayout, &'a [f32])]) -> Vec<(String, Vec<usize>, &'a [f32])> {
    let mut out = Vec::new();
    for &(name, layout, params) in nets {
        assert_eq!(
            params.len(),
            layout.len(),
            "{name}: parameters of another layout"
        );
        for (l, &(i, o, at)) in layout.layers().iter().enumerate() {
            let prefix = format!("{name}.layers.{l}");
            out.push((
                format!("{prefix}.weight"),
                vec![i, o],
                &params[at..at + i * o],
            ));
            out.push((
                format!("{prefix}.bias"),
                vec![o],
                &params[at + i * o..at + i * o + o],
            ));
        }
    }
    out
}

/// Writes `nets` (name, layout, flat parameters) into one safetensors file at `path`.
pub fn save(path: &Path, nets: &[(&str, &MlpLayout, &[f32])]) -> Result<(), String> {
    let bytes: Vec<(String, Vec<usize>, Vec<u8>)> = tensors(nets)
        .into_iter()
        .map(|(name, shape, values)| {
            let data = values.iter().flat_map(|v| v.to_le_bytes()).collect();
            (name, shape, data)
        })
        .collect();
    let mut views = Vec::with_capacity(bytes.len());
    for (name, shape, data) in &bytes {
        let view = TensorView::new(Dtype::F32, shape.clone(), data).map_err(|e| e.to_string())?;
        views.push((name.clone(), view));
    }
    let info = HashMap::from([
        ("format".to_string(), "safetensors".to_string()),
        ("producer".to_string(), "getup".to_string()),
    ]);
    safetensors::serialize_to_file(views, Some(info), path).map_err(|e| e.to_string())
}

/// Reads the networks `nets` (name, layout) from the safetensors file at `path`, each as a flat
/// vector; an error names the tensor that is missing or of another shape.
pub fn load(path: &Path, nets: &[(&str, &MlpLayout)]) -> Result<Vec<Vec<f32>>, String> {
    let bytes = std::fs::read(path).map_err(|e| e.to_string())?;
    let file = SafeTensors::deserialize(&bytes).map_err(|e| e.to_string())?;
    let mut out = Vec::with_capacity(nets.len());
    for &(name, layout) in nets {
        let mut params = Vec::with_capacity(layout.len());
        for (l, &(i, o, _)) in layout.layers().iter().enumerate() {
            for (part, shape) in [("weight", vec![i, o]), ("bias", vec![o])] {
                let key = format!("{name}.layers.{l}.{part}");
                let t = file
                    .tensor(&key)
                    .map_err(|_| format!("no tensor `{key}` (a network of another shape?)"))?;
                if t.dtype() != Dtype::F32 || t.shape() != shape.as_slice() {
                    return Err(format!(
                        "tensor `{key}` is {:?} {:?}, the network needs F32 {shape:?}",
                        t.dtype(),
                        t.shape()
                    ));
                }
                let values = t.data().chunks_exact(4);
                params.extend(values.map(|c| f32::from_le_bytes(c.try_into().expect("4 bytes"))));
            }
        }
        out.push(params);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn networks_survive_a_round_trip_and_a_wrong_shape_is_named() {
        let actor = MlpLayout::new(3, &[4], 2);
        let critic = MlpLayout::new(5, &[4], 1);
        let a: Vec<f32> = (0..actor.len()).map(|i| i as f32 * 0.5 - 3.0).collect();
        let c: Vec<f32> = (0..2 * critic.len())
            .map(|i| 1.0 / (1.0 + i as f32))
            .collect();
        let (c1, c2) = c.split_at(critic.len());
        let path = std::env::temp_dir().join(format!("getup-weights-{}", std::process::id()));
        save(
            &path,
            &[
                (ACTOR, &actor, &a),
                (CRITICS[0], &critic, c1),
                (CRITICS[1], &critic, c2),
            ],
        )
        .unwrap();
        let back = load(&path, &[(CRITICS[1], &critic), (ACTOR, &actor)]).unwrap();
        assert_eq!((&back[0][..], &back[1][..]), (c2, &a[..]));
        let wider = MlpLayout::new(3, &[5], 2);
        let err = load(&path, &[(ACTOR, &wider)]).unwrap_err();
        assert!(
            err.contains("net.layers.0.weight") && err.contains("[3, 5]"),
            "{err}"
        );
        let err = load(&path, &[("q3", &critic)]).unwrap_err();
        assert!(err.contains("q3.layers.0.weight"), "{err}");
        std::fs::remove_file(&path).ok();
    }
}
