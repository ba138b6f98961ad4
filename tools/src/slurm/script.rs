//! The text of `dcil sweep --slurm`'s job-array script, and the checks of every value that goes
//! into it. Plain string work with no dependency, so that the fuzzer (fuzz/) compiles this file
//! as it is (the tool is a binary crate).

use std::fmt::Write as _;
use std::path::Path;

/// The `#SBATCH` values of a script.
#[derive(Debug, Clone, Copy)]
pub struct Sbatch<'a> {
    /// `--partition`, if any.
    pub partition: Option<&'a str>,
    /// `--time`.
    pub time_limit: &'a str,
    /// `--mem`.
    pub mem: &'a str,
    /// `--cpus-per-task`.
    pub cpus_per_task: u32,
    /// The `%N` of `--array`, if any.
    pub array_throttle: Option<u32>,
}

/// A sorted list of task indices as Slurm's `--array` spec: `0-3,7,9-10`.
pub fn array_spec(indices: &[usize]) -> String {
    let mut out = String::new();
    let mut i = 0;
    while i < indices.len() {
        let start = indices[i];
        let mut end = start;
        while i + 1 < indices.len() && indices[i + 1] == end + 1 {
            i += 1;
            end = indices[i];
        }
        if !out.is_empty() {
            out.push(',');
        }
        if end == start {
            let _ = write!(out, "{start}");
        } else {
            let _ = write!(out, "{start}-{end}");
        }
        i += 1;
    }
    out
}

/// A Slurm partition list: names of letters, digits, `_`, `-` and `.`, separated by commas.
pub fn partition(s: &str) -> Result<String, String> {
    let name_ok = |n: &str| {
        !n.is_empty()
            && n.len() <= 64
            && n.bytes()
                .all(|b| b.is_ascii_alphanumeric() || b"_-.".contains(&b))
    };
    if s.len() <= 1024 && s.split(',').all(name_ok) {
        Ok(s.to_owned())
    } else {
        Err(format!(
            "{s:?} is not a Slurm partition list (names of letters, digits, _ - and ., separated by commas)"
        ))
    }
}

/// A Slurm time limit: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS (numbers of at most 8
/// digits), or UNLIMITED / INFINITE.
pub fn time_limit(s: &str) -> Result<String, String> {
    let number = |n: &str| !n.is_empty() && n.len() <= 8 && n.bytes().all(|b| b.is_ascii_digit());
    let ok = if ["unlimited", "infinite"].contains(&s.to_ascii_lowercase().as_str()) {
        true
    } else {
        let (days, rest) = match s.split_once('-') {
            Some((d, r)) => (Some(d), r),
            None => (None, s),
        };
        let fields: Vec<&str> = rest.split(':').collect();
        days.is_none_or(number)
            && (1..=3).contains(&fields.len())
            && fields.iter().all(|f| number(f))
    };
    if ok {
        Ok(s.to_owned())
    } else {
        Err(format!(
            "{s:?} is not a Slurm time limit (MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS or UNLIMITED)"
        ))
    }
}

/// A Slurm memory size: a number of megabytes, or a number with the unit K, M, G or T.
pub fn memory(s: &str) -> Result<String, String> {
    let digits = s.trim_end_matches(['K', 'M', 'G', 'T', 'k', 'm', 'g', 't']);
    let unit = s.len() - digits.len();
    if unit <= 1
        && !digits.is_empty()
        && digits.len() <= 12
        && digits.bytes().all(|b| b.is_ascii_digit())
    {
        Ok(s.to_owned())
    } else {
        Err(format!(
            "{s:?} is not a Slurm memory size (a number of megabytes, or with K, M, G or T: 4G)"
        ))
    }
}

/// Refuses a path that no script line can hold: control characters (a newline would start
/// a new shell line) or text that is not UTF-8.
fn script_path<'p>(what: &str, p: &'p Path) -> Result<&'p str, String> {
    let s = p
        .to_str()
        .ok_or_else(|| format!("{what} {}: not UTF-8", p.display()))?;
    if s.chars().any(char::is_control) {
        return Err(format!(
            "{what} {s:?}: holds a control character (a newline, a tab…), which a Slurm script cannot hold"
        ));
    }
    Ok(s)
}

/// A value for an `#SBATCH` line, as sbatch reads them: in double quotes, with `"`, `\` and
/// `#` (which would start a comment) escaped by a backslash.
fn sbatch_word(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        if matches!(c, '"' | '\\' | '#') {
            out.push('\\');
        }
        out.push(c);
    }
    out.push('"');
    out
}

