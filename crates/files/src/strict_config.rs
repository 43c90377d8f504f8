//! Config files: typed through serde, their keys checked first against the defaults'
//! serialised shape, so that an error names the key's dotted path.

use std::path::Path;

/// A config that cannot run: the offending key and why.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{key}: {reason}")]
pub struct ConfigError {
    /// Dotted path of the key (`ppo.lr_actor`), or the file for parse errors.
    pub key: String,
    /// What is wrong and what would be accepted.
    pub reason: String,
}

impl ConfigError {
    /// The error of `key`, with what is wrong and what would be accepted.
    pub fn new(key: impl Into<String>, reason: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            reason: reason.into(),
        }
    }
}

/// Edit distance between two keys, for suggestions.
fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            cur.push(
                (prev[j] + usize::from(ca != *cb))
                    .min(prev[j + 1] + 1)
                    .min(cur[j] + 1),
            );
        }
        prev = cur;
    }
    prev[b.len()]
}

/// Every key of `value` under `template`'s shape; tables whose template is a tagged enum
/// (`kind`, `rule`) are left to serde, which names their fields itself.
pub fn check_keys(
    value: &toml::Value,
    template: &toml::Value,
    path: &str,
) -> Result<(), ConfigError> {
    let (Some(table), Some(tmpl)) = (value.as_table(), template.as_table()) else {
        return Ok(());
    };
    if tmpl.contains_key("kind") || tmpl.contains_key("rule") {
        return Ok(());
    }
    for (key, v) in table {
        let full = if path.is_empty() {
            key.clone()
        } else {
            format!("{path}.{key}")
        };
        match tmpl.get(key) {
            Some(t) => check_keys(v, t, &full)?,
            None => {
                let closest = tmpl.keys().min_by_key(|k| levenshtein(key, k));
                let hint = match closest {
                    Some(k) if levenshtein(key, k) <= 3 => {
                        let p = if path.is_empty() {
                            k.clone()
                        } else {
                            format!("{path}.{k}")
                        };
                        format!("unknown key; did you mean `{p}`?")
                    }
                    _ => format!(
                        "unknown key; valid keys here: {}",
                        tmpl.keys().cloned().collect::<Vec<_>>().join(", ")
                    ),
                };
                return Err(ConfigError::new(full, hint));
            }
        }
    }
    Ok(())
}

/// Sets `path = value` (a TOML literal, or a bare string) in `doc`, creating tables on the way.
/// Sets `KEY=VALUE` in `doc`. A nested table the file does not have (`env.puck_start` of
/// `--set env.puck_start.x=[-0.5, -0.4]`) starts from `template`'s (the defaults), so that
/// its other keys keep their defaults instead of going missing.
pub fn apply_override(
    doc: &mut toml::Value,
    template: &toml::Value,
    assignment: &str,
) -> Result<(), ConfigError> {
    let (path, raw) = assignment.split_once('=').ok_or_else(|| {
        ConfigError::new(
            assignment,
            "an override is KEY=VALUE, e.g. ppo.lr_actor=3e-4",
        )
    })?;
    let path = path.trim();
    let raw = raw.trim();
    let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
        .ok()
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| toml::Value::String(raw.to_string()));
    let mut node = doc;
    let mut defaults = Some(template);
    let parts: Vec<&str> = path.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let last = i + 1 == parts.len();
        let (name, index) = split_index(part, path)?;
        let kind = node.type_str();
        let table = node.as_table_mut().ok_or_else(|| {
            // The key above this part holds a value, not a table (`run = 3`, then `run.name`).
            let parent = parts[..i].join(".");
            ConfigError::new(
                &parent,
                format!("holds a value of type {kind}, not a table (`[{parent}]`), so `{path}` cannot be set"),
            )
        })?;
        let Some(k) = index else {
            if last {
                table.insert(name.to_string(), value);
                return Ok(());
            }
            defaults = defaults.and_then(|d| d.get(name));
            let seed = match defaults {
                // A top-level section fills its own defaults; a nested table from the template.
                Some(d) if i > 0 && d.is_table() => d.clone(),
                _ => toml::Value::Table(toml::Table::new()),
            };
            node = table.entry(name.to_string()).or_insert(seed);
            continue;
        };
        // `name[k]`: entry k of a list the config already has (`prior.expert[1].beta=2`).
        let list_key = parts[..i]
            .iter()
            .chain(std::iter::once(&name))
            .copied()
            .collect::<Vec<_>>()
            .join(".");
        let list = table
            .get_mut(name)
            .and_then(|v| v.as_array_mut())
            .ok_or_else(|| {
                ConfigError::new(
                    &list_key,
                    format!("is not a list in this config, so `{list_key}[{k}]` names nothing"),
                )
            })?;
        let len = list.len();
        let slot = list.get_mut(k).ok_or_else(|| {
            ConfigError::new(
                format!("{list_key}[{k}]"),
                format!("out of range: the list has {len} entries, indices 0..{len}"),
            )
        })?;
        if last {
            *slot = value;
            return Ok(());
        }
        defaults = None;
        node = slot;
    }
    Err(ConfigError::new(assignment, "empty key"))
}

