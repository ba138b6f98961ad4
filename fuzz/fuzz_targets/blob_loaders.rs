//! The three blob loaders agree on every input: the host's `BlobView::parse`, the device's
//! `load_into` (weights into RAM) and `load_in_place` (weights viewed where they are). None
//! panics; a blob one accepts as a maze policy, all accept, with the same action bit for bit.
#![no_main]

use dcil_core::PolicyScratch;
use dcil_core::format::{self, BlobView};
use dcil_maze::policy::{self, Params};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let view = BlobView::parse(data);
    let mut params = Params::ZERO;
    let into = policy::load_into(data, &mut params);
    // The in-place loader reads f32 the caller holds: the weight section as f32.
    let weights: Vec<f32> = format::weights_section(data)
        .and_then(|(off, n)| data.get(off..off + 4 * n))
        .map(|b| {
            b.chunks_exact(4)
                .map(|w| f32::from_le_bytes([w[0], w[1], w[2], w[3]]))
                .collect()
        })
        .unwrap_or_default();
    let in_place = policy::load_in_place(data, &weights);
    match (&into, &in_place) {
        (Ok(a), Ok(b)) => {
            assert!(
                view.is_ok(),
                "the host parser refuses what the device loads"
            );
            let (mut s1, mut s2) = (PolicyScratch::ZERO, PolicyScratch::ZERO);
            let (mut x, mut y) = ([0.0f32; 1], [0.0f32; 1]);
            let st = *a.skills.initial_state();
            let g = a.skills.skills()[0].goal;
            a.policy.act_into(&st, &g, &mut s1, &mut x);
            b.policy.act_into(&st, &g, &mut s2, &mut y);
            assert_eq!(x[0].to_bits(), y[0].to_bits());
            assert!(x[0].is_finite());
            assert_eq!(a.skills, b.skills);
        }
        (Err(a), Err(b)) => assert_eq!(a, b, "the device loaders refuse for different reasons"),
        _ => panic!("one device loader accepts what the other refuses: {into:?} / {in_place:?}"),
    }
    if let Err(e) = &view {
        assert!(
            into.is_err(),
            "the device loads what the host parser refuses ({e})"
        );
    }
});
