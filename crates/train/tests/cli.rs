//! The `train` binary: bad configs and flags exit with code 2, name the offending key and leave
//! no run directory; SIGINT mid-run checkpoints, exits 130 and the run resumes to the end.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn train() -> Command {
    Command::new(env!("CARGO_BIN_EXE_train"))
}

fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cep-rl-cli-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn tiny_config(dir: &Path, fits: usize) -> PathBuf {
    let path = dir.join("tiny.toml");
    let text = format!(
        "[run]\nfits = {fits}\ncheckpoint_every = 0\n\n[method]\nkind = \"cep_ppo_fixed\"\nsigma_h = 0.3\n{}",
        common::SMALL_LEARNER
    );
    std::fs::write(&path, text).unwrap();
    path
}

/// Each case (the arguments, a needle of the error) exits 2, says the needle and writes no run
/// directory.
fn refused(dir: &Path, cases: &[(Vec<&str>, &str)]) {
    for (i, (args, needle)) in cases.iter().enumerate() {
        let out = dir.join(format!("runs{i}"));
        let output = train()
            .args(args)
            .arg("--out")
            .arg(&out)
            .current_dir(dir)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(
            stderr.contains(needle),
            "{args:?}: `{needle}` not in {stderr}"
        );
        assert!(!out.exists(), "{args:?} left {}", out.display());
    }
}

