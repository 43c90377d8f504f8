//! Every `[env]` table in configs/ parses (unknown keys rejected) and validates as the config of
//! the env it names (`name`: PuckHit by default, or `kuka_reach`), and the documented demo
//! config is exactly the defaults.

use std::path::Path;

use env::kuka_reach::ReachConfig;
use env::puck_hit::EnvConfig;

#[derive(serde::Deserialize)]
struct WithEnv {
    #[serde(default)]
    env: Option<toml::Value>,
}

#[test]
fn env_tables_in_configs_parse_and_validate() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let file: WithEnv = toml::from_str(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"));
        let Some(mut table) = file.env else { continue };
        let name = table
            .as_table_mut()
            .and_then(|t| t.remove("name"))
            .and_then(|n| n.as_str().map(str::to_string));
        if name.as_deref() == Some("kuka_reach") {
            let cfg: ReachConfig = table
                .try_into()
                .unwrap_or_else(|e| panic!("{path:?} [env]: {e}"));
            cfg.validate().unwrap_or_else(|e| panic!("{path:?}: {e}"));
            checked += 1;
            continue;
        }
        let cfg: EnvConfig = table
            .try_into()
            .unwrap_or_else(|e| panic!("{path:?} [env]: {e}"));
        cfg.validate().unwrap_or_else(|e| panic!("{path:?}: {e}"));
        if path.file_name().unwrap() == "env_demo.toml" {
            assert_eq!(
                cfg,
                EnvConfig::default(),
                "env_demo.toml drifted from the defaults"
            );
        }
        checked += 1;
    }
    assert!(checked >= 1, "no [env] table found in {dir:?}");
}
