//! `osmc-franka`: run an osmc scenario's controller inside the Franka torque loop, against a
//! robot or franka-sim (docs/franka.md).
//!
//! Exit codes: 0 ok, 2 bad input (a scenario field, an option, the robot's URDF), 1 the robot
//! refused or the run stopped (the log keeps what was recorded).

use clap::{Parser, Subcommand};
use osmc_franka::dry_run::{self, StateSource};
use osmc_franka::move_to_start;
use osmc_franka::robot_connection::{connect, read_state, robot_urdf};
use osmc_franka::robot_model::{FRANKA_DOF, RobotUrdf};
use osmc_franka::run_summary::RunSummary;
use osmc_franka::{FrankaController, FrankaLoopError, Result, torque_loop};
use osmc_sim::Scenario;
use osmc_sim::log::{Stamp, StatusMsg};
use std::collections::BTreeMap;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser, Debug)]
#[command(
    name = "osmc-franka",
    version,
    about = "Run osmc's controllers in the Franka torque loop (FCI, franka-rs): a robot or franka-sim"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run a scenario's controller on the robot: its schedule from the robot's initial
    /// configuration, for the scenario's duration.
    Run(RunArgs),
}

#[derive(clap::Args, Debug)]
struct RunArgs {
    /// The scenario (TOML, robot.kind = "spatial", a torque controller).
    scenario: PathBuf,
    /// The robot's address (host or host:port). Optional with --dry-run: without it the dry run
    /// uses the scenario's initial.q0.
    #[arg(long)]
    robot: Option<String>,
    /// Print the robot model, the controller, the schedule and the first torques; command nothing.
    #[arg(long)]
    dry_run: bool,
    /// Write the MCAP log here.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print the run's summary as JSON on stdout.
    #[arg(long)]
    json: bool,
    /// Run only this long (s of robot time).
    #[arg(long)]
    duration: Option<f64>,
    /// Replace the scenario's coordinate model.
    #[arg(long)]
    model: Option<PathBuf>,
    /// The tip link of the task (default: the scenario's when the URDF has it, else the flange).
    #[arg(long)]
    tip: Option<String>,
    /// A URDF for a robot that serves none (FCI v5), or for a dry run without a robot.
    #[arg(long)]
    urdf: Option<PathBuf>,
    /// First move the robot to the scenario's initial.q0 (a joint-position motion under the
    /// robot's joint impedance, peak speed 1 rad/s), then start the torque loop there.
    #[arg(long)]
    move_to_start: bool,
    /// Run on a machine without a realtime kernel (franka-sim): franka-rs's RealtimeConfig::Ignore.
    #[arg(long)]
    no_realtime: bool,
    /// franka-rs's low-pass filter of the command (Hz; 1000 = off).
    #[arg(long, default_value_t = franka::MAX_CUTOFF_FREQUENCY)]
    cutoff_hz: f64,
}

fn main() -> ExitCode {
    let Command::Run(args) = Cli::parse().command;
    match run(&args) {
        Ok(code) => ExitCode::from(code),
        Err(e) => {
            eprintln!("osmc-franka: {e}");
            ExitCode::from(e.exit_code() as u8)
        }
    }
}

