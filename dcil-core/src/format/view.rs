//! The one metadata decoder: a checked, zero-copy view of the postcard-encoded [`Meta`]
//! (varints, little-endian f32, length-prefixed sequences).
//!
//! [`MetaView::parse`] walks the bytes once, checks every length against the blob's own layer
//! sizes and every value against its range, and keeps the float runs as borrowed bytes. The
//! typed loaders copy from it into the compiled policy type; `dcil inspect` reads it as it is;
//! the encoder runs it on what it wrote. It never builds the capacity-sized [`Meta`], so a
//! microcontroller loads a blob with little stack.
//!
//! Varints must be canonical (the shortest encoding, as postcard writes them) and fit their
//! type, so one policy has exactly one encoding.
//!
//! [`Meta`]: super::Meta

use super::{
    Arch, LoadError, MAX_ACTION, MAX_GOAL, MAX_REV_LEN, MAX_SKILLS, MAX_STATE, Meta, Provenance,
    SkillSpec,
};
use crate::goal::{GoalDim, GoalEncoding, GoalKind};

/// A run of little-endian f32 inside a blob (checked finite by [`MetaView::parse`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct F32s<'a> {
    bytes: &'a [u8],
}

impl<'a> F32s<'a> {
    /// The f32 of `bytes` (a trailing partial word is not one).
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Self { bytes }
    }

    /// Number of values.
    pub fn len(&self) -> usize {
        self.bytes.len() / 4
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    /// Value `i`.
    pub fn get(&self, i: usize) -> Option<f32> {
        let (words, _) = self.bytes.as_chunks::<4>();
        words.get(i).map(|w| f32::from_le_bytes(*w))
    }

    /// The values in order.
    pub fn iter(&self) -> impl Iterator<Item = f32> + 'a {
        let (words, _) = self.bytes.as_chunks::<4>();
        words.iter().map(|w| f32::from_le_bytes(*w))
    }

    /// The values as an array of exactly `K`, or `None` for another length.
    pub fn to_array<const K: usize>(&self) -> Option<[f32; K]> {
        if self.len() != K {
            return None;
        }
        let mut out = [0.0; K];
        for (o, v) in out.iter_mut().zip(self.iter()) {
            *o = v;
        }
        Some(out)
    }
}

/// One skill as the blob stores it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkillView<'a> {
    /// Where the skill starts (S values).
    pub start: F32s<'a>,
    /// The skill-goal (G values).
    pub goal: F32s<'a>,
    /// Success radius (finite, > 0).
    pub eps: f32,
    /// Budget in control steps (>= 1).
    pub budget: u32,
}

/// The checked metadata of a blob, borrowing its float runs from the blob.
#[derive(Debug, Clone)]
pub struct MetaView<'a> {
    /// Layer sizes.
    pub arch: Arch,
    /// The goal projection (G entries, indices < S).
    pub goal_space: heapless::Vec<GoalDim, MAX_GOAL>,
    /// How the goal enters the policy input.
    pub goal_encoding: GoalEncoding,
    /// Normaliser mean (S + G values).
    pub norm_mean: F32s<'a>,
    /// Normaliser inverse standard deviation (S + G values, > 0).
    pub norm_inv_std: F32s<'a>,
    /// Normaliser clip (finite, > 0).
    pub norm_clip: f32,
    /// Action lower bounds (A values).
    pub action_low: F32s<'a>,
    /// Action upper bounds (A values, each above its lower bound).
    pub action_high: F32s<'a>,
    /// Golden input: a raw `[state, goal]` vector (S + G values).
    pub golden_input: F32s<'a>,
    /// The deterministic action for the golden input (A values).
    pub golden_output: F32s<'a>,
    /// The training seed.
    pub seed: u64,
    /// The hash of the training configuration.
    pub config_hash: u64,
    /// The code revision that trained it (at most 40 bytes of UTF-8).
    pub code_rev: &'a str,
    skills: &'a [u8],
    skill_count: usize,
}

struct Reader<'a> {
    b: &'a [u8],
}

impl<'a> Reader<'a> {
    fn byte(&mut self) -> Result<u8, LoadError> {
        let (first, rest) = self.b.split_first().ok_or(LoadError::Decode)?;
        self.b = rest;
        Ok(*first)
    }

