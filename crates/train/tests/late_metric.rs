//! A task metric first reported after fit 0 is kept: metrics.csv gains its column when it first
//! appears, the rows before holding NaN (SB3's logger takes a key whenever it is first recorded).

#[allow(dead_code)]
#[path = "../examples/custom_task.rs"]
mod custom_task;

use std::path::Path;
use std::sync::atomic::AtomicBool;

use custom_task::{Reach2d, Reach2dConfig};
use env::{ActionError, BoxSpace, Env, Step, StepStats};

/// reach_2d, whose steps report the scalar `late` from its second episode on.
struct Late {
    inner: Reach2d,
    episodes: usize,
}

#[derive(Debug, Clone)]
struct LateInfo<I> {
    inner: I,
    late: bool,
}

impl<I: StepStats> StepStats for LateInfo<I> {
    fn collision(&self) -> bool {
        self.inner.collision()
    }
    fn distance(&self) -> Option<f64> {
        self.inner.distance()
    }
    fn scalars(&self) -> Vec<(&'static str, f64)> {
        if self.late {
            vec![("late", 1.0)]
        } else {
            Vec::new()
        }
    }
}

impl Env for Late {
    type Info = LateInfo<<Reach2d as Env>::Info>;
    fn observation_space(&self) -> &BoxSpace {
        self.inner.observation_space()
    }
    fn action_space(&self) -> &BoxSpace {
        self.inner.action_space()
    }
    fn reset(&mut self, seed: Option<u64>) -> Vec<f64> {
        self.episodes += 1;
        self.inner.reset(seed)
    }
    fn step(&mut self, action: &[f64]) -> Result<Step<Self::Info>, ActionError> {
        let s = self.inner.step(action)?;
        Ok(Step {
            obs: s.obs,
            reward: s.reward,
            terminated: s.terminated,
            truncated: s.truncated,
            info: LateInfo {
                inner: s.info,
                late: self.episodes > 1,
            },
        })
    }
}

#[test]
fn a_metric_first_reported_in_fit_1_gets_its_column_then() {
    train::register_env("reach_2d_late", |c: &Reach2dConfig, seed| {
        Ok(Late {
            inner: Reach2d::new(c, seed)?,
            episodes: 0,
        })
    });
    let out = std::env::temp_dir().join(format!("cep-rl-late-metric-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/custom_task.toml");
    // One episode per env per fit (20 envs × 100 steps): fit 0's steps are every env's first
    // episode, fit 1's their second.
    let sets = [
        "env.name=\"reach_2d_late\"".to_string(),
        "method.kind=\"ppo\"".into(),
        "run.fits=2".into(),
        format!("run.out_dir={:?}", out.display().to_string()),
    ];
    let cfg = train::RunConfig::load(&path, &sets).unwrap();
    let dir = train::run(&cfg, "A", |_| {}, &AtomicBool::new(false)).unwrap();
    let text = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(header.last(), Some(&"late"), "{header:?}");
    assert_eq!(train::metrics_column(&text, "late"), Some(header.len() - 1));
    assert_eq!(header.len(), train::CSV_COLUMNS.len() + 1);
    let rows = train::metrics_rows(&text);
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    assert!(
        rows[0][header.len() - 1].is_nan(),
        "fit 0 reported no `late`"
    );
    assert_eq!(rows[1][header.len() - 1], 1.0);
    // The fixed columns of fit 0 were kept as written.
    assert_eq!(rows[0][train::column("fit").unwrap()], 0.0);
    assert!(rows[0][train::column("episodic_return").unwrap()].is_finite());
    let _ = std::fs::remove_dir_all(&out);
}