#[test]
fn bad_configs_and_flags_exit_2_naming_the_key_without_a_run_directory() {
    let dir = scratch("bad");
    let config = tiny_config(&dir, 2);
    let config = config.to_str().unwrap();
    let bad_file = dir.join("bad_section.toml");
    std::fs::write(&bad_file, "[envv]\n").unwrap();
    let bad_file = bad_file.to_str().unwrap();
    let configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let experts = configs.join("cep_ppo_experts.toml");
    let experts = experts.to_str().unwrap();
    let reactive = configs.join("reactive_3d.toml");
    let reactive = reactive.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        // serde's errors carry the key's full path.
        (
            vec!["--config", config, "--set", "env.robot=ur5"],
            "env.robot: unknown variant `ur5`",
        ),
        (
            vec!["--config", reactive, "--set", "reactive.starts=-5"],
            "reactive.starts",
        ),
        (
            vec![
                "--config",
                experts,
                "--set",
                "prior.expert[1].kind=\"boxx\"",
            ],
            "prior.expert[1].kind: unknown variant `boxx`",
        ),
        // `--set` reaches list entries by index, and says when an index names nothing.
        (
            vec!["--config", experts, "--set", "prior.expert[9].beta=2"],
            "prior.expert[9]: out of range: the list has 3 entries",
        ),
        (
            vec!["--config", experts, "--set", "prior.expert[x].beta=2"],
            "NAME[INDEX]",
        ),
        (
            vec!["--config", config, "--set", "ppo.gamma[0]=1"],
            "is not a list",
        ),
        (
            vec!["--config", config, "--set", "ppo.lr_actor=-1"],
            "ppo.lr_actor",
        ),
        (
            vec!["--config", config, "--set", "ppo.lr_acotr=1e-3"],
            "did you mean `ppo.lr_actor`",
        ),
        (
            vec!["--config", config, "--set", "env.puck_mass=0"],
            "env.puck_mass",
        ),
        (
            vec!["--config", config, "--set", "ppo.gamma=1.5"],
            "ppo.gamma",
        ),
        (vec!["--config", config, "--set", "ppo.clip=2"], "ppo.clip"),
        (
            vec!["--config", config, "--set", "prior.optimizer.samples=0"],
            "prior.optimizer.samples",
        ),
        (
            vec!["--config", config, "--set", "prior.optimizer.smoothing=0"],
            "prior.optimizer.smoothing",
        ),
        (vec!["--config", config, "--set", "run.fits=0"], "run.fits"),
        (
            vec!["--config", config, "--set", "run.name=a/b"],
            "run.name",
        ),
        (
            vec!["--config", config, "--set", "method.sigma_h=-1"],
            "method.sigma_h",
        ),
        (
            vec!["--config", config, "--set", "method.kind=\"sac\""],
            "unknown variant `sac`",
        ),
        (vec!["--config", config, "--set", "noequals"], "KEY=VALUE"),
        (vec!["--config", bad_file], "did you mean `env`"),
        (vec!["--config", "no_such_config"], "no_such_config.toml"),
        (vec!["--config", config, "--seed", "minus-one"], "--seed"),
        (
            vec!["--config", config, "--seed", "-1"],
            "run.seed: `-1` is not a whole number",
        ),
        (
            vec!["--config", config, "--set", "bc.objective=\"l2\""],
            "bc.objective: unknown variant `l2`",
        ),
        (vec!["--config", config, "--bogus"], "--bogus"),
        (vec![], "--config"),
        // Each subcommand takes its own kind of file and says which one a file is for.
        (
            vec!["run", "--config", reactive],
            "run it with `train reactive`",
        ),
        (vec!["sweep", "--config", config], "run it with `train run`"),
        (vec!["reactive", "--config", config], "is a run config"),
        (vec!["calibrate", "--config", reactive], "`train calibrate`"),
        (
            vec!["run", "--config", config, "--set", "ppo.clip=2"],
            "ppo.clip",
        ),
        (vec!["run"], "--config"),
    ];
    refused(&dir, &cases);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn each_program_has_its_subcommand_and_the_bare_form_still_runs() {
    let dir = scratch("sub");
    let config = tiny_config(&dir, 1);
    for (i, form) in [vec!["run", "--config"], vec!["--config"]]
        .iter()
        .enumerate()
    {
        let out = dir.join(format!("runs{i}"));
        let status = train()
            .args(form)
            .arg(&config)
            .args(["--quiet", "--out"])
            .arg(&out)
            .current_dir(&dir)
            .status()
            .unwrap();
        assert!(status.success(), "{form:?}");
        let runs: Vec<_> = std::fs::read_dir(&out).unwrap().collect();
        assert_eq!(runs.len(), 1, "{form:?}");
        let run = runs[0].as_ref().unwrap().path();
        assert_eq!(csv_rows(&run).len(), 1, "{form:?}: one fit");
    }
    let help = train().arg("--help").output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    for sub in [
        "run",
        "sweep",
        "plan",
        "job",
        "report",
        "eval",
        "reactive",
        "calibrate",
    ] {
        assert!(
            help.lines().any(|l| l.trim_start().starts_with(sub)),
            "`{sub}` not in --help:\n{help}"
        );
    }
    let help = train().args(["sweep", "--help"]).output().unwrap();
    assert!(help.status.success());
    assert!(String::from_utf8_lossy(&help.stdout).contains("--resume"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn set_reaches_a_list_entry() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/cep_ppo_experts.toml");
    let base = train::RunConfig::load(&path, &[]).unwrap().to_toml();
    let cfg = train::RunConfig::load(&path, &["prior.expert[0].gain=7.5".into()]).unwrap();
    let text = cfg.to_toml();
    assert!(
        text.contains("gain = 7.5") && !base.contains("gain = 7.5"),
        "{text}"
    );
    // Only that entry changed: the rest of the text is the same.
    assert_eq!(text.replace("gain = 7.5", "gain = 4.0"), base);
}

fn csv_rows(run: &Path) -> Vec<String> {
    std::fs::read_to_string(run.join("metrics.csv"))
        .unwrap_or_default()
        .lines()
        .skip(1)
        .map(String::from)
        .collect()
}

#[test]
fn sigint_checkpoints_exits_130_and_the_run_resumes() {
    let dir = scratch("sigint");
    let fits = 400;
    let config = tiny_config(&dir, fits);
    let out = dir.join("runs");
    let child = train()
        .args(["--quiet", "--config"])
        .arg(&config)
        .arg("--out")
        .arg(&out)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait for the first fit's row (the Ctrl-C handler is installed before the run starts).
    let start = Instant::now();
    let run = loop {
        let run = std::fs::read_dir(&out)
            .ok()
            .and_then(|mut d| d.next())
            .map(|e| e.unwrap().path());
        if let Some(run) = run.filter(|r| !csv_rows(r).is_empty()) {
            break run;
        }
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "no fit within 60 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    };
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("resume with"), "{stderr}");
    // The command it prints reuses this binary's profile (a dev build is not sent to a fresh
    // release build).
    let profile = if cfg!(debug_assertions) {
        "cargo run -p train"
    } else {
        "cargo run --release -p train"
    };
    assert!(stderr.contains(profile), "{stderr}");
    // A loadable checkpoint at the fit metrics.csv ends on; every row complete.
    let ckpt = train::latest_checkpoint(&run)
        .unwrap()
        .expect("a checkpoint");
    let ckpt = rl::Checkpoint::from_bytes(&std::fs::read(&ckpt).unwrap()).unwrap();
    let rows = csv_rows(&run);
    assert!(ckpt.fit < fits, "stopped at fit {} of {fits}", ckpt.fit);
    assert_eq!(rows.len(), ckpt.fit);
    for row in &rows {
        // Today's columns and PuckHit's one named scalar.
        assert_eq!(
            row.split(',').count(),
            train::CSV_COLUMNS.len() + 1,
            "{row}"
        );
    }
    assert!(!run.join("summary.json").exists());
    // Resuming finishes the run.
    let output = train()
        .arg("--quiet")
        .arg("--resume")
        .arg(&run)
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert_eq!(csv_rows(&run).len(), fits);
    assert!(run.join("summary.json").is_file());
    std::fs::remove_dir_all(&dir).unwrap();
}