    /// A canonical unsigned LEB128 varint that fits in `bits` bits.
    fn varint(&mut self, bits: u32) -> Result<u64, LoadError> {
        let max_bytes = bits.div_ceil(7);
        let mut v = 0u64;
        for i in 0..max_bytes {
            let b = self.byte()?;
            let payload = u64::from(b & 0x7F);
            // The last byte may hold only the bits the type has left.
            let shift = 7 * i;
            if shift + 7 > bits && payload >> (bits - shift) != 0 {
                return Err(LoadError::Decode);
            }
            v |= payload << shift;
            if b & 0x80 == 0 {
                // A zero final byte after others is a longer encoding of a shorter value.
                return if i > 0 && b == 0 {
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

    fn take(&mut self, n: usize) -> Result<&'a [u8], LoadError> {
        let (head, rest) = self.b.split_at_checked(n).ok_or(LoadError::Decode)?;
        self.b = rest;
        Ok(head)
    }

    fn f32(&mut self) -> Result<f32, LoadError> {
        let (w, rest) = self.b.split_first_chunk::<4>().ok_or(LoadError::Decode)?;
        self.b = rest;
        Ok(f32::from_le_bytes(*w))
    }

    /// A sequence of exactly `n` finite f32 (`what` names it in errors).
    fn f32s(&mut self, what: &'static str, n: usize) -> Result<F32s<'a>, LoadError> {
        let found = self.len()?;
        if found != n {
            return Err(LoadError::ShapeMismatch {
                what,
                expected: n,
                found,
            });
        }
        let bytes = self.take(4 * n)?;
        let run = F32s { bytes };
        finite(what, run)?;
        Ok(run)
    }

    fn skill(&mut self, s: usize, g: usize, k: usize) -> Result<SkillView<'a>, LoadError> {
        let start = self.f32s("skill start", s)?;
        let goal = self.f32s("skill goal", g)?;
        let eps = self.f32()?;
        if !(eps.is_finite() && eps > 0.0) {
            return Err(LoadError::InvalidValue {
                what: "skill eps (> 0)",
                index: k,
            });
        }
        let budget = self.u32()?;
        if budget == 0 {
            return Err(LoadError::InvalidValue {
                what: "skill budget (>= 1)",
                index: k,
            });
        }
        Ok(SkillView {
            start,
            goal,
            eps,
            budget,
        })
    }
}

/// The first non-finite value of `what`, as an error.
fn finite(what: &'static str, xs: F32s<'_>) -> Result<(), LoadError> {
    match xs.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(LoadError::NonFinite { what, index }),
        None => Ok(()),
    }
}

/// The first value of `what` that is not positive, as an error.
fn positive(what: &'static str, xs: F32s<'_>) -> Result<(), LoadError> {
    match xs.iter().position(|v| v <= 0.0) {
        Some(index) => Err(LoadError::InvalidValue { what, index }),
        None => Ok(()),
    }
}

impl<'a> MetaView<'a> {
    /// Decodes and checks the metadata, in wire order: layer sizes (within the format's
    /// capacities), goal space, goal encoding, normaliser, action bounds, skills, golden
    /// vector, provenance; no byte may be left over.
    pub fn parse(bytes: &'a [u8]) -> Result<Self, LoadError> {
        let mut r = Reader { b: bytes };
        let arch = Arch {
            state: r.u16()?,
            goal: r.u16()?,
            hidden: [r.u16()?, r.u16()?],
            action: r.u16()?,
        };
        let (s, g, a) = (
            usize::from(arch.state),
            usize::from(arch.goal),
            usize::from(arch.action),
        );
        for (what, capacity, found) in [
            ("state dimension", MAX_STATE, s),
            ("goal dimension", MAX_GOAL, g),
            ("action dimension", MAX_ACTION, a),
            (
                "hidden width 1",
                usize::from(u16::MAX),
                usize::from(arch.hidden[0]),
            ),
            (
                "hidden width 2",
                usize::from(u16::MAX),
                usize::from(arch.hidden[1]),
            ),
        ] {
            if found == 0 || found > capacity {
                return Err(LoadError::ShapeMismatch {
                    what,
                    // The nearest allowed size (not `clamp`, which asserts).
                    expected: if found == 0 { 1 } else { capacity },
                    found,
                });
            }
        }
        let n = r.len()?;
        if n != g {
            return Err(LoadError::ShapeMismatch {
                what: "goal space",
                expected: g,
                found: n,
            });
        }
        let mut goal_space = heapless::Vec::new();
        for k in 0..n {
            let index = r.u16()?;
            let kind = match r.u32()? {
                0 => GoalKind::Position,
                1 => GoalKind::Flag,
                _ => return Err(LoadError::Decode),
            };
            if usize::from(index) >= s {
                return Err(LoadError::InvalidValue {
                    what: "goal space index",
                    index: k,
                });
            }
            goal_space
                .push(GoalDim { index, kind })
                .map_err(|_| LoadError::Decode)?;
        }
        let goal_encoding = match r.u32()? {
            0 => GoalEncoding::Absolute,
            1 => GoalEncoding::Relative,
            _ => return Err(LoadError::Decode),
        };
        let input = arch.input();
        let norm_mean = r.f32s("normaliser mean", input)?;
        let norm_inv_std = r.f32s("normaliser inv_std", input)?;
        positive("normaliser inv_std", norm_inv_std)?;
        let norm_clip = r.f32()?;
        if !(norm_clip.is_finite() && norm_clip > 0.0) {
            return Err(LoadError::InvalidValue {
                what: "normaliser clip",
                index: 0,
            });
        }
        let action_low = r.f32s("action low", a)?;
        let action_high = r.f32s("action high", a)?;
        for k in 0..a {
            let (l, h) = (action_low.get(k), action_high.get(k));
            let (Some(l), Some(h)) = (l, h) else {
                return Err(LoadError::Decode);
            };
            if !(l < h && (h - l).is_finite()) {
                return Err(LoadError::InvalidValue {
                    what: "action bounds (low < high)",
                    index: k,
                });
            }
        }
        let skill_count = r.len()?;
        if skill_count == 0 || skill_count > MAX_SKILLS {
            return Err(LoadError::ShapeMismatch {
                what: "skills",
                expected: if skill_count == 0 { 1 } else { MAX_SKILLS },
                found: skill_count,
            });
        }
        let before = r.b;
        for k in 0..skill_count {
            r.skill(s, g, k)?;
        }
        let skills = before
            .get(..before.len() - r.b.len())
            .ok_or(LoadError::Decode)?;
        let golden_input = r.f32s("golden input", input)?;
        let golden_output = r.f32s("golden output", a)?;
        let seed = r.varint(64)?;
        let config_hash = r.varint(64)?;
        let n = r.len()?;
        if n > MAX_REV_LEN {
            return Err(LoadError::Decode);
        }
        let code_rev = core::str::from_utf8(r.take(n)?).map_err(|_| LoadError::Decode)?;
        if !r.b.is_empty() {
            return Err(LoadError::Decode);
        }
        Ok(Self {
            arch,
            goal_space,
            goal_encoding,
            norm_mean,
            norm_inv_std,
            norm_clip,
            action_low,
            action_high,
            golden_input,
            golden_output,
            seed,
            config_hash,
            code_rev,
            skills,
            skill_count,
        })
    }

    /// Number of skills (1 ..= `MAX_SKILLS`).
    pub fn skill_count(&self) -> usize {
        self.skill_count
    }

    /// The metadata as the encoder takes it (to write a blob again, for example with other
    /// weights). A parsed view always fits; the error is for a caller's own view only.
    pub fn to_meta(&self) -> Result<Meta, LoadError> {
        fn vec<const C: usize>(r: F32s<'_>) -> Result<heapless::Vec<f32, C>, LoadError> {
            let mut v = heapless::Vec::new();
            for x in r.iter() {
                v.push(x).map_err(|_| LoadError::Decode)?;
            }
            Ok(v)
        }
        let mut skills = heapless::Vec::new();
        for s in self.skills() {
            skills
                .push(SkillSpec {
                    start: vec(s.start)?,
                    goal: vec(s.goal)?,
                    eps: s.eps,
                    budget: s.budget,
                })
                .map_err(|_| LoadError::Decode)?;
        }
        Ok(Meta {
            arch: self.arch,
            goal_space: self.goal_space.clone(),
            goal_encoding: self.goal_encoding,
            norm_mean: vec(self.norm_mean)?,
            norm_inv_std: vec(self.norm_inv_std)?,
            norm_clip: self.norm_clip,
            action_low: vec(self.action_low)?,
            action_high: vec(self.action_high)?,
            skills,
            golden_input: vec(self.golden_input)?,
            golden_output: vec(self.golden_output)?,
            provenance: Provenance {
                seed: self.seed,
                config_hash: self.config_hash,
                code_rev: heapless::String::try_from(self.code_rev)
                    .map_err(|_| LoadError::Decode)?,
            },
        })
    }

    /// The skills, in chain order.
    pub fn skills(&self) -> impl Iterator<Item = SkillView<'a>> + 'a {
        let (s, g) = (usize::from(self.arch.state), usize::from(self.arch.goal));
        let mut r = Reader { b: self.skills };
        // Parsed once already, so every entry decodes.
        (0..self.skill_count).map_while(move |k| r.skill(s, g, k).ok())
    }
}
