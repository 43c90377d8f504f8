//! Scene families, the committed calibration, and the failure causes of an episode.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use reactive::Sphere;
use reactive::benchmark::scene::{Failure, FinalMotion, Scene};
use reactive::family::Family;

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

fn sorted(mut s: Vec<Sphere>) -> Vec<[i64; 4]> {
    let mut keys: Vec<[i64; 4]> = s
        .drain(..)
        .map(|o| {
            let q = |v: f64| (v * 1e6).round() as i64;
            [q(o.center[0]), q(o.center[1]), q(o.center[2]), q(o.radius)]
        })
        .collect();
    keys.sort_unstable();
    keys
}

/// A built-in scene, read from its file (crates/arm/scenes/) like a user's.
fn scene(file: &str) -> Scene {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../arm/scenes");
    let text = std::fs::read_to_string(dir.join(file)).unwrap();
    let parsed = Scene::parse(&text, file).unwrap();
    let builtin = Scene::builtin(file.trim_end_matches(".toml")).unwrap();
    assert_eq!(
        builtin.resolve(file).unwrap(),
        parsed,
        "{file}: the built-in scene is the file's"
    );
    parsed
}

/// Five of the hard scenes are members of their families (family.rs's module docs): the
/// generators lay out the same spheres.
#[test]
fn the_hard_scenes_are_family_members() {
    let cases = [
        (
            "one_obstacle.toml",
            Family::OneSphere {
                radius: 0.1,
                offset: 0.05,
            },
        ),
        (
            "cross.toml",
            Family::Cross {
                spacing: 0.1,
                offset: 0.05,
            },
        ),
        (
            "double_cross.toml",
            Family::DoubleCross {
                spacing: 0.1,
                offset: 0.05,
            },
        ),
        (
            "cage_i.toml",
            Family::CageI {
                size: 0.6,
                radius: 0.05,
            },
        ),
        (
            "cage_ii.toml",
            Family::CageIi {
                size: 0.64,
                radius: 0.05,
            },
        ),
    ];
    for (file, family) in cases {
        let hard = scene(file);
        assert_eq!(
            sorted(family.obstacles(hard.target)),
            sorted(hard.obstacles.clone()),
            "{file}"
        );
    }
    // 3 Obstacles: the layout at offset 0, with its first sphere larger.
    let hard = scene("three_obstacles.toml");
    let member = Family::ThreeSpheres {
        radius: 0.07,
        offset: 0.0,
    }
    .obstacles(hard.target);
    let centres = |s: &[Sphere]| sorted(s.iter().map(|o| Sphere { radius: 0.0, ..*o }).collect());
    assert_eq!(centres(&member), centres(&hard.obstacles));
}

#[test]
fn family_scene_files_resolve_and_bad_ones_name_the_key() {
    let head = "name = \"X\"\ntarget = [0.45, 0.45, 0.45]\ntarget_rpy = [0.0, 0.0, 0.0]\n";
    let ok = Scene::parse(
        &format!("{head}[family]\nkind = \"cage_ii\"\nsize = 0.5\nradius = 0.05\n"),
        "s",
    )
    .unwrap();
    assert_eq!(ok.obstacles.len(), 20);
    // Every cage sphere is half a size from the target along each axis it is off.
    for o in &ok.obstacles {
        for (c, t) in o.center.iter().zip(ok.target) {
            let d = (c - t).abs();
            assert!(d < 1e-12 || (d - 0.25).abs() < 1e-12, "{o:?}");
        }
    }
    let cases = [
        (
            "[family]\nkind = \"cross\"\nspacing = -0.1\noffset = 0.0\n",
            "s.family.spacing",
        ),
        (
            "[family]\nkind = \"cross\"\nspacing = 0.1\noffset = 0.9\n",
            "s.family.offset",
        ),
        ("[family]\nkind = \"cross\"\nspacing = 0.1\n", "offset"),
        (
            "[family]\nkind = \"crosss\"\nspacing = 0.1\noffset = 0.0\n",
            "cross",
        ),
        (
            "[family]\nkind = \"one_sphere\"\nradius = 0.1\noffset = 0.0\n[[obstacle]]\ncenter = [0.0, 0.0, 0.0]\nradius = 0.1\n",
            "s.family",
        ),
    ];
    for (body, key) in cases {
        let err = Scene::parse(&format!("{head}{body}"), "s").unwrap_err();
        assert!(err.to_string().contains(key), "{body}: {err}");
    }
}