fn run(args: &RunArgs) -> Result<u8> {
    let sc = Scenario::from_file(&args.scenario)?;
    if args.dry_run {
        return dry(args, &sc).map(|()| 0);
    }
    let Some(address) = args.robot.as_deref() else {
        return Err(FrankaLoopError::bad(
            "--robot",
            "a run needs the robot's address (or --dry-run)",
        ));
    };
    let robot = connect(address, !args.no_realtime)?;
    let mut state = read_state(&robot, address)?;
    let urdf = robot_urdf(&robot, address, args.urdf.as_deref())?;
    if args.move_to_start {
        let q0 = scenario_q0(&sc)?;
        let took = move_to_start::move_to(&robot, address, &state, &q0)?;
        eprintln!("moved to the scenario's initial.q0 in {took:.3} s");
        state = read_state(&robot, address)?;
    }
    let mut ctl = FrankaController::new(
        &sc,
        urdf,
        args.tip.as_deref(),
        &state.q,
        args.model.as_deref(),
    )?;
    let duration = args.duration.unwrap_or(sc.spec.duration);
    let outcome = torque_loop::run(&robot, address, &mut ctl, duration, args.cutoff_hz)?;
    let summary = RunSummary::of(
        &outcome,
        &sc.spec.name,
        ctl.lp.controller_name(),
        &ctl.urdf.origin,
        &ctl.adapted.tip,
    );
    eprintln!("{summary}");
    let summary_json = serde_json::to_string(&summary).map_err(|e| FrankaLoopError::Output {
        path: "summary".into(),
        reason: e.to_string(),
    })?;
    if args.json {
        println!("{summary_json}");
    }
    if let Some(out) = &args.out {
        let mut meta = BTreeMap::new();
        meta.insert("name".to_string(), sc.spec.name.clone());
        meta.insert("description".to_string(), sc.spec.description.clone());
        meta.insert("file".to_string(), sc.file.clone());
        meta.insert("controller".to_string(), sc.spec.controller.kind.clone());
        meta.insert("command".to_string(), "torque".to_string());
        meta.insert("task".to_string(), ctl.lp.task().to_string());
        meta.insert("robot".to_string(), format!("franka {address}"));
        meta.insert("urdf".to_string(), ctl.urdf.origin.clone());
        meta.insert("tip".to_string(), ctl.adapted.tip.clone());
        meta.insert("dof".to_string(), FRANKA_DOF.to_string());
        meta.insert("step".to_string(), "0.001".to_string());
        meta.insert("duration".to_string(), duration.to_string());
        meta.insert(
            "osmc_version".to_string(),
            env!("CARGO_PKG_VERSION").to_string(),
        );
        meta.insert(
            "controller_parameters".to_string(),
            ctl.lp.controller_parameters().to_string(),
        );
        let status = StatusMsg {
            timestamp: Stamp::from_secs(outcome.t_end),
            t: outcome.t_end,
            status: summary.status.clone(),
            reason: summary.reason.clone(),
            metrics_json: summary_json,
        };
        let inputs = sc.input_paths(args.model.as_deref());
        let path = outcome.records.write_mcap(out, &inputs, &meta, &status)?;
        eprintln!("log: {}", path.display());
    }
    match outcome.failure {
        None => Ok(0),
        Some(e) => {
            eprintln!("osmc-franka: {e}");
            Ok(1)
        }
    }
}

/// The scenario's `initial.q0` as a Franka configuration.
fn scenario_q0(sc: &Scenario) -> Result<[f64; FRANKA_DOF]> {
    let q0 = sc.spec.initial.q0.as_deref().ok_or_else(|| {
        FrankaLoopError::bad(
            format!("{}: initial.q0", sc.file),
            "needed to start from the scenario's configuration (a dry run without a robot, --move-to-start)",
        )
    })?;
    q0.try_into().map_err(|_| {
        FrankaLoopError::bad(
            format!("{}: initial.q0", sc.file),
            format!("{} values, a Franka has {FRANKA_DOF} joints", q0.len()),
        )
    })
}

/// The dry run: on the robot's state when it is reachable, else on the scenario's initial.q0;
/// with --move-to-start, on initial.q0 at rest (where the loop would start).
fn dry(args: &RunArgs, sc: &Scenario) -> Result<()> {
    let zero = [0.0; FRANKA_DOF];
    let from_robot = match args.robot.as_deref() {
        Some(address) => match connect(address, !args.no_realtime).and_then(|robot| {
            let state = read_state(&robot, address)?;
            let urdf = robot_urdf(&robot, address, args.urdf.as_deref())?;
            Ok((state, urdf))
        }) {
            Ok(found) => Some(found),
            Err(e) => {
                eprintln!("robot not reachable ({e}): the dry run uses the scenario's initial.q0");
                None
            }
        },
        None => None,
    };
    let (urdf, q, qd, previous, source) = match from_robot {
        Some((state, urdf)) if args.move_to_start => {
            let q0 = scenario_q0(sc)?;
            println!(
                "would move from q = {:?} to the scenario's initial.q0 in {:.3} s",
                state.q,
                move_to_start::duration(&state.q_d, &q0)
            );
            (urdf, q0, zero, zero, StateSource::Scenario)
        }
        Some((state, urdf)) => (urdf, state.q, state.dq, state.tau_J_d, StateSource::Robot),
        None => {
            let path = match (&args.urdf, &sc.spec.robot.urdf) {
                (Some(p), _) => p.clone(),
                (None, Some(u)) => sc.resolve(u),
                (None, None) => {
                    return Err(FrankaLoopError::bad(
                        "--urdf",
                        "no robot and no URDF: give --robot, --urdf or robot.urdf",
                    ));
                }
            };
            let q0 = scenario_q0(sc)?;
            (
                RobotUrdf::file(&path)?,
                q0,
                zero,
                zero,
                StateSource::Scenario,
            )
        }
    };
    let mut ctl = FrankaController::new(sc, urdf, args.tip.as_deref(), &q, args.model.as_deref())?;
    println!("{}", dry_run::describe(&ctl));
    println!(
        "{}",
        dry_run::first_step(&mut ctl, &q, &qd, &previous, source)?
    );
    Ok(())
}
