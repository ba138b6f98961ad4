//! The Slurm script writer on any values: each is refused, or the script has exactly the
//! lines dcil writes (comments and `#SBATCH` lines, then the task's three command lines): no
//! value starts a line of its own. The value checks accept nothing with a space or a control
//! character.
#![no_main]

use std::path::Path;

use libfuzzer_sys::fuzz_target;

// The tool is a binary crate; its script writer is one dependency-free file.
#[path = "../../tools/src/slurm/script.rs"]
#[allow(dead_code)]
mod script;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    // Fields separated by the unit separator: partition, time, mem, dcil, workdir, out, demos.
    let f: Vec<&str> = text.split('\u{1f}').collect();
    let at = |i: usize, d: &'static str| f.get(i).copied().unwrap_or(d);
    for (check, value) in [
        (
            script::partition as fn(&str) -> Result<String, String>,
            at(0, "debug"),
        ),
        (script::time_limit, at(1, "04:00:00")),
        (script::memory, at(2, "4G")),
    ] {
        if check(value).is_ok() {
            assert!(
                !value.chars().any(|c| c.is_whitespace() || c.is_control()),
                "{value:?}"
            );
        }
    }
    let partition = f.first().copied().filter(|p| !p.is_empty());
    let args = script::Sbatch {
        partition,
        time_limit: at(1, "04:00:00"),
        mem: at(2, "4G"),
        cpus_per_task: 1,
        array_throttle: None,
    };
    let out = Path::new(at(5, "/out"));
    let config = out.join("slurm/config.toml");
    let cmd = script::TaskCommand {
        config: &config,
        grid: [
            ("--demos", at(6, "1..2").to_owned()),
            ("--seeds", "1".to_owned()),
            ("--variants", "full".to_owned()),
            ("--methods", "dcil".to_owned()),
        ],
        out,
        checkpoint_every: 1000,
    };
    let Ok(s) = script::write(
        &args,
        Path::new(at(3, "/dcil")),
        Path::new(at(4, "/w")),
        &cmd,
        &[0, 2, 3],
    ) else {
        return;
    };
    let lines: Vec<&str> = s.lines().collect();
    let body: Vec<&str> = lines
        .iter()
        .copied()
        .filter(|l| !l.starts_with('#'))
        .collect();
    assert_eq!(body.len(), 3, "{s}");
    assert_eq!(body[0], "set -eu");
    assert!(body[1].starts_with("export RAYON_NUM_THREADS="), "{s}");
    assert!(body[2].starts_with("exec "), "{s}");
    assert!(lines[0] == "#!/bin/bash" && s.ends_with('\n'));
    for l in lines.iter().filter(|l| l.starts_with("#SBATCH ")) {
        assert!(l.starts_with("#SBATCH --"), "{l}");
    }
});
