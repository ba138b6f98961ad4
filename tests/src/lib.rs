//! Shared fixtures for the integration tests: a small Dubins-shaped policy and its blob.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic, missing_docs)]

use dcil_core::format::{self, Arch, Meta, Provenance, SkillSpec};
use dcil_core::{ActionBounds, GoalDim, GoalPolicy, MlpParams, ObsNormalizer, PolicyScratch};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro128PlusPlus;

/// State (x, y, θ), goal (x, y), one steering action: the Dubins maze's shapes.
pub const S: usize = 3;
pub const G: usize = 2;
pub const IN: usize = S + G;
pub const H1: usize = 16;
pub const H2: usize = 16;
pub const A: usize = 1;
pub const N: usize = 8;

pub type Params = MlpParams<IN, H1, H2, A>;
pub type Policy<'w> = GoalPolicy<'w, S, G, IN, H1, H2, A>;

/// Uniform in [-scale, scale) from a seeded xoshiro stream (24-bit mantissa, exact in f32).
pub fn uniform(rng: &mut Xoshiro128PlusPlus, scale: f32) -> f32 {
    let u = (rng.next_u32() >> 8) as f32 / (1u32 << 24) as f32;
    (2.0 * u - 1.0) * scale
}

/// Deterministic weights: layer weights scaled by 1/sqrt(fan_in), biases by 0.1.
pub fn params(seed: u64) -> Params {
    let mut rng = Xoshiro128PlusPlus::seed_from_u64(seed);
    let mut p = Params::ZERO;
    for row in &mut p.w1 {
        row.iter_mut()
            .for_each(|w| *w = uniform(&mut rng, 1.0 / (IN as f32).sqrt()));
    }
    p.b1.iter_mut().for_each(|b| *b = uniform(&mut rng, 0.1));
    for row in &mut p.w2 {
        row.iter_mut().for_each(|w| *w = uniform(&mut rng, 0.25));
    }
    p.b2.iter_mut().for_each(|b| *b = uniform(&mut rng, 0.1));
    for row in &mut p.w3 {
        row.iter_mut().for_each(|w| *w = uniform(&mut rng, 0.25));
    }
    p.b3.iter_mut().for_each(|b| *b = uniform(&mut rng, 0.1));
    p
}

pub fn normalizer() -> ObsNormalizer<IN> {
    ObsNormalizer {
        mean: [2.5, 2.5, 0.0, 2.5, 2.5],
        inv_std: [0.7, 0.7, 0.5, 0.7, 0.7],
        clip: 5.0,
    }
}

pub fn bounds() -> ActionBounds<A> {
    ActionBounds::new([-1.0], [1.0]).unwrap()
}

pub fn policy(p: &Params) -> Policy<'_> {
    GoalPolicy::new(normalizer(), p.view(), bounds()).unwrap()
}

pub const GOLDEN_INPUT: [f32; IN] = [0.6, 0.5, 0.1, 1.76, 0.24];

pub fn act(pol: &Policy<'_>, input: &[f32; IN]) -> [f32; A] {
    let mut scratch = PolicyScratch::ZERO;
    scratch.input = *input;
    let mut out = [0.0; A];
    pol.act_on_input(&mut scratch, &mut out);
    out
}

/// A metadata block for `p`, with its golden output computed by dcil-core.
pub fn meta(p: &Params) -> Meta {
    let n = normalizer();
    let b = bounds();
    let skills = [(1.76, 0.24), (2.93, 0.29), (3.99, 0.12), (4.78, 0.80)];
    Meta {
        arch: Arch {
            state: S as u16,
            goal: G as u16,
            hidden: [H1 as u16, H2 as u16],
            action: 1,
        },
        goal_space: heapless::Vec::from_slice(&[GoalDim::position(0), GoalDim::position(1)])
            .unwrap(),
        goal_encoding: dcil_core::GoalEncoding::Absolute,
        norm_mean: heapless::Vec::from_slice(&n.mean).unwrap(),
        norm_inv_std: heapless::Vec::from_slice(&n.inv_std).unwrap(),
        norm_clip: n.clip,
        action_low: heapless::Vec::from_slice(b.low()).unwrap(),
        action_high: heapless::Vec::from_slice(b.high()).unwrap(),
        skills: skills
            .iter()
            .enumerate()
            .map(|(i, (x, y))| SkillSpec {
                // Skill 0 starts at the demonstration's start; skill i at goal i − 1.
                start: heapless::Vec::from_slice(&match i {
                    0 => [0.6, 0.5, -0.18],
                    _ => [skills[i - 1].0, skills[i - 1].1, 0.1 * i as f32],
                })
                .unwrap(),
                goal: heapless::Vec::from_slice(&[*x, *y]).unwrap(),
                eps: 0.1,
                budget: 13 + 2 * (i as u32 % 2),
            })
            .collect(),
        golden_input: heapless::Vec::from_slice(&GOLDEN_INPUT).unwrap(),
        golden_output: heapless::Vec::from_slice(&act(&policy(p), &GOLDEN_INPUT)).unwrap(),
        provenance: Provenance {
            seed: 42,
            config_hash: 0x0123_4567_89ab_cdef,
            code_rev: heapless::String::try_from("0000000000000000000000000000000000000000")
                .unwrap(),
        },
    }
}

