//! `osmc`: simulate the thesis's experiments and inspect coordinate models.
//!
//! Exit codes: 0 ok, 2 bad input (one line naming the file, the field and the problem),
//! 1 the run failed (the time and the reason; the log keeps what was simulated),
//! 128 + signal (130 for SIGINT, 143 for SIGTERM) when a signal interrupted the run (the log
//! is finished with what was simulated and status "interrupted").

use clap::{Parser, Subcommand};
use osmc_sim::interrupt::Signals;
use osmc_sim::{RunOptions, RunResult, SimError, run_scenario_file, scenario::Scenario};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The scenario `osmc demo` runs: experiment (d), the long 3-DoF schedule with
/// feed-forward and prefilter, on the shipped model 5 (Fig. 6.17).
const DEMO_SCENARIO: &str = "d_feedforward_long_3dof.toml";

#[derive(Parser, Debug)]
#[command(
    name = "osmc",
    version,
    about = "Orthogonal self-motion coordinates: closed-loop simulation (thesis ch. 6-7)"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the main demo: scenario (d) with the shipped 3-DoF model, write demo.mcap, print the metrics.
    Demo {
        /// Where to write the log.
        #[arg(long, default_value = "demo.mcap")]
        out: PathBuf,
        /// Print the metrics as JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Use another coordinate model.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Simulate only this long (s).
        #[arg(long)]
        duration: Option<f64>,
    },
    /// Simulate a scenario file (also `osmc run`).
    #[command(visible_alias = "run")]
    Simulate {
        /// The scenario (TOML).
        scenario: PathBuf,
        /// Replace the scenario's coordinate model.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Write the MCAP log here (default: <scenario name>.mcap in the current directory).
        // The doc comment is also clap's help text, printed as written: rustdoc must not read
        // `<scenario name>` as an HTML tag.
        #[allow(rustdoc::invalid_html_tags)]
        #[arg(long)]
        out: Option<PathBuf>,
        /// Do not write a log.
        #[arg(long, conflicts_with = "out")]
        no_log: bool,
        /// Print the metrics as JSON instead of a table.
        #[arg(long)]
        json: bool,
        /// Simulate only this long (s).
        #[arg(long)]
        duration: Option<f64>,
    },
    /// Run a scenario from many initial configurations (q0 perturbed uniformly by ±spread
    /// per joint; the first run is q0 itself) on all cores, without logs; write one CSV row
    /// of metrics per run and print the coupling statistics. Plot the table with
    /// `python -m osmc.plot TABLE.csv -o sweep.png`.
    Sweep {
        /// The scenario (TOML) with `initial.q0`.
        scenario: PathBuf,
        /// Number of runs.
        #[arg(long, default_value_t = 100)]
        samples: usize,
        /// Largest offset of each joint from the scenario's q0 (rad).
        #[arg(long, default_value_t = 0.3)]
        spread: f64,
        /// Seed of the offsets.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Worker threads (default: one per core).
        #[arg(long, default_value_t = 0)]
        jobs: usize,
        /// The table (CSV).
        #[arg(long, default_value = "sweep.csv")]
        out: PathBuf,
        /// Replace the scenario's coordinate model.
        #[arg(long)]
        model: Option<PathBuf>,
        /// Simulate only this long (s) per run.
        #[arg(long)]
        duration: Option<f64>,
    },
    /// List the shipped scenarios, one line each.
    Scenarios {
        /// The directory to list (default: scenarios/ of the repository).
        #[arg(long)]
        dir: Option<PathBuf>,
    },
    /// List the controllers and the parameters each declares (the keys of a scenario's
    /// `[controller]` table and the keyword arguments of Python's `osmc.Controller`).
    Controllers {
        /// Only this controller.
        name: Option<String>,
        /// Print the Markdown tables of docs/controllers.md.
        #[arg(long)]
        markdown: bool,
    },
    /// Print a coordinate model's metadata.
    Inspect {
        /// The model: a .safetensors file, or a model directory (its model.safetensors).
        model: PathBuf,
    },
    /// Do exact orthogonal self-motion coordinates exist? The twist of span(A Jᵀ) over
    /// sampled configurations (Frobenius: 0 where they exist), the verdict and which
    /// controller to use.
    Integrability {
        /// A URDF (planar or spatial) or a coordinate model (.safetensors).
        source: PathBuf,
        /// The task ("x", "xy", "pose", "xyz", ...); default: the model's.
        #[arg(long)]
        task: Option<String>,
        /// The tip link of a spatial URDF.
        #[arg(long)]
        tip: Option<String>,
        /// A (default: the model's, else inverse_mass).
        #[arg(long, value_enum)]
        metric: Option<MetricArg>,
        /// Number of sampled configurations.
        #[arg(long, default_value_t = 100)]
        samples: usize,
        /// Seed of the sampler.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Also write the figures as JSON here.
        #[arg(long)]
        json: Option<PathBuf>,
    },
}

