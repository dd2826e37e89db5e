//! Weight files (docs/weights.md): round trips in f64 and f32, and one named error per
//! malformed case.

use nalgebra::DMatrix;
use osmc_core::coords::{
    Domain, Metric, Mlp, ModelMetadata, Normalisation, SelfMotionCoordinates, load_weights,
    load_weights_from_bytes, save_weights, weights_to_bytes,
};
use osmc_core::{OsmcError, PlanarChain, Task};
use safetensors::{Dtype, tensor::TensorView};
use serde_json::{Value, json};
use std::collections::HashMap;

/// f32 storage rounds each weight to 24 bits; outputs of an O(1) network agree to this.
const F32_TOL: f64 = 1e-5;

fn chain3() -> PlanarChain {
    PlanarChain::thesis(3).expect("thesis robot")
}

fn metadata(task: &str) -> ModelMetadata {
    ModelMetadata::new(
        &chain3(),
        &Task::parse(task).expect("task"),
        Metric::InverseMass,
        json!({"config": {"epochs": 3}, "final_train_loss": 1e-4, "final_val_loss": 2e-4}),
    )
}

fn network() -> Mlp {
    Mlp::random(&[3, 12, 7, 2], 11)
        .expect("valid")
        .with_normalisation(Some(Normalisation {
            offset: vec![0.1, -0.2, 0.3],
            scale: vec![0.5, 1.5, 2.0],
        }))
        .expect("valid")
}

/// A tensor for a hand-built file: (name, dtype, shape, little-endian bytes).
type RawTensor = (String, Dtype, Vec<usize>, Vec<u8>);

fn f64_tensor(name: &str, shape: &[usize], values: &[f64]) -> RawTensor {
    (
        name.to_string(),
        Dtype::F64,
        shape.to_vec(),
        values.iter().flat_map(|v| v.to_le_bytes()).collect(),
    )
}

