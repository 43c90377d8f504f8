//! `train --config cep_ppo.toml`: parses the CLI and the config, then runs the experiment. The
//! `train` binary is [`cli_main`]; a user's crate that registers its own env
//! ([`register_env`](crate::register_env)) calls it from its `main` to get the same CLI. This
//! file holds the parser, the dispatch and what every subcommand shares; the run programs'
//! subcommands are in `runs.rs`, the reactive benchmark's in `reactive.rs`.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use rl::FitMetrics;

use crate::EXIT_BAD_INPUT;
use crate::{RunConfig, TrainError, resolve_config_path};

mod reactive;
mod runs;

use reactive::{calibrate, reactive};
use runs::{SweepFrom, eval, job, plan, report, run_one, sweep};

/// Train a policy on PuckHit with one of the paper's methods, into runs/<name>__seed<k>__<time>/.
///
/// Each program has its subcommand: `train run` (one run), `train sweep` (every member × seed
/// of a sweep file in parallel, then its report), `train reactive` (the reactive-motion
/// benchmark: RMP, APF and CEP on the KUKA LWR), `train calibrate` (the benchmark's scene
/// calibration), `train plan` / `train job` (a sweep as a Slurm job array), `train report` and
/// `train eval`. The bare form `train --config FILE` (and `train --resume DIR`) runs whichever
/// program FILE is for, by the table it opens with: [sweep], [reactive], [calibration], or a
/// run config.
#[derive(Parser, Debug)]
#[command(
    version,
    about,
    args_conflicts_with_subcommands = true,
    subcommand_negates_reqs = true
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    args: ConfigArgs,
}

/// The flags of a program that starts from a config file (or resumes a directory).
#[derive(clap::Args, Debug, Clone)]
struct ConfigArgs {
    /// A config file, or a bare name looked up in configs/ (`cep_ppo` or `cep_ppo.toml`).
    #[arg(long, required_unless_present = "resume")]
    config: Option<String>,
    /// Continues the run in RUN_DIR from its last checkpoint (its config.toml is used), or the
    /// sweep in a sweep directory (finished runs kept, interrupted ones resumed, the rest run).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["config", "seed", "out", "set"])]
    resume: Option<PathBuf>,
    /// With `--resume RUN_DIR`: extends the run to N fits (at least its `run.fits`); its
    /// config.toml is rewritten with `run.fits = N`, and the fits after its last checkpoint give
    /// the bits of a run configured with N fits from the start.
    #[arg(long, value_name = "N", requires = "resume")]
    fits: Option<usize>,
    /// Overrides `run.seed` (a run only: a sweep runs its `sweep.seeds`, the benchmark and the
    /// calibration take `--set reactive.seed=K` / `--set calibration.seed=K`).
    #[arg(long, allow_hyphen_values = true, value_parser = parse_seed)]
    seed: Option<u64>,
    /// Overrides the parent folder of the run directory (`run.out_dir`, `sweep.out_dir`,
    /// `reactive.out_dir`, `calibration.out_dir`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Prints one line per fit (or episode) instead of a progress bar.
    #[arg(long)]
    quiet: bool,
    /// Sets a config key, validated like the file: `--set ppo.lr_actor=3e-4` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

/// `train reactive`'s flags: the config's, and where to record its episodes.
#[derive(clap::Args, Debug, Clone)]
struct ReactiveArgs {
    #[command(flatten)]
    args: ConfigArgs,
    /// Also records start 0 of every method × environment for the rerun viewer, one
    /// `<method>__<environment>.rrd` each in DIR: the LWR's capsules, the spheres and the goal
    /// in 3-D beside the clearance and goal errors (a build with `--features viewer`).
    #[arg(long, value_name = "DIR")]
    rerun: Option<PathBuf>,
}

/// The programs a config file can be for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Program {
    Run,
    Sweep,
    Reactive,
    Calibrate,
}