pub fn flat_weights(p: &Params) -> Vec<f32> {
    p.iter().copied().collect()
}

/// Encodes `meta` with `weights` into a fresh buffer.
pub fn encode(meta: &Meta, weights: &[f32]) -> Vec<u8> {
    let mut buf = vec![0u8; format::max_encoded_len(weights.len())];
    let n = format::encode_into(meta, weights, &mut buf).unwrap();
    buf.truncate(n);
    buf
}

/// The sample blob: seed-42 weights and their metadata.
pub fn sample_blob() -> Vec<u8> {
    let p = params(42);
    encode(&meta(&p), &flat_weights(&p))
}

/// Recomputes the CRC after a deliberate edit, so tests reach the checks behind it.
pub fn reseal(blob: &mut [u8]) {
    let n = blob.len();
    let crc = format::crc32(&blob[..n - 4]);
    blob[n - 4..].copy_from_slice(&crc.to_le_bytes());
}

/// The tiny blob of `docs/format.md`'s worked example: a 5 → 2 → 2 → 1 policy, one skill.
pub fn worked_example_blob() -> Vec<u8> {
    type P = MlpParams<5, 2, 2, 1>;
    let mut p = P::ZERO;
    p.w1 = [[0.5, 0.0, 0.0, -0.5, 0.0], [0.0, 0.5, 0.0, 0.0, -0.5]];
    p.w2 = [[1.0, 0.0], [0.0, 1.0]];
    p.w3 = [[1.0, -1.0]];
    p.b3 = [0.25];
    let n = ObsNormalizer::<5>::identity(10.0);
    let b = bounds();
    let pol: GoalPolicy<'_, 3, 2, 5, 2, 2, 1> = GoalPolicy::new(n, p.view(), b).unwrap();
    let golden_input = [0.6, 0.5, 0.0, 1.0, 0.5];
    let mut scratch = PolicyScratch::ZERO;
    scratch.input = golden_input;
    let mut out = [0.0];
    pol.act_on_input(&mut scratch, &mut out);
    let meta = Meta {
        arch: Arch {
            state: 3,
            goal: 2,
            hidden: [2, 2],
            action: 1,
        },
        goal_space: heapless::Vec::from_slice(&[GoalDim::position(0), GoalDim::position(1)])
            .unwrap(),
        goal_encoding: dcil_core::GoalEncoding::Absolute,
        norm_mean: heapless::Vec::from_slice(&n.mean).unwrap(),
        norm_inv_std: heapless::Vec::from_slice(&n.inv_std).unwrap(),
        norm_clip: n.clip,
        action_low: heapless::Vec::from_slice(b.low()).unwrap(),
        action_high: heapless::Vec::from_slice(b.high()).unwrap(),
        skills: heapless::Vec::from_slice(&[SkillSpec {
            start: heapless::Vec::from_slice(&[0.6, 0.5, 0.0]).unwrap(),
            goal: heapless::Vec::from_slice(&[1.0, 0.5]).unwrap(),
            eps: 0.1,
            budget: 13,
        }])
        .unwrap(),
        golden_input: heapless::Vec::from_slice(&golden_input).unwrap(),
        golden_output: heapless::Vec::from_slice(&out).unwrap(),
        provenance: Provenance {
            seed: 1,
            config_hash: 0,
            code_rev: heapless::String::try_from("docs").unwrap(),
        },
    };
    encode(&meta, &p.iter().copied().collect::<Vec<_>>())
}

/// `xxd`-style lines: offset, 16 hex bytes.
pub fn hex_dump(bytes: &[u8]) -> String {
    bytes
        .chunks(16)
        .enumerate()
        .map(|(i, c)| {
            let hex: Vec<String> = c.iter().map(|b| format!("{b:02x}")).collect();
            format!("{:04x}: {}\n", i * 16, hex.join(" "))
        })
        .collect()
}

/// The lines a firmware image prints for a closed-loop run (`firmware/src/bin/`): each chain
/// event, the ticks, the skills reached and the action-trace hash, made on the host from the
/// run's tick reports so the emulated boards' output can be compared with them.
pub fn firmware_lines<const ACT: usize>(
    reports: &[dcil_runtime::TickReport<ACT>],
    reached: usize,
) -> String {
    use std::fmt::Write as _;
    let mut hash = dcil_runtime::ActionHash::new();
    let mut out = String::new();
    for r in reports {
        hash.add(&r.action);
        if let Some(e) = r.event {
            let _ = writeln!(out, "event tick {} {} {}", r.tick, e.name(), e.index());
        }
    }
    let _ = writeln!(out, "ticks {}", reports.len());
    let _ = writeln!(out, "skills reached {reached}");
    let _ = writeln!(out, "trace hash 0x{:016x}", hash.value());
    out
}