/// The metric A of `osmc integrability`.
#[derive(clap::ValueEnum, Clone, Copy, Debug)]
enum MetricArg {
    /// A = M⁻¹ (dynamic decoupling).
    #[value(name = "inverse_mass")]
    InverseMass,
    /// A = I (kinematic decoupling).
    Identity,
}

fn integrability(
    opts: &osmc_sim::integrability::IntegrabilityOptions,
    json: Option<&Path>,
) -> ExitCode {
    let res = match osmc_sim::integrability::integrability(opts) {
        Ok(r) => r,
        Err(e) => return fail(&e),
    };
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&res.json()).unwrap_or_default() + "\n";
        let written =
            osmc_sim::output_file::OutputFile::create(path, std::slice::from_ref(&opts.source))
                .and_then(|mut f| {
                    std::io::Write::write_all(&mut f, text.as_bytes()).map_err(|e| {
                        osmc_sim::SimError::Output {
                            path: path.display().to_string(),
                            reason: e.to_string(),
                        }
                    })?;
                    f.commit()
                });
        if let Err(e) = written {
            return fail(&e);
        }
    }
    emit(&format!("{}\n", res.line())).unwrap_or_else(|c| c)
}

/// Writes `text` to stdout. A closed pipe (`osmc scenarios | head -1`) ends the output
/// quietly, as other Unix tools do; any other failure (`> /dev/full`) is an error on stderr
/// and exit code 1 (`Err`), never a panic of `println!`.
fn emit(text: &str) -> Result<ExitCode, ExitCode> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("error: stdout: {e}");
            Err(ExitCode::from(1))
        }
    }
}

/// scenarios/ in the current directory (the repository root), else the one next to the
/// sources this binary was built from.
fn scenarios_dir() -> PathBuf {
    let local = PathBuf::from("scenarios");
    if local.is_dir() {
        return local;
    }
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios")
}

fn report(res: &RunResult, json: bool, signals: Option<&Signals>) -> ExitCode {
    let status = if res.failure.is_some() {
        "failed"
    } else if res.interrupted.is_some() {
        "interrupted"
    } else {
        "ok"
    };
    let mut text;
    if json {
        let v = serde_json::json!({
            "name": res.name,
            "status": status,
            "reason": res.failure.as_ref().map(|f| f.to_string()),
            "log": res.log_path.as_ref().map(|p| p.display().to_string()),
            "metrics": res.metrics,
        });
        text = serde_json::to_string_pretty(&v).unwrap_or_default() + "\n";
    } else {
        text = format!("scenario {}\n{}", res.name, res.metrics.table());
        if let Some(p) = &res.log_path {
            text.push_str(&format!("log: {}\n", p.display()));
        }
    }
    let printed = emit(&text);
    match (&res.failure, &res.interrupted) {
        (Some(f), _) => {
            eprintln!("error: {f}");
            ExitCode::from(1)
        }
        (None, Some(why)) => {
            eprintln!(
                "interrupted by {why}; the log holds what was simulated (status \"interrupted\")"
            );
            let sig = signals.and_then(Signals::received).unwrap_or(2);
            ExitCode::from((128 + sig).clamp(1, 255) as u8)
        }
        (None, None) => printed.unwrap_or_else(|c| c),
    }
}