fn f32_tensor(name: &str, shape: &[usize], values: &[f64]) -> RawTensor {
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
fn tensors_of(mlp: &Mlp, make: fn(&str, &[usize], &[f64]) -> RawTensor) -> Vec<RawTensor> {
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
fn file_bytes(tensors: &[RawTensor], osmc_json: Option<String>) -> Vec<u8> {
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

fn json_of(mlp: &Mlp, meta: &ModelMetadata) -> Value {
    let mut v = serde_json::to_value(meta).expect("json");
    v["normalisation"] = serde_json::to_value(mlp.normalisation()).expect("json");
    v
}

fn evaluate(mlp: &Mlp, q: &[f64]) -> (Vec<f64>, DMatrix<f64>) {
    let mut ws = mlp.workspace();
    let mut phi = vec![0.0; mlp.output_dim()];
    let mut jac = DMatrix::zeros(mlp.output_dim(), mlp.input_dim());
    mlp.value_and_jacobian(&mut ws, q, &mut phi, &mut jac)
        .expect("valid");
    (phi, jac)
}

fn weights_error(result: osmc_core::Result<(Mlp, ModelMetadata)>) -> (String, String) {
    match result {
        Err(OsmcError::Weights { tensor, reason }) => (tensor, reason),
        Err(e) => panic!("expected a Weights error, got {e:?}"),
        Ok(_) => panic!("expected a Weights error, the file loaded"),
    }
}

#[test]
fn f64_round_trip_through_a_file_is_exact() {
    let mlp = network();
    let meta = metadata("x");
    let dir = std::env::temp_dir().join(format!("osmc-coords-weights-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("model.safetensors");
    save_weights(&path, &mlp, &meta).expect("save");
    let (back, back_meta) = load_weights(&path).expect("load");
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(back.sizes(), mlp.sizes());
    for l in 0..mlp.num_layers() {
        assert_eq!(back.weight(l), mlp.weight(l), "layer {l}");
        assert_eq!(back.bias(l), mlp.bias(l), "layer {l}");
    }
    assert_eq!(back.normalisation(), mlp.normalisation());
    let mut want = meta.clone();
    want.normalisation = mlp.normalisation();
    assert_eq!(back_meta, want);
    assert_eq!(back_meta.chain().expect("chain"), chain3());
    assert_eq!(
        back_meta.task_space().expect("task"),
        Task::parse("x").expect("task")
    );
    let q = [0.3, -0.4, 1.2];
    assert_eq!(evaluate(&back, &q), evaluate(&mlp, &q));
}

#[test]
fn f32_file_written_by_the_safetensors_crate_loads() {
    let mlp = network();
    let meta = metadata("y");
    let bytes = file_bytes(
        &tensors_of(&mlp, f32_tensor),
        Some(json_of(&mlp, &meta).to_string()),
    );
    let (back, back_meta) = load_weights_from_bytes(&bytes).expect("load f32");
    assert_eq!(back_meta.task, "y");
    assert_eq!(back_meta.metric, Metric::InverseMass);
    let q = [-0.7, 0.4, 0.9];
    let ((p0, j0), (p1, j1)) = (evaluate(&mlp, &q), evaluate(&back, &q));
    for i in 0..p0.len() {
        assert!((p0[i] - p1[i]).abs() < F32_TOL, "φ[{i}]");
    }
    assert!((j0 - j1).amax() < F32_TOL);
    // The stored numbers are exactly the f32 roundings, widened.
    let w0 = mlp.weight(0).expect("layer");
    let w1 = back.weight(0).expect("layer");
    assert_eq!(w1[(1, 2)], f64::from(w0[(1, 2)] as f32));
}

#[test]
fn metadata_describes_the_robot() {
    let chain = PlanarChain::new(
        vec![
            osmc_core::Link {
                length: 0.4,
                mass: 1.5,
                com: [0.2, 0.01],
                inertia: 0.03,
            },
            osmc_core::Link::rod(0.3, 0.8),
            osmc_core::Link::rod(0.2, 0.5),
            osmc_core::Link::rod(0.1, 0.2),
        ],
        0.0,
    )
    .expect("chain");
    let meta = ModelMetadata::new(
        &chain,
        &Task::parse("xy").expect("task"),
        Metric::Identity,
        Value::Null,
    );
    let mlp = Mlp::random(&[4, 6, 2], 3).expect("valid");
    let (_, back) =
        load_weights_from_bytes(&weights_to_bytes(&mlp, &meta).expect("save")).expect("load");
    assert_eq!(back.chain().expect("chain"), chain);
    assert_eq!(back.robot.gravity(), 0.0);
    assert_eq!(back.metric, Metric::Identity);
}

/// A valid file's parts, to be broken one at a time.
fn valid_parts() -> (Mlp, Vec<RawTensor>, Value) {
    let mlp = network();
    let tensors = tensors_of(&mlp, f64_tensor);
    let json = json_of(&mlp, &metadata("x"));
    (mlp, tensors, json)
}

fn load(tensors: &[RawTensor], json: &Value) -> osmc_core::Result<(Mlp, ModelMetadata)> {
    load_weights_from_bytes(&file_bytes(tensors, Some(json.to_string())))
}

#[test]
fn the_valid_parts_load() {
    let (_, t, j) = valid_parts();
    load(&t, &j).expect("the unbroken file must load, or the error tests prove nothing");
}

#[test]
fn broken_shape_chain_is_named() {
    let (_, mut t, j) = valid_parts();
    // layers.1.weight is (7, 12); make it (7, 11).
    t[2] = f64_tensor("layers.1.weight", &[7, 11], &[0.1; 77]);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "layers.1.weight");
    assert!(
        reason.contains("(7, 11)") && reason.contains("12"),
        "{reason}"
    );
}

#[test]
fn bias_of_wrong_length_is_named() {
    let (_, mut t, j) = valid_parts();
    t[3] = f64_tensor("layers.1.bias", &[6], &[0.0; 6]);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "layers.1.bias");
    assert!(
        reason.contains("(6,)") && reason.contains("(7, 12)"),
        "{reason}"
    );
}

#[test]
fn wrong_input_size_is_named() {
    let (_, t, mut j) = valid_parts();
    // The same network claimed for a 4-joint robot.
    let four = PlanarChain::thesis(4).expect("chain");
    j["robot"] =
        serde_json::to_value(osmc_core::coords::RobotParams::from_chain(&four)).expect("json");
    j["normalisation"] = Value::Null;
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "layers.0.weight");
    assert!(
        reason.contains("(12, 3)") && reason.contains("n = 4"),
        "{reason}"
    );
}

#[test]
fn wrong_output_size_is_named() {
    let (_, t, mut j) = valid_parts();
    // Task "xy" leaves r = 1, the network has 2 outputs.
    j["task"] = json!("xy");
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "layers.2.weight");
    assert!(
        reason.contains("(2, 7)") && reason.contains("r = n - m = 3 - 2 = 1"),
        "{reason}"
    );
}

#[test]
fn non_finite_weight_is_named() {
    let (_, mut t, j) = valid_parts();
    let mut values = vec![0.1; 7 * 12];
    values[13] = f64::NAN;
    t[2] = f64_tensor("layers.1.weight", &[7, 12], &values);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "layers.1.weight");
    assert!(
        reason.contains("row 1, column 1") && reason.contains("NaN"),
        "{reason}"
    );
    let (_, mut t, j) = valid_parts();
    t[5] = f32_tensor("layers.2.bias", &[2], &[0.0, f64::INFINITY]);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "layers.2.bias");
    assert!(reason.contains("inf"), "{reason}");
}