/// docs/reactive/calibration/candidates.csv chose, per environment, the member with the least
/// distance to the paper's rates (recomputed here from the rates and the calibration config),
/// and configs/reactive/calibrated/ holds exactly those members.
#[test]
fn the_committed_calibrated_scenes_are_the_calibrations_choice() {
    let cal: toml::Table = toml::from_str(
        &std::fs::read_to_string(configs().join("reactive_calibration.toml")).unwrap(),
    )
    .unwrap();
    let c = cal["calibration"].as_table().unwrap();
    let paper = |k: &str| -> Vec<f64> {
        c[k].as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_float().unwrap())
            .collect()
    };
    let (rmp, apf) = (paper("paper_rmp"), paper("paper_apf"));
    let names: Vec<String> = c["environment"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap().to_string())
        .collect();
    let csv = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../docs/reactive/calibration/candidates.csv"),
    )
    .unwrap();
    let mut best: BTreeMap<String, (f64, String)> = BTreeMap::new();
    let mut chosen: BTreeMap<String, String> = BTreeMap::new();
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let e = names
            .iter()
            .position(|n| n == f[0])
            .expect("a configured environment");
        if f[5].is_empty() {
            continue; // no start clears this member
        }
        let n: f64 = f[4].parse().unwrap();
        let rate = |i: usize| 100.0 * f[i].parse::<f64>().unwrap() / n;
        let d = (rate(5) - rmp[e]).hypot(rate(6) - apf[e]);
        let recorded: f64 = f[9].parse().unwrap();
        assert!((d - recorded).abs() < 1e-9, "{line}: distance {d}");
        if best.get(f[0]).is_none_or(|(b, _)| d < *b) {
            best.insert(f[0].to_string(), (d, f[3].to_string()));
        }
        if f[10] == "1" {
            chosen.insert(f[0].to_string(), f[3].to_string());
        }
    }
    assert_eq!(best.len(), 6);
    for name in &names {
        assert_eq!(
            best[name].1, chosen[name],
            "{name}: the chosen member is the closest"
        );
        let file = configs().join(format!(
            "reactive/calibrated/{}.toml",
            reactive::benchmark::bench::slug(name)
        ));
        let s: Scene = toml::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        let params = s
            .family
            .expect("a calibrated scene is a family member")
            .parameters()
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ");
        assert_eq!(params, chosen[name], "{}", file.display());
        assert_eq!(&s.name, name);
    }
}

#[test]
fn failure_causes_are_tested_in_order() {
    let stopped_near = FinalMotion {
        clearance: 0.05,
        speed: 0.001,
        closed: 0.0,
        turned: 0.0,
        path: 0.0,
    };
    let (gamma, link) = (0.2, 0.06);
    assert_eq!(
        stopped_near.cause(true, false, gamma, link),
        Failure::Collided
    );
    assert_eq!(
        stopped_near.cause(false, true, gamma, link),
        Failure::Orientation
    );
    assert_eq!(
        stopped_near.cause(false, false, gamma, link),
        Failure::Stall
    );
    // The same stop with every link axis beyond γ is no stall.
    let far = FinalMotion {
        clearance: 0.15,
        ..stopped_near
    };
    assert_eq!(far.cause(false, false, gamma, link), Failure::Stopped);
    let closing = FinalMotion {
        speed: 0.05,
        closed: 0.02,
        path: 0.05,
        ..stopped_near
    };
    assert_eq!(closing.cause(false, false, gamma, link), Failure::Closing);
    let turning = FinalMotion {
        closed: -0.01,
        turned: 0.05,
        ..closing
    };
    assert_eq!(turning.cause(false, false, gamma, link), Failure::Closing);
    let circling = FinalMotion {
        closed: 0.0,
        turned: 0.0,
        ..closing
    };
    assert_eq!(
        circling.cause(false, false, gamma, link),
        Failure::Oscillating
    );
}
