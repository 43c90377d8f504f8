//! A tiny config trains end to end in seconds and leaves every artefact: the resolved config,
//! metrics.csv with the documented columns and one row per fit, TensorBoard scalars equal to
//! the CSV's, a checkpoint, summary.json, and an evaluation picture.

// Tests are exempt from the workspace's 120-line rule (clippy.toml).
#![allow(clippy::too_many_lines)]

mod common;

use std::path::PathBuf;

use std::sync::atomic::AtomicBool;

use train::{CSV_COLUMNS, RunConfig, run};

fn tiny() -> String {
    [
        r#"
[run]
name = "tiny"
seed = 3
fits = 2
checkpoint_every = 1
keep_checkpoints = 1

[method]
kind = "cep_ppo_learned"

"#,
        common::SMALL_LEARNER,
    ]
    .concat()
}

/// A minimal TFRecord + protobuf reader: the (tag, step, simple_value) of every scalar in a
/// TensorBoard event file, each record's two checksums checked. Records are `len: u64,
/// crc(len): u32, data, crc(data): u32`; data is
/// an `Event` (step = field 2, summary = field 5) whose `Summary` holds `Value`s (tag = field 1,
/// simple_value = field 2).
fn read_scalars(mut bytes: &[u8]) -> Vec<(String, i64, f32)> {
    fn varint(b: &mut &[u8]) -> u64 {
        let mut v = 0u64;
        for shift in (0..64).step_by(7) {
            let byte = b[0];
            *b = &b[1..];
            v |= u64::from(byte & 0x7f) << shift;
            if byte & 0x80 == 0 {
                break;
            }
        }
        v
    }
    /// (field number, wire type, payload) of each field of a message.
    fn fields(mut b: &[u8]) -> Vec<(u64, u64, Vec<u8>)> {
        let mut out = Vec::new();
        while !b.is_empty() {
            let key = varint(&mut b);
            let (field, wire) = (key >> 3, key & 7);
            let payload = match wire {
                0 => varint(&mut b).to_le_bytes().to_vec(),
                1 => {
                    let p = b[..8].to_vec();
                    b = &b[8..];
                    p
                }
                2 => {
                    let n = varint(&mut b) as usize;
                    let p = b[..n].to_vec();
                    b = &b[n..];
                    p
                }
                5 => {
                    let p = b[..4].to_vec();
                    b = &b[4..];
                    p
                }
                w => panic!("unexpected wire type {w}"),
            };
            out.push((field, wire, payload));
        }
        out
    }
    /// TFRecord's masked CRC-32C (Castagnoli, reflected polynomial 0x82F63B78).
    fn masked_crc(data: &[u8]) -> u32 {
        let mut crc = !0u32;
        for &byte in data {
            crc ^= u32::from(byte);
            for _ in 0..8 {
                crc = if crc & 1 == 1 {
                    (crc >> 1) ^ 0x82F6_3B78
                } else {
                    crc >> 1
                };
            }
        }
        let crc = !crc;
        crc.rotate_right(15).wrapping_add(0xa282_ead8)
    }
    let word = |b: &[u8]| u32::from_le_bytes(b[..4].try_into().unwrap());
    let mut scalars = Vec::new();
    while !bytes.is_empty() {
        let len = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        assert_eq!(
            word(&bytes[8..12]),
            masked_crc(&bytes[..8]),
            "length checksum"
        );
        let data = &bytes[12..12 + len];
        assert_eq!(word(&bytes[12 + len..]), masked_crc(data), "data checksum");
        bytes = &bytes[12 + len + 4..];
        let event = fields(data);
        let step = event
            .iter()
            .find(|f| f.0 == 2)
            .map_or(0, |f| i64::from_le_bytes(f.2[..8].try_into().unwrap()));
        for summary in event.iter().filter(|f| f.0 == 5) {
            for value in fields(&summary.2).into_iter().filter(|f| f.0 == 1) {
                let value = fields(&value.2);
                let tag = value.iter().find(|f| f.0 == 1).expect("a tag");
                let simple = value
                    .iter()
                    .find(|f| f.0 == 2 && f.1 == 5)
                    .expect("a scalar");
                scalars.push((
                    String::from_utf8(tag.2.clone()).unwrap(),
                    step,
                    f32::from_le_bytes(simple.2[..4].try_into().unwrap()),
                ));
            }
        }
    }
    scalars
}

