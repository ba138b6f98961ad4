//! The `dcil` binary on small inputs: what it writes, what it prints, how it fails.
#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn dcil(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_dcil"))
        .args(args)
        .output()
        .expect("dcil runs")
}

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("dcil-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn policy() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/policies/maze.dcil")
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
        "config.txt",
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
    assert_eq!(v["skills"].as_array().unwrap().len(), 20);
    let e = dcil(&["eval", "--json", policy().to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&e.stdout).unwrap();
    assert_eq!(v["max_zone"], 23);
    assert_eq!(v["skills_reached"], 19);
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
    let o = dcil(&["train", "--max-steps", "0x"]);
    assert!(!o.status.success());
}

#[test]
fn config_prints_the_defaults() {
    let o = dcil(&["config"]);
    assert!(o.status.success());
    let text = String::from_utf8(o.stdout).unwrap();
    for key in [
        "eps_dist",
        "batch_size",
        "overshoot",
        "bonus",
        "goal_encoding",
        "gamma",
    ] {
        assert!(text.contains(key), "{key} missing from\n{text}");
    }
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
