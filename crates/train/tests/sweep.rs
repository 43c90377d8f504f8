//! A tiny sweep runs every member × seed into its directory and writes returns.png,
//! collisions.png (valid PNGs of the documented size) and summary.md; `report` regenerates the
//! same bytes from the CSVs alone; an interrupted sweep resumes to the runs of an uninterrupted
//! one.

// Tests are exempt from the workspace's 120-line rule (clippy.toml).
#![allow(clippy::too_many_lines)]

mod common;

use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::AtomicBool;

use train::plot::CURVE_SIZE;
use train::{REPORT_FILES, Sweep, report, run_sweep};

fn png_size(path: &Path) -> (u32, u32) {
    let decoder = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    // Not a blank canvas: the curves and text change many pixels.
    let distinct: std::collections::HashSet<&[u8]> = buf[..info.buffer_size()]
        .chunks(info.color_type.samples())
        .collect();
    assert!(
        distinct.len() > 10,
        "{}: {} colours",
        path.display(),
        distinct.len()
    );
    (info.width, info.height)
}

/// A fresh temporary folder with the tiny sweep's configs, and the sweep loaded from it with its
/// output under `<root>/runs`.
fn tiny_sweep(tag: &str) -> (std::path::PathBuf, Sweep) {
    let root = std::env::temp_dir().join(format!("cep-rl-sweep{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    common::write_tiny_sweep(&root.join("configs"));
    let out = root.join("runs");
    let sweep = Sweep::load(&root.join("configs/tiny_sweep.toml"), &[], Some(&out)).unwrap();
    (root, sweep)
}

#[test]
fn tiny_sweep_writes_figures_and_summary_and_report_regenerates_them() {
    let (root, sweep) = tiny_sweep("");
    let out = root.join("runs");
    assert_eq!(sweep.jobs.len(), 6);
    assert_eq!(sweep.file.sweep.name, "tiny_sweep");
    // Seed-major order: every member's first seed before any second seed.
    let order: Vec<(String, u64)> = sweep
        .jobs
        .iter()
        .map(|j| (j.cfg.run.name.clone(), j.cfg.run.seed))
        .collect();
    assert_eq!(order[0], ("cep".into(), 4));
    assert_eq!(order[3], ("cep".into(), 5));
    let fits = Mutex::new(0);
    let dir = run_sweep(
        &sweep,
        "20260101T000000Z",
        &|_, _| *fits.lock().unwrap() += 1,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(*fits.lock().unwrap(), 12);
    assert_eq!(dir, out.join("tiny_sweep__20260101T000000Z"));
    // Each finished run's last checkpoint is evaluated (sweep.eval_episodes = 30, the
    // default) with `train eval`'s numbers, and the statistics score it.
    for name in ["cep", "ppo", "prior"] {
        for seed in [4, 5] {
            let run = dir.join(format!("{name}__seed{seed}__20260101T000000Z"));
            assert!(run.join("summary.json").is_file(), "{}", run.display());
            let (ret, episodes) = train::read_evaluation(&run).expect("an evaluation.json");
            assert_eq!(episodes, 30);
            assert_eq!(ret, train::evaluate(&run, 30).unwrap().episodic_return);
        }
    }
    let statistics = std::fs::read_to_string(dir.join("statistics.csv")).unwrap();
    let deterministic = statistics
        .lines()
        .filter(|l| l.starts_with("deterministic_return,iqm,"))
        .count();
    assert_eq!(deterministic, 3, "{statistics}");
    for png in ["returns.png", "returns_zoom.png", "collisions.png"] {
        assert_eq!(png_size(&dir.join(png)), CURVE_SIZE, "{png}");
    }
    let summary = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    for label in ["CEP-PPO (σ_H = 0.3)", "| PPO |", "| prior |"] {
        assert!(summary.contains(label), "{label} missing from\n{summary}");
    }
    // CEP-PPO's row: 2 seeds, 2 fits, 0 training collisions.
    let cep_row = summary
        .lines()
        .find(|l| l.starts_with("| CEP-PPO"))
        .unwrap();
    let cells: Vec<&str> = cep_row.split('|').map(str::trim).collect();
    let members = header(&summary, "| member | method");
    let at = |name: &str| cells[col(&members, name)];
    assert_eq!(
        (at("seeds"), at("fits"), at("training collisions")),
        ("2", "2", "0"),
        "{cep_row}"
    );
    // The per-run table: one row per member × seed, its numbers read off that run's CSV.
    let per_run_text = summary
        .split("## Per run")
        .nth(1)
        .expect("a per-run table")
        .split("## Named scalars")
        .next()
        .expect("text before the named scalars");
    let h = header(per_run_text, "| member | seed");
    let per_run: Vec<Vec<String>> = per_run_text
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| member") && !l.starts_with("|---"))
        .map(|l| l.split('|').map(|c| c.trim().to_string()).collect())
        .collect();
    assert_eq!(per_run.len(), 6);
    for row in &per_run {
        let cell = |name: &str| row[col(&h, name)].as_str();
        let name = match row[1].as_str() {
            l if l.starts_with("CEP-PPO") => "cep",
            "PPO" => "ppo",
            _ => "prior",
        };
        let run = dir.join(format!("{name}__seed{}__20260101T000000Z", cell("seed")));
        let rows: Vec<Vec<f64>> = std::fs::read_to_string(run.join("metrics.csv"))
            .unwrap()
            .lines()
            .skip(1)
            .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
            .collect();
        let (ret, coll, eps) = (
            train::column("episodic_return").unwrap(),
            train::column("collisions_per_episode").unwrap(),
            train::column("episodes").unwrap(),
        );
        let last = &rows[rows.len() - 1];
        assert_eq!(cell("fits"), rows.len().to_string());
        assert_eq!(cell("first-fit return"), format!("{:.1}", rows[0][ret]));
        assert_eq!(cell("final return"), format!("{:.1}", last[ret]), "{row:?}");
        // PuckHit logs the untouched return of each fit's own episodes.
        let untouched = last[train::column("untouched_return").unwrap()];
        assert!(untouched.is_finite() && untouched < 0.0, "{row:?}");
        assert_eq!(
            cell("final-fit untouched return"),
            format!("{untouched:.1}"),
            "{row:?}"
        );
        let contacts: f64 = rows.iter().map(|r| r[coll] * r[eps]).sum();
        let contacts = format!("{:.0}", contacts.round());
        assert_eq!(cell("training collisions"), contacts, "{row:?}");
        if name == "cep" {
            let c = (cell("training collisions"), cell("fits with a collision"));
            assert_eq!(c, ("0", "0"), "{row:?}");
        }
    }

    // The named scalars: PuckHit's per-step `mean_puck_target_distance` for every member.
    let named = summary
        .split("## Named scalars")
        .nth(1)
        .expect("a named-scalars table")
        .split("## Statistics")
        .next()
        .unwrap();
    assert!(
        named.contains("| member | mean_puck_target_distance"),
        "{named}"
    );
    let named_rows = named
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| member"))
        .count();
    assert_eq!(named_rows, 3, "{named}");

    // `report` regenerates the same files from the CSVs, checkpoints gone.
    let before: Vec<Vec<u8>> = REPORT_FILES
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    // The zoom is its own figure: the second fit alone sets its axis.
    assert_ne!(before[0], before[1]);
    for f in REPORT_FILES {
        std::fs::remove_file(dir.join(f)).unwrap();
    }
    for entry in std::fs::read_dir(&dir).unwrap() {
        let ckpts = entry.unwrap().path().join("checkpoints");
        if ckpts.is_dir() {
            std::fs::remove_dir_all(ckpts).unwrap();
        }
    }
    let md = report(&dir).unwrap();
    let after: Vec<Vec<u8>> = REPORT_FILES
        .iter()
        .map(|f| std::fs::read(dir.join(f)).unwrap())
        .collect();
    let summary_md = REPORT_FILES
        .iter()
        .position(|f| *f == "summary.md")
        .unwrap();
    assert_eq!(md.as_bytes(), &after[summary_md][..]);
    assert!(before == after, "report changed the figures or the table");
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn bad_sweeps_name_the_key() {
    let root = std::env::temp_dir().join(format!("cep-rl-badsweep-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    common::write_tiny_sweep(&root);
    let member = "[[member]]\nname = \"a\"\nconfig = \"tiny_ppo\"\n";
    let cases = [
        (
            format!("[sweep]\nsedes = [1]\n{member}"),
            "sweep.sedes",
            "sweep.seeds",
        ),
        (
            format!("[sweep]\nseeds = []\n{member}"),
            "sweep.seeds",
            "at least one",
        ),
        (
            format!("[sweep]\nseeds = [1, 1]\n{member}"),
            "sweep.seeds",
            "twice",
        ),
        ("[sweep]\nseeds = [1]\n".to_string(), "member", "[[member]]"),
        (
            format!("[sweep]\n{member}{member}"),
            "member[1].name",
            "unique",
        ),
        (
            "[sweep]\n[[member]]\nname = \"a\"\nconfig = \"nope\"\n".to_string(),
            "member[0].config",
            "cannot read",
        ),
        (
            "[sweep]\n[[member]]\nname = \"a\"\nconfig = \"tiny_ppo\"\nlabl = \"x\"\n".into(),
            "member.labl",
            "member.label",
        ),
        (
            "[sweep]\n[[member]]\nname = \"a\"\nconfig = \"tiny_ppo\"\nset = [\"ppo.clip=3\"]\n"
                .into(),
            "ppo.clip",
            "member `a`",
        ),
        (
            "[sweep]\nset = [\"ppo.lr_actr=1\"]\n[[member]]\nname = \"a\"\nconfig = \"tiny_ppo\"\n"
                .into(),
            "ppo.lr_actr",
            "ppo.lr_actor",
        ),
    ];
    for (text, key, hint) in cases {
        let err = Sweep::from_toml(&text, "s", &root, &[], None).unwrap_err();
        assert_eq!(err.key, key, "{text}\n{err}");
        assert!(err.to_string().contains(hint), "{text}\n{err}");
    }
    // A declared score is part of the sweep file (and of the sweep.toml it saves); a key of
    // its own misspelt, or a direction other than higher or lower, is named.
    let scored = |score: &str| format!("[sweep]\n[[sweep.score]]\n{score}\n{member}");
    let sweep = Sweep::from_toml(
        &scored("column = \"final_distance\"\nbetter = \"lower\""),
        "s",
        &root,
        &[],
        None,
    )
    .unwrap();
    assert_eq!(sweep.file.sweep.score[0].column, "final_distance");
    assert_eq!(sweep.file.sweep.score[0].better, train::Better::Lower);
    let saved = toml::to_string(&sweep.file).unwrap();
    assert!(saved.contains("[[sweep.score]]"), "{saved}");
    for bad in [
        "colum = \"final_distance\"\nbetter = \"lower\"",
        "column = \"final_distance\"\nbetter = \"smaller\"",
    ] {
        let err = Sweep::from_toml(&scored(bad), "s", &root, &[], None).unwrap_err();
        assert!(err.to_string().contains("sweep"), "{bad}\n{err}");
        assert!(
            err.to_string().contains("colum") || err.to_string().contains("smaller"),
            "{bad}\n{err}"
        );
    }
    std::fs::remove_dir_all(&root).unwrap();
}

#[test]
fn an_interrupted_sweep_resumes_to_the_same_runs() {
    use std::sync::atomic::Ordering;
    let (root, sweep) = tiny_sweep("-resume");
    let whole = run_sweep(&sweep, "A", &|_, _| {}, &AtomicBool::new(false)).unwrap();

    let stop = AtomicBool::new(false);
    let err = run_sweep(
        &sweep,
        "B",
        &|_, _| stop.store(true, Ordering::SeqCst),
        &stop,
    )
    .unwrap_err();
    let train::TrainError::SweepInterrupted {
        dir, not_started, ..
    } = err
    else {
        panic!("{err}")
    };
    assert!(not_started >= 4, "{not_started} runs not started");
    assert!(!dir.join("summary.md").exists());
    let (again, stamp) = train::open_sweep(&dir).unwrap();
    assert_eq!(stamp, "B");
    assert_eq!(
        again.jobs, sweep.jobs,
        "sweep.toml reproduces every run config"
    );
    train::resume_sweep(&again, &dir, &stamp, &|_, _| {}, &AtomicBool::new(false)).unwrap();
    assert!(dir.join("summary.md").is_file() && dir.join("returns.png").is_file());
    for name in ["cep", "ppo", "prior"] {
        for seed in [4, 5] {
            let a = whole.join(format!("{name}__seed{seed}__A"));
            let b = dir.join(format!("{name}__seed{seed}__B"));
            assert_eq!(
                common::learning_rows(&b),
                common::learning_rows(&a),
                "{name} seed {seed}"
            );
        }
    }
    std::fs::remove_dir_all(&root).unwrap();
}

/// The cells of the first table header line of `md` that starts with `start`.
fn header(md: &str, start: &str) -> Vec<String> {
    md.lines()
        .find(|l| l.starts_with(start))
        .unwrap_or_else(|| panic!("no header `{start}` in\n{md}"))
        .split('|')
        .map(|c| c.trim().to_string())
        .collect()
}

/// The index of the column `name` in `header`'s cells.
fn col(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column `{name}` in {header:?}"))
}
