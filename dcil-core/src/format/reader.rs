//! The metadata read straight into the compiled policy type, field by field, in postcard's
//! wire format (varints, little-endian f32, length-prefixed sequences).
//!
//! This is the device path: it never builds the capacity-sized [`Meta`](super::Meta) (about
//! 2.4 KB, several copies of it during serde decoding), so loading needs little stack. It
//! applies the same checks, with the same errors, as `Meta::validate` and the shape check.

use super::meta::{finite, positive};
use super::{LoadError, MAX_REV_LEN, Provenance};
use crate::goal::{GoalDim, GoalEncoding, GoalKind};
use crate::skill::Skill;

struct Reader<'a> {
    b: &'a [u8],
}

impl<'a> Reader<'a> {
    fn byte(&mut self) -> Result<u8, LoadError> {
        let (first, rest) = self.b.split_first().ok_or(LoadError::Decode)?;
        self.b = rest;
        Ok(*first)
    }

    /// An unsigned LEB128 varint of at most `max_bytes` bytes that fits in `bits` bits.
    fn varint(&mut self, bits: u32) -> Result<u64, LoadError> {
        let max_bytes = bits.div_ceil(7);
        let mut v = 0u64;
        for i in 0..max_bytes {
            let b = self.byte()?;
            v |= u64::from(b & 0x7F) << (7 * i);
            if b & 0x80 == 0 {
                return if bits < 64 && v >> bits != 0 {
                    Err(LoadError::Decode)
                } else {
                    Ok(v)
                };
            }
        }
        Err(LoadError::Decode)
    }

    fn u16(&mut self) -> Result<u16, LoadError> {
        u16::try_from(self.varint(16)?).map_err(|_| LoadError::Decode)
    }
    fn u32(&mut self) -> Result<u32, LoadError> {
        u32::try_from(self.varint(32)?).map_err(|_| LoadError::Decode)
    }
    fn len(&mut self) -> Result<usize, LoadError> {
        usize::try_from(self.varint(32)?).map_err(|_| LoadError::Decode)
    }

    fn f32(&mut self) -> Result<f32, LoadError> {
        let (w, rest) = self.b.split_first_chunk::<4>().ok_or(LoadError::Decode)?;
        self.b = rest;
        Ok(f32::from_le_bytes(*w))
    }

    /// A sequence of exactly `K` f32 (`what` names it in errors), all finite.
    fn f32s<const K: usize>(&mut self, what: &'static str) -> Result<[f32; K], LoadError> {
        let n = self.len()?;
        if n != K {
            return Err(LoadError::ShapeMismatch {
                what,
                expected: K,
                found: n,
            });
        }
        let mut out = [0.0; K];
        for v in &mut out {
            *v = self.f32()?;
        }
        finite(what, &out)?;
        Ok(out)
    }
}

/// The metadata of a blob, in the compiled policy type's sizes.
#[derive(Debug, Clone)]
pub(crate) struct TypedMeta<
    const S: usize,
    const G: usize,
    const IN: usize,
    const A: usize,
    const N: usize,
> {
    pub(crate) goal_space: [GoalDim; G],
    pub(crate) goal_encoding: GoalEncoding,
    pub(crate) mean: [f32; IN],
    pub(crate) inv_std: [f32; IN],
    pub(crate) clip: f32,
    pub(crate) low: [f32; A],
    pub(crate) high: [f32; A],
    pub(crate) initial_state: [f32; S],
    pub(crate) skills: heapless::Vec<Skill<G>, N>,
    pub(crate) golden_input: [f32; IN],
    pub(crate) golden_output: [f32; A],
    pub(crate) provenance: Provenance,
}

