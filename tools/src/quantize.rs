//! `dcil quantize RUN`: the int8 form of a run's f32 policy calibrated on the states the f32
//! policy visits in its own chained run, for runs whose `policy-int8.dcil` was calibrated on
//! replay states (`dcil.int8_calibration = "replay"`, the maze's default); both chains are
//! reported. With `"chain"` a run writes this same blob itself.

use std::path::{Path, PathBuf};

use dcil_core::TimeoutRule;
use dcil_core::format::{self, LoadedPolicy, MetaView};
use dcil_train::chain_eval::{self, ChainRun};
use dcil_train::env::GoalEnv;
use dcil_train::quant::Int8Actor;
use serde::Serialize;

/// What `dcil quantize` measured.
#[derive(Debug, Serialize)]
pub struct Report {
    /// The int8 blob written.
    pub out: String,
    /// Bytes of the f32 and int8 blobs.
    pub bytes: [usize; 2],
    /// Calibration inputs (ticks of the f32 chain).
    pub calibration_ticks: usize,
    /// The f32 and int8 chains: skills reached.
    pub skills_reached: [usize; 2],
    /// The f32 and int8 chains: every goal reached with the task done, none after a timeout.
    pub chain_strict: [bool; 2],
    /// Skills in the chain.
    pub skills_total: usize,
}

/// Runs `dcil quantize`.
pub fn run(dir: &Path, out: Option<PathBuf>, json: bool) -> Result<(), String> {
    let blob_path = dir.join("policy.dcil");
    let bytes = std::fs::read(&blob_path).map_err(|e| format!("{}: {e}", blob_path.display()))?;
    let out = out.unwrap_or_else(|| dir.join("policy-int8-chain.dcil"));
    // Anything under that name, a dangling link too, is left alone.
    if std::fs::symlink_metadata(&out).is_ok() {
        return Err(format!(
            "{} exists: dcil quantize does not replace a file",
            out.display()
        ));
    }
    let view = format::BlobView::parse(&bytes)
        .map_err(|e| format!("{}: invalid policy blob: {e}", blob_path.display()))?;
    if view.kind() != format::WeightKind::F32 {
        return Err(format!("{}: already an int8 blob", blob_path.display()));
    }
    let flat: Vec<f32> = view
        .weights()
        .map(|w| w.iter().collect())
        .unwrap_or_default();
    let env = crate::envs::for_blob(view.meta().arch)
        .map_err(|e| format!("{}: {e}", blob_path.display()))?;
    let (int8, r) = env.quantize(dir, &bytes, &flat, view.meta())?;
    crate::files::write_new(&out, &int8)?;
    let report = Report {
        out: out.display().to_string(),
        bytes: [bytes.len(), int8.len()],
        ..r
    };
    if json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| e.to_string())?
        );
    } else {
        println!(
            "wrote {} ({} bytes, f32 {}), calibrated on {} ticks of the f32 chain\n  f32:  {} of {} skills{}\n  int8: {} of {} skills{}",
            report.out,
            report.bytes[1],
            report.bytes[0],
            report.calibration_ticks,
            report.skills_reached[0],
            report.skills_total,
            if report.chain_strict[0] {
                ", strict full chain"
            } else {
                ""
            },
            report.skills_reached[1],
            report.skills_total,
            if report.chain_strict[1] {
                ", strict full chain"
            } else {
                ""
            },
        );
    }
    Ok(())
}

/// The int8 blob of `l` (f32 weights `flat`, metadata `meta`) calibrated on its chained run in `env`,
/// and the two chains (`int8_chain` runs the int8 blob).
pub fn quantize_loaded<
    E,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
>(
    env: &mut E,
    l: &LoadedPolicy<'_, S, G, IN, H1, H2, A, N>,
    flat: &[f32],
    meta: &MetaView<'_>,
    int8_chain: impl FnOnce(&[u8]) -> Result<ChainRun<S>, String>,
) -> Result<(Vec<u8>, Report), String>
where
    E: GoalEnv<S, G, A>,
{
    // The policy's own evaluation leaves the encoded, normalised input in its scratch.
    let mut inputs = Vec::new();
    let mut scratch = dcil_core::PolicyScratch::ZERO;
    let f32_run = chain_eval::run_chain(
        env,
        &l.skills,
        &l.goal_space,
        TimeoutRule::Continue,
        |s, g| {
            let mut a = [0.0f32; A];
            l.policy.act_into(s, g, &mut scratch, &mut a);
            inputs.extend_from_slice(&scratch.normalized);
            a
        },
    );
    let q = Int8Actor::calibrate(flat, [IN, H1, H2, A], &inputs);
    let mut m = meta.to_meta().map_err(|e| e.to_string())?;
    scratch.input = meta.golden_input.to_array().ok_or("golden input")?;
    l.policy.act_on_input(&mut scratch, &mut [0.0f32; A]);
    let mut pre = [0.0f32; A];
    q.forward(&scratch.normalized, &mut pre);
    let mut out = [0.0f32; A];
    l.policy.bounds().squash(&pre, &mut out);
    m.golden_output = heapless::Vec::from_slice(&out).map_err(|_| "golden output")?;
    let mut buf = vec![0u8; format::max_encoded_len(format::int8_section_words(&m.arch))];
    let n = format::encode_int8_into(&m, &q.blob_layers(), &mut buf).map_err(|e| e.to_string())?;
    buf.truncate(n);
    let int8_run = int8_chain(&buf)?;
    Ok((
        buf,
        Report {
            out: String::new(),
            bytes: [0, 0],
            calibration_ticks: inputs.len() / IN,
            skills_reached: [f32_run.skills_reached, int8_run.skills_reached],
            chain_strict: [f32_run.strict(), int8_run.strict()],
            skills_total: l.skills.len(),
        },
    ))
}
