//! The second-order prefilter (thesis eq. 6.13) against its analytic step response.

use osmc_core::OsmcError;
use osmc_core::control::{Prefilter, PrefilterState, THESIS_OMEGA0, THESIS_ZETA};

/// RK4 with ω₀·dt ≈ 6e-3 has a global error ~1e-10; allow two orders of margin.
const STEP_RESPONSE_TOL: f64 = 1e-8;
const DT: f64 = 1e-3;

/// x(t), ẋ(t) of G(s) = ω²/(s² + 2ζωs + ω²) from rest at x0 after a step to u (ζ < 1).
fn analytic(x0: f64, u: f64, w: f64, z: f64, t: f64) -> (f64, f64) {
    let s = (1.0 - z * z).sqrt();
    let wd = w * s;
    let decay = (-z * w * t).exp();
    let x = u - (u - x0) * decay * ((wd * t).cos() + z / s * (wd * t).sin());
    let v = (u - x0) * w / s * decay * (wd * t).sin();
    (x, v)
}

#[test]
fn step_response_matches_the_closed_form() {
    for (w, z) in [(THESIS_OMEGA0, THESIS_ZETA), (3.0, 0.2), (10.0, 0.95)] {
        let f = Prefilter::new(3, w, z).expect("valid");
        let x0 = [0.0, 1.0, -0.5];
        let u = [1.0, -0.3, 0.25];
        let mut s = PrefilterState::new(f, &x0).expect("valid");
        let (mut xd, mut vd, mut ad) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        let mut err: f64 = 0.0;
        for step in 1..=3000 {
            s.step_rk4(&u, DT).expect("valid");
            let t = step as f64 * DT;
            f.desired(s.state(), &u, &mut xd, &mut vd, &mut ad)
                .expect("valid");
            for i in 0..3 {
                let (x, v) = analytic(x0[i], u[i], w, z, t);
                err = err.max((xd[i] - x).abs()).max((vd[i] - v).abs() / w);
                // ẍ_d is the filter's own law.
                let a = w * w * (u[i] - xd[i]) - 2.0 * z * w * vd[i];
                assert_eq!(ad[i], a);
            }
        }
        assert!(err < STEP_RESPONSE_TOL, "ω₀ = {w}, ζ = {z}: {err:e}");
        // The thesis's filter has settled to 1e-3 of the step after 3 s (e^{-ζω₀t} ≈ 2e-6).
        if w == THESIS_OMEGA0 {
            assert!(
                s.position()
                    .iter()
                    .zip(&u)
                    .all(|(a, b)| (a - b).abs() < 1e-3)
            );
        }
    }
}

#[test]
fn derivative_is_exposed_for_a_joint_integration() {
    let f = Prefilter::thesis(2).expect("valid");
    let mut out = [0.0; 4];
    f.derivative(&[0.1, 0.2, 0.3, 0.4], &[1.0, 0.0], &mut out)
        .expect("valid");
    let (w, z) = (THESIS_OMEGA0, THESIS_ZETA);
    assert_eq!(out[0], 0.3);
    assert_eq!(out[1], 0.4);
    assert!((out[2] - (w * w * 0.9 - 2.0 * z * w * 0.3)).abs() < 1e-12);
    assert!((out[3] - (w * w * -0.2 - 2.0 * z * w * 0.4)).abs() < 1e-12);
    assert!(matches!(
        f.derivative(&[0.0; 3], &[1.0, 0.0], &mut out),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        f.derivative(&[0.0; 4], &[f64::NAN, 0.0], &mut out),
        Err(OsmcError::NonFinite { .. })
    ));
}

#[test]
fn bad_parameters_are_refused() {
    assert!(
        matches!(Prefilter::new(1, 0.0, 0.7), Err(OsmcError::InvalidParameter { ref what, .. }) if what.contains("omega0"))
    );
    assert!(
        matches!(Prefilter::new(1, 1.0, -0.1), Err(OsmcError::InvalidParameter { ref what, .. }) if what.contains("zeta"))
    );
    assert!(matches!(
        Prefilter::new(1, f64::NAN, 0.7),
        Err(OsmcError::NonFinite { .. })
    ));
    assert!(Prefilter::new(0, 1.0, 0.7).is_err());
    let f = Prefilter::thesis(2).expect("valid");
    assert!(PrefilterState::new(f, &[0.0]).is_err());
}
