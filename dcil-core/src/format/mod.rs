//! The policy blob: one versioned, self-checking binary file per trained policy.
//!
//! ```text
//! offset  size  field
//! 0       4     MAGIC = "DCIL"
//! 4       2     FORMAT_VERSION, u16 little-endian
//! 6       2     flags, u16 LE: 0 (f32 weights) or FLAG_INT8 (int8 weights)
//! 8       4     meta_len, u32 LE: length of the postcard-encoded Meta
//! 12      4     weight_count, u32 LE: number of f32 weights (int8: the section's 32-bit words)
//! 16      m     Meta, postcard (layer sizes, goal space, normaliser, action bounds, skills
//!               with their starts, golden vector, provenance)
//! ..      0-3   zero padding so that the weights start at a multiple of 4
//! W       4·n   weights, f32 little-endian, order w1 b1 w2 b2 w3 b3 (row-major); with
//!               FLAG_INT8 the int8 section of [`int8`](self::int8_section_words) instead
//! end-4   4     CRC-32 (IEEE) of every byte before it, u32 LE
//! ```
//!
//! The full specification, with a worked example, is `docs/format.md`. The metadata has one
//! decoder, [`MetaView::parse`]; loading ([`load_into`], [`load_in_place`]) runs it, compares
//! the sizes with the compiled policy type and re-computes the golden vector, so a policy that
//! loads cannot fail afterwards.

mod blob;
mod crc;
mod error;
mod int8;
mod load;
mod meta;
mod view;

pub use blob::{BlobView, encode_int8_into, encode_into, max_encoded_len, weights_section};
pub use crc::crc32;
pub use error::{EncodeError, LoadError};
pub use int8::{Int8Layer, int8_section_words};
pub use load::{LoadedPolicy, load_in_place, load_into};
pub use meta::{Arch, Meta, Provenance, SkillSpec};
pub use view::{F32s, MetaView, SkillView};

/// Bytes kept at a 4-byte boundary: a blob embedded as `&Aligned(*include_bytes!(…))` holds
/// its weight section as an aligned `[f32]` (`load_in_place`).
#[repr(C, align(4))]
#[derive(Debug)]
pub struct Aligned<T: ?Sized>(pub T);

/// The first four bytes of every blob.
pub const MAGIC: [u8; 4] = *b"DCIL";
/// The format version this crate reads and writes. Every change of layout or of `Meta` bumps it.
pub const FORMAT_VERSION: u16 = 3;
/// Flag bit: the weight section is int8 (`docs/format.md`). A reader that does not know a
/// flag refuses the blob, so an f32 blob's bytes are the same as before int8 existed.
pub const FLAG_INT8: u16 = 1;

/// How a blob stores its network.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightKind {
    /// f32 weights, as trained.
    F32,
    /// int8 weights with per-output-channel scales, int8 activations (`nn::quant`).
    Int8,
}

/// Bytes before the postcard-encoded metadata.
pub const PREFIX_LEN: usize = 16;
/// Upper bound on the encoded metadata: every vector at capacity, every varint at its widest
/// (5 bytes for a length or a u16/u32, 10 for a u64).
pub const MAX_META_LEN: usize = {
    /// A length-prefixed run of `n` f32.
    const fn f32s(n: usize) -> usize {
        5 + 4 * n
    }
    let arch = 5 * 5;
    let goal_space = 5 + MAX_GOAL * (5 + 5);
    let encoding = 5;
    let norm = 2 * f32s(MAX_INPUT) + 4;
    let bounds = 2 * f32s(MAX_ACTION);
    let skills = 5 + MAX_SKILLS * (f32s(MAX_STATE) + f32s(MAX_GOAL) + 4 + 5);
    let golden = f32s(MAX_INPUT) + f32s(MAX_ACTION);
    let provenance = 10 + 10 + 5 + MAX_REV_LEN;
    arch + goal_space + encoding + norm + bounds + skills + golden + provenance
};
/// Capacity of the state vector (a manipulation task's state has a few hundred values: bodies'
/// poses and velocities, contact flags).
pub const MAX_STATE: usize = 256;
/// Capacity of the goal vector.
pub const MAX_GOAL: usize = 8;
/// Capacity of the policy input (state + goal).
pub const MAX_INPUT: usize = MAX_STATE + MAX_GOAL;
/// Capacity of the action vector.
pub const MAX_ACTION: usize = 16;
/// Capacity of the skill table.
pub const MAX_SKILLS: usize = 32;
/// Capacity of the code revision string.
pub const MAX_REV_LEN: usize = 40;
