//! The record of a finished run: the summary `dcil train --json` prints, `summary.json` holds
//! and a sweep keeps, one line per run, in `runs.jsonl`; with its schema version, so that a
//! record written by an older dcil is read into today's meaning ([`any_version`]).
//!
//! Versions: 1, records without a `record` key (before 2026-12-21), which may lack
//! `env_steps_to_first_strict_chain` (written before the strict count); 2, the key written
//! always (`null`: no strict chain). A version-1 record with the key is read as version 2.

use dcil_train::baselines::Method;
use dcil_train::config::Variant;
use serde::{Deserialize, Serialize};

/// The schema version this build writes.
pub const RECORD_VERSION: u32 = 2;

fn version_1() -> u32 {
    1
}

/// The summary printed as JSON (and kept in a sweep's records).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Summary {
    /// The record's schema version: [`RECORD_VERSION`] when written. A record without one is
    /// version 1; [`any_version`] reads every version into this one's meaning.
    #[serde(default = "version_1")]
    pub record: u32,
    /// The final chained evaluation reached the last goal with the task done (Fetch: the box in
    /// the compartment).
    pub chain_success: bool,
    /// The final chained evaluation reached every goal, none after a timeout.
    #[serde(default)]
    pub chain_strict: bool,
    /// Env steps taken.
    pub env_steps: u64,
    /// Env steps at the first full chain.
    pub env_steps_to_first_chain: Option<u64>,
    /// Wall seconds at the first full chain.
    pub wall_seconds_to_first_chain: Option<f64>,
    /// Env steps at the first strict full chain (every goal, none after a timeout), if any.
    /// Known from record version 2 on ([`Summary::strict_known`]).
    #[serde(default)]
    pub env_steps_to_first_strict_chain: Option<u64>,
    /// Wall seconds of training.
    pub wall_seconds: f64,
    /// Env steps per second (evaluations included).
    pub env_steps_per_second: f64,
    /// Skills reached in the final chained evaluation.
    pub skills_reached: usize,
    /// Skills in the chain.
    pub skills_total: usize,
    /// Highest zone (1–23) of the final chained evaluation (0 on Fetch).
    pub max_zone: u8,
    /// Fetch: the box is in the target compartment at the end of the final chained run.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub box_placed: Option<bool>,
    /// Env steps at the evaluation whose policy was exported (with the robust stop rule the
    /// most robust measured policy; else the first full chain, else the best chain seen).
    pub policy_from_step: u64,
    /// Wall seconds of training at that evaluation (DCIL runs; absent in older records).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wall_seconds_to_policy: Option<f64>,
    /// The robust stop rule's measurements (`dcil.robust_runs`), when it ran: how many, and the
    /// exported policy's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust_stop: Option<RobustStop>,
    /// The training seed.
    pub seed: u64,
    /// The demonstration ("rrt:D" or the file).
    pub demo: String,
    /// Which ablation.
    pub variant: Variant,
    /// What was trained (DCIL unless a baseline; for a baseline `max_zone` is its progress
    /// measure and the "chain" is its one goal, the demonstration's end).
    #[serde(default, skip_serializing_if = "is_dcil")]
    pub method: Method,
    /// Updates rolled back because they left a loss or a parameter non-finite.
    #[serde(default)]
    pub divergences: u32,
    /// Training was stopped because updates kept diverging (the policy is the best evaluated).
    #[serde(default)]
    pub diverged: bool,
    /// The int8 policy's chained run (DCIL runs; absent in older records).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub int8: Option<Int8Summary>,
    /// The exported policies under the environment's robustness noise (DCIL runs of an
    /// environment that has one; absent in older records).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robustness: Option<Robustness>,
    /// The run directory, when one was written.
    pub out: Option<String>,
}

/// The exported policies' chains under noise: how many of `runs` noisy runs chain strictly,
/// and how many do the task.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Robustness {
    /// The noise, as `dcil eval` names it.
    pub noise: String,
    /// Runs.
    pub runs: u64,
    /// The first run's noise seed.
    pub seed: u64,
    /// Strict chains of the f32 policy: every goal reached in its budget, in order, and the
    /// task done.
    pub f32_strict: u64,
    /// Strict chains of the int8 policy, if there is one.
    pub int8_strict: Option<u64>,
    /// Runs of the f32 policy that reach the last goal with the task done, a skill that runs
    /// out of its budget handing over to the next ([`dcil_core::TimeoutRule::Continue`], the
    /// paper's evaluation; Fetch: the box placed). Absent in records before 2026-12-24.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub f32_task: Option<u64>,
    /// The same of the int8 policy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub int8_task: Option<u64>,
}

