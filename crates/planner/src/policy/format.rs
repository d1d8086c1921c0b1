//! The policy file format written by `m2acd-train` (`python/m2acd/export.py`): the parsed
//! `policy.json` and the loading of `policy.safetensors` tensors into networks (see the
//! [`crate::policy`] module docs for the layout).

use std::collections::HashMap;
use std::path::Path;

use safetensors::{Dtype, SafeTensors};
use serde::Deserialize;
use sha2::{Digest, Sha256};

use super::mlp::{Activation, Dense, Mlp};
use super::PolicyError;

#[derive(Debug, Deserialize)]
pub(super) struct LayerJson {
    pub(super) weight: String,
    pub(super) bias: String,
    pub(super) activation: String,
}

#[derive(Debug, Deserialize)]
pub(super) struct NetworkJson {
    pub(super) layers: Vec<LayerJson>,
}

#[derive(Debug, Deserialize)]
pub(super) struct NormalizationJson {
    pub(super) mean: Vec<f32>,
    pub(super) std: Vec<f32>,
}

#[derive(Debug, Deserialize)]
pub(super) struct ObservationJson {
    pub(super) names: Vec<String>,
    pub(super) dim: usize,
    #[serde(default)]
    pub(super) normalization: Option<NormalizationJson>,
}

#[derive(Debug, Deserialize)]
pub(super) struct ActionJson {
    pub(super) dim: usize,
    pub(super) low: f32,
    pub(super) high: f32,
}

/// The parsed `policy.json` (the fields the planner uses; the rest is kept as raw JSON).
#[derive(Debug, Deserialize)]
pub(super) struct PolicyJson {
    pub(super) format: String,
    pub(super) version: u32,
    pub(super) algorithm: String,
    pub(super) robot: String,
    pub(super) urdf_sha256: String,
    pub(super) observation: ObservationJson,
    pub(super) action: ActionJson,
    pub(super) networks: HashMap<String, NetworkJson>,
    pub(super) acting: String,
    #[serde(default)]
    pub(super) env: serde_json::Value,
    #[serde(default)]
    pub(super) training: serde_json::Value,
}

/// Hex SHA-256 of a URDF text (UTF-8 bytes), as recorded in `policy.json`.
pub fn urdf_sha256(urdf_xml: &str) -> String {
    let digest = Sha256::digest(urdf_xml.as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

pub(super) fn read_file(path: &Path) -> Result<Vec<u8>, PolicyError> {
    std::fs::read(path).map_err(|source| PolicyError::Io {
        path: path.display().to_string(),
        source,
    })
}

pub(super) fn load_mlp(
    name: &str,
    net: &NetworkJson,
    tensors: &SafeTensors<'_>,
) -> Result<Mlp, PolicyError> {
    if net.layers.is_empty() {
        return Err(PolicyError::Structure(format!(
            "network {name} has no layers"
        )));
    }
    let mut layers = Vec::with_capacity(net.layers.len());
    for layer in &net.layers {
        let (weight, w_shape) = load_f32(tensors, &layer.weight)?;
        let (bias, b_shape) = load_f32(tensors, &layer.bias)?;
        if w_shape.len() != 2 || b_shape.len() != 1 || b_shape[0] != w_shape[0] {
            return Err(PolicyError::Tensor {
                name: layer.weight.clone(),
                problem: format!("weight shape {w_shape:?} does not fit bias shape {b_shape:?}"),
            });
        }
        let dense = Dense::new(
            &weight,
            bias,
            w_shape[1],
            w_shape[0],
            Activation::parse(&layer.activation)?,
        );
        if let Some(prev) = layers.last() {
            let prev: &Dense = prev;
            if prev.outputs != dense.inputs {
                return Err(PolicyError::Structure(format!(
                    "network {name}: layer {} takes {} inputs but the previous layer gives {}",
                    layer.weight, dense.inputs, prev.outputs
                )));
            }
        }
        layers.push(dense);
    }
    Ok(Mlp { layers })
}

pub(super) fn load_f32(
    tensors: &SafeTensors<'_>,
    name: &str,
) -> Result<(Vec<f32>, Vec<usize>), PolicyError> {
    let view = tensors.tensor(name).map_err(|e| PolicyError::Tensor {
        name: name.to_string(),
        problem: e.to_string(),
    })?;
    if view.dtype() != Dtype::F32 {
        return Err(PolicyError::Tensor {
            name: name.to_string(),
            problem: format!("dtype {:?}, expected F32", view.dtype()),
        });
    }
    let values: Vec<f32> = view
        .data()
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    if values.iter().any(|v| !v.is_finite()) {
        return Err(PolicyError::Tensor {
            name: name.to_string(),
            problem: "contains non-finite values".to_string(),
        });
    }
    Ok((values, view.shape().to_vec()))
}