#[test]
fn unknown_version_is_named() {
    let (_, t, mut j) = valid_parts();
    j["format_version"] = json!(2);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "metadata.format_version");
    assert!(
        reason.contains('2') && reason.contains("version 1"),
        "{reason}"
    );
}

#[test]
fn missing_metadata_keys_are_named() {
    for key in [
        "format_version",
        "robot",
        "task",
        "metric",
        "activation",
        "normalisation",
        "training",
    ] {
        let (_, t, mut j) = valid_parts();
        j.as_object_mut().expect("object").remove(key);
        let (tensor, reason) = weights_error(load(&t, &j));
        assert_eq!(tensor, format!("metadata.{key}"));
        assert!(reason.contains("missing"), "{key}: {reason}");
    }
    for key in ["lengths", "masses", "com", "inertia", "gravity"] {
        let (_, t, mut j) = valid_parts();
        j["robot"].as_object_mut().expect("object").remove(key);
        let (tensor, _) = weights_error(load(&t, &j));
        assert_eq!(tensor, format!("metadata.robot.{key}"));
    }
    // No "osmc" entry at all, and no metadata at all.
    let (_, t, _) = valid_parts();
    let (tensor, reason) = weights_error(load_weights_from_bytes(&file_bytes(&t, None)));
    assert_eq!(tensor, "metadata");
    assert!(reason.contains("osmc"), "{reason}");
}

#[test]
fn unknown_activation_and_metric_are_named() {
    let (_, t, mut j) = valid_parts();
    j["activation"] = json!("relu");
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "metadata.activation");
    assert!(reason.contains("relu"), "{reason}");
    let (_, t, mut j) = valid_parts();
    j["metric"] = json!("euclidean");
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "metadata.metric");
    assert!(reason.contains("euclidean"), "{reason}");
}

#[test]
fn bad_robot_task_and_normalisation_are_named() {
    let (_, t, mut j) = valid_parts();
    j["robot"]["masses"] = json!([1.0, 1.0]);
    let (tensor, _) = weights_error(load(&t, &j));
    assert_eq!(tensor, "metadata.robot.masses");
    let (_, t, mut j) = valid_parts();
    j["robot"]["lengths"] = json!([0.3, -0.3, 0.3]);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "metadata.robot");
    assert!(reason.contains("lengths"), "{reason}");
    let (_, t, mut j) = valid_parts();
    j["task"] = json!("xyz");
    let (tensor, _) = weights_error(load(&t, &j));
    assert_eq!(tensor, "metadata.task");
    let (_, t, mut j) = valid_parts();
    j["task"] = json!("xyphi");
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "metadata.task");
    assert!(reason.contains("no redundancy"), "{reason}");
    let (_, t, mut j) = valid_parts();
    j["normalisation"]["scale"] = json!([1.0, 2.0]);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert!(tensor.contains("normalisation.scale"), "{tensor}");
    assert!(reason.contains('2') && reason.contains('3'), "{reason}");
}