/// Reads and checks the metadata for a policy of the given sizes.
pub(crate) fn read<
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
>(
    bytes: &[u8],
) -> Result<TypedMeta<S, G, IN, A, N>, LoadError> {
    let mut r = Reader { b: bytes };
    let (state, goal, h1, h2, action) = (r.u16()?, r.u16()?, r.u16()?, r.u16()?, r.u16()?);
    for (what, expected, found) in [
        ("state dimension", S, usize::from(state)),
        ("goal dimension", G, usize::from(goal)),
        ("hidden width 1", H1, usize::from(h1)),
        ("hidden width 2", H2, usize::from(h2)),
        ("action dimension", A, usize::from(action)),
    ] {
        if expected != found {
            return Err(LoadError::ShapeMismatch {
                what,
                expected,
                found,
            });
        }
    }
    let n = r.len()?;
    if n != G {
        return Err(LoadError::ShapeMismatch {
            what: "goal space",
            expected: G,
            found: n,
        });
    }
    let mut goal_space = [GoalDim::position(0); G];
    for (k, d) in goal_space.iter_mut().enumerate() {
        let index = r.u16()?;
        let kind = match r.u32()? {
            0 => GoalKind::Position,
            1 => GoalKind::Flag,
            _ => return Err(LoadError::Decode),
        };
        if usize::from(index) >= S {
            return Err(LoadError::InvalidValue {
                what: "goal space index",
                index: k,
            });
        }
        *d = GoalDim { index, kind };
    }
    let goal_encoding = match r.u32()? {
        0 => GoalEncoding::Absolute,
        1 => GoalEncoding::Relative,
        _ => return Err(LoadError::Decode),
    };
    let mean = r.f32s::<IN>("normaliser mean")?;
    let inv_std = r.f32s::<IN>("normaliser inv_std")?;
    positive("normaliser inv_std", &inv_std)?;
    let clip = r.f32()?;
    finite("normaliser clip", &[clip])?;
    positive("normaliser clip", &[clip])?;
    let low = r.f32s::<A>("action low")?;
    let high = r.f32s::<A>("action high")?;
    for (k, (l, h)) in low.iter().zip(&high).enumerate() {
        if !(l < h && (h - l).is_finite()) {
            return Err(LoadError::InvalidValue {
                what: "action bounds (low < high)",
                index: k,
            });
        }
    }
    let initial_state = r.f32s::<S>("initial state")?;
    let n = r.len()?;
    if n == 0 {
        return Err(LoadError::ShapeMismatch {
            what: "skills",
            expected: 1,
            found: 0,
        });
    }
    if n > N {
        return Err(LoadError::ShapeMismatch {
            what: "skill capacity",
            expected: N,
            found: n,
        });
    }
    let mut skills = heapless::Vec::new();
    for k in 0..n {
        let m = r.len()?;
        if m != G {
            return Err(LoadError::ShapeMismatch {
                what: "skill goal",
                expected: G,
                found: m,
            });
        }
        let mut goal = [0.0; G];
        for v in &mut goal {
            *v = r.f32()?;
        }
        if !goal.iter().all(|v| v.is_finite()) {
            return Err(LoadError::NonFinite {
                what: "skill goal",
                index: k,
            });
        }
        let eps = r.f32()?;
        if !(eps.is_finite() && eps > 0.0) {
            return Err(LoadError::InvalidValue {
                what: "skill eps (> 0)",
                index: k,
            });
        }
        let budget = r.u32()?;
        if budget == 0 {
            return Err(LoadError::InvalidValue {
                what: "skill budget (>= 1)",
                index: k,
            });
        }
        skills
            .push(Skill { goal, eps, budget })
            .map_err(|_| LoadError::Decode)?;
    }
    let golden_input = r.f32s::<IN>("golden input")?;
    let golden_output = r.f32s::<A>("golden output")?;
    let seed = r.varint(64)?;
    let config_hash = r.varint(64)?;
    let n = r.len()?;
    if n > MAX_REV_LEN {
        return Err(LoadError::Decode);
    }
    let (rev, rest) = r.b.split_at_checked(n).ok_or(LoadError::Decode)?;
    r.b = rest;
    let rev = core::str::from_utf8(rev).map_err(|_| LoadError::Decode)?;
    let code_rev = heapless::String::try_from(rev).map_err(|_| LoadError::Decode)?;
    if !r.b.is_empty() {
        return Err(LoadError::Decode);
    }
    Ok(TypedMeta {
        goal_space,
        goal_encoding,
        mean,
        inv_std,
        clip,
        low,
        high,
        initial_state,
        skills,
        golden_input,
        golden_output,
        provenance: Provenance {
            seed,
            config_hash,
            code_rev,
        },
    })
}
