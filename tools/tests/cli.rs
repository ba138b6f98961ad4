//! The `dcil` binary on small inputs: what it writes, what it prints, how it fails.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::dcil;

fn tmp(name: &str) -> PathBuf {
    common::fresh_path("cli", name)
}

fn policy() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../envs/maze/data/policy.dcil")
}

#[test]
fn train_writes_a_complete_run_directory_and_a_json_summary() {
    let out = tmp("train");
    let o = dcil(&[
        "train",
        "--max-steps",
        "300",
        "--eval-every",
        "100",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    let last = stdout.lines().last().unwrap();
    let v: serde_json::Value = serde_json::from_str(last).unwrap();
    for key in [
        "chain_success",
        "env_steps",
        "env_steps_to_first_chain",
        "wall_seconds",
        "env_steps_per_second",
        "skills_reached",
        "skills_total",
        "max_zone",
    ] {
        assert!(v.get(key).is_some(), "summary lacks {key}: {last}");
    }
    assert_eq!(v["env_steps"], 300);
    for f in [
        "policy.dcil",
        "metrics.csv",
        "summary.json",
        "demo.csv",
        "config.toml",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert_eq!(
        std::fs::read_to_string(out.join("metrics.csv"))
            .unwrap()
            .lines()
            .count(),
        4
    );
    let i = dcil(&["inspect", out.join("policy.dcil").to_str().unwrap()]);
    assert!(i.status.success());
    // The int8 policy beside it: a valid blob whose golden vector the int8 kernels reproduce.
    let q = dcil(&[
        "inspect",
        "--json",
        out.join("policy-int8.dcil").to_str().unwrap(),
    ]);
    assert!(q.status.success(), "{}", String::from_utf8_lossy(&q.stderr));
    let v: serde_json::Value = serde_json::from_slice(&q.stdout).unwrap();
    assert_eq!(v["weight_kind"], "int8");
    assert_eq!(v["golden_check"], "ok");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let int8_bytes = summary["int8"]["bytes"].as_u64().unwrap();
    assert_eq!(
        int8_bytes,
        std::fs::metadata(out.join("policy-int8.dcil"))
            .unwrap()
            .len()
    );
    assert!(int8_bytes < summary["int8"]["f32_bytes"].as_u64().unwrap());
    // A second run into the same non-empty directory is refused unless forced.
    let again = dcil(&[
        "train",
        "--max-steps",
        "100",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    // Without --out, each run replaces runs/latest.
    let cwd = tmp("latest");
    std::fs::create_dir_all(&cwd).unwrap();
    for _ in 0..2 {
        let o = Command::new(env!("CARGO_BIN_EXE_dcil"))
            .args(["train", "--max-steps", "100", "--quiet"])
            .current_dir(&cwd)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    assert!(cwd.join("runs/latest/policy.dcil").is_file());
}

#[test]
fn inspect_and_eval_report_a_valid_blob() {
    let o = dcil(&["inspect", policy().to_str().unwrap()]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(
        text.contains("CRC-32") && text.contains("reproduced bit for bit"),
        "{text}"
    );
    let j = dcil(&["inspect", "--json", policy().to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&j.stdout).unwrap();
    assert_eq!(v["golden_check"], "ok");
    assert_eq!(v["skills"].as_array().unwrap().len(), 10);
    // Skill 0 starts where the demonstration does; every skill has its start.
    assert_eq!(v["skills"][0]["start"].as_array().unwrap().len(), 3);
    assert_eq!(
        v["skills"][0]["start"][0].as_f64(),
        Some(0.6000000238418579)
    );
    let e = dcil(&["eval", "--json", policy().to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
    assert_eq!(v["max_zone"], 23);
    assert_eq!(v["skills_reached"], 10);
    assert_eq!(v["chain_success"], true);
}

#[test]
fn pushed_runs_compare_the_forward_chain_with_recovery() {
    let p = policy();
    let pushed = |extra: &[&str]| {
        let mut args = vec!["eval", p.to_str().unwrap(), "--json", "--runs", "40"];
        args.extend_from_slice(extra);
        let o = dcil(&args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    // Pushes of size 0: every run ends, with recovery too, and the default rule (re-entries
    // only onto a path) never re-enters. The committed policy's path strays from a skill's
    // straight path once, so the rule that re-enters anywhere does there (and still ends);
    // with a reach bound it never re-enters a run the forward chain takes to the end.
    let zero = ["--pushes", "1", "--push-radius", "0", "--push-turn", "0"];
    let v = pushed(&zero);
    for k in ["forward_only", "with_recovery"] {
        assert_eq!(v[k]["chain_done"], 40, "{v}");
        assert_eq!(v[k]["stuck"], 0, "{v}");
        assert_eq!(v[k]["reentries"], 0, "{v}");
        assert_eq!(v[k]["no_escape"], 0, "{v}");
    }
    let anywhere = pushed(&[&zero[..], &["--anywhere"]].concat());
    assert_eq!(anywhere["with_recovery"]["chain_done"], 40, "{anywhere}");
    assert!(
        anywhere["with_recovery"]["reentries"].as_u64().unwrap() > 0,
        "{anywhere}"
    );
    assert_eq!(anywhere["recovery"]["anywhere"], true);
    let bounded = pushed(&[&zero[..], &["--max-step", "0.2", "--anywhere"]].concat());
    assert_eq!(bounded["with_recovery"]["chain_done"], 40, "{bounded}");
    assert_eq!(bounded["with_recovery"]["reentries"], 0, "{bounded}");
    // Real pushes: the same pushes for both, and the same result twice.
    let a = pushed(&["--pushes", "1", "--push-seed", "7"]);
    assert_eq!(a, pushed(&["--pushes", "1", "--push-seed", "7"]));
    assert_eq!(
        a["forward_only"]["pushes_applied"],
        a["with_recovery"]["pushes_applied"]
    );
    assert!(
        a["forward_only"]["chain_done"].as_u64().unwrap() < 40,
        "{a}"
    );
    assert!(a["with_recovery"]["reentries"].as_u64().unwrap() > 0, "{a}");
    // A rule the controller cannot run with is refused, in words.
    let o = dcil(&["eval", p.to_str().unwrap(), "--pushes", "1", "--hold", "0"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--hold at least 1"));
    let o = dcil(&[
        "eval",
        p.to_str().unwrap(),
        "--pushes",
        "1",
        "--push-radius",
        "nan",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--push-radius"));
}

#[test]
fn corrupt_or_missing_files_get_a_one_line_error_and_a_failure_status() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let mut blob = std::fs::read(policy()).unwrap();
    blob[100] ^= 4;
    let bad = dir.join("bad.dcil");
    std::fs::write(&bad, &blob).unwrap();
    for args in [
        vec!["inspect", bad.to_str().unwrap()],
        vec!["eval", bad.to_str().unwrap()],
        vec!["inspect", "/no/such/file.dcil"],
    ] {
        let o = dcil(&args);
        assert!(!o.status.success(), "{args:?}");
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(!err.contains("panicked"));
    }
    let csv = dir.join("demo.csv");
    std::fs::write(&csv, "x,y,theta\n0.6,0.5,0\n0.7,0.5\n").unwrap();
    let o = dcil(&["demo", "--check", csv.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("demo.csv:3"));
    // A demonstration that does not move, or leaves the maze, is refused naming the file.
    std::fs::write(&csv, "x,y,theta\n0.6,0.5,0\n0.6,0.5,0\n").unwrap();
    let o = dcil(&["demo", "--check", csv.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("demo.csv: the demonstration does not move"),
        "{err}"
    );
    std::fs::write(&csv, "y,x,theta\n0.5,0.6,0\n0.5,5.6,0\n").unwrap();
    let o = dcil(&[
        "train",
        "--demo",
        csv.to_str().unwrap(),
        "--out",
        dir.join("r").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("demo.csv: state 1 (row 2): outside the maze"),
        "{err}"
    );
    assert!(!dir.join("r").exists());
    let o = dcil(&["train", "--max-steps", "0x"]);
    assert!(!o.status.success());
}

#[test]
fn config_prints_toml_that_reads_back() {
    let o = dcil(&["config"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    for key in [
        "[skills]",
        "eps_dist",
        "[ablation]",
        "chaining_bonus",
        "bonus",
        "goal_encoding",
        "[sac]",
        "gamma",
        "batch_size",
        "relabel_fraction",
    ] {
        assert!(text.contains(key), "{key} missing from\n{text}");
    }
    let dir = tmp("config");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("c.toml");
    std::fs::write(&f, text.replace("gamma = 0.99", "gamma = 0.95")).unwrap();
    let back = dcil(&["config", "--config", f.to_str().unwrap()]);
    assert!(back.status.success());
    assert!(String::from_utf8_lossy(&back.stdout).contains("gamma = 0.95"));
}

#[test]
fn bad_config_files_name_the_key_and_leave_nothing_behind() {
    let dir = tmp("badcfg");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("run");
    for (text, needle) in [
        (
            "[sac]\nbatch_size = 64\ngama = 0.9\n",
            "c.toml:3: unknown field `gama`",
        ),
        (
            "[sac]\ngamma = 1.5\n",
            "`sac.gamma` = 1.5: must be in (0, 1)",
        ),
        ("[dcil]\nbonus = \"fast\"\n", "c.toml:2:"),
        (
            "[dcil]\nbonus_deficit = -1.0\n",
            "`dcil.bonus_deficit` = -1.0: must be a number at least 0",
        ),
        ("variant = \"full\"\n", "c.toml:1: unknown field `variant`"),
        ("[dcil]\nmax_steps = [\n", "c.toml:"),
    ] {
        let f = dir.join("c.toml");
        std::fs::write(&f, text).unwrap();
        let o = dcil(&[
            "train",
            "--config",
            f.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "{text}");
        let err = String::from_utf8(o.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{needle} not in {err}");
        assert!(!out.exists());
    }
    let o = dcil(&["train", "--config", "/no/such.toml"]);
    assert!(!o.status.success());
    // A demonstration path in a config file is relative to the file; a missing one is refused
    // before training.
    std::fs::write(dir.join("c.toml"), "[env]\ndemo = \"missing.csv\"\n").unwrap();
    let o = dcil(&[
        "train",
        "--config",
        dir.join("c.toml").to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        !o.status.success() && err.contains("`env.demo`") && err.contains("missing.csv"),
        "{err}"
    );
    assert!(!out.exists());
    let o = dcil(&[
        "train",
        "--her-fraction",
        "2",
        "--out",
        out.to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--her-fraction 2: must be in [0, 1]"), "{err}");
    // Every key is a flag or a file key, negative numbers included, and errors use the flag.
    let o = dcil(&["train", "--gamma", "-0.1", "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--gamma -0.1: must be in (0, 1)"), "{err}");
    let o = dcil(&["train", "--batch-size", "0", "--out", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--batch-size 0"));
    let o = dcil(&["train", "--eval-every", "0", "--out", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--eval-every 0: must be at least 1"));
    assert!(!out.exists());
    // Output paths are checked before the first env step, in the user's words.
    for (out_arg, needle) in [
        (".", "needs a final directory name"),
        ("..", "needs a final directory name"),
        ("/proc/nope", "--out /proc/nope: cannot"),
    ] {
        let t = std::time::Instant::now();
        let o = dcil(&["train", "--out", out_arg, "--force"]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && err.contains(needle),
            "{out_arg}: {err}"
        );
        assert!(
            t.elapsed().as_secs() < 5,
            "{out_arg}: failed only after training"
        );
    }
    let o = dcil(&["train", "--out", dir.join("c.toml").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("is a file"));
    // --force never removes what dcil did not write.
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("thesis.tex"), "precious").unwrap();
    let o = dcil(&[
        "train",
        "--max-steps",
        "100",
        "--out",
        mine.to_str().unwrap(),
        "--force",
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("not made by dcil"));
    assert_eq!(
        std::fs::read_to_string(mine.join("thesis.tex")).unwrap(),
        "precious"
    );
    // An output path that cannot be made fails without a partial directory.
    let file = dir.join("file");
    std::fs::write(&file, "x").unwrap();
    let o = dcil(&[
        "train",
        "--max-steps",
        "100",
        "--out",
        file.join("run").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        std::fs::read_dir(&dir).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .contains("partial"))
    );
}

/// A PNG of the given width with some content, and an SVG document.
fn assert_figure(stem: &Path, width: u32) {
    let png = std::fs::read(stem.with_extension("png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "{}", stem.display());
    assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), width);
    assert!(png.len() > 5_000, "{} is nearly empty", stem.display());
    let svg = std::fs::read_to_string(stem.with_extension("svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("</svg>") && svg.len() > 2_000);
}

#[test]
fn train_from_a_config_file_writes_config_and_plots_and_plot_redraws_them() {
    let dir = tmp("cfgtrain");
    std::fs::create_dir_all(&dir).unwrap();
    let f = dir.join("c.toml");
    std::fs::write(
        &f,
        "seed = 3\n[env]\ndemo_seed = 2\n[dcil]\nmax_steps = 300\n[sac]\ntau = 0.01\n",
    )
    .unwrap();
    let out = dir.join("run");
    let o = dcil(&[
        "train",
        "--config",
        f.to_str().unwrap(),
        "--seed",
        "4",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let cfg = std::fs::read_to_string(out.join("config.toml")).unwrap();
    // The file's values, the flag over the file.
    assert!(
        cfg.contains("max_steps = 300")
            && cfg.contains("seed = 4")
            && cfg.contains("tau = 0.01")
            && cfg.contains("demo_seed = 2"),
        "{cfg}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(
        (s["seed"].as_u64(), s["demo"].as_str()),
        (Some(4), Some("rrt:2"))
    );
    assert_figure(&out.join("maze"), 720);
    assert_figure(&out.join("learning"), 800);
    // The resolved config repeats the run: same blob.
    let again = dir.join("again");
    let o = dcil(&[
        "train",
        "--config",
        out.join("config.toml").to_str().unwrap(),
        "--out",
        again.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success());
    assert_eq!(
        std::fs::read(out.join("policy.dcil")).unwrap(),
        std::fs::read(again.join("policy.dcil")).unwrap()
    );
    // dcil plot redraws a run directory, and draws a bare blob with a demonstration.
    let p = dir.join("plots");
    let o = dcil(&["plot", out.to_str().unwrap(), "--out", p.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // maze.png, maze.svg, chain.gif, learning.png, learning.svg.
    assert_eq!(String::from_utf8_lossy(&o.stdout).lines().count(), 5);
    assert_figure(&p.join("maze"), 720);
    assert_figure(&p.join("learning"), 800);
    assert!(
        std::fs::read(p.join("chain.gif"))
            .unwrap()
            .starts_with(b"GIF89a")
    );
    // The learning curves say what they count; the maze numbers its zones.
    let svg = std::fs::read_to_string(p.join("learning.svg")).unwrap();
    assert!(svg.contains("skills chained (of") && svg.contains("highest zone (of 23)"));
    let svg = std::fs::read_to_string(p.join("maze.svg")).unwrap();
    assert!(svg.lines().any(|l| l.trim() == "23") && svg.contains("skill starts (heading)"));
    let npy = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/demos/rrt1.npy");
    let b = dir.join("blob");
    let o = dcil(&[
        "plot",
        policy().to_str().unwrap(),
        "--demo",
        npy.to_str().unwrap(),
        "--out",
        b.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_figure(&b.join("maze"), 720);
    let svg = std::fs::read_to_string(b.join("maze.svg")).unwrap();
    assert!(
        svg.contains("10 of 10 skills chained"),
        "the title reports the chain"
    );
    let o = dcil(&["plot", "/no/such/run"]);
    assert!(!o.status.success());
    assert_eq!(String::from_utf8_lossy(&o.stderr).lines().count(), 1);
}

/// `dcil sweep` of full DCIL and no-bonus over `demos` × `seeds`, 200 env steps each, into `out`.
fn full_and_no_bonus(out: &Path, demos: &str, seeds: &str, extra: &[&str]) -> std::process::Output {
    let mut args = vec![
        "sweep",
        "--demos",
        demos,
        "--seeds",
        seeds,
        "--variants",
        "full,no-bonus",
        "--max-steps",
        "200",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ];
    args.extend_from_slice(extra);
    dcil(&args)
}

#[test]
fn sweep_writes_the_table_the_rows_and_the_figures() {
    // Demo 1, seeds 1–2, full and no-bonus, 200 env steps each, into `out`.
    let small_sweep = |out: &Path, extra: &[&str]| full_and_no_bonus(out, "1", "1..2", extra);
    let out = tmp("sweep");
    let o = small_sweep(&out, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8(o.stdout).unwrap();
    assert!(
        table.contains("| full | 2 |") && table.contains("| no-bonus | 2 |"),
        "{table}"
    );
    assert!(table.contains("Welch"));
    let rows = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(rows.lines().count(), 5);
    assert!(rows.lines().nth(1).unwrap().starts_with("full,1,1,"));
    // Each run's row ends with its divergences and its policies under the train-end noise.
    let header: Vec<&str> = rows.lines().next().unwrap().split(',').collect();
    assert_eq!(
        header[header.len() - 8..],
        [
            "box_placed",
            "divergences",
            "diverged",
            "noisy_runs",
            "noisy_f32_strict",
            "noisy_int8_strict",
            "noisy_f32_task",
            "noisy_int8_task"
        ]
    );
    for row in rows.lines().skip(1) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells.len(), header.len(), "{row}");
        assert_eq!(cells[header.len() - 5], "100", "{row}");
    }
    let curves = std::fs::read_to_string(out.join("curves.csv")).unwrap();
    assert_eq!(curves.lines().count(), 1 + 2 * 101);
    // summary.md is the printed table, the int8 policies' table included, without the last
    // line (where the rows and figures are).
    assert!(table.contains("| full | 2 | 0 (0) | 0 (0) |"), "{table}");
    assert_eq!(
        std::fs::read_to_string(out.join("summary.md")).unwrap(),
        table
            .lines()
            .filter(|l| !l.starts_with("(per-run rows"))
            .map(|l| format!("{l}\n"))
            .collect::<String>()
    );
    assert_figure(&out.join("fig_ablation"), 800);
    assert_figure(&out.join("fig_zones"), 800);
    // --jobs 2: the same rows in the same order, but for the wall times.
    let par = tmp("sweep-jobs");
    let o = small_sweep(&par, &["--jobs", "2"]);
    // (the table counts diverged runs: none here)
    assert!(table.contains("| 0 / 0 |"), "{table}");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let steps_only = |csv: &str| -> Vec<String> {
        csv.lines()
            .map(|l| {
                l.split(',')
                    .enumerate()
                    .filter(|(i, _)| ![5, 7, 8].contains(i))
                    .map(|(_, f)| f)
                    .collect::<Vec<_>>()
                    .join(",")
            })
            .collect()
    };
    let par_rows = std::fs::read_to_string(par.join("runs.csv")).unwrap();
    assert_eq!(steps_only(&par_rows), steps_only(&rows));
    // --resume: the recorded runs are reused (the same rows, wall times included); a record
    // of other settings is not.
    let records = std::fs::read_to_string(out.join("runs.jsonl")).unwrap();
    assert_eq!(records.lines().count(), 4);
    let o = small_sweep(&out, &["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(err.matches("(recorded earlier)").count(), 4, "{err}");
    assert_eq!(std::fs::read_to_string(out.join("runs.csv")).unwrap(), rows);
    let o = small_sweep(&out, &["--resume", "--alpha", "0.02"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("(recorded earlier)"));
    assert_eq!(
        std::fs::read_to_string(out.join("runs.jsonl"))
            .unwrap()
            .lines()
            .count(),
        8
    );
    // A damaged record is refused with the file and the line.
    std::fs::write(out.join("runs.jsonl"), format!("{records}{{not json\n")).unwrap();
    let o = small_sweep(&out, &["--resume"]);
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("runs.jsonl, line 5"), "{err}");
    // A last record cut short (a kill or a full disk) is set aside and its run done again;
    // the other records are kept.
    let mut lines: Vec<&str> = records.lines().collect();
    let last = lines.pop().unwrap();
    let torn = format!("{}\n{}", lines.join("\n"), &last[..last.len() / 2]);
    std::fs::write(out.join("runs.jsonl"), &torn).unwrap();
    let o = small_sweep(&out, &["--resume"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("cut short"), "{err}");
    assert_eq!(err.matches("(recorded earlier)").count(), 3, "{err}");
    let again = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(steps_only(&again), steps_only(&rows));
    // Without --resume, an existing record is never emptied; --fresh keeps it aside.
    let o = small_sweep(&out, &[]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--fresh"));
    assert_eq!(
        std::fs::read_to_string(out.join("runs.jsonl"))
            .unwrap()
            .lines()
            .count(),
        4
    );
    let o = small_sweep(&out, &["--fresh"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(out.join("runs.jsonl.old"))
            .unwrap()
            .lines()
            .count(),
        4
    );
    // A set too large for any sweep is refused at once.
    let o = dcil(&[
        "sweep",
        "--demos",
        "1..100000000000",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("at most 10000"));
    // --json: the same summary for scripts.
    let o = dcil(&[
        "sweep",
        "--fresh",
        "--demos",
        "2",
        "--seeds",
        "1",
        "--variants",
        "no-overshoot",
        "--max-steps",
        "100",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A second --fresh kept the first one's record aside too, under the next free name.
    assert_eq!(
        std::fs::read_to_string(out.join("runs.jsonl.old"))
            .unwrap()
            .lines()
            .count(),
        4
    );
    assert!(out.join("runs.jsonl.old.1").is_file());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v[0]["variant"], "no-overshoot");
    assert_eq!(v[0]["runs"], 1);
    assert!(v[0]["welch_vs_full"].is_null());
}

#[test]
fn demo_imports_npy_and_version_reports_the_format() {
    let dir = tmp("npy");
    std::fs::create_dir_all(&dir).unwrap();
    let npy = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/demos/rrt1.npy");
    let csv = dir.join("from_npy.csv");
    let o = dcil(&[
        "demo",
        "--check",
        npy.to_str().unwrap(),
        "--out",
        csv.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let rrt = dcil(&["demo", "--seed", "1"]);
    assert_eq!(
        std::fs::read(&csv).unwrap(),
        rrt.stdout,
        "the .npy fixture is RRT demo 1"
    );
    let v = dcil(&["version"]);
    assert!(String::from_utf8_lossy(&v.stdout).contains("policy blob format 3"));
}

#[test]
fn demo_generates_a_loadable_csv() {
    let dir = tmp("demo");
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("d.csv");
    let o = dcil(&["demo", "--seed", "4", "--out", csv.to_str().unwrap()]);
    assert!(o.status.success());
    let c = dcil(&["demo", "--check", csv.to_str().unwrap()]);
    assert!(c.status.success());
    assert!(String::from_utf8_lossy(&c.stderr).contains("skills"));
}

#[test]
fn quiet_runs_report_and_piped_logs_are_plain() {
    let dir = tmp("quiet");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("run");
    let o = dcil(&[
        "-v",
        "train",
        "--max-steps",
        "200",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let err = String::from_utf8(o.stderr).unwrap();
    // The result line is a result, printed with --quiet too; logs through a pipe carry no colour.
    assert!(
        err.contains("skills chained") && err.contains("wrote"),
        "{err}"
    );
    assert!(err.contains("run directory written"), "{err}");
    assert!(
        !err.contains('\u{1b}'),
        "ANSI escapes in piped logs: {err:?}"
    );
    // dcil plot of a bare blob writes beside the blob, not into the current directory.
    let blob = dir.join("p.dcil");
    std::fs::copy(out.join("policy.dcil"), &blob).unwrap();
    let cwd = dir.join("elsewhere");
    std::fs::create_dir_all(&cwd).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_dcil"))
        .args(["plot", blob.to_str().unwrap()])
        .current_dir(&cwd)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(dir.join("maze.png").is_file());
    assert!(
        std::fs::read(dir.join("chain.gif"))
            .unwrap()
            .starts_with(b"GIF89a")
    );
    assert_eq!(std::fs::read_dir(&cwd).unwrap().count(), 0);
    // A stopped run's partial directory blocks a new run until --force, which removes it.
    let stale = dir.join(".run2.partial-999999999");
    std::fs::create_dir_all(&stale).unwrap();
    std::fs::write(stale.join(".dcil-run"), "dcil run directory\n").unwrap();
    std::fs::write(stale.join("metrics.csv"), "env_steps\n").unwrap();
    let run2 = dir.join("run2");
    let o = dcil(&[
        "train",
        "--max-steps",
        "100",
        "--out",
        run2.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("stopped run"));
    assert!(stale.exists());
    let o = dcil(&[
        "train",
        "--max-steps",
        "100",
        "--out",
        run2.to_str().unwrap(),
        "--force",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(!stale.exists() && run2.join("policy.dcil").is_file());
}

#[test]
fn sweep_runs_the_baselines_beside_dcil_and_draws_figure_6() {
    let out = tmp("sweep-baselines");
    let o = dcil(&[
        "sweep",
        "--methods",
        "dcil,bc,backplay,pwil",
        "--variants",
        "full",
        "--demos",
        "1",
        "--seeds",
        "1",
        "--max-steps",
        "300",
        "--eval-every",
        "100",
        "--learning-starts",
        "100",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8(o.stdout).unwrap();
    for m in [
        "| dcil | 1 |",
        "| bc | 1 |",
        "| backplay | 1 |",
        "| pwil | 1 |",
    ] {
        assert!(table.contains(m), "{m} missing:\n{table}");
    }
    let rows = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let first: Vec<&str> = rows
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap())
        .collect();
    assert_eq!(first, ["full", "bc", "backplay", "pwil"]);
    assert!(out.join("fig6_baselines.png").exists());
    // A resumed sweep reuses every run, baselines included.
    let o = dcil(&[
        "sweep",
        "--methods",
        "dcil,bc,backplay,pwil",
        "--variants",
        "full",
        "--demos",
        "1",
        "--seeds",
        "1",
        "--max-steps",
        "300",
        "--eval-every",
        "100",
        "--learning-starts",
        "100",
        "--out",
        out.to_str().unwrap(),
        "--resume",
    ]);
    assert!(o.status.success());
    assert_eq!(
        String::from_utf8_lossy(&o.stderr)
            .matches("(recorded earlier)")
            .count(),
        4
    );
    // The baselines are the maze's; --method is a train flag.
    let o = dcil(&["sweep", "--method", "bc", "--out", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("--methods"));
}

#[test]
fn train_a_baseline_writes_its_run_without_a_blob() {
    let out = tmp("train-bc");
    let o = dcil(&[
        "train",
        "--method",
        "bc",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value =
        serde_json::from_str(String::from_utf8(o.stdout).unwrap().lines().last().unwrap()).unwrap();
    assert_eq!(s["method"], "bc");
    assert!(s["max_zone"].as_u64().unwrap() >= 1);
    assert!(out.join("summary.json").exists() && out.join("metrics.csv").exists());
    // No blob, and no curve: BC takes no env step.
    assert!(!out.join("policy.dcil").exists() && !out.join("learning.png").exists());
    let out = tmp("train-pwil");
    let o = dcil(&[
        "train",
        "--method",
        "pwil",
        "--max-steps",
        "300",
        "--eval-every",
        "100",
        "--learning-starts",
        "100",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.join("learning.png").exists() && !out.join("policy.dcil").exists());
    let rows = std::fs::read_to_string(out.join("metrics.csv")).unwrap();
    assert_eq!(rows.lines().count(), 4);
    let o = dcil(&["train", "--method", "nope", "--out", out.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown method"));
}

/// runs.csv without its wall-time columns (wall seconds to the first chain, wall seconds,
/// env steps/s).
fn rows_without_wall_times(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            [&c[..5], &[c[6]], &c[9..]].concat().join(",") + "\n"
        })
        .collect()
}

#[test]
fn a_sweep_as_array_tasks_collects_to_the_local_sweep() {
    let grid = |out: &Path, extra: &[&str]| full_and_no_bonus(out, "1..2", "1", extra);
    let ok = |o: &std::process::Output| {
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let local = tmp("slurm-local");
    ok(&grid(&local, &[]));
    let arr = tmp("slurm-array");
    // The script: one array task per sweep task, its threads from Slurm.
    let o = grid(&arr, &["--slurm", "--array-throttle", "2", "--mem", "1G"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("4 of 4 tasks: --array=0-3"));
    let script_path = arr.join("slurm/sweep.sbatch");
    let script = std::fs::read_to_string(&script_path).unwrap();
    for line in [
        "#SBATCH --array=0-3%2",
        "#SBATCH --cpus-per-task=1",
        "#SBATCH --mem=1G",
        "RAYON_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-1}\"",
        "--task \"$SLURM_ARRAY_TASK_ID\"",
    ] {
        assert!(script.contains(line), "{line} not in\n{script}");
    }
    assert!(arr.join("slurm/config.toml").is_file());
    // Tasks 0, 1 and 3 finish; task 2 is killed while writing (a temporary file is left).
    for i in ["0", "1", "3"] {
        ok(&grid(&arr, &["--task", i]));
    }
    let records = arr.join("records");
    std::fs::write(records.join(".no-bonus-demo-1.json.tmp-99"), "{\"half").unwrap();
    let o = grid(&arr, &["--collect"]);
    ok(&o);
    assert!(
        String::from_utf8_lossy(&o.stderr)
            .contains("3 of 4 tasks recorded; missing: no-bonus demo 1 seed 1"),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(arr.join("runs.csv"))
            .unwrap()
            .lines()
            .count(),
        4
    );
    // Resubmitted: only the missing task.
    let o = grid(&arr, &["--slurm"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("1 of 4 tasks: --array=2"));
    let script = std::fs::read_to_string(&script_path).unwrap();
    assert!(script.contains("#SBATCH --array=2\n"), "{script}");
    // The script itself runs the task, as an array task would.
    let o = Command::new("bash")
        .arg(&script_path)
        .env("SLURM_ARRAY_TASK_ID", "2")
        .output()
        .unwrap();
    ok(&o);
    ok(&grid(&arr, &["--collect"]));
    assert_eq!(
        rows_without_wall_times(&arr.join("runs.csv")),
        rows_without_wall_times(&local.join("runs.csv"))
    );
    // A task recorded is not run again; one outside the grid is refused.
    let o = grid(&arr, &["--task", "2"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stderr).contains("(recorded earlier)"));
    let o = grid(&arr, &["--task", "4"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--task 4: the sweep has 4 tasks"));
    // Every task recorded: nothing to submit.
    let o = grid(&arr, &["--slurm"]);
    ok(&o);
    assert!(String::from_utf8_lossy(&o.stdout).contains("every one of the 4 tasks has a record"));
    // A damaged record is named, not skipped.
    std::fs::write(records.join("x.json"), "{").unwrap();
    let o = grid(&arr, &["--collect"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("x.json: not a run record"));
    let _ = std::fs::remove_dir_all(&local);
    let _ = std::fs::remove_dir_all(&arr);
}

/// `dcil plot RUN RUN…` draws the paper's Figure 7 over finished runs, into --out only.
#[test]
fn plot_of_several_runs_draws_figure_7_into_out() {
    let runs: Vec<PathBuf> = ["fig7-a", "fig7-b"].iter().map(|n| tmp(n)).collect();
    for (r, seed) in runs.iter().zip(["1", "2"]) {
        let o = dcil(&[
            "train",
            "--max-steps",
            "200",
            "--eval-every",
            "100",
            "--seed",
            seed,
            "--out",
            r.to_str().unwrap(),
            "--quiet",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let out = tmp("fig7-out");
    let args = |extra: &[&str]| {
        let mut a = vec!["plot", runs[0].to_str().unwrap(), runs[1].to_str().unwrap()];
        a.extend_from_slice(extra);
        a.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let run = |a: Vec<String>| dcil(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let no_out = run(args(&[]));
    assert!(!no_out.status.success());
    assert!(String::from_utf8_lossy(&no_out.stderr).contains("--out"));
    let o = run(args(&["--out", out.to_str().unwrap()]));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for f in ["fig7_fetch.png", "fig7_fetch.svg"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    // A figure there is not replaced unless forced; a folder that is not a run is refused.
    assert!(
        !run(args(&["--out", out.to_str().unwrap()]))
            .status
            .success()
    );
    assert!(
        run(args(&["--out", out.to_str().unwrap(), "--force"]))
            .status
            .success()
    );
    let o = dcil(&[
        "plot",
        runs[0].to_str().unwrap(),
        out.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("not a finished run"));
}

/// `dcil.int8_calibration = "chain"` exports the int8 blob that `dcil quantize` makes of the
/// run's f32 blob, byte for byte: both calibrate on the states of the policy's own chained run.
#[test]
fn an_int8_form_calibrated_on_the_chain_is_the_one_dcil_quantize_makes() {
    let out = tmp("chain-calibration");
    let o = dcil(&[
        "train",
        "--max-steps",
        "300",
        "--eval-every",
        "100",
        "--int8-calibration",
        "chain",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("int8_calibration = \"chain\""), "{config}");
    let q = dcil(&["quantize", out.to_str().unwrap()]);
    assert!(q.status.success(), "{}", String::from_utf8_lossy(&q.stderr));
    assert_eq!(
        std::fs::read(out.join("policy-int8.dcil")).unwrap(),
        std::fs::read(out.join("policy-int8-chain.dcil")).unwrap()
    );
    let bad = dcil(&[
        "train",
        "--max-steps",
        "100",
        "--int8-calibration",
        "buffer",
    ]);
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("buffer"));
}

#[test]
fn quantize_writes_an_int8_blob_beside_the_run_and_never_replaces_one() {
    let run = tmp("quantize");
    std::fs::create_dir_all(&run).unwrap();
    std::fs::copy(policy(), run.join("policy.dcil")).unwrap();
    let o = dcil(&["quantize", run.to_str().unwrap(), "--json"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The committed f32 policy chains all 10 skills strictly; its int8 form is a valid blob.
    assert_eq!(v["skills_reached"][0], 10);
    assert_eq!(v["chain_strict"][0], true);
    assert!(v["calibration_ticks"].as_u64().unwrap() > 50);
    let out = run.join("policy-int8-chain.dcil");
    let i = dcil(&["inspect", "--json", out.to_str().unwrap()]);
    let iv: serde_json::Value = serde_json::from_slice(&i.stdout).unwrap();
    assert_eq!(
        (iv["weight_kind"].as_str(), iv["golden_check"].as_str()),
        (Some("int8"), Some("ok"))
    );
    assert_eq!(
        v["bytes"][1].as_u64(),
        Some(std::fs::metadata(&out).unwrap().len())
    );
    let again = dcil(&["quantize", run.to_str().unwrap()]);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("does not replace"));
    // An int8 blob is not quantised again.
    let twice = tmp("quantize-int8");
    std::fs::create_dir_all(&twice).unwrap();
    std::fs::copy(&out, twice.join("policy.dcil")).unwrap();
    let o = dcil(&["quantize", twice.to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&o.stderr).contains("already an int8 blob"));
}

#[test]
fn eval_with_action_noise_counts_the_chains_that_survive_it() {
    let run = |amp: &str, runs: &str| -> serde_json::Value {
        let o = dcil(&[
            "eval",
            "--json",
            "--action-noise",
            amp,
            "--runs",
            runs,
            policy().to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_slice(&o.stdout).unwrap()
    };
    // No noise: every run is the committed chain.
    assert_eq!(run("0", "3")["chain_strict"], 3);
    // Noise as large as the steering range: the car cannot follow the demonstration.
    let v = run("1.0", "4");
    assert!(v["chain_strict"].as_u64().unwrap() < 4, "{v}");
    // The same seed gives the same count.
    assert_eq!(run("0.01", "6"), run("0.01", "6"));
    let bad = dcil(&["eval", "--action-noise", "-1", policy().to_str().unwrap()]);
    assert!(!bad.status.success());
}

/// No file dcil did not write is replaced, and none is written through a link: `dcil plot`
/// beside a blob, `quantize --out` a dangling link, a sweep's `runs.csv` a link, `--out` a
/// link to an empty directory; dcil's own `quantize` output does not block the next train.
#[test]
fn files_dcil_did_not_write_are_never_replaced_nor_written_through_links() {
    let dir = tmp("links");
    std::fs::create_dir_all(&dir).unwrap();
    let outside = dir.join("outside.txt");
    std::fs::write(&outside, "the user's").unwrap();
    // plot BLOB: the blob's folder is not a run directory.
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::copy(policy(), mine.join("policy.dcil")).unwrap();
    std::fs::write(mine.join("maze.png"), "my figure").unwrap();
    let blob = mine.join("policy.dcil");
    let o = dcil(&["plot", blob.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("did not write"), "{e}");
    assert_eq!(
        std::fs::read_to_string(mine.join("maze.png")).unwrap(),
        "my figure"
    );
    std::fs::remove_file(mine.join("maze.png")).unwrap();
    std::os::unix::fs::symlink(&outside, mine.join("chain.gif")).unwrap();
    let o = dcil(&["plot", blob.to_str().unwrap()]);
    assert!(!o.status.success());
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "the user's");
    // Nothing of the refused drawing is left behind.
    let names: Vec<String> = std::fs::read_dir(&mine)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
    std::fs::remove_file(mine.join("chain.gif")).unwrap();
    let o = dcil(&["plot", blob.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(mine.join("chain.gif").is_file());
    // quantize --out a dangling link: refused, nothing made where it points.
    let nowhere = dir.join("nowhere.dcil");
    std::os::unix::fs::symlink(&nowhere, dir.join("q.dcil")).unwrap();
    let o = dcil(&[
        "quantize",
        mine.to_str().unwrap(),
        "--out",
        dir.join("q.dcil").to_str().unwrap(),
    ]);
    assert!(!o.status.success() && !nowhere.exists());
    // --out a link to an empty directory: the run goes into that directory, the link stays.
    let real = dir.join("real");
    std::fs::create_dir_all(&real).unwrap();
    let link = dir.join("latest");
    std::os::unix::fs::symlink(&real, &link).unwrap();
    let o = dcil(&[
        "train",
        "--max-steps",
        "100",
        "--out",
        link.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    assert!(real.join("policy.dcil").is_file());
    // dcil quantize into the run, then a new run into it with --force: all of it is dcil's.
    let o = dcil(&["quantize", real.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = dcil(&[
        "train",
        "--max-steps",
        "100",
        "--out",
        real.to_str().unwrap(),
        "--force",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A sweep's runs.csv a link: refused, not followed.
    let sw = dir.join("sweep");
    std::fs::create_dir_all(&sw).unwrap();
    std::os::unix::fs::symlink(&outside, sw.join("runs.csv")).unwrap();
    let o = dcil(&[
        "sweep",
        "--demos",
        "1",
        "--seeds",
        "1",
        "--variants",
        "full",
        "--max-steps",
        "100",
        "--out",
        sw.to_str().unwrap(),
        "--quiet",
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("symbolic link"), "{e}");
    assert_eq!(std::fs::read_to_string(&outside).unwrap(), "the user's");
}

/// Settings that cannot run are refused up front with the figure: memory that would not fit,
/// budgets that would never end, a grid with a run twice.
#[test]
fn settings_that_cannot_run_are_refused_up_front() {
    let dir = tmp("limits");
    std::fs::create_dir_all(&dir).unwrap();
    let wide = dir.join("wide.toml");
    let widths = vec!["4096"; 200].join(", ");
    std::fs::write(&wide, format!("[sac]\ncritic_hidden = [{widths}]\n")).unwrap();
    let t = std::time::Instant::now();
    let o = dcil(&[
        "train",
        "--config",
        wide.to_str().unwrap(),
        "--out",
        dir.join("w").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("GB of memory"), "{e}");
    assert!(t.elapsed().as_secs() < 5);
    let o = dcil(&[
        "train",
        "--beta",
        "1e30",
        "--out",
        dir.join("b").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("budget over 100000"),
        "{e}"
    );
    // The maze has one goal space; the run directory is not made.
    let g = dir.join("g");
    let o = dcil(&["train", "--goal", "fingers", "--out", g.to_str().unwrap()]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("--goal fingers: maze has one goal space"),
        "{e}"
    );
    assert!(!g.exists());
    let o = dcil(&[
        "sweep",
        "--demos",
        "1,1",
        "--out",
        dir.join("s").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("given twice"), "{e}");
    let o = dcil(&[
        "sweep",
        "--demos",
        "1..9999",
        "--seeds",
        "1..9999",
        "--out",
        dir.join("s").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("at most 100000"), "{e}");
    // Every key is printed by `dcil config`, the quiet defaults too.
    let o = dcil(&["config"]);
    let text = String::from_utf8_lossy(&o.stdout);
    for key in [
        "eps_turn",
        "arc_end",
        "strict_stop",
        "bonus_deficit",
        "arrival_resets",
        "arrival_pool",
    ] {
        assert!(text.contains(key), "{key}");
    }
    // A Fetch blob is refused by eval, saying why: in a build without Fetch no environment has
    // its shape, in one with it Fetch's chain is its run's final evaluation; pushes are the
    // maze's.
    let fetch = Path::new(env!("CARGO_MANIFEST_DIR")).join("../envs/fetch/data/policy.dcil");
    for (extra, why) in [
        (&[][..], "chain"),
        (&["--action-noise", "0.01"][..], "chain"),
        (&["--pushes", "1"][..], "another environment"),
    ] {
        let mut a = vec!["eval", fetch.to_str().unwrap()];
        a.extend_from_slice(extra);
        let o = dcil(&a);
        let e = String::from_utf8_lossy(&o.stderr);
        let said = if cfg!(feature = "fetch") || why != "chain" {
            e.contains(why)
        } else {
            e.contains("no environment of this build has a policy of this shape")
        };
        assert!(!o.status.success() && said, "{extra:?}: {e}");
    }
    // The quadrotor's blob chains through the same seam; its pushes and plot say they are the
    // maze's.
    let quad = Path::new(env!("CARGO_MANIFEST_DIR")).join("../envs/quad/data/policy.dcil");
    let o = dcil(&["eval", quad.to_str().unwrap()]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success()
            && out.contains("chained to the end (9 of 9 skills reached, zone 4 of 4"),
        "{out}"
    );
    let o = dcil(&[
        "eval",
        quad.to_str().unwrap(),
        "--action-noise",
        "0.05",
        "--runs",
        "20",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["runs"], 20);
    assert!(v["chain_success"].as_u64().unwrap() <= 20);
    for a in [
        &["eval", quad.to_str().unwrap(), "--pushes", "1"][..],
        &["plot", quad.to_str().unwrap()],
    ] {
        let o = dcil(a);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && e.contains("are the maze's"),
            "{a:?}: {e}"
        );
    }
    // A negative value of an eval flag gets the flag's own range error.
    let o = dcil(&["eval", policy().to_str().unwrap(), "--action-noise", "-1"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("--action-noise must be"), "{e}");
}

#[test]
fn the_quadrotor_trains_through_the_same_tool_and_its_run_can_be_replaced() {
    let out = tmp("quad");
    let o = dcil(&[
        "train",
        "--env",
        "quad",
        "--out",
        out.to_str().unwrap(),
        "--json",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8(o.stdout).unwrap();
    let v: serde_json::Value = serde_json::from_str(stdout.lines().last().unwrap()).unwrap();
    // The committed quadrotor policy's run: demo 1, seed 1, every goal in order.
    assert_eq!(
        (v["chain_strict"].clone(), v["skills_total"].clone()),
        (true.into(), 9.into())
    );
    assert_eq!(v["demo"], "pilot:1");
    // Every DCIL run ends with its exported policies measured under noise, f32 and int8.
    let r = &v["robustness"];
    assert_eq!(
        (r["runs"].as_u64(), r["seed"].as_u64()),
        (Some(100), Some(3_000_001)),
        "{v}"
    );
    assert!(r["f32_strict"].as_u64().unwrap() <= 100 && r["int8_strict"].as_u64().is_some());
    // A strict chain does the task; the task can also be done with a skill out of its budget.
    for form in ["f32", "int8"] {
        let (strict, task) = (&r[format!("{form}_strict")], &r[format!("{form}_task")]);
        assert!(
            strict.as_u64().unwrap() <= task.as_u64().unwrap() && task.as_u64() <= Some(100),
            "{form}: {r}"
        );
    }
    assert!(r["noise"].as_str().unwrap().contains("action noise ±0.01"));
    for f in [
        "policy.dcil",
        "policy-int8.dcil",
        "demo.csv",
        "config.toml",
        "slalom.png",
        "slalom.svg",
        "learning.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let settings = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(settings.contains("name = \"quad\"") && settings.contains("eval_timeout = \"stop\""));
    // The blob is the committed one but for its code revision and checksum.
    let ours = std::fs::read(out.join("policy.dcil")).unwrap();
    let committed =
        std::fs::read(Path::new(env!("CARGO_MANIFEST_DIR")).join("../envs/quad/data/policy.dcil"))
            .unwrap();
    assert_eq!(ours.len(), committed.len());
    let differing = ours.iter().zip(&committed).filter(|(a, b)| a != b).count();
    assert!(differing <= 44, "{differing} bytes differ");
    // Its own figures are dcil's: --force replaces the run.
    let o = dcil(&[
        "train",
        "--env",
        "quad",
        "--max-steps",
        "200",
        "--out",
        out.to_str().unwrap(),
        "--force",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // A name no environment has is refused, naming those there are.
    let o = dcil(&[
        "train",
        "--env",
        "boat",
        "--out",
        tmp("boat").to_str().unwrap(),
    ]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("no environment `boat`") && e.contains("quad"),
        "{e}"
    );
}

#[test]
fn eval_runs_every_part_of_the_noise_model_seeded() {
    let quad = Path::new(env!("CARGO_MANIFEST_DIR")).join("../envs/quad/data/policy.dcil");
    let q = quad.to_str().unwrap();
    let json = |extra: &[&str]| {
        let mut a = vec!["eval", q, "--runs", "12", "--push-seed", "5", "--json"];
        a.extend_from_slice(extra);
        let o = dcil(&a);
        assert!(
            o.status.success(),
            "{extra:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        serde_json::from_slice::<serde_json::Value>(&o.stdout).unwrap()
    };
    // Each part is named in the line; the same seed gives the same counts.
    let all = [
        "--action-noise",
        "0.02",
        "--goal-noise",
        "0.01",
        "--state-noise",
        "0.02",
        "--start-noise",
        "0.02",
    ];
    let v = json(&all);
    for k in ["action_noise", "goal_noise", "state_noise", "start_noise"] {
        assert!(v.get(k).is_some(), "{k}: {v}");
    }
    assert_eq!(v, json(&all));
    // A part at 0 is no part: the action-noise draws do not depend on the sensor's stream.
    let a = json(&["--action-noise", "0.02"]);
    let b = json(&[
        "--action-noise",
        "0.02",
        "--goal-noise",
        "0",
        "--state-noise",
        "0",
    ]);
    assert_eq!(a["chain_strict"], b["chain_strict"]);
    assert_eq!(a["skills_reached_mean"], b["skills_reached_mean"]);
    // Sensor noise costs chains the exact world keeps (the committed quadrotor policy: 12 of 12
    // without it).
    assert_eq!(json(&["--action-noise", "0"])["chain_strict"], 12);
    let noisy = json(&["--goal-noise", "0.05", "--state-noise", "0.1"]);
    assert!(noisy["chain_strict"].as_u64().unwrap() < 12, "{noisy}");
    // A tick of sensor delay is deterministic: every run the same.
    let late = json(&["--delay", "1"]);
    let mean = late["skills_reached_mean"].as_f64().unwrap();
    assert_eq!(mean.fract(), 0.0, "{late}");
    assert!(late["chain_strict"].as_u64().unwrap() < 12, "{late}");
    // Predicted past the delay with the quadrotor's own model, every run chains again.
    let predicted = json(&["--delay", "1", "--predict"]);
    assert_eq!(
        (&predicted["chain_strict"], &predicted["predict"]),
        (&12.into(), &true.into())
    );
    let o = dcil(&["eval", q, "--predict"]);
    assert!(!o.status.success(), "--predict needs --delay");
    let o = dcil(&["eval", q, "--delay", "17", "--predict"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && e.contains("at most 16"), "{e}");
    // Values no run can use are refused, naming the flag.
    for (flag, bad) in [
        ("--goal-noise", "-0.1"),
        ("--start-noise", "NaN"),
        ("--delay", "5000"),
        ("--start-perturb", "-1"),
        ("--norm-floor", "inf"),
    ] {
        let o = dcil(&["eval", q, flag, bad]);
        let e = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success() && e.contains(flag), "{flag} {bad}: {e}");
    }
    // The quadrotor's state is its whole simulator state: it has no start perturbation of its
    // own (Fetch has), and says so.
    let o = dcil(&["eval", q, "--start-perturb", "1"]);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && e.contains("no start perturbation of its own"),
        "{e}"
    );
    // A floor of 0 is none; a floor above every input's std changes what the policy does.
    let floored = |f: &str| json(&["--action-noise", "0", "--norm-floor", f]);
    assert_eq!(floored("0")["chain_strict"], 12);
    assert_eq!(
        floored("0")["skills_reached_mean"],
        json(&["--action-noise", "0"])["skills_reached_mean"]
    );
    assert_eq!(floored("1000")["norm_floor"], 1000.0);
    assert_ne!(
        floored("1000")["skills_reached_mean"],
        json(&["--action-noise", "0"])["skills_reached_mean"]
    );
}
