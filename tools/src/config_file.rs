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
