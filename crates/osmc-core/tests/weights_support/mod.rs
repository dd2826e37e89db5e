//! Shared parts of the weight-file tests (coords_weights, coords_weights_errors): a small
//! network and its metadata, hand-built safetensors files, a valid file's parts to break
//! one at a time, and a spatial (Panda) record.
#![allow(dead_code)]

use nalgebra::DMatrix;
use osmc_core::coords::{
    Domain, Metric, Mlp, ModelMetadata, Normalisation, SelfMotionCoordinates,
    load_weights_from_bytes,
};
use osmc_core::{OsmcError, PlanarChain, Task};
use safetensors::{Dtype, tensor::TensorView};
use serde_json::{Value, json};
use std::collections::HashMap;

/// f32 storage rounds each weight to 24 bits; outputs of an O(1) network agree to this.
pub const F32_TOL: f64 = 1e-5;

pub fn chain3() -> PlanarChain {
    PlanarChain::thesis(3).expect("thesis robot")
}

pub fn metadata(task: &str) -> ModelMetadata {
    ModelMetadata::new(
        &chain3(),
        &Task::parse(task).expect("task"),
        Metric::InverseMass,
        json!({"config": {"epochs": 3}, "final_train_loss": 1e-4, "final_val_loss": 2e-4}),
    )
}

pub fn network() -> Mlp {
    Mlp::random(&[3, 12, 7, 2], 11)
        .expect("valid")
        .with_normalisation(Some(Normalisation {
            offset: vec![0.1, -0.2, 0.3],
            scale: vec![0.5, 1.5, 2.0],
        }))
        .expect("valid")
}

/// A tensor for a hand-built file: (name, dtype, shape, little-endian bytes).
pub type RawTensor = (String, Dtype, Vec<usize>, Vec<u8>);

pub fn f64_tensor(name: &str, shape: &[usize], values: &[f64]) -> RawTensor {
    (
        name.to_string(),
        Dtype::F64,
        shape.to_vec(),
        values.iter().flat_map(|v| v.to_le_bytes()).collect(),
    )
}

pub fn f32_tensor(name: &str, shape: &[usize], values: &[f64]) -> RawTensor {
    (
        name.to_string(),
        Dtype::F32,
        shape.to_vec(),
        values
            .iter()
            .flat_map(|&v| (v as f32).to_le_bytes())
            .collect(),
    )
}

/// The tensors of `mlp` (row-major), written by `make`.
pub fn tensors_of(mlp: &Mlp, make: fn(&str, &[usize], &[f64]) -> RawTensor) -> Vec<RawTensor> {
    let mut out = Vec::new();
    for l in 0..mlp.num_layers() {
        let w = mlp.weight(l).expect("layer");
        let data: Vec<f64> = (0..w.nrows())
            .flat_map(|i| (0..w.ncols()).map(move |j| (i, j)))
            .map(|(i, j)| w[(i, j)])
            .collect();
        out.push(make(
            &format!("layers.{l}.weight"),
            &[w.nrows(), w.ncols()],
            &data,
        ));
        let b = mlp.bias(l).expect("layer");
        out.push(make(&format!("layers.{l}.bias"), &[b.len()], b));
    }
    out
}

/// Serialises tensors and a metadata JSON document with the safetensors crate, as the
/// trainer does from Python.
pub fn file_bytes(tensors: &[RawTensor], osmc_json: Option<String>) -> Vec<u8> {
    let views: Vec<(String, TensorView<'_>)> = tensors
        .iter()
        .map(|(n, d, s, b)| {
            (
                n.clone(),
                TensorView::new(*d, s.clone(), b).expect("consistent tensor"),
            )
        })
        .collect();
    let info = osmc_json.map(|j| HashMap::from([("osmc".to_string(), j)]));
    safetensors::serialize(views, info).expect("serialise")
}

pub fn json_of(mlp: &Mlp, meta: &ModelMetadata) -> Value {
    let mut v = serde_json::to_value(meta).expect("json");
    v["normalisation"] = serde_json::to_value(mlp.normalisation()).expect("json");
    v
}

pub fn evaluate(mlp: &Mlp, q: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
    let mut ws = mlp.workspace();
    let mut phi = vec![0.0; mlp.output_dim()];
    let mut jac = DMatrix::zeros(mlp.output_dim(), mlp.input_dim());
    mlp.value_and_jacobian(&mut ws, q, &mut phi, &mut jac)
        .expect("valid");
    (phi, jac)
}

pub fn weights_error(result: osmc_core::Result<(Mlp, ModelMetadata)>) -> (String, String) {
    match result {
        Err(OsmcError::Weights { tensor, reason }) => (tensor, reason),
        Err(e) => panic!("expected a Weights error, got {e:?}"),
        Ok(_) => panic!("expected a Weights error, the file loaded"),
    }
}

/// A valid file's parts, to be broken one at a time.
pub fn valid_parts() -> (Mlp, Vec<RawTensor>, Value) {
    let mlp = network();
    let tensors = tensors_of(&mlp, f64_tensor);
    let json = json_of(&mlp, &metadata("x"));
    (mlp, tensors, json)
}

pub fn load(tensors: &[RawTensor], json: &Value) -> osmc_core::Result<(Mlp, ModelMetadata)> {
    load_weights_from_bytes(&file_bytes(tensors, Some(json.to_string())))
}

/// The domain a model was trained on (joint box, σ_min threshold, task region).
pub fn domain3() -> Domain {
    Domain {
        q_min: vec![0.0, -1.5, -1.5],
        q_max: vec![2.5, 2.0, 2.0],
        min_sigma: 0.1,
        task_min: Some(vec![-0.25]),
        task_max: Some(vec![0.75]),
    }
}

pub fn panda() -> osmc_core::spatial::SpatialChain {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/urdf/panda.urdf");
    osmc_core::spatial::urdf::load_spatial_urdf(&path, Some("panda_hand_tcp")).expect("panda")
}

pub fn spatial_parts(task: &str) -> (Mlp, Vec<RawTensor>, Value) {
    use osmc_core::coords::{RobotReference, SpatialRobot};
    let chain = panda();
    let t = Task::parse(task).expect("task");
    let r = 7 - t.dim();
    let mlp = Mlp::random(&[7, 10, r], 5).expect("valid");
    let robot = SpatialRobot {
        reference: Some(RobotReference {
            q: vec![0.1; 7],
            tip_position: [0.3, 0.0, 0.5],
            mass_diagonal: vec![1.0; 7],
        }),
        ..SpatialRobot::new("models/urdf/panda.urdf", &chain)
    };
    let meta = ModelMetadata::for_record(
        osmc_core::coords::RobotRecord::Spatial(robot),
        &t,
        Metric::InverseMass,
        json!({}),
    );
    let tensors = tensors_of(&mlp, f64_tensor);
    let json = json_of(&mlp, &meta);
    (mlp, tensors, json)
}