/// `expert[1]` as ("expert", Some(1)), `beta` as ("beta", None).
fn split_index<'a>(part: &'a str, path: &str) -> Result<(&'a str, Option<usize>), ConfigError> {
    let Some(open) = part.find('[') else {
        return Ok((part, None));
    };
    let index = part[open + 1..]
        .strip_suffix(']')
        .and_then(|k| k.parse::<usize>().ok())
        .ok_or_else(|| {
            ConfigError::new(
                path,
                format!(
                    "`{part}`: a list entry is NAME[INDEX] with a whole number, e.g. expert[1]"
                ),
            )
        })?;
    Ok((&part[..open], Some(index)))
}

/// `name` can name a run or sweep directory: non-empty ASCII letters, digits, '_', '-'; else
/// the error names `key`.
pub fn check_run_name(key: impl Into<String>, name: &str) -> Result<(), ConfigError> {
    let valid = !name.is_empty()
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if valid {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("`{name}` must be non-empty ASCII letters, digits, '_' or '-'"),
        ))
    }
}

/// Whether a config text has a top-level table `name` (`[sweep]`, `[reactive]`), which makes it a
/// sweep or a benchmark rather than a run config.
/// The one TOML loader of run, sweep and benchmark configs, in three steps their `from_toml`
/// share: [`read_config`] (a file's text, the error naming the file), [`parse_config`] (the
/// document with `--set` overrides applied and its keys checked against `template`, the
/// serialised defaults) and [`into_config`] (the typed config).
pub fn read_config(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path)
        .map_err(|e| ConfigError::new(path.display().to_string(), e.to_string()))
}

/// See [`read_config`].
pub fn parse_config(
    text: &str,
    overrides: &[String],
    template: &toml::Value,
) -> Result<toml::Value, ConfigError> {
    let mut doc: toml::Value = toml::from_str::<toml::Table>(text)
        .map(toml::Value::Table)
        .map_err(|e| ConfigError::new("toml", e.to_string()))?;
    for o in overrides {
        apply_override(&mut doc, template, o)?;
    }
    check_keys(&doc, template, "")?;
    Ok(doc)
}

/// See [`read_config`]; a value of the wrong type is an error under `key`.
pub fn into_config<T: serde::de::DeserializeOwned>(
    doc: toml::Value,
    key: &str,
) -> Result<T, ConfigError> {
    deserialize(doc, "").map_err(|e| {
        if e.key.is_empty() {
            ConfigError::new(key, e.reason)
        } else {
            e
        }
    })
}

/// `value`, the table at dotted key `prefix` of a config (`"env"`, `"prior.expert[1]"`), as a
/// `T`; a value serde refuses (a wrong type, an unknown variant) is an error at its full key,
/// e.g. `env.robot` (serde_path_to_error), not at the table's.
pub fn into_config_at<T: serde::de::DeserializeOwned>(
    value: toml::Value,
    prefix: &str,
) -> Result<T, ConfigError> {
    deserialize(value, prefix)
}

fn deserialize<T: serde::de::DeserializeOwned>(
    value: toml::Value,
    prefix: &str,
) -> Result<T, ConfigError> {
    serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        let key = match (prefix, path.as_str()) {
            (p, ".") => p.to_string(),
            ("", path) => path.to_string(),
            (p, path) => format!("{p}.{path}"),
        };
        let inner: toml::de::Error = e.into_inner();
        ConfigError::new(key, inner.message().to_string())
    })
}

/// Whether a config text has a top-level table `name` (`[sweep]`, `[reactive]`), which makes
/// it a sweep or a benchmark rather than a run config.
pub fn has_table(text: &str, name: &str) -> bool {
    toml::from_str::<toml::Table>(text).is_ok_and(|t| t.contains_key(name))
}

/// `over`'s keys into `base`: tables key by key, every other value replaced (a benchmark's
/// `base` config under its own, a task prior's given keys over its defaults).
pub fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}
