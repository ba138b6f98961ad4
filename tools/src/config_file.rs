//! The training configuration as TOML: the file `--config` reads, what `dcil config` prints
//! and what a run directory's `config.toml` holds (so `dcil train --config DIR/config.toml`
//! repeats a run bit for bit). Sections and keys are those of [`TrainConfig`]; every one is
//! optional. Errors are one line naming the file, the line and the key.

use std::path::Path;

use dcil_train::config::TrainConfig;

/// Reads a TOML file over the defaults. A relative `env.demo` path is relative to the file's
/// directory.
pub fn read(path: &Path) -> Result<TrainConfig, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut c = from_toml(&text).map_err(|e| format!("{}{e}", path.display()))?;
    if let Some(d) = c.env.demo.as_mut().filter(|d| d.is_relative()) {
        *d = path.parent().unwrap_or(Path::new("")).join(&*d);
    }
    Ok(c)
}

/// Parses TOML over the defaults and validates it; an error starts with `:LINE: `.
pub fn from_toml(text: &str) -> Result<TrainConfig, String> {
    TrainConfig::from_toml(text)
}

/// The configuration as a TOML document.
pub fn to_toml(c: &TrainConfig) -> String {
    c.to_toml()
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

#[cfg(test)]
mod tests {
    use super::*;
    use dcil_train::config::Variant;

    #[test]
    fn the_defaults_round_trip_and_an_empty_file_is_the_defaults() {
        let d = TrainConfig::default();
        assert_eq!(from_toml(&to_toml(&d)).unwrap(), d);
        assert_eq!(from_toml("").unwrap(), d);
    }

    #[test]
    fn a_file_sets_only_the_keys_it_names() {
        let c = from_toml("seed = 7\n[ablation]\nchaining_bonus = false\n[sac]\ngamma = 0.95\n")
            .unwrap();
        assert_eq!((c.seed, c.sac.gamma), (7, 0.95));
        assert_eq!(c.ablation.variant(), Variant::NoBonus);
        // Every other key of a section it opens keeps the section's default.
        let d = TrainConfig::default();
        assert_eq!(c.sac.critic_hidden, d.sac.critic_hidden);
        assert_eq!(c.sac.entropy, d.sac.entropy);
        assert_eq!(c.dcil, d.dcil);
    }

    #[test]
    fn unknown_keys_and_bad_values_name_the_key_and_line() {
        let e = from_toml("seed = 1\n[sac]\ngama = 0.9\n").unwrap_err();
        assert!(e.starts_with(":3:") && e.contains("gama"), "{e}");
        let e = from_toml("[sac]\ngamma = 1.5\n").unwrap_err();
        assert!(e.contains("`sac.gamma`") && e.contains("1.5"), "{e}");
        let e = from_toml("[her]\nrelabel_fraction = -0.1\n").unwrap_err();
        assert!(e.contains("`her.relabel_fraction`"), "{e}");
        let e = from_toml("[dcil]\nbonus = \"fast\"\n").unwrap_err();
        assert!(e.starts_with(":2:") && e.contains("fast"), "{e}");
        let e = from_toml("[dcil]\nmax_steps = \"many\"\n").unwrap_err();
        assert!(e.starts_with(":2:"), "{e}");
        let e = from_toml("[sac]\ncritic_hidden = []\n").unwrap_err();
        assert!(e.contains("`sac.critic_hidden`"), "{e}");
        assert!(!e.contains('\n'));
    }
}
