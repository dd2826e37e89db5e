//! Inverse dynamics τ = M(q)q̈ + C(q, q̇)q̇ + g(q) by the Recursive Newton–Euler Algorithm
//! (Featherstone ch. 5; Siciliano et al., *Robotics*, §7.5), planar form.
//!
//! Forward pass, base to tip: ωᵢ = Σ q̇, αᵢ = Σ q̈; the base accelerates upwards with g
//! (the usual trick that replaces gravity); joint-origin and centre-of-mass accelerations
//! a = a_{i−1} + αᵢ ẑ × r − ωᵢ² r. Backward pass, tip to base: the force on link i is
//! fᵢ = mᵢ a_{cᵢ} + f_{i+1}, its moment about joint i
//! nᵢ = Iᵢ αᵢ + rᵢ × mᵢ a_{cᵢ} + dᵢ × f_{i+1} + n_{i+1}, and τᵢ = sᵢ nᵢ (axis sign sᵢ = ±1).
//! An independent second route to M (column by column), C q̇ and g.

use crate::error::{Result, check_result, check_vec};
use crate::planar::chain::{PlanarChain, Workspace};
use crate::planar::kinematics::update_positions;
use nalgebra::DVector;

/// τ = M q̈ + C q̇ + g, stored in `ws.tau`.
pub fn rnea<'w>(
    chain: &PlanarChain,
    ws: &'w mut Workspace,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
) -> Result<&'w DVector<f64>> {
    ws.check(chain)?;
    check_vec("q", q, chain.dof())?;
    check_vec("qd", qd, chain.dof())?;
    check_vec("qdd", qdd, chain.dof())?;
    update_positions(chain, ws, q);
    fill_rnea(chain, ws, qd, qdd, chain.gravity());
    check_result(
        "the inverse dynamics tau(q, qd, qdd)",
        ws.tau.as_slice(),
        &[("qd", qd), ("qdd", qdd)],
    )?;
    Ok(&ws.tau)
}

#[inline]
fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// RNEA with gravity `g` after [`update_positions`]; result in `ws.tau`.
pub(crate) fn fill_rnea(chain: &PlanarChain, ws: &mut Workspace, qd: &[f64], qdd: &[f64], g: f64) {
    let n = ws.n;
    let signs = &chain.placement().signs;
    let (mut omega, mut alpha) = (0.0, 0.0);
    let mut a = [0.0, g];
    ws.acc[0] = a;
    for i in 0..n {
        omega += signs[i] * qd[i];
        alpha += signs[i] * qdd[i];
        ws.omega[i] = omega;
        ws.alpha[i] = alpha;
        let base = ws.p[i];
        let w2 = omega * omega;
        let r = [ws.c[i][0] - base[0], ws.c[i][1] - base[1]];
        let ac = [
            a[0] - alpha * r[1] - w2 * r[0],
            a[1] + alpha * r[0] - w2 * r[1],
        ];
        let m = chain.links()[i].mass;
        // Newton: the net force on body i, kept in `force[i]` until the backward pass.
        ws.force[i] = [m * ac[0], m * ac[1]];
        let d = [ws.p[i + 1][0] - base[0], ws.p[i + 1][1] - base[1]];
        a = [
            a[0] - alpha * d[1] - w2 * d[0],
            a[1] + alpha * d[0] - w2 * d[1],
        ];
        ws.acc[i + 1] = a;
    }
    let (mut f_next, mut n_next) = ([0.0, 0.0], 0.0);
    for i in (0..n).rev() {
        let base = ws.p[i];
        let r = [ws.c[i][0] - base[0], ws.c[i][1] - base[1]];
        let d = [ws.p[i + 1][0] - base[0], ws.p[i + 1][1] - base[1]];
        let fb = ws.force[i];
        let moment =
            chain.links()[i].inertia * ws.alpha[i] + cross(r, fb) + cross(d, f_next) + n_next;
        f_next = [fb[0] + f_next[0], fb[1] + f_next[1]];
        n_next = moment;
        ws.tau[i] = signs[i] * moment;
    }
}
