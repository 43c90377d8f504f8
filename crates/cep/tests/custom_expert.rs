//! Experts of a registered kind in a declared prior: a Gaussian one decides as the built-in
//! expert it mirrors, and an energy of its own kind constrains the search.

use cep::{
    Batch, Energy, ExpertConfig, ExpertEnergy, ExpertRole, ExpertsPrior, ExpertsPriorConfig,
    Gaussian, GaussianExpert, Prior,
};

/// `toward`: N(obs[0..2] · gain, variance I), a Gaussian expert over a 2-D action.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Toward {
    gain: f64,
    variance: f64,
}

/// `slow`: a Gaussian N(0, variance I) whose variance has a default.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Slow {
    #[serde(default = "half")]
    variance: f64,
}

fn half() -> f64 {
    0.5
}

/// `below`: a hard ceiling a_1 <= obs[2] as an energy the tree cannot fold (−∞ above, 0 below).
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Below {}

#[derive(Debug)]
struct Ceiling(f64);

impl Energy for Ceiling {
    fn dim(&self) -> usize {
        2
    }
    fn accumulate(&self, actions: Batch<'_>, _beta: f64, out: &mut [f64]) {
        for (o, &a) in out.iter_mut().zip(actions.coord(1)) {
            if a > self.0 {
                *o = f64::NEG_INFINITY;
            }
        }
    }
}

fn register() {
    cep::register_expert("toward", ExpertRole::Gaussian, |c: &Toward, obs| {
        let mean = [c.gain * obs[0], c.gain * obs[1]];
        Gaussian::diagonal(&mean, &[c.variance; 2]).map(ExpertEnergy::Gaussian)
    });
    cep::register_expert("slow", ExpertRole::Gaussian, |c: &Slow, _| {
        Gaussian::diagonal(&[0.0; 2], &[c.variance; 2]).map(ExpertEnergy::Gaussian)
    });
    cep::register_expert("below", ExpertRole::Other, |_: &Below, obs| {
        Ok(ExpertEnergy::Other(Box::new(Ceiling(obs[2]))))
    });
}

fn prior(expert: &str) -> ExpertsPrior {
    let cfg: ExpertsPriorConfig =
        toml::from_str(&format!("action_dim = 2\nexpert = [{expert}]")).unwrap();
    ExpertsPrior::new(cfg, 3).unwrap()
}

#[test]
fn a_registered_gaussian_expert_decides_as_the_built_in_one_it_mirrors() {
    register();
    let registered = prior(r#"{ kind = "toward", gain = 2.0, variance = 0.5 }"#);
    let ExpertConfig::Custom(c) = &registered.config().expert[0] else {
        panic!("a registered kind reads as a custom expert");
    };
    assert_eq!((c.kind.as_str(), c.beta), ("toward", 1.0));
    // The same Gaussian for obs = (0.3, -0.2, ·), declared with the built-in kind.
    let builtin = ExpertsPrior::new(
        ExpertsPriorConfig {
            action_dim: 2,
            expert: vec![ExpertConfig::Gaussian(GaussianExpert {
                beta: 1.0,
                action: Vec::new(),
                mean: vec![0.6, -0.4],
                mean_obs: Vec::new(),
                variance: vec![0.5; 2],
            })],
            ..ExpertsPriorConfig::default()
        },
        3,
    )
    .unwrap();
    let obs = [0.3, -0.2, 9.0];
    let high = Gaussian::diagonal(&[1.0, 1.0], &[0.2, 0.2]).unwrap();
    for seed in 0..5 {
        assert_eq!(
            registered.decide(&obs, Some(&high), seed).unwrap(),
            builtin.decide(&obs, Some(&high), seed).unwrap()
        );
    }
    // It is written back with its own keys, and read again as the same expert.
    let written = toml::to_string(registered.config()).unwrap();
    assert!(
        written.contains("kind = \"toward\"") && written.contains("gain = 2.0"),
        "{written}"
    );
    let again: ExpertsPriorConfig = toml::from_str(&written).unwrap();
    assert_eq!(&again, registered.config());
}

/// A run records what ran: a registered expert is written back with its type's defaults for
/// the keys left out, so that a changed default cannot change a resumed run.
#[test]
fn a_registered_expert_is_written_back_with_its_defaults() {
    register();
    let slow = prior(r#"{ kind = "slow" }"#);
    let written = toml::to_string(slow.config()).unwrap();
    assert!(written.contains("variance = 0.5"), "{written}");
    let again: ExpertsPriorConfig = toml::from_str(&written).unwrap();
    assert_eq!(&again, slow.config());
    let given = prior(r#"{ kind = "slow", variance = 2.0 }"#);
    assert!(
        toml::to_string(given.config())
            .unwrap()
            .contains("variance = 2.0")
    );
}

#[test]
fn a_registered_energy_constrains_every_decision() {
    register();
    let free = prior(r#"{ kind = "toward", gain = 2.0, variance = 0.5 }"#);
    let capped = prior(r#"{ kind = "toward", gain = 2.0, variance = 0.5 }, { kind = "below" }"#);
    // The agent asks for a_1 = 1; the ceiling is 0.1.
    let obs = [0.3, 0.2, 0.1];
    let high = Gaussian::diagonal(&[0.0, 1.0], &[0.05, 0.05]).unwrap();
    for seed in 0..5 {
        assert!(free.decide(&obs, Some(&high), seed).unwrap().action[1] > 0.5);
        let a = capped.decide(&obs, Some(&high), seed).unwrap();
        assert!(!a.fallback && a.action[1] <= 0.1, "{a:?}");
    }
}

#[test]
fn a_registered_experts_bad_keys_and_an_unknown_kind_are_named() {
    register();
    let cfg =
        |t: &str| toml::from_str::<ExpertsPriorConfig>(&format!("action_dim = 2\nexpert = [{t}]"));
    let bad = cfg(r#"{ kind = "toward", gain = 2.0, varianse = 0.5 }"#).unwrap();
    let err = ExpertsPrior::new(bad, 3).unwrap_err().to_string();
    assert!(
        err.contains("expert[0]") && err.contains("toward") && err.contains("varianse"),
        "{err}"
    );
    let err = cfg(r#"{ kind = "towards", gain = 2.0 }"#)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("towards") && err.contains("go_to") && err.contains(", toward"),
        "{err}"
    );
    // A value of the wrong type names its key.
    let bad = cfg(r#"{ kind = "toward", gain = "fast", variance = 0.5 }"#).unwrap();
    let err = ExpertsPrior::new(bad, 3).unwrap_err().to_string();
    assert!(err.contains("gain") && err.contains("string"), "{err}");
    // The search needs a Gaussian on every entry: an `Other` expert alone is refused.
    let alone = cfg(r#"{ kind = "below" }"#).unwrap();
    assert!(matches!(
        ExpertsPrior::new(alone, 3),
        Err(cep::CepError::Uncovered { action: 0 })
    ));
}