/// A path in an `#SBATCH --output` pattern: `%` written `%%`, so that only dcil's own `%A`
/// and `%a` are patterns.
fn pattern_literal(s: &str) -> String {
    s.replace('%', "%%")
}

/// A word for a POSIX shell: quoted unless it is plain.
fn sh(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b"-_./,:=%+@".contains(&b));
    if plain {
        word.to_string()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

/// What one array task runs: `dcil sweep` with the task's selection of the grid.
pub struct TaskCommand<'a> {
    /// The sweep's settings, resolved into one config file.
    pub config: &'a Path,
    /// `--demos`, `--seeds`, `--variants`, `--methods` as the sweep was given them.
    pub grid: [(&'static str, String); 4],
    /// The sweep's output folder (shared by every task).
    pub out: &'a Path,
    /// `--checkpoint-every`: a task stopped (its time limit, `scancel`) and run again goes on
    /// from its checkpoint.
    pub checkpoint_every: u64,
}

/// The job-array script for the tasks `missing` (indices into the sweep's task list), or why
/// a value cannot go into one. Every line but the three of the task's command is a comment;
/// every path is quoted for the line it is on.
pub fn write(
    args: &Sbatch<'_>,
    dcil: &Path,
    workdir: &Path,
    cmd: &TaskCommand<'_>,
    missing: &[usize],
) -> Result<String, String> {
    // The values were checked by the flags' parsers; checked again, since the script is
    // what every array task runs.
    if let Some(p) = args.partition {
        partition(p).map_err(|e| format!("--partition: {e}"))?;
    }
    time_limit(args.time_limit).map_err(|e| format!("--time: {e}"))?;
    memory(args.mem).map_err(|e| format!("--mem: {e}"))?;
    script_path("the dcil binary", dcil)?;
    let workdir_s = script_path("the working directory", workdir)?;
    script_path("--config", cmd.config)?;
    let out_s = script_path("--out", cmd.out)?;
    for (flag, value) in &cmd.grid {
        if value.chars().any(char::is_control) {
            return Err(format!("{flag} {value:?}: holds a control character"));
        }
    }
    let logs = format!("{}/slurm/logs", out_s.trim_end_matches('/'));
    let mut s = String::from("#!/bin/bash\n");
    let _ = writeln!(
        s,
        "# Written by `dcil sweep --slurm`: one array task per sweep task."
    );
    let _ = writeln!(
        s,
        "# Each task writes OUT/records/<run>.json when it finishes (temporary file + rename)."
    );
    let _ = writeln!(s, "#SBATCH --job-name=dcil-sweep");
    let throttle = args
        .array_throttle
        .map_or(String::new(), |n| format!("%{n}"));
    let _ = writeln!(s, "#SBATCH --array={}{throttle}", array_spec(missing));
    let _ = writeln!(s, "#SBATCH --cpus-per-task={}", args.cpus_per_task);
    let _ = writeln!(s, "#SBATCH --mem={}", args.mem);
    let _ = writeln!(s, "#SBATCH --time={}", args.time_limit);
    if let Some(p) = args.partition {
        let _ = writeln!(s, "#SBATCH --partition={p}");
    }
    let _ = writeln!(s, "#SBATCH --chdir={}", sbatch_word(workdir_s));
    let _ = writeln!(
        s,
        "#SBATCH --output={}",
        sbatch_word(&format!("{}/task-%A-%a.out", pattern_literal(&logs)))
    );
    let _ = writeln!(s, "set -eu");
    let _ = writeln!(
        s,
        "export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-1}}\""
    );
    let mut line = format!(
        "exec {} sweep --config {}",
        sh(&dcil.display().to_string()),
        sh(&cmd.config.display().to_string())
    );
    for (flag, value) in &cmd.grid {
        let _ = write!(line, " {flag} {}", sh(value));
    }
    let _ = write!(
        line,
        " --out {} --checkpoint-every {} --quiet --task \"$SLURM_ARRAY_TASK_ID\"",
        sh(&cmd.out.display().to_string()),
        cmd.checkpoint_every
    );
    s.push_str(&line);
    s.push('\n');
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn array_specs_compress_runs() {
        assert_eq!(array_spec(&[]), "");
        assert_eq!(array_spec(&[4]), "4");
        assert_eq!(array_spec(&[0, 1, 2, 3, 7, 9, 10]), "0-3,7,9-10");
        assert_eq!(array_spec(&[1, 3, 5]), "1,3,5");
    }

    #[test]
    fn slurm_values_are_checked_in_slurms_own_syntax() {
        for ok in [
            "04:00:00",
            "30",
            "30:00",
            "2-12",
            "2-12:30",
            "2-12:30:00",
            "UNLIMITED",
        ] {
            assert_eq!(time_limit(ok).unwrap(), ok);
        }
        for bad in [
            "",
            "4h",
            "1:2:3:4",
            "04:00:00\ntouch /tmp/x",
            "1-",
            "-1",
            "1 2",
        ] {
            assert!(time_limit(bad).is_err(), "{bad:?}");
        }
        for ok in ["4G", "4000", "512M", "1t"] {
            assert_eq!(memory(ok).unwrap(), ok);
        }
        for bad in ["", "G", "4GB\n", "4G\ntouch /tmp/x", "-4G", "4 G", "4GG"] {
            assert!(memory(bad).is_err(), "{bad:?}");
        }
        for ok in ["debug", "gpu-a100,cpu_long", "p.1"] {
            assert_eq!(partition(ok).unwrap(), ok);
        }
        for bad in ["", "a,,b", "debug\ntouch /tmp/x", "a b", "a;b", "$(x)"] {
            assert!(partition(bad).is_err(), "{bad:?}");
        }
    }

    fn args() -> Sbatch<'static> {
        Sbatch {
            partition: None,
            time_limit: "04:00:00",
            mem: "4G",
            cpus_per_task: 1,
            array_throttle: None,
        }
    }

    fn command<'a>(config: &'a Path, out: &'a Path) -> TaskCommand<'a> {
        TaskCommand {
            config,
            grid: [
                ("--demos", "1..2".into()),
                ("--seeds", "1".into()),
                ("--variants", "full".into()),
                ("--methods", "dcil".into()),
            ],
            out,
            checkpoint_every: 1000,
        }
    }

    #[test]
    fn the_script_quotes_every_path_and_refuses_what_it_cannot_hold() {
        let out = Path::new("/data/my runs/it's \"#1\" 100%");
        let config = out.join("slurm/config.toml");
        let s = write(
            &args(),
            Path::new("/opt/dcil bin/dcil"),
            Path::new("/home/a b"),
            &command(&config, out),
            &[0, 1],
        )
        .unwrap();
        assert!(s.contains("#SBATCH --chdir=\"/home/a b\"\n"), "{s}");
        assert!(
            s.contains(
                "#SBATCH --output=\"/data/my runs/it's \\\"\\#1\\\" 100%%/slurm/logs/task-%A-%a.out\"\n"
            ),
            "{s}"
        );
        assert!(
            s.contains("exec '/opt/dcil bin/dcil' sweep --config '/data/my runs/it'\\''s"),
            "{s}"
        );
        // Every line but the command is a comment or a fixed shell line.
        let body: Vec<&str> = s.lines().filter(|l| !l.starts_with('#')).collect();
        assert_eq!(body.len(), 3, "{s}");
        for (what, bad) in [
            ("out", Path::new("/data/x\ntouch /tmp/pwned")),
            ("out", Path::new("/data/x\r")),
        ] {
            let e = write(
                &args(),
                Path::new("/d"),
                Path::new("/w"),
                &command(&config, bad),
                &[0],
            )
            .unwrap_err();
            assert!(e.contains("control character"), "{what}: {e}");
        }
        let e = write(
            &args(),
            Path::new("/d"),
            Path::new("/w\nid"),
            &command(&config, out),
            &[0],
        )
        .unwrap_err();
        assert!(e.contains("working directory"), "{e}");
        for (field, value) in [
            ("time", "1:00\nid"),
            ("mem", "4G\nid"),
            ("partition", "p\nid"),
        ] {
            let mut a = args();
            match field {
                "time" => a.time_limit = value,
                "mem" => a.mem = value,
                _ => a.partition = Some(value),
            }
            let e = write(
                &a,
                Path::new("/d"),
                Path::new("/w"),
                &command(&config, out),
                &[0],
            )
            .unwrap_err();
            assert!(e.starts_with(&format!("--{field}")), "{e}");
        }
    }

    #[test]
    fn shell_words_are_quoted_when_needed() {
        assert_eq!(sh("/a/b-c_1.toml"), "/a/b-c_1.toml");
        assert_eq!(sh("a b"), "'a b'");
        assert_eq!(sh("it's"), r"'it'\''s'");
        assert_eq!(sh("$HOME"), "'$HOME'");
        assert_eq!(sh(""), "''");
    }
}
