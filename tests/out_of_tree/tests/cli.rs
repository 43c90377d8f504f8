//! push_ball trains, resumes and evaluates through this crate's own `pusher` binary (`train`'s
//! command line with its registrations), as a user of cep-rl runs their extension.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn pusher(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pusher"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args(args)
        .output()
        .unwrap()
}

/// Runs `pusher` with `args` into `out` and returns its one run directory.
fn run_into(out: &Path, args: &[&str]) -> PathBuf {
    let o = out.display().to_string();
    let mut all = vec!["--config", "pusher.toml", "--quiet", "--out", &o];
    all.extend(args);
    let done = pusher(&all);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let runs: Vec<PathBuf> = std::fs::read_dir(out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(runs.len(), 1, "{runs:?}");
    runs[0].clone()
}

/// metrics.csv's column `name`, fit by fit.
fn column(dir: &Path, name: &str) -> Vec<f64> {
    let table = train::MetricsTable::read(dir).unwrap();
    table.column(name).unwrap_or_else(|e| panic!("{e}"))
}

/// metrics.csv without its timing columns (`mean_sigma_h` included: the composers keep a
/// running sum of σ_H and a fit's mean is a difference of two sums, which a resumed run's
/// composers, continuing from the checkpoint's sums, round as the uninterrupted run's).
fn learning(dir: &Path) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    text.lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .zip(&header)
                .filter(|(_, h)| !train::TIMING_COLUMNS.contains(h))
                .map(|(v, _)| v.to_string())
                .collect()
        })
        .collect()
}

#[test]
fn push_ball_trains_resumes_and_evaluates_through_its_own_binary() {
    let out = std::env::temp_dir().join(format!("pusher-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    // The prior alone pushes the ball: every episode starts it 0.25 m or more from its goal
    // (src/task.rs), and a ball the pusher never touched would stay there.
    let prior = run_into(
        &out.join("prior"),
        &["--set", "method.kind=\"prior\"", "--set", "run.fits=1"],
    );
    assert!(column(&prior, "final_distance")[0] < 0.15);
    assert!(column(&prior, "ball_travel")[0] > 0.1);
    // CEP-PPO with the declared push_through expert: its per-step and per-episode metrics are
    // columns of metrics.csv.
    let whole = run_into(&out.join("whole"), &[]);
    assert_eq!(column(&whole, "env_steps"), [480.0, 960.0, 1440.0]);
    assert!(
        column(&whole, "pusher_ball_gap")
            .iter()
            .all(|g| g.is_finite() && *g > -0.01)
    );
    assert!(column(&whole, "ball_travel").iter().all(|t| *t > 0.0));
    // summary.json holds both by name, at their last fit's values.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("summary.json")).unwrap())
            .unwrap();
    for name in ["pusher_ball_gap", "ball_travel"] {
        assert_eq!(
            summary["final_scalars"][name].as_f64(),
            column(&whole, name).last().copied(),
            "{name}"
        );
    }
    let recorded = std::fs::read_to_string(whole.join("config.toml")).unwrap();
    assert!(recorded.contains("kind = \"push_through\""), "{recorded}");
    // Two fits, then extended to three from its checkpoint: the bits of the three-fit run.
    let short = run_into(&out.join("short"), &["--set", "run.fits=2"]);
    let dir = short.display().to_string();
    let resumed = pusher(&["--quiet", "--resume", &dir, "--fits", "3"]);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert_eq!(learning(&short), learning(&whole));
    // `pusher eval` builds the learner and the prior from the run directory.
    let whole_dir = whole.display().to_string();
    let eval = pusher(&["eval", &whole_dir, "--episodes", "2"]);
    assert!(
        eval.status.success(),
        "{}",
        String::from_utf8_lossy(&eval.stderr)
    );
    let (ret, episodes) = train::read_evaluation(&whole).expect("an evaluation.json");
    assert_eq!(episodes, 2);
    assert!(ret.is_finite());
    // The crate's learner through the same lifecycle, its own scalar logged beside the task's.
    let climb = run_into(
        &out.join("climb"),
        &["--set", "learner.kind=\"hill_climb\""],
    );
    assert_eq!(column(&climb, "env_steps"), [240.0, 480.0, 720.0]);
    // Its own scalar (`record_scalar`) is a column of the same file.
    assert_eq!(column(&climb, "accepted").len(), 3);
    assert!(column(&climb, "ball_travel").iter().all(|t| *t > 0.0));
    // A misspelt key of the crate's env or expert is refused, named, and nothing is written.
    for (set, named) in [
        ("env.max_sped=1", "env.max_speed"),
        ("prior.expert[0].behnd=0.1", "behind"),
    ] {
        let bad = out.join("bad");
        let o = bad.display().to_string();
        let refused = pusher(&[
            "--config",
            "pusher.toml",
            "--quiet",
            "--out",
            &o,
            "--set",
            set,
        ]);
        assert_eq!(refused.status.code(), Some(2), "{set}");
        let err = String::from_utf8_lossy(&refused.stderr);
        assert!(err.contains(named), "{set}: {err}");
        assert!(!bad.exists() || std::fs::read_dir(&bad).unwrap().next().is_none());
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// A sweep of this crate's task reports its metrics by name: summary.md's Named-scalars table
/// has both (and the learned Σ_H head's `policy_sigma_h`), the declared `[[sweep.score]]` scores `ball_travel` with intervals in
/// statistics.csv, and every run's summary.json holds their last values.
#[test]
fn a_sweep_reports_the_tasks_metrics_by_name_and_scores_one() {
    let out = std::env::temp_dir().join(format!("pusher-sweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let o = out.display().to_string();
    let done = pusher(&["--config", "pusher_sweep.toml", "--quiet", "--out", &o]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let sweeps: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("sweep.toml").is_file())
        .collect();
    assert_eq!(sweeps.len(), 1, "{sweeps:?}");
    let dir = &sweeps[0];
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    let named = md
        .split("## Named scalars")
        .nth(1)
        .expect("a named-scalars table");
    let header = named
        .lines()
        .find(|l| l.starts_with("| member |"))
        .expect("its header");
    for name in ["pusher_ball_gap", "ball_travel", "policy_sigma_h"] {
        assert!(header.contains(&format!("| {name} |")), "{header}");
    }
    assert!(
        md.contains("### final-fit `ball_travel` (sweep.score)"),
        "{md}"
    );
    let stats = std::fs::read_to_string(dir.join("statistics.csv")).unwrap();
    let scored: Vec<&str> = stats
        .lines()
        .filter(|l| l.starts_with("final_ball_travel,"))
        .collect();
    // mean and IQM for each of two members, and their probability of improvement.
    assert_eq!(scored.len(), 5, "{stats}");
    let mut runs = 0;
    for run in std::fs::read_dir(dir).unwrap().map(|e| e.unwrap().path()) {
        let Ok(text) = std::fs::read_to_string(run.join("summary.json")) else {
            continue;
        };
        let summary: serde_json::Value = serde_json::from_str(&text).unwrap();
        let travel = column(&run, "ball_travel");
        assert_eq!(
            summary["final_scalars"]["ball_travel"].as_f64(),
            travel.last().copied()
        );
        runs += 1;
    }
    assert_eq!(runs, 4);
    std::fs::remove_dir_all(&out).unwrap();
}
