//! Weight files (docs/weights.md): round trips in f64 and f32, the metadata and domain
//! read back, spatial records and the shipped models. The named errors of malformed files
//! are in coords_weights_errors.rs.

use crate::weights_support::*;
use osmc_core::coords::{
    Metric, Mlp, ModelMetadata, load_weights, load_weights_from_bytes, save_weights,
    weights_to_bytes,
};
use osmc_core::{PlanarChain, Task};
use serde_json::{Value, json};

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

#[test]
fn the_valid_parts_load() {
    let (_, t, j) = valid_parts();
    load(&t, &j).expect("the unbroken file must load, or the error tests prove nothing");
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
