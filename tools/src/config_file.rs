//! Settings files: the file `--config` reads ([`TrainConfig::from_toml`] with the file's name
//! and directory), and the absolute demonstration path a run directory's `config.toml` keeps
//! (so `dcil train --config DIR/config.toml` repeats a run from anywhere).

use std::path::Path;

use dcil_train::config::TrainConfig;

/// Reads a TOML file over the defaults. A relative `env.demo` path is relative to the file's
/// directory.
pub fn read(path: &Path) -> Result<TrainConfig, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut c = TrainConfig::from_toml(&text).map_err(|e| format!("{}{e}", path.display()))?;
    if let Some(d) = c.env.demo.as_mut().filter(|d| d.is_relative()) {
        *d = path.parent().unwrap_or(Path::new("")).join(&*d);
    }
    Ok(c)
}

/// Reads a TOML file over `base` (an environment's own settings) instead of the defaults.
pub fn read_over(path: &Path, base: &TrainConfig) -> Result<TrainConfig, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut c =
        TrainConfig::from_toml_over(&text, base).map_err(|e| format!("{}{e}", path.display()))?;
    if let Some(d) = c.env.demo.as_mut().filter(|d| d.is_relative()) {
        *d = path.parent().unwrap_or(Path::new("")).join(&*d);
    }
    Ok(c)
}

/// Makes the demonstration path absolute, so a run directory's `config.toml` names the same
/// file from anywhere; a missing file is refused here, before any training.
pub fn absolute_demo(mut c: TrainConfig) -> Result<TrainConfig, String> {
    if let Some(d) = &c.env.demo {
        let abs = std::fs::canonicalize(d)
            .map_err(|e| format!("`env.demo` = \"{}\": {e}", d.display()))?;
        c.env.demo = Some(abs);
    }
    Ok(c)
}

/// The keys (`section.key`) whose values differ between two configurations.
pub fn differences(a: &TrainConfig, b: &TrainConfig) -> Vec<String> {
    fn flat(prefix: &str, v: &toml::Value, out: &mut Vec<(String, String)>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    flat(&key, v, out);
                }
            }
            other => out.push((prefix.to_owned(), other.to_string())),
        }
    }
    let table = |c: &TrainConfig| {
        let mut out = Vec::new();
        if let Ok(v) = toml::Value::try_from(c) {
            flat("", &v, &mut out);
        }
        out
    };
    let (ta, tb) = (table(a), table(b));
    let value = |t: &[(String, String)], k: &str| {
        t.iter().find(|(key, _)| key == k).map(|(_, v)| v.clone())
    };
    let mut keys: Vec<&String> = ta.iter().chain(&tb).map(|(k, _)| k).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| value(&ta, k) != value(&tb, k))
        .map(|k| {
            format!(
                "{k}: the run's {}, given {}",
                value(&ta, k).unwrap_or_else(|| "none".into()),
                value(&tb, k).unwrap_or_else(|| "none".into())
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn differences_name_the_keys() {
        let a = TrainConfig::default();
        assert!(differences(&a, &a).is_empty());
        let mut b = a.clone();
        b.seed = a.seed + 1;
        b.skills.beta = 9.5;
        let d = differences(&a, &b);
        assert_eq!(d.len(), 2, "{d:?}");
        assert!(d[0].starts_with("seed: "), "{d:?}");
        assert!(
            d[1].starts_with("skills.beta: ") && d[1].ends_with("9.5"),
            "{d:?}"
        );
    }
}
