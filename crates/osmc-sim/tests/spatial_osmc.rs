//! OSMC on the Panda: the shipped pose model (models/panda_pose_inverse_mass) under the
//! augmented impedance holds the end-effector pose while its ξ jump swings the elbow (end to
//! end, a short run of g_panda_osmc_elbow); a model for another robot (tip, gravity, an edited
//! URDF) is refused naming the culprit with its numbers; the model's domain is watched on the
//! spatial chain.

use crate::common::scenarios;
use osmc_sim::{RunOptions, Scenario, run_scenario};

const OSMC: &str = "g_panda_osmc_elbow.toml";
/// Peak end-effector position deviation (m) per radian of joint reconfiguration accepted in
/// the first ξ jump of the OSMC impedance run (full run measured 6.5e-3 m/rad: the fit error
/// of the learned ξ, median 0.9° in the M⁻¹ metric, leaks into the task; the projector's run
/// reaches 2.5e-5 m/rad — the target of "within 2×" of the projector is not met by the impedance).
const MAX_DEVIATION_PER_RAD: f64 = 0.02;
/// The same for augmented feed-forward with the prefilter (measured 2.7e-12 m/rad: the
/// feed-forward along the smooth ξ trajectory cancels the coupling the fit leaves).
const MAX_FEEDFORWARD_DEVIATION_PER_RAD: f64 = 1e-6;
/// The fraction of the first ξ jump (0.5) covered by t = 1.2 s.
const XI_PROGRESS: f64 = 0.6;

fn text() -> String {
    std::fs::read_to_string(scenarios().join(OSMC)).expect("scenario file")
}

fn parse(text: &str) -> Scenario {
    Scenario::from_str_in(text, "test.toml", &scenarios()).expect("valid scenario")
}

#[test]
fn osmc_panda_scenario_holds_the_pose_while_the_elbow_moves() {
    first_xi_jump(OSMC, MAX_DEVIATION_PER_RAD);
}

#[test]
fn osmc_panda_feedforward_holds_the_pose_to_rounding() {
    first_xi_jump(
        "g_panda_feedforward_elbow.toml",
        MAX_FEEDFORWARD_DEVIATION_PER_RAD,
    );
}

/// Runs a Panda scenario to t = 1.2 s (the first ξ jump at 0.5 s) and checks ξ's progress, the
/// elbow's swing, the hand's peak position deviation per radian and the domain report.
fn first_xi_jump(file: &str, max_per_rad: f64) {
    let sc = Scenario::from_file(&scenarios().join(file)).expect("scenario");
    let res = run_scenario(
        &sc,
        &RunOptions {
            duration: Some(1.2),
            ..Default::default()
        },
    )
    .expect("runs");
    assert!(res.failure.is_none(), "{:?}", res.failure);
    assert_eq!(res.dims, (7, 6, 1));
    let (rows, _, t) = res.array("t").expect("t");
    let (_, n, q) = res.array("q").expect("q");
    let (_, m, x) = res.array("x").expect("x");
    let (_, _, xi) = res.array("xi").expect("xi");
    let (_, _, xi_set) = res.array("xi_set").expect("xi_set");
    let ks: Vec<usize> = (0..rows).filter(|&k| t[k] >= 0.5).collect();
    let k0 = ks[0] - 1;
    let (mut dev, mut reconf): (f64, f64) = (0.0, 0.0);
    for &k in &ks {
        let d = (0..3)
            .map(|i| (x[k * m + i] - x[k0 * m + i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let dq = (0..n)
            .map(|j| (q[k * n + j] - q[k0 * n + j]).powi(2))
            .sum::<f64>()
            .sqrt();
        dev = dev.max(d);
        reconf = reconf.max(dq);
    }
    let last = rows - 1;
    let jump = xi_set[last] - xi[k0];
    assert!(
        (xi[last] - xi[k0]) > XI_PROGRESS * jump,
        "ξ moved {} of the jump {jump}",
        xi[last] - xi[k0]
    );
    assert!(reconf > 0.2, "the elbow swings: |Δq| = {reconf} rad");
    assert!(
        dev / reconf < max_per_rad,
        "peak hand deviation {dev} m over {reconf} rad = {} m/rad",
        dev / reconf
    );
    // The model's domain is watched on the spatial chain; this run stays inside it.
    let domain = res
        .metrics
        .domain
        .as_ref()
        .expect("the model records a domain");
    assert!(domain.stayed_inside, "{domain:?}");
}

#[test]
fn a_model_for_another_robot_is_refused_naming_the_culprit() {
    let err = |text: String| -> String {
        match run_scenario(&parse(&text), &RunOptions::default()) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("a mismatched model ran"),
        }
    };
    let base = text();
    let e = err(base.replace(r#"tip = "panda_hand_tcp""#, r#"tip = "panda_link8""#));
    assert!(
        e.contains("coordinates.model")
            && e.contains("panda_hand_tcp")
            && e.contains("panda_link8"),
        "{e}"
    );
    let e = err(base.replace(r#"task = "pose""#, "task = \"pose\"\ngravity = 3.7"));
    assert!(
        e.contains("coordinates.model") && e.contains("9.81") && e.contains("3.7"),
        "{e}"
    );
    // The same joint names and tip but other inertias: the reference diag M differs.
    let urdf =
        std::fs::read_to_string(scenarios().join("../models/urdf/panda.urdf")).expect("urdf");
    // Link 1 (the first moving body): 4.97 kg → 14.97 kg.
    let edited = urdf.replacen(
        r#"<mass value="4.970684"/>"#,
        r#"<mass value="14.970684"/>"#,
        1,
    );
    assert_ne!(edited, urdf);
    let dir = std::env::temp_dir().join(format!("osmc_panda_edit_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("panda_heavy.urdf");
    std::fs::write(&path, edited).expect("write");
    let model = scenarios().join("../models/panda_pose_inverse_mass/model.safetensors");
    let e = err(base
        .replace(
            r#"urdf = "../models/urdf/panda.urdf""#,
            &format!("urdf = {:?}", path.display().to_string()),
        )
        .replace(
            r#"model = "../models/panda_pose_inverse_mass/model.safetensors""#,
            &format!("model = {:?}", model.display().to_string()),
        ));
    assert!(e.contains("coordinates.model") && e.contains("M["), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn leaving_the_domain_is_flagged_on_the_spatial_chain() {
    // q5 = 1.4 rad lies outside the model's joint box ([-1, 1]) but inside the URDF's limits.
    let text = text().replace(
        "q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6]",
        "q0 = [0.0, -0.3, 0.0, -2.2, 1.4, 0.8, -1.6]",
    );
    let res = run_scenario(
        &parse(&text),
        &RunOptions {
            duration: Some(0.02),
            ..Default::default()
        },
    )
    .expect("runs");
    let domain = res.metrics.domain.as_ref().expect("domain report");
    assert!(!domain.stayed_inside);
    let reason = domain.first_reason.as_deref().unwrap_or_default();
    assert!(reason.contains("q5") && reason.contains("1.4"), "{reason}");
}