/// What the robust stop rule measured while training (on its own noise seeds).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct RobustStop {
    /// Robust measurements made.
    pub measurements: usize,
    /// Noisy runs per measurement.
    pub runs: u32,
    /// The exported policy's strict chains in them, f32 (absent: no measured policy was
    /// exported).
    pub f32_strict: Option<u32>,
    /// And its int8 form's.
    pub int8_strict: Option<u32>,
    /// Whether the exported policy met the target (the run ended by the rule).
    pub met: bool,
}

#[allow(
    clippy::trivially_copy_pass_by_ref,
    reason = "serde's skip_serializing_if signature"
)]
fn is_dcil(m: &Method) -> bool {
    *m == Method::Dcil
}

impl Summary {
    /// Whether the record knows its first strict chain (version 2 on; an older record left
    /// `env_steps_to_first_strict_chain` out, unknown).
    pub fn strict_known(&self) -> bool {
        self.record >= 2
    }
}

/// Reads a record of any version (`deserialize_with` for a record inside another): a version-1
/// record that has the strict count is version 2.
pub fn any_version<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Summary, D::Error> {
    let v = serde_json::Value::deserialize(d)?;
    let has_strict = v.get("env_steps_to_first_strict_chain").is_some();
    let mut s: Summary = serde_json::from_value(v).map_err(serde::de::Error::custom)?;
    if s.record < 2 && has_strict {
        s.record = 2;
    }
    if s.record > RECORD_VERSION {
        return Err(serde::de::Error::custom(format!(
            "a run record of version {} (this dcil reads up to {RECORD_VERSION}): it was written by a newer dcil",
            s.record
        )));
    }
    Ok(s)
}

/// What the int8 policy of a run does, beside the f32 one.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct Int8Summary {
    /// Its chained evaluation reached the last goal with the task done.
    pub chain_success: bool,
    /// And every goal, none after a timeout.
    pub chain_strict: bool,
    /// Skills reached.
    pub skills_reached: usize,
    /// Highest zone of the chained run (0 on Fetch).
    pub max_zone: u8,
    /// Bytes of the int8 blob.
    pub bytes: usize,
    /// Bytes of the f32 blob.
    pub f32_bytes: usize,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(line: &str) -> Result<Summary, serde_json::Error> {
        any_version(&mut serde_json::Deserializer::from_str(line))
    }

    const OLD: &str = r#"{"chain_success":true,"env_steps":5,"env_steps_to_first_chain":5,"wall_seconds_to_first_chain":1.0,"wall_seconds":1.0,"env_steps_per_second":5.0,"skills_reached":1,"skills_total":1,"max_zone":1,"policy_from_step":5,"seed":1,"demo":"rrt:1","variant":"full","out":null"#;

    #[test]
    fn records_of_every_version_read_into_todays_meaning() {
        // Version 1 before the strict count: unknown.
        let v1 = read(&format!("{OLD}}}")).unwrap();
        assert_eq!((v1.record, v1.strict_known()), (1, false));
        // Version 1 with it (null: none): version 2.
        let v1s = read(&format!("{OLD},\"env_steps_to_first_strict_chain\":null}}")).unwrap();
        assert_eq!((v1s.record, v1s.env_steps_to_first_strict_chain), (2, None));
        assert!(v1s.strict_known());
        // Today's, written and read back.
        let mut now = v1s.clone();
        (now.record, now.env_steps_to_first_strict_chain) = (RECORD_VERSION, Some(5));
        let text = serde_json::to_string(&now).unwrap();
        assert!(text.starts_with("{\"record\":2,"), "{text}");
        let back = read(&text).unwrap();
        assert_eq!(back.env_steps_to_first_strict_chain, Some(5));
        // A newer dcil's record is refused, saying so.
        let e = read(&format!("{OLD},\"record\":3}}"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("newer dcil"), "{e}");
    }
}
