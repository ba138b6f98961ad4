//! A sweep's records: `runs.jsonl` (one line per finished run) and `records/` (one file per
//! array task), read back with the settings they were run with.

use std::path::PathBuf;

use super::*;

/// The runs recorded in `path` (empty when it does not exist). A last line without its
/// newline is a record cut short: it is left out (its run is done again) and the file is cut
/// back to the records before it. Any other line that is not a record is an error naming the
/// file and the line.
pub(super) fn load_records(path: &std::path::Path) -> Result<Vec<Run>, String> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{}: {e}", path.display())),
    };
    let complete = text.rfind('\n').map_or(0, |i| i + 1);
    let (whole, torn) = text.split_at(complete);
    let runs = whole
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| {
            serde_json::from_str(l)
                .map_err(|e| format!("{}, line {}: not a run record: {e}", path.display(), i + 1))
        })
        .collect::<Result<Vec<Run>, String>>()?;
    if !torn.trim().is_empty() {
        let line = whole.lines().count() + 1;
        eprintln!(
            "dcil: {}, line {line}: a record cut short ({} bytes) is set aside; its run is done again",
            path.display(),
            torn.len()
        );
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(|e| format!("{}: {e}", path.display()))?;
        f.set_len(complete as u64)
            .and_then(|()| f.sync_all())
            .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(runs)
}

/// The records of `OUT/records/` (one finished run per file; temporary files, which start with
/// a dot, are a task still writing or one that was killed, and are not records).
pub(super) fn load_record_files(dir: &std::path::Path) -> Result<Vec<Run>, String> {
    let entries = match std::fs::read_dir(dir) {
        Ok(e) => e,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(format!("{}: {e}", dir.display())),
    };
    let mut paths: Vec<PathBuf> = entries
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| {
            p.extension().is_some_and(|x| x == "json")
                && !p
                    .file_name()
                    .is_some_and(|n| n.to_string_lossy().starts_with('.'))
        })
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            serde_json::from_str(text.trim())
                .map_err(|e| format!("{}: not a run record: {e}", p.display()))
        })
        .collect()
}

/// Every record of the sweep's folder: `runs.jsonl` (local sweeps) and `records/` (array
/// tasks).
pub(super) fn recorded(out: &std::path::Path) -> Result<Vec<Run>, String> {
    let mut runs = load_records(&out.join("runs.jsonl"))?;
    runs.extend(load_record_files(&out.join("records"))?);
    Ok(runs)
}

/// The latest record with the task's settings (seeds and variant included).
pub(super) fn find<'a>(earlier: &'a [Run], task: &Task) -> Option<&'a Run> {
    earlier.iter().rev().find(|r| r.settings == task.settings)
}

/// Moves a record aside as `runs.jsonl.old`, or `runs.jsonl.old.N` with the first free N: an
/// earlier record kept so is never replaced. The name it now has.
pub(super) fn set_aside(records: &std::path::Path) -> Result<std::path::PathBuf, String> {
    let base = records.with_extension("jsonl.old");
    for n in 0..10_000u32 {
        let to = if n == 0 {
            base.clone()
        } else {
            base.with_extension(format!("old.{n}"))
        };
        match crate::files::rename_new(records, &to) {
            Ok(()) => return Ok(to),
            Err(_) if std::fs::symlink_metadata(&to).is_ok() => {}
            Err(e) => return Err(e),
        }
    }
    Err(format!(
        "{}: 10,000 earlier records are kept beside it; move some away",
        records.display()
    ))
}