fn fail(e: &SimError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(e.exit_code() as u8)
}

fn run(
    path: &Path,
    model: Option<PathBuf>,
    out: Option<PathBuf>,
    duration: Option<f64>,
    json: bool,
) -> ExitCode {
    // Without the handlers a Ctrl-C would kill the process mid-file; if they cannot be
    // installed the run still goes ahead, uninterruptible as before.
    let signals = match Signals::install() {
        Ok(s) => Some(s),
        Err(e) => {
            eprintln!(
                "warning: cannot install signal handlers ({e}); Ctrl-C will not finish the log"
            );
            None
        }
    };
    let opts = RunOptions {
        model,
        out,
        duration,
        progress: true,
        interrupt: signals.as_ref().map(Signals::interrupt),
        discard_samples: true,
    };
    match run_scenario_file(path, &opts) {
        Ok(res) => report(&res, json, signals.as_ref()),
        Err(e) => match signals.as_ref().and_then(Signals::received) {
            // A signal during start-up (reading a large model, say) ends the run like one
            // during the loop: nothing was written, the exit code names the signal.
            Some(sig) => interrupted_at_start(sig),
            None => fail(&e),
        },
    }
}

/// The exit of a run a signal stopped before its first step (nothing written).
fn interrupted_at_start(sig: i32) -> ExitCode {
    eprintln!(
        "interrupted by {} during start-up; nothing was written",
        osmc_sim::interrupt::signal_name(sig)
    );
    ExitCode::from((128 + sig).clamp(1, 255) as u8)
}