#[test]
fn missing_layer_and_missing_bias_are_named() {
    let (_, t, j) = valid_parts();
    // Drop layers.1.* entirely: 0 and 2 remain.
    let gap: Vec<RawTensor> = t
        .iter()
        .filter(|x| !x.0.starts_with("layers.1."))
        .cloned()
        .collect();
    let (tensor, reason) = weights_error(load(&gap, &j));
    assert_eq!(tensor, "layers.1.weight");
    assert!(
        reason.contains("missing layer") && reason.contains("[0, 2]"),
        "{reason}"
    );
    let no_bias: Vec<RawTensor> = t
        .iter()
        .filter(|x| x.0 != "layers.2.bias")
        .cloned()
        .collect();
    let (tensor, reason) = weights_error(load(&no_bias, &j));
    assert_eq!(tensor, "layers.2.bias");
    assert!(reason.contains("missing"), "{reason}");
    let (tensor, _) = weights_error(load(&[], &j));
    assert_eq!(tensor, "layers.0.weight");
}

#[test]
fn unexpected_tensor_and_dtype_are_named() {
    let (_, mut t, j) = valid_parts();
    t.push(f64_tensor("optimizer.state", &[1], &[0.0]));
    let (tensor, _) = weights_error(load(&t, &j));
    assert_eq!(tensor, "optimizer.state");
    let (_, mut t, j) = valid_parts();
    t[1] = ("layers.0.bias".into(), Dtype::I32, vec![12], vec![0; 48]);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "layers.0.bias");
    assert!(
        reason.contains("I32") && reason.contains("F32 or F64"),
        "{reason}"
    );
    let (_, mut t, j) = valid_parts();
    t[0] = f64_tensor("layers.0.weight", &[12, 3, 1], &[0.1; 36]);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "layers.0.weight");
    assert!(reason.contains("(12, 3, 1)"), "{reason}");
}

#[test]
fn truncated_file_is_named() {
    let (_, t, j) = valid_parts();
    let bytes = file_bytes(&t, Some(j.to_string()));
    // Cut in the tensor data, and cut inside the JSON header.
    for cut in [bytes.len() - 5, 40] {
        let (tensor, reason) = weights_error(load_weights_from_bytes(&bytes[..cut]));
        assert_eq!(tensor, "file");
        assert!(reason.contains("truncated"), "cut at {cut}: {reason}");
    }
}

#[test]
fn not_a_safetensors_file_is_named() {
    for bytes in [
        b"PK\x03\x04 this is a zip file, not safetensors".to_vec(),
        b"{\"layers\": []}".to_vec(),
        vec![1, 2, 3],
        Vec::new(),
    ] {
        let (tensor, reason) = weights_error(load_weights_from_bytes(&bytes));
        assert_eq!(tensor, "file");
        assert!(
            reason.contains("not a safetensors file"),
            "{bytes:?}: {reason}"
        );
    }
}

#[test]
fn missing_file_is_an_io_error() {
    let e = load_weights("/nonexistent/osmc/model.safetensors").expect_err("no file");
    assert!(
        matches!(&e, OsmcError::Io { path, .. } if path.contains("model.safetensors")),
        "{e}"
    );
}

#[test]
fn metadata_json_must_be_json() {
    let (_, t, _) = valid_parts();
    let bytes = file_bytes(&t, Some("{not json".to_string()));
    let (tensor, reason) = weights_error(load_weights_from_bytes(&bytes));
    assert_eq!(tensor, "metadata");
    assert!(reason.contains("JSON"), "{reason}");
}

