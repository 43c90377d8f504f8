//! A run's config is resolved once into what runs, from the file on: loading it types its `[env]`
//! table once and builds one probe env for the spaces, and the run builds its 20 training envs
//! from that and types nothing again.

#[allow(dead_code)]
#[path = "../examples/custom_task.rs"]
mod custom_task;

use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use custom_task::{Reach2d, Reach2dConfig};
use serde::{Deserialize, Deserializer, Serialize};

/// How many times a `[env]` table became a config.
static TYPED: AtomicUsize = AtomicUsize::new(0);
/// How many envs were built.
static BUILT: AtomicUsize = AtomicUsize::new(0);

/// custom_task.rs's config, counting each time it is typed.
#[derive(Default, Serialize)]
#[serde(transparent)]
struct Counted(Reach2dConfig);

impl<'de> Deserialize<'de> for Counted {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        TYPED.fetch_add(1, Ordering::SeqCst);
        Reach2dConfig::deserialize(d).map(Counted)
    }
}

#[test]
fn a_run_types_its_env_config_once() {
    train::register_env("reach_2d_counted", |c: &Counted, seed| {
        BUILT.fetch_add(1, Ordering::SeqCst);
        Reach2d::new(&c.0, seed)
    });
    let out = std::env::temp_dir().join(format!("cep-rl-resolved-once-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/custom_task.toml");
    let sets = [
        "env.name=\"reach_2d_counted\"".to_string(),
        "run.fits=1".into(),
        format!("run.out_dir={:?}", out.display().to_string()),
    ];
    let (typed, built) = (TYPED.load(Ordering::SeqCst), BUILT.load(Ordering::SeqCst));
    let cfg = train::RunConfig::load(&path, &sets).unwrap();
    assert_eq!(cfg.ppo.num_envs, 20);
    assert_eq!(
        BUILT.load(Ordering::SeqCst) - built,
        1,
        "loading builds one probe env"
    );
    let dir = train::run(&cfg, "A", |_| {}, &AtomicBool::new(false)).unwrap();
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    assert_eq!(train::metrics_rows(&metrics).len(), 1);
    assert_eq!(
        TYPED.load(Ordering::SeqCst) - typed,
        1,
        "loading and running typed its [env] table more than once"
    );
    assert_eq!(
        BUILT.load(Ordering::SeqCst) - built,
        21,
        "the run built more than its 20 envs beside the probe"
    );
    let _ = std::fs::remove_dir_all(&out);
}
