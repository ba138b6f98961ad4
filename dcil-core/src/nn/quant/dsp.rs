//! The Cortex-M4/M7 path: SXTB16 and UXTB16 split a word of four bytes into two pairs of
//! 16-bit halves (bytes 0 and 2, or 1 and 3 after a rotation), SMLAD multiplies both pairs and
//! adds them to the accumulator: four products in six instructions and two loads.
//!
//! The only `unsafe` of dcil-core: register-only instructions of ARMv7E-M, no memory access.

use core::arch::asm;

macro_rules! unpack {
    ($name:ident, $insn:literal) => {
        #[inline(always)]
        fn $name(v: u32) -> u32 {
            let r;
            // SAFETY: a register-only instruction of ARMv7E-M.
            unsafe {
                asm!(concat!($insn, " {r}, {v}"), r = lateout(reg) r, v = in(reg) v,
                    options(pure, nomem, nostack, preserves_flags))
            };
            r
        }
    };
    ($name:ident, $insn:literal, ror8) => {
        #[inline(always)]
        fn $name(v: u32) -> u32 {
            let r;
            // SAFETY: as above.
            unsafe {
                asm!(concat!($insn, " {r}, {v}, ror #8"), r = lateout(reg) r, v = in(reg) v,
                    options(pure, nomem, nostack, preserves_flags))
            };
            r
        }
    };
}
unpack!(sxtb16, "sxtb16");
unpack!(sxtb16_ror8, "sxtb16", ror8);
unpack!(uxtb16, "uxtb16");
unpack!(uxtb16_ror8, "uxtb16", ror8);

/// `acc + lo(a)·lo(b) + hi(a)·hi(b)` on signed halves.
#[inline(always)]
fn smlad(a: u32, b: u32, acc: i32) -> i32 {
    let r;
    // SAFETY: as above (it may set the Q flag, which nothing reads).
    unsafe {
        asm!("smlad {r}, {a}, {b}, {acc}", r = lateout(reg) r, a = in(reg) a, b = in(reg) b,
            acc = in(reg) acc, options(pure, nomem, nostack))
    };
    r
}

#[inline]
pub(super) fn dot(w: &[u8], x: &[u8]) -> i32 {
    let n = w.len().min(x.len());
    let (wc, wt) = w.get(..n).unwrap_or_default().as_chunks::<4>();
    let (xc, xt) = x.get(..n).unwrap_or_default().as_chunks::<4>();
    let mut acc = 0i32;
    for (w, x) in wc.iter().zip(xc) {
        let (w, x) = (u32::from_le_bytes(*w), u32::from_le_bytes(*x));
        acc = smlad(sxtb16(w), uxtb16(x), acc);
        acc = smlad(sxtb16_ror8(w), uxtb16_ror8(x), acc);
    }
    acc.wrapping_add(super::dot_hidden_scalar(wt, xt))
}

/// Two halves as one word: `lo` in bits 0–15, `hi` in 16–31.
#[inline(always)]
fn halves(lo: i16, hi: i16) -> u32 {
    u32::from(lo as u16) | (u32::from(hi as u16) << 16)
}

#[inline]
pub(super) fn dot_input_pair(w0: &[u8], w1: &[u8], q: &[i16]) -> (i32, i32) {
    let n = w0.len().min(w1.len()).min(q.len());
    let (c0, _) = w0.get(..n).unwrap_or_default().as_chunks::<4>();
    let (c1, _) = w1.get(..n).unwrap_or_default().as_chunks::<4>();
    let (qc, _) = q.get(..n).unwrap_or_default().as_chunks::<4>();
    let (mut a0, mut a1) = (0i32, 0i32);
    for ((w0, w1), &[x0, x2, x1, x3]) in c0.iter().zip(c1).zip(qc) {
        // The group is kept as (x0, x2, x1, x3): two words that match SXTB16's halves.
        let (even, odd) = (halves(x0, x2), halves(x1, x3));
        let (w0, w1) = (u32::from_le_bytes(*w0), u32::from_le_bytes(*w1));
        a0 = smlad(sxtb16(w0), even, a0);
        a0 = smlad(sxtb16_ror8(w0), odd, a0);
        a1 = smlad(sxtb16(w1), even, a1);
        a1 = smlad(sxtb16_ror8(w1), odd, a1);
    }
    // The last partial group, in order.
    let full = n - n % 4;
    let tail = |w: &[u8]| {
        let mut acc = 0i32;
        for (w, x) in w
            .get(full..n)
            .unwrap_or_default()
            .iter()
            .zip(q.get(full..n).unwrap_or_default())
        {
            acc = acc.wrapping_add(i32::from(*w as i8) * i32::from(*x));
        }
        acc
    };
    (a0.wrapping_add(tail(w0)), a1.wrapping_add(tail(w1)))
}

#[inline]
pub(super) fn dot_pair(w0: &[u8], w1: &[u8], x: &[u8]) -> (i32, i32) {
    let n = w0.len().min(w1.len()).min(x.len());
    let (c0, t0) = w0.get(..n).unwrap_or_default().as_chunks::<4>();
    let (c1, t1) = w1.get(..n).unwrap_or_default().as_chunks::<4>();
    let (xc, xt) = x.get(..n).unwrap_or_default().as_chunks::<4>();
    let (mut a0, mut a1) = (0i32, 0i32);
    for ((w0, w1), x) in c0.iter().zip(c1).zip(xc) {
        let x = u32::from_le_bytes(*x);
        let (xa, xb) = (uxtb16(x), uxtb16_ror8(x));
        let (w0, w1) = (u32::from_le_bytes(*w0), u32::from_le_bytes(*w1));
        a0 = smlad(sxtb16(w0), xa, a0);
        a0 = smlad(sxtb16_ror8(w0), xb, a0);
        a1 = smlad(sxtb16(w1), xa, a1);
        a1 = smlad(sxtb16_ror8(w1), xb, a1);
    }
    (
        a0.wrapping_add(super::dot_hidden_scalar(t0, xt)),
        a1.wrapping_add(super::dot_hidden_scalar(t1, xt)),
    )
}