impl Program {
    fn name(self) -> &'static str {
        match self {
            Program::Run => "run",
            Program::Sweep => "sweep",
            Program::Reactive => "reactive",
            Program::Calibrate => "calibrate",
        }
    }

    /// What a file of this program opens with, for the messages.
    fn what(self) -> &'static str {
        match self {
            Program::Run => "a run config ([run], [method], [env], [prior], [ppo], [bc])",
            Program::Sweep => "a sweep ([sweep] and [[member]] tables)",
            Program::Reactive => "a reactive benchmark ([reactive])",
            Program::Calibrate => "a scene calibration ([calibration])",
        }
    }

    /// The program a config file is for, by its top-level table: the bare `train --config FILE`
    /// form only, and the explicit subcommands' check that FILE is theirs.
    fn of_file(text: &str) -> Program {
        if crate::is_sweep(text) {
            Program::Sweep
        } else if ::reactive::benchmark::bench::is_reactive(text) {
            Program::Reactive
        } else if ::reactive::benchmark::calibrate::is_calibration(text) {
            Program::Calibrate
        } else {
            Program::Run
        }
    }
}

#[derive(clap::Subcommand, Debug)]
enum Command {
    /// Trains one run of a run config (cep_ppo.toml, ppo.toml, …) into
    /// runs/<name>__seed<k>__<time>/, or resumes one (`--resume RUN_DIR`).
    Run(ConfigArgs),
    /// Runs every member × seed of a sweep config (compare_baselines.toml, …) in parallel into
    /// runs/<sweep>__<time>/ and writes returns.png, returns_zoom.png, collisions.png,
    /// profiles.png, statistics.csv and summary.md there; `--resume SWEEP_DIR` continues one.
    Sweep(ConfigArgs),
    /// Runs the reactive-motion benchmark of a [reactive] config (reactive_3d.toml, …): RMP, APF
    /// and CEP on the KUKA LWR into runs/<name>__<time>/ (results.md, results.csv, episodes.csv,
    /// pictures/).
    Reactive(ReactiveArgs),
    /// Calibrates the benchmark's scenes on the baselines (reactive_calibration.toml) into
    /// runs/<name>__<time>/ (calibration.md, candidates.csv, scenes/).
    Calibrate(ConfigArgs),
    /// Evaluates a run's last checkpoint: return, collisions and final distance of the
    /// deterministic policy.
    Eval {
        /// The run directory.
        run_dir: PathBuf,
        /// Episodes to run.
        #[arg(long, default_value_t = 10)]
        episodes: usize,
        /// Also draws the first episode from above into this PNG (table, rims, target,
        /// end-effector and puck paths).
        #[arg(long, value_name = "OUT_PNG")]
        render: Option<PathBuf>,
        /// Also records the evaluated episodes for the rerun viewer into this .rrd file: the
        /// arm, puck and table in 3-D beside the reward, the actions and the joint speeds
        /// (a build with `--features viewer`).
        #[arg(long, value_name = "FILE.rrd")]
        rerun: Option<PathBuf>,
    },
    /// Lays a sweep out for a Slurm job array without running it: the sweep directory with one
    /// resolved config per member × seed (jobs/), jobs.tsv and sbatch.sh (resources from the
    /// sweep file's `[slurm]` table). Submit with `sbatch SWEEP_DIR/sbatch.sh`.
    Plan {
        /// The sweep config (a path, or a bare name looked up in configs/).
        config: String,
        /// Sets a key of every member's run config, as with a local sweep (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Overrides `sweep.out_dir`, the parent folder of the sweep directory.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Runs job K of a planned sweep directory (what array task K runs, K =
    /// $SLURM_ARRAY_TASK_ID) exactly as the local runner would: resumes a stopped attempt from
    /// its checkpoint, leaves a finished run alone.
    Job {
        /// The sweep directory `train plan` made.
        sweep_dir: PathBuf,
        /// The job index (jobs.tsv's first column).
        index: usize,
    },
    /// Regenerates a sweep's returns.png, returns_zoom.png, collisions.png, profiles.png,
    /// statistics.csv and summary.md, and
    /// each run's summary.json, from its runs' metrics.csv.
    Report {
        /// The sweep directory (runs/<sweep>__<time>/).
        sweep_dir: PathBuf,
    },
}

fn load(cli: &ConfigArgs, arg: &str) -> Result<(PathBuf, lifecycle::Resolved), String> {
    let path = resolve_config_path(arg, Path::new("configs"));
    let text = std::fs::read_to_string(&path)
        .map_err(|e| format!("cannot read config {}: {e}", path.display()))?;
    let mut overrides = Vec::new();
    // The file's stem names the run unless the file sets `run.name` (a file that does not
    // parse is reported by `from_toml` below).
    let named = text
        .parse::<toml::Table>()
        .ok()
        .and_then(|t| t.get("run")?.get("name").cloned())
        .is_some();
    if let (false, Some(stem)) = (named, path.file_stem().and_then(|s| s.to_str())) {
        overrides.push(format!("run.name={stem:?}"));
    }
    if let Some(seed) = cli.seed {
        overrides.push(format!("run.seed={seed}"));
    }
    if let Some(out) = &cli.out {
        overrides.push(format!("run.out_dir={:?}", out.display().to_string()));
    }
    overrides.extend(cli.set.iter().cloned());
    let cfg = RunConfig::from_toml(&text, &overrides)
        .map_err(|e| format!("invalid config {}: {e}", path.display()))?;
    Ok((path, cfg))
}

/// Whether a program prints one line per fit (or episode) rather than a progress bar: with
/// `--quiet`, and whenever stderr is not a terminal (a Slurm log, `nohup`, CI), where a bar
/// would print nothing until the end.
fn lines_only(quiet: bool) -> bool {
    quiet || !std::io::stderr().is_terminal()
}

/// A progress bar over `len` `unit`s (hidden where [`lines_only`], whose callers print lines
/// instead).
fn progress_bar(quiet: bool, len: usize, unit: &str, prefix: Option<String>) -> ProgressBar {
    if lines_only(quiet) {
        return ProgressBar::hidden();
    }
    let template = format!(
        "{}[{{bar:30}}] {unit} {{pos}}/{{len}} {{msg}} ({{elapsed}}, eta {{eta}})",
        if prefix.is_some() { "{prefix} " } else { "" }
    );
    let bar = ProgressBar::new(len as u64);
    bar.set_style(
        ProgressStyle::with_template(&template)
            .expect("a valid template")
            .progress_chars("=> "),
    );
    if let Some(p) = prefix {
        bar.set_prefix(p);
    }
    bar
}

/// The one line printed per fit where there is no progress bar ([`lines_only`]): the fit, its
/// env steps, mean return, table contacts per episode, final distance and env steps/s.
fn fit_line(m: &FitMetrics) -> String {
    format!(
        "fit {:>4} steps {:>9} return {:>9.1} collisions/ep {:>6.2} distance {:>6.3} sps {:>5.0}",
        m.fit,
        m.env_steps,
        m.episodic_return,
        m.collisions_per_episode,
        m.final_distance,
        m.steps_per_second
    )
}

/// The `train` command line: parses `std::env::args`, runs, and returns the exit status (0 done,
/// 1 a run failed, 2 bad input, 130 interrupted).
pub fn cli_main() -> ExitCode {
    let cli = Cli::parse();
    // `train reactive --rerun DIR`.
    let mut recordings = None;
    let (program, args) = match cli.command {
        Some(Command::Eval {
            run_dir,
            episodes,
            render,
            rerun,
        }) => {
            let outputs = runs::EvalOutputs {
                render: render.as_deref(),
                rerun: rerun.as_deref(),
            };
            return eval(&run_dir, episodes, &outputs);
        }
        Some(Command::Plan { config, set, out }) => return plan(&config, &set, out.as_deref()),
        Some(Command::Report { sweep_dir }) => return report(&sweep_dir),
        Some(Command::Job { sweep_dir, index }) => return job(&sweep_dir, index, &stop_flag()),
        Some(Command::Run(args)) => (Some(Program::Run), args),
        Some(Command::Sweep(args)) => (Some(Program::Sweep), args),
        Some(Command::Reactive(ReactiveArgs { args, rerun })) => {
            recordings = rerun;
            (Some(Program::Reactive), args)
        }
        Some(Command::Calibrate(args)) => (Some(Program::Calibrate), args),
        None => (None, cli.args),
    };
    // What the config file or resumed directory is for; a subcommand must be given its own kind.
    let found = match (&args.config, &args.resume) {
        (Some(arg), _) => {
            let path = resolve_config_path(arg, Path::new("configs"));
            match std::fs::read_to_string(&path) {
                Ok(text) => Some((Program::of_file(&text), path)),
                Err(e) => {
                    return bad_input(format!("cannot read config {}: {e}", path.display()));
                }
            }
        }
        (None, Some(dir)) if dir.join("sweep.toml").is_file() => {
            Some((Program::Sweep, dir.clone()))
        }
        (None, Some(dir)) => Some((Program::Run, dir.clone())),
        (None, None) => None,
    };
    if let (Some(asked), Some((is, path))) = (program, &found)
        && asked != *is
    {
        return bad_input(format!(
            "`train {}`: {} is {}; run it with `train {}`",
            asked.name(),
            path.display(),
            is.what(),
            is.name()
        ));
    }
    if args.resume.is_some() && matches!(program, Some(Program::Reactive | Program::Calibrate)) {
        return bad_input("--resume: the benchmark and the calibration start over; give --config");
    }
    let program = program
        .or(found.as_ref().map(|(p, _)| *p))
        .unwrap_or(Program::Run);
    let stop = stop_flag();
    match (program, &args.resume) {
        (Program::Sweep, Some(_)) if args.fits.is_some() => {
            bad_input("--fits extends one run: give --resume RUN_DIR (a run of the sweep)")
        }
        (Program::Sweep, Some(dir)) => sweep(&args, SweepFrom::Dir(dir), &stop),
        (Program::Sweep, None) => {
            let path = found.map(|(_, p)| p).unwrap_or_default();
            sweep(&args, SweepFrom::Config(&path), &stop)
        }
        (Program::Reactive, _) => reactive(
            &args,
            &found.map(|(_, p)| p).unwrap_or_default(),
            recordings.as_deref(),
        ),
        (Program::Calibrate, _) => calibrate(&args, &found.map(|(_, p)| p).unwrap_or_default()),
        (Program::Run, _) => run_one(&args, &stop),
    }
}

/// `--seed`'s value: a whole number >= 0 (`run.seed`), or an error naming the key.
fn parse_seed(text: &str) -> Result<u64, String> {
    text.parse().map_err(|_| {
        format!(
            "run.seed: `{text}` is not a whole number >= 0 (0 to {})",
            u64::MAX
        )
    })
}

/// The flag Ctrl-C sets: a run checkpoints at the end of its fit and stops.
fn stop_flag() -> Arc<AtomicBool> {
    // No "unoptimised build" warning: the dev profile builds every dependency optimised, and
    // a dev-profile run trains at the release binary's speed (docs/benchmarks.md).
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    if let Err(e) = ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)) {
        eprintln!("warning: Ctrl-C will not checkpoint: {e}");
    }
    stop
}

/// Ends a command on `e`, with the exit status its kind says ([`TrainError::exit_code`]).
fn failed(e: &TrainError) -> ExitCode {
    eprintln!("error: {e}");
    ExitCode::from(e.exit_code())
}

/// Ends a command on input it cannot take (a flag, a file of another program), exit 2.
fn bad_input(why: impl std::fmt::Display) -> ExitCode {
    eprintln!("error: {why}");
    ExitCode::from(EXIT_BAD_INPUT)
}

/// A recording flag (`flag`) given to a build without the `viewer` feature: how to get one.
#[cfg(not(feature = "viewer"))]
fn no_viewer(flag: &str) -> ExitCode {
    bad_input(format!(
        "{flag}: recordings for the rerun viewer need a build with the `viewer` feature: \
         cargo run --release -p train --features viewer -- ... (then open them with \
         `pip install rerun-sdk=={v}` and `rerun FILE.rrd`)",
        v = crate::RERUN_VERSION
    ))
}

/// `--release ` when this binary was built with the release profile, so the commands it prints
/// reuse the build the user already has (a dev build's resume must not start a release build).
fn profile_flag() -> &'static str {
    if cfg!(debug_assertions) {
        ""
    } else {
        "--release "
    }
}
