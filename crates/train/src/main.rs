//! `train --config cep_ppo.toml`: parses the CLI and the config, then runs the experiment.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Parser;
use train::{RunConfig, resolve_config_path, run, timestamp};

/// Train a policy on PuckHit with one of the paper's methods, into runs/<name>__seed<k>__<time>/.
#[derive(Parser, Debug)]
#[command(version, about)]
struct Cli {
    /// A config file, or a bare name looked up in configs/ (`cep_ppo` or `cep_ppo.toml`).
    #[arg(long)]
    config: String,
    /// Overrides `run.seed`.
    #[arg(long)]
    seed: Option<u64>,
    /// Overrides `run.out_dir`, the parent folder of run directories.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Prints one line per fit and nothing else.
    #[arg(long)]
    quiet: bool,
    /// Sets a config key, validated like the file: `--set ppo.lr_actor=3e-4` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    if cfg!(debug_assertions) {
        eprintln!(
            "warning: this is an unoptimised build, in which burn runs ~100x slower; use `cargo run --release -p train -- ...`"
        );
    }
    let path = resolve_config_path(&cli.config, Path::new("configs"));
    let mut overrides = Vec::new();
    if let Some(stem) = path.file_stem().and_then(|s| s.to_str()) {
        overrides.push(format!("run.name=\"{stem}\""));
    }
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read config {}: {e}", path.display());
            return ExitCode::from(2);
        }
    };
    // A name in the file wins over the file's stem; the command line wins over both.
    if text.lines().any(|l| l.trim_start().starts_with("name")) {
        overrides.clear();
    }
    if let Some(seed) = cli.seed {
        overrides.push(format!("run.seed={seed}"));
    }
    if let Some(out) = &cli.out {
        overrides.push(format!("run.out_dir={:?}", out.display().to_string()));
    }
    overrides.extend(cli.set.iter().cloned());
    let cfg = match RunConfig::from_toml(&text, &overrides) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("error: invalid config {}: {e}", path.display());
            return ExitCode::from(2);
        }
    };
    let quiet = cli.quiet;
    if !quiet {
        eprintln!(
            "{}: method {:?}, seed {}, {} fits of {} env steps",
            path.display(),
            cfg.method,
            cfg.run.seed,
            cfg.run.fits,
            cfg.ppo.steps_per_fit
        );
    }
    let result = run(&cfg, &timestamp(), |m| {
        println!(
            "fit {:>4}  steps {:>9}  return {:>10.1}  collisions/ep {:>7.2}  distance {:>6.3}  kl {:>8.5}  sps {:>6.0}",
            m.fit,
            m.env_steps,
            m.episodic_return,
            m.collisions_per_episode,
            m.final_distance,
            m.approx_kl,
            m.steps_per_second
        );
    });
    match result {
        Ok(dir) => {
            if !quiet {
                eprintln!("run directory: {}", dir.display());
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}