#[test]
fn the_documented_example_metadata_is_accepted() {
    // docs/weights.md shows an example document; it must be one the loader accepts.
    let doc = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../docs/weights.md"
    ))
    .expect("docs/weights.md");
    let start = doc.find("```json\n").expect("a json example") + "```json\n".len();
    let end = start + doc[start..].find("```").expect("closed block");
    let meta = ModelMetadata::from_json(&doc[start..end]).expect("the documented example loads");
    assert_eq!(meta.chain().expect("chain").dof(), 3);
    assert_eq!(meta.task, "xy");
    assert_eq!(meta.metric, Metric::InverseMass);
    assert!(meta.normalisation.is_some());
}

/// The domain a model was trained on (joint box, σ_min threshold, task region).
fn domain3() -> Domain {
    Domain {
        q_min: vec![0.0, -1.5, -1.5],
        q_max: vec![2.5, 2.0, 2.0],
        min_sigma: 0.1,
        task_min: Some(vec![-0.25]),
        task_max: Some(vec![0.75]),
    }
}

#[test]
fn domain_is_stored_and_read_back() {
    let mlp = network();
    let mut meta = metadata("x");
    meta.domain = Some(domain3());
    let bytes = weights_to_bytes(&mlp, &meta).expect("serialise");
    let (_, back) = load_weights_from_bytes(&bytes).expect("load");
    assert_eq!(back.domain, Some(domain3()));
    // A file without a domain (written before it existed) still loads, with none.
    let (_, t, j) = valid_parts();
    assert!(j.get("domain").is_none());
    assert_eq!(load(&t, &j).expect("load").1.domain, None);
    // A domain without a task region.
    let (_, t, mut j) = valid_parts();
    j["domain"] = json!({"q_min": [-3, -3, -3], "q_max": [3, 3, 3], "min_sigma": 0.0});
    let d = load(&t, &j).expect("load").1.domain.expect("domain");
    assert_eq!((d.task_min, d.min_sigma), (None, 0.0));
}

#[test]
fn malformed_domain_is_named() {
    let cases = [
        (
            json!({"q_min": [0, 0], "q_max": [1, 1], "min_sigma": 0.1}),
            "metadata.domain.q_min",
            "3 entries",
        ),
        (
            json!({"q_min": [0, 0, 2], "q_max": [1, 1, 1], "min_sigma": 0.1}),
            "metadata.domain.q_min",
            "entry 3",
        ),
        (
            json!({"q_min": [0, 0, 0], "q_max": [1, 1, 1], "min_sigma": -1.0}),
            "metadata.domain.min_sigma",
            "-1",
        ),
        (
            json!({"q_min": [0, 0, 0], "q_max": [1, 1, 1], "min_sigma": 0.1, "task_min": [0.0, 0.0], "task_max": [1.0, 1.0]}),
            "metadata.domain.task_min",
            "1 entries",
        ),
        (
            json!({"q_min": "wide", "q_max": [1, 1, 1], "min_sigma": 0.1}),
            "metadata.domain",
            "invalid type",
        ),
    ];
    for (domain, want_tensor, want_reason) in cases {
        let (_, t, mut j) = valid_parts();
        j["domain"] = domain.clone();
        let (tensor, reason) = weights_error(load(&t, &j));
        assert_eq!(tensor, want_tensor, "{domain}: {reason}");
        assert!(reason.contains(want_reason), "{domain}: {reason}");
    }
}

fn panda() -> osmc_core::spatial::SpatialChain {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/urdf/panda.urdf");
    osmc_core::spatial::urdf::load_spatial_urdf(&path, Some("panda_hand_tcp")).expect("panda")
}

fn spatial_parts(task: &str) -> (Mlp, Vec<RawTensor>, Value) {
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
    let meta = ModelMetadata::new_spatial(robot, &t, Metric::InverseMass, json!({}));
    let tensors = tensors_of(&mlp, f64_tensor);
    let json = json_of(&mlp, &meta);
    (mlp, tensors, json)
}

