use dcil_core::{Mlp, MlpScratch};
use dcil_tests::*;

/// The same network in f64, to show the pinned bits are the right numbers and not just stable.
fn reference_f64(p: &Params, x: &[f32; IN]) -> f64 {
    let layer = |w: &[Vec<f64>], b: &[f64], x: &[f64], relu: bool| -> Vec<f64> {
        w.iter()
            .zip(b)
            .map(|(row, b)| {
                let v = b + row.iter().zip(x).map(|(w, x)| w * x).sum::<f64>();
                if relu { v.max(0.0) } else { v }
            })
            .collect()
    };
    let rows = |w: &[[f32; IN]]| {
        w.iter()
            .map(|r| r.iter().map(|v| *v as f64).collect())
            .collect()
    };
    let w1: Vec<Vec<f64>> = rows(&p.w1);
    let w2: Vec<Vec<f64>> =
        p.w2.iter()
            .map(|r| r.iter().map(|v| *v as f64).collect())
            .collect();
    let w3: Vec<Vec<f64>> =
        p.w3.iter()
            .map(|r| r.iter().map(|v| *v as f64).collect())
            .collect();
    let f = |v: &[f32]| v.iter().map(|v| *v as f64).collect::<Vec<f64>>();
    let h1 = layer(&w1, &f(&p.b1), &f(x), true);
    let h2 = layer(&w2, &f(&p.b2), &h1, true);
    layer(&w3, &f(&p.b3), &h2, false)[0]
}

const INPUTS: [[f32; IN]; 4] = [
    [0.1, -0.2, 0.3, -0.4, 0.5],
    [0.0; IN],
    [1.0, 2.0, -3.0, 4.0, -5.0],
    GOLDEN_INPUT,
];

/// MLP outputs of `params(42)` on `INPUTS`, as f32 bits. A change here means the arithmetic
/// changed: every deployed blob's golden check would fail, so bump the format version.
const MLP_BITS: [u32; 4] = [0xbce3_b6f4, 0xbd3b_d9a7, 0xbef3_a27c, 0xbd81_8112];
/// Policy actions (normalise → MLP → tanh) on the same inputs.
const ACTION_BITS: [u32; 4] = [0xbe55_e282, 0xbe44_d937, 0xbe30_552f, 0xbdbf_6062];

#[test]
fn mlp_outputs_are_pinned_bit_patterns() {
    let p = params(42);
    let mlp: Mlp<'_, IN, H1, H2, A> = p.view();
    let mut scratch = MlpScratch::ZERO;
    let mut got = [0u32; 4];
    for (x, g) in INPUTS.iter().zip(&mut got) {
        let mut out = [0.0];
        mlp.forward_into(x, &mut scratch, &mut out);
        *g = out[0].to_bits();
        let r = reference_f64(&p, x);
        assert!((out[0] as f64 - r).abs() < 1e-5, "{} vs f64 {r}", out[0]);
    }
    assert_eq!(got, MLP_BITS, "got {got:#010x?}");
}

#[test]
fn policy_actions_are_pinned_bit_patterns() {
    let p = params(42);
    let pol = policy(&p);
    let got: Vec<u32> = INPUTS.iter().map(|x| act(&pol, x)[0].to_bits()).collect();
    assert_eq!(got, ACTION_BITS, "got {got:#010x?}");
    for x in &INPUTS {
        assert!(act(&pol, x)[0].abs() <= 1.0);
    }
}
