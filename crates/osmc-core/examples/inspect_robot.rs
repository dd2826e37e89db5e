//! Prints f, J, J̇, M, C and g of a URDF robot at a configuration.
//!
//! `cargo run -p osmc-core --example inspect_robot -- models/urdf/planar3.urdf [q1 q2 ...]`

use osmc_core::planar::urdf::load_urdf;
use osmc_core::{OsmcError, Workspace, planar::dynamics as dyn_, planar::kinematics as kin};
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), OsmcError> {
    let mut args = std::env::args().skip(1);
    let path = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "models/urdf/planar3.urdf".into()),
    );
    let chain = load_urdf(&path, None)?;
    let n = chain.dof();
    let rest: Vec<String> = args.collect();
    let q: Vec<f64> = if rest.is_empty() {
        (0..n).map(|i| if i == 0 { 0.4 } else { 0.5 }).collect()
    } else {
        rest.iter()
            .enumerate()
            .map(|(i, s)| {
                s.parse().map_err(|_| OsmcError::InvalidParameter {
                    what: "q".into(),
                    index: i,
                    value: f64::NAN,
                    reason: format!("{s:?} is not a number"),
                })
            })
            .collect::<Result<_, _>>()?
    };
    let qd = vec![0.5; n];
    let mut ws = Workspace::new(&chain);
    println!(
        "robot   {} ({} joints, reach {:.3} m, gravity {} m/s²)",
        path.display(),
        n,
        chain.reach(),
        chain.gravity()
    );
    println!("q       {q:?} rad");
    println!("q̇       {qd:?} rad/s");
    let f = kin::forward_kinematics(&chain, &mut ws, &q)?;
    println!(
        "f(q)    x = {:.6} m, y = {:.6} m, φ = {:.6} rad",
        f[0], f[1], f[2]
    );
    print!("J(q) (rows x, y, φ){}", kin::jacobian(&chain, &mut ws, &q)?);
    print!("J̇(q, q̇){}", kin::jacobian_dot(&chain, &mut ws, &q, &qd)?);
    print!("M(q) (CRBA){}", dyn_::crba(&chain, &mut ws, &q)?);
    print!(
        "C(q, q̇) (Christoffel){}",
        dyn_::coriolis_matrix(&chain, &mut ws, &q, &qd)?
    );
    print!(
        "g(q){}",
        dyn_::gravity_torques(&chain, &mut ws, &q)?.transpose()
    );
    Ok(())
}
