//! Prints f, J, J̇q̇, M, C and g of a URDF robot — a planar chain or a spatial arm such as
//! the Panda — at a configuration.
//!
//! `cargo run -p osmc-core --example inspect_robot -- models/urdf/planar3.urdf [q1 q2 ...]`
//! `cargo run -p osmc-core --example inspect_robot -- models/urdf/panda.urdf --tip panda_hand_tcp`

use osmc_core::OsmcError;
use osmc_core::control::registry::RegistryRobot;
use osmc_core::robots::{AnyRobot, RobotVisitor};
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

/// Prints the quantities of the robot it visits at `q`, with q̇ = 0.5 rad/s per joint.
struct Print {
    path: PathBuf,
    q: Option<Vec<f64>>,
}

impl RobotVisitor for Print {
    type Output = Result<(), OsmcError>;
    fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
        let n = robot.dof();
        // The default configuration lies inside every shipped arm's joint limits.
        let q = self.q.unwrap_or_else(|| {
            robot
                .sampling_box()
                .iter()
                .enumerate()
                .map(|(i, [lo, hi])| (if i == 0 { 0.4_f64 } else { 0.5 }).clamp(*lo, *hi))
                .collect()
        });
        if q.len() != n {
            return Err(OsmcError::InvalidParameter {
                what: "q".into(),
                index: q.len(),
                value: f64::NAN,
                reason: format!("{} values given, the robot has {n} joints", q.len()),
            });
        }
        let qd = vec![0.5; n];
        let mut ws = robot.workspace();
        let mut pose = vec![0.0; robot.pose_dim()];
        robot.tip_pose(&mut ws, &q, &mut pose)?;
        let axes = robot.pose_axis_names();
        println!(
            "robot   {} ({} chain, {n} joints)",
            self.path.display(),
            robot.kind()
        );
        println!("q       {q:?} rad");
        println!("q̇       {qd:?} rad/s");
        println!("f(q)    {pose:?} (rows {axes})");
        print!("J(q) (rows {axes}){}", robot.pose_jacobian(&mut ws, &q)?);
        let mut jdqd = vec![0.0; robot.pose_dim()];
        robot.pose_jacobian_dot_times(&mut ws, &q, &qd, &mut jdqd)?;
        println!("J̇(q, q̇) q̇  {jdqd:?}");
        print!("M(q) (CRBA){}", robot.mass_matrix(&mut ws, &q)?);
        print!(
            "C(q, q̇) (Christoffel){}",
            robot.coriolis_matrix(&mut ws, &q, &qd)?
        );
        print!("g(q){}", robot.gravity_torques(&mut ws, &q)?.transpose());
        Ok(())
    }
}

fn run() -> Result<(), OsmcError> {
    let mut args = std::env::args().skip(1).peekable();
    let path = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "models/urdf/planar3.urdf".into()),
    );
    let mut tip = None;
    if args.peek().map(String::as_str) == Some("--tip") {
        args.next();
        tip = Some(args.next().ok_or_else(|| OsmcError::Urdf {
            element: "--tip".into(),
            reason: "needs a link name".into(),
        })?);
    }
    let rest: Vec<String> = args.collect();
    let q = if rest.is_empty() {
        None
    } else {
        Some(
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
                .collect::<Result<_, _>>()?,
        )
    };
    let robot = AnyRobot::from_urdf(&path, tip.as_deref())?;
    robot.visit(Print { path, q })
}