#[test]
fn spatial_robot_record_round_trips() {
    for task in ["pose", "xyz"] {
        let (mlp, tensors, json) = spatial_parts(task);
        assert_eq!(json["robot"]["kind"], "spatial");
        assert_eq!(json["robot"]["tip"], "panda_hand_tcp");
        assert_eq!(
            json["robot"]["joint_names"].as_array().map(Vec::len),
            Some(7)
        );
        let (back, meta) = load(&tensors, &json).expect("loads");
        assert_eq!(meta.dof(), 7);
        assert_eq!(meta.robot.kind(), "spatial");
        assert_eq!(meta.robot.gravity(), 9.81);
        let s = meta.robot.spatial().expect("spatial");
        assert_eq!(s.joint_names, panda().joint_names());
        assert_eq!(meta.task_space().expect("task").to_string(), task);
        assert_eq!(back.output_dim(), mlp.output_dim());
        // Written again, it is the same document.
        let bytes = weights_to_bytes(&back, &meta).expect("bytes");
        let (_, again) = load_weights_from_bytes(&bytes).expect("loads");
        assert_eq!(again, meta);
        // A spatial model has no planar chain; the error says what it is.
        let e = meta.chain().expect_err("no planar chain").to_string();
        assert!(e.contains("spatial") && e.contains("panda_hand_tcp"), "{e}");
    }
}

#[test]
fn spatial_record_errors_are_named() {
    let (_, tensors, json) = spatial_parts("pose");
    let mut j = json.clone();
    j["robot"]["kind"] = json!("humanoid");
    let (tensor, reason) = weights_error(load(&tensors, &j));
    assert_eq!(tensor, "metadata.robot.kind");
    assert!(reason.contains("humanoid"), "{reason}");
    for key in ["urdf", "tip", "gravity", "joint_names"] {
        let mut j = json.clone();
        j["robot"].as_object_mut().expect("object").remove(key);
        let (tensor, reason) = weights_error(load(&tensors, &j));
        assert_eq!(tensor, format!("metadata.robot.{key}"), "{reason}");
    }
    let mut j = json.clone();
    j["robot"]["reference"]["mass_diagonal"] = json!([1.0, 2.0]);
    let (tensor, reason) = weights_error(load(&tensors, &j));
    assert_eq!(tensor, "metadata.robot.reference.mass_diagonal");
    assert!(
        reason.contains("2 entries") && reason.contains('7'),
        "{reason}"
    );
    let mut j = json.clone();
    j["robot"]["gravity"] = json!(-1.0);
    let (tensor, reason) = weights_error(load(&tensors, &j));
    assert_eq!(tensor, "metadata.robot.gravity");
    assert!(reason.contains("-1"), "{reason}");
    // Six joints named but a 7-input network: the first layer's shape is named.
    let (_, xyz_tensors, mut j) = spatial_parts("xyz");
    j["robot"]["joint_names"]
        .as_array_mut()
        .expect("array")
        .pop();
    j["robot"]
        .as_object_mut()
        .expect("object")
        .remove("reference");
    let (tensor, reason) = weights_error(load(&xyz_tensors, &j));
    assert_eq!(tensor, "layers.0.weight", "{reason}");
    assert!(reason.contains("n = 6"), "{reason}");
    // Unknown keys in a spatial record are refused.
    let mut j = json;
    j["robot"]["lengths"] = json!([1.0]);
    let (tensor, _) = weights_error(load(&tensors, &j));
    assert_eq!(tensor, "metadata.robot");
}

#[test]
fn shipped_planar_models_load_unchanged() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models");
    for name in [
        "m1_2dof_x_identity",
        "m2_3dof_xy_identity",
        "m3_3dof_x_identity",
        "m4_4dof_xy_identity",
        "m5_3dof_x_inverse_mass",
    ] {
        let (_, meta) =
            load_weights(root.join(name).join("model.safetensors")).expect("shipped model loads");
        assert_eq!(meta.robot.kind(), "planar", "{name}");
        assert!(meta.robot.planar().is_some() && meta.robot.spatial().is_none());
        assert_eq!(meta.chain().expect("planar chain").dof(), meta.dof());
        // Written back, a planar record has no kind key (files stay as they were).
        let v = serde_json::to_value(&meta).expect("json");
        assert!(v["robot"].get("kind").is_none(), "{name}");
    }
}