#[allow(clippy::too_many_arguments)]
fn sweep(
    path: &Path,
    samples: usize,
    spread: f64,
    seed: u64,
    jobs: usize,
    out: &Path,
    model: Option<PathBuf>,
    duration: Option<f64>,
) -> ExitCode {
    if samples == 0 {
        eprintln!("error: --samples: must be at least 1");
        return ExitCode::from(2);
    }
    if let Err(e) = osmc_sim::sweep::check_table_target(out, &[path.to_path_buf()]) {
        return fail(&e);
    }
    let sc = match Scenario::from_file(path) {
        Ok(sc) => sc,
        Err(e) => return fail(&e),
    };
    let inputs = sc.input_paths(model.as_deref());
    if let Err(e) = osmc_sim::sweep::check_table_target(out, &inputs) {
        return fail(&e);
    }
    let q0s = match osmc_sim::perturbed_configurations(&sc, samples, spread, seed) {
        Ok(q) => q,
        Err(e) => return fail(&e),
    };
    let signals = Signals::install().ok();
    let bar = indicatif::ProgressBar::new(samples as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:40} {pos}/{len} runs, {elapsed} ({eta} left)",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let tick = bar.clone();
    let opts = osmc_sim::SweepOptions {
        model,
        duration,
        jobs,
        interrupt: signals.as_ref().map(Signals::interrupt),
        progress: Some(osmc_sim::Progress(std::sync::Arc::new(move |d, _| {
            tick.set_position(d as u64)
        }))),
    };
    let res = match osmc_sim::sweep(&sc, &q0s, &opts) {
        Ok(r) => r,
        Err(e) => {
            bar.abandon();
            return fail(&e);
        }
    };
    bar.finish_and_clear();
    if let Err(e) = res.write_csv(out, &inputs) {
        return fail(&e);
    }
    let printed = emit(&format!("{}table: {}\n", res.summary(), out.display()));
    if res.interrupted.is_none() && res.all_failed() {
        eprintln!(
            "error: every one of the {} runs failed (reasons in the table's `reason` column)",
            res.rows.len()
        );
        return ExitCode::from(1);
    }
    match &res.interrupted {
        Some(_) => {
            let sig = signals.as_ref().and_then(Signals::received).unwrap_or(2);
            ExitCode::from((128 + sig).clamp(1, 255) as u8)
        }
        None => printed.unwrap_or_else(|c| c),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Demo {
            out,
            json,
            model,
            duration,
        } => run(
            &scenarios_dir().join(DEMO_SCENARIO),
            model,
            Some(out),
            duration,
            json,
        ),
        Command::Sweep {
            scenario,
            samples,
            spread,
            seed,
            jobs,
            out,
            model,
            duration,
        } => sweep(
            &scenario, samples, spread, seed, jobs, &out, model, duration,
        ),
        Command::Simulate {
            scenario,
            model,
            out,
            no_log,
            json,
            duration,
        } => {
            let out = if no_log {
                None
            } else {
                match out {
                    Some(o) => Some(o),
                    None => match Scenario::from_file(&scenario) {
                        Ok(sc) => Some(PathBuf::from(format!("{}.mcap", sc.spec.name))),
                        Err(e) => return fail(&e),
                    },
                }
            };
            run(&scenario, model, out, duration, json)
        }
        Command::Scenarios { dir } => {
            let dir = dir.unwrap_or_else(scenarios_dir);
            let mut files: Vec<PathBuf> = match std::fs::read_dir(&dir) {
                Ok(rd) => rd
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "toml"))
                    .collect(),
                Err(e) => {
                    eprintln!("error: {}: cannot list: {e}", dir.display());
                    return ExitCode::from(2);
                }
            };
            files.sort();
            let mut text = String::new();
            for f in files {
                let fname = f
                    .file_name()
                    .map(|s| s.to_string_lossy().to_string())
                    .unwrap_or_default();
                match Scenario::from_file(&f) {
                    Ok(sc) => text.push_str(&format!("{fname:<40} {}\n", sc.spec.description)),
                    Err(e) => text.push_str(&format!("{fname:<40} (invalid: {e})\n")),
                }
            }
            emit(&text).unwrap_or_else(|c| c)
        }
        Command::Controllers { name, markdown } => {
            let text = match controllers_text(name.as_deref(), markdown) {
                Ok(t) => t,
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(2);
                }
            };
            emit(&text).unwrap_or_else(|c| c)
        }
        Command::Inspect { model } => match osmc_sim::model_support::describe(&model) {
            Ok(text) => emit(&text).unwrap_or_else(|c| c),
            Err(e) => fail(&e),
        },
        Command::Integrability {
            source,
            task,
            tip,
            metric,
            samples,
            seed,
            json,
        } => {
            let metric = metric.map(|m| match m {
                MetricArg::InverseMass => osmc_core::coords::Metric::InverseMass,
                MetricArg::Identity => osmc_core::coords::Metric::Identity,
            });
            let opts = osmc_sim::integrability::IntegrabilityOptions {
                source,
                task,
                tip,
                metric,
                samples,
                seed,
            };
            integrability(&opts, json.as_deref())
        }
    }
}

/// The controllers' listing: one block per controller with its declared parameters.
fn controllers_text(name: Option<&str>, markdown: bool) -> Result<String, String> {
    use osmc_core::control::{REGISTRY, params, registry};
    if markdown {
        return Ok(params::markdown_table());
    }
    let regs: Vec<&registry::Registration> = match name {
        Some(n) => vec![registry::registration(n).map_err(|e| e.to_string())?],
        None => REGISTRY.iter().collect(),
    };
    let mut s = String::new();
    for r in regs {
        s.push_str(&format!(
            "{}  ({})\n  {}\n",
            r.name,
            r.command.name(),
            r.summary
        ));
        for p in r.params {
            let unit = if p.unit.is_empty() {
                String::new()
            } else {
                format!(" [{}]", p.unit)
            };
            s.push_str(&format!(
                "    {:<22} {}{unit}, default {}: {}\n",
                p.name,
                p.shape.describe(),
                p.default.describe(),
                p.doc
            ));
        }
    }
    Ok(s)
}
