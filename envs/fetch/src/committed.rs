//! The committed Fetch policy: the one run of Figure 7 that chains the task (`dcil train --env
//! fetch --demo-seed 3 --seed 1`, `docs/results.md`; `data/policy.toml` holds its settings), and
//! its int8 form (`dcil quantize`, calibrated on its own chained run). The processor-in-the-loop
//! firmware embeds one of them; the host side of that loop loads the same bytes from here.

pub use dcil_core::format::Aligned;

/// The committed Fetch policy blob (f32), 4-aligned.
pub static BLOB: &Aligned<[u8]> = &Aligned(*include_bytes!("../data/policy.dcil"));

/// Its int8 form, 4-aligned.
pub static BLOB_INT8: &Aligned<[u8]> = &Aligned(*include_bytes!("../data/policy-int8.dcil"));

/// The expert demonstration's seed the policy was trained on (`expert_demo(DEMO_SEED)` gives
/// its skills' start states back).
pub const DEMO_SEED: u64 = 3;