fn out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("cep-rl-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn tiny_run_leaves_every_artefact() {
    let out = out_dir("e2e");
    let cfg = RunConfig::from_toml(
        &tiny(),
        &[format!("run.out_dir={:?}", out.display().to_string())],
    )
    .unwrap();
    let mut seen = 0;
    let dir = run(
        &cfg,
        "20260101T000000Z",
        |_| seen += 1,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert_eq!(seen, 2);
    assert_eq!(dir, out.join("tiny__seed3__20260101T000000Z"));
    let resolved = RunConfig::load(&dir.join("config.toml"), &[]).unwrap();
    assert_eq!(resolved.config(), cfg.config());
    let csv = std::fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let mut lines = csv.lines();
    // Today's columns, then the task's named scalars (PuckHit's `StepStats::scalars`), then
    // the learner's (the learned head's deterministic σ_H).
    let header = format!(
        "{},mean_puck_target_distance,policy_sigma_h",
        CSV_COLUMNS.join(",")
    );
    assert_eq!(lines.next().unwrap(), header);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 2);
    assert!(rows.iter().all(|r| r.len() == CSV_COLUMNS.len() + 2));
    // The mean over every step of the puck–target distance: a distance on the table, and not
    // the episodes' final one.
    let mean_distance = rows[1][CSV_COLUMNS.len()];
    assert!(
        mean_distance > 0.0 && mean_distance < 2.5,
        "{mean_distance}"
    );
    assert_ne!(
        mean_distance,
        rows[1][train::column("final_distance").unwrap()]
    );
    assert_eq!(rows[1][1], 400.0, "env_steps after two fits");
    // CEP-PPO's hard constraint: no table collision in any training episode.
    assert!(rows.iter().all(|r| r[5] == 0.0), "collisions {rows:?}");
    // The arm's joints (the default robot) were read on every step: the fit's largest speed and
    // angle against KUKA's limits are logged, the arm moved, and stayed inside them.
    for name in ["max_joint_speed_ratio", "max_joint_angle_ratio"] {
        let v: Vec<f64> = rows
            .iter()
            .map(|r| r[train::column(name).unwrap()])
            .collect();
        assert!(v.iter().all(|&x| x > 0.0 && x <= 1.0), "{name} {v:?}");
    }
    let ckpts: Vec<_> = std::fs::read_dir(dir.join("checkpoints"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(ckpts, vec![std::ffi::OsString::from("fit_000002.ckpt")]);
    let ckpt = std::fs::read(dir.join("checkpoints/fit_000002.ckpt")).unwrap();
    assert_eq!(rl::Checkpoint::from_bytes(&ckpt).unwrap().fit, 2);
    let events: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.starts_with("events.out.tfevents"))
        .collect();
    assert_eq!(events.len(), 1, "one TensorBoard event file: {events:?}");
    // Every finite value of every logged column is in the event file at step = env_steps, and
    // nothing else is.
    let scalars = read_scalars(&std::fs::read(dir.join(&events[0])).unwrap());
    let mut expected = Vec::new();
    for row in &rows {
        for (tag, name) in train::TENSORBOARD_TAGS {
            let v = row[train::column(name).unwrap()];
            if v.is_finite() {
                expected.push((tag.to_string(), row[1] as i64, v as f32));
            }
        }
        // The named scalars' columns under `task/<name>`.
        for (k, name) in ["mean_puck_target_distance", "policy_sigma_h"]
            .iter()
            .enumerate()
        {
            let v = row[CSV_COLUMNS.len() + k];
            expected.push((format!("task/{name}"), row[1] as i64, v as f32));
        }
    }
    assert!(expected.len() >= 2 * 12, "{expected:?}");
    // The named reward terms are logged too, and per episode they add up to its return (each
    // env runs exactly one episode per fit here).
    let (terms, mut got): (Vec<_>, Vec<_>) = scalars
        .iter()
        .cloned()
        .partition(|s| s.0.starts_with("rewards/"));
    for row in &rows {
        let step = row[1] as i64;
        let of = |tag: &str| {
            terms
                .iter()
                .find(|t| t.0 == tag && t.1 == step)
                .map(|t| t.2)
        };
        let (distance, table) = (
            of("rewards/distance").unwrap(),
            of("rewards/table").unwrap(),
        );
        let ret = row[train::column("episodic_return").unwrap()];
        assert!(distance < 0.0 && table <= 0.0, "{distance} {table}");
        assert!(
            ((distance + table) as f64 - ret).abs() < 1e-3 * ret.abs(),
            "{distance} + {table} vs {ret}"
        );
    }
    got.sort_by(|a, b| a.partial_cmp(b).unwrap());
    expected.sort_by(|a, b| a.partial_cmp(b).unwrap());
    assert_eq!(got, expected);
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["fits"], 2);
    assert_eq!(summary["env_steps"], 400);
    // The checkpoint evaluates: CEP-PPO's deterministic policy keeps off the table too.
    let eval = train::evaluate(&dir, 2).unwrap();
    assert_eq!(eval.episodes, 2);
    assert_eq!(eval.collisions_per_episode, 0.0);
    assert!(eval.episodic_return.is_finite() && eval.final_distance.is_finite());
    let png = dir.join("episode.png");
    let first = train::render_episode(&dir, &png).unwrap();
    assert_eq!(first.episodes, 1);
    let info = png::Decoder::new(std::fs::File::open(&png).unwrap())
        .read_info()
        .unwrap()
        .info()
        .clone();
    assert_eq!(info.width, train::plot::EPISODE_WIDTH);
    assert!(
        info.height > 300 && info.height < info.width,
        "{}",
        info.height
    );
    // The same stamp again (two runs in the same second) runs beside it, numbered, instead of
    // overwriting it.
    let before = std::fs::read(dir.join("metrics.csv")).unwrap();
    let again = run(&cfg, "20260101T000000Z", |_| {}, &AtomicBool::new(false)).unwrap();
    assert_eq!(
        again.file_name().unwrap().to_str().unwrap(),
        format!("{}_2", dir.file_name().unwrap().to_str().unwrap())
    );
    assert_eq!(std::fs::read(dir.join("metrics.csv")).unwrap(), before);
    std::fs::remove_dir_all(&out).unwrap();
}
