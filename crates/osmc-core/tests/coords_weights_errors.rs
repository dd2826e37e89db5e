//! Weight files (docs/weights.md): one named error per malformed case (tensor shapes,
//! dtypes and names, metadata keys, robot records, domains, truncated or foreign files).

use crate::weights_support::*;
use osmc_core::coords::{Precision, load_weights, load_weights_from_bytes};
use osmc_core::{OsmcError, PlanarChain};
use safetensors::Dtype;
use serde_json::{Value, json};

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
    // The file holds a record; the physics of the robot it describes is checked where the
    // robot is built from it (the record's chain, or `RobotModel::check_record`).
    let (_, t, mut j) = valid_parts();
    j["robot"]["lengths"] = json!([0.3, -0.3, 0.3]);
    let (_, meta) = load(&t, &j).expect("the record itself is consistent");
    let (tensor, reason) = match meta.chain() {
        Err(OsmcError::Weights { tensor, reason }) => (tensor, reason),
        other => panic!("expected a Weights error building the chain, got {other:?}"),
    };
    assert_eq!(tensor, "metadata.robot");
    assert!(reason.contains("lengths"), "{reason}");
    let chain = osmc_core::PlanarChain::thesis(3).expect("chain");
    let err = osmc_core::RobotModel::check_record(&chain, &meta.robot)
        .expect_err("a record with a negative length is no robot");
    assert!(err.to_string().contains("lengths"), "{err}");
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

/// An f64 weight beyond the f32 range loads for f64 evaluation, but f32 or mixed precision
/// (where it would become ±inf, φ and N NaN) is refused naming the tensor and element.
#[test]
fn weights_beyond_the_f32_range_are_refused_for_f32_and_mixed() {
    let (_, mut t, j) = valid_parts();
    let mut values = vec![0.1; 7 * 12];
    values[13] = 1e300;
    t[2] = f64_tensor("layers.1.weight", &[7, 12], &values);
    let (mlp, _) = load(&t, &j).expect("an f64 evaluation is fine");
    for f32_like in [true, false] {
        let c = osmc_core::coords::Coordinates::from(mlp.clone());
        let precision = if f32_like {
            Precision::F32
        } else {
            Precision::Mixed
        };
        let e = c.with_precision(precision).expect_err("f32 range");
        let OsmcError::Weights { tensor, reason } = e else {
            panic!("{e}")
        };
        assert_eq!(tensor, "layers.1.weight");
        assert!(
            reason.contains("row 1, column 1") && reason.contains("f32 range"),
            "{reason}"
        );
    }
}

/// A normalisation scale of 0 would make the network ignore a joint: refused.
#[test]
fn a_zero_normalisation_scale_is_refused() {
    let (_, t, mut j) = valid_parts();
    j["normalisation"]["scale"] = json!([1.0, 0.0, 1.0]);
    let (tensor, reason) = weights_error(load(&t, &j));
    assert_eq!(tensor, "normalisation.scale");
    assert!(reason.contains("index 1 is 0"), "{reason}");
}
