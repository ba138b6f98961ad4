//! The int8 weight section (flag [`FLAG_INT8`](super::FLAG_INT8)): its layout, its checks, and
//! the in-place [`QMlp`] over it.
//!
//! ```text
//! f32 words   in_mul₁ in_mul₂ in_mul₃, then per layer its output scales and biases:
//!             scale₁ (H1) bias₁ (H1) scale₂ (H2) bias₂ (H2) scale₃ (A) bias₃ (A)
//! i8 bytes    w₁ (H1×I) w₂ (H2×H1) w₃ (A×H2), row-major
//! padding     zero bytes to a multiple of 4
//! ```

use super::{Arch, LoadError};
use crate::nn::{QDense, QMlp};

/// The layers' (fan-in, outputs).
fn layers(a: &Arch) -> [(usize, usize); 3] {
    let (h1, h2) = (usize::from(a.hidden[0]), usize::from(a.hidden[1]));
    [(a.input(), h1), (h1, h2), (h2, usize::from(a.action))]
}

/// f32 words before the int8 weights (saturating, as [`Arch::param_count`]).
pub(crate) fn f32_words(a: &Arch) -> usize {
    layers(a)
        .iter()
        .fold(3usize, |n, (_, o)| n.saturating_add(o.saturating_mul(2)))
}

/// Bytes of int8 weights.
pub(crate) fn weight_bytes(a: &Arch) -> usize {
    layers(a)
        .iter()
        .fold(0usize, |n, (i, o)| n.saturating_add(i.saturating_mul(*o)))
}

/// The 32-bit words of an int8 weight section for `a` (the header's word count).
pub fn int8_section_words(a: &Arch) -> usize {
    f32_words(a).saturating_add(weight_bytes(a).div_ceil(4))
}

/// Checks an int8 section of the right length: its f32 values finite, every input multiplier
/// positive, its padding zero.
pub(crate) fn check(a: &Arch, section: &[u8]) -> Result<(), LoadError> {
    let f = f32_words(a);
    let (floats, rest) = f
        .checked_mul(4)
        .and_then(|n| section.split_at_checked(n))
        .ok_or(LoadError::Decode)?;
    if let Some(index) = super::blob::first_non_finite(floats) {
        return Err(LoadError::NonFinite {
            what: "int8 scales and biases",
            index,
        });
    }
    let (words, _) = floats.as_chunks::<4>();
    if let Some(index) = words
        .iter()
        .take(3)
        .position(|w| f32::from_le_bytes(*w) <= 0.0)
    {
        return Err(LoadError::InvalidValue {
            what: "int8 input multiplier (> 0)",
            index,
        });
    }
    let pad = rest.get(weight_bytes(a)..).ok_or(LoadError::Decode)?;
    if pad.iter().any(|b| *b != 0) {
        return Err(LoadError::BadPadding);
    }
    Ok(())
}

/// `N` rows of `K` bytes from the front of `b`, and the rest.
fn rows<const K: usize, const N: usize>(b: &[u8]) -> Option<(&[[u8; K]; N], &[u8])> {
    let (head, rest) = b.split_at_checked(K.checked_mul(N)?)?;
    let (chunks, _) = head.as_chunks::<K>();
    Some((chunks.try_into().ok()?, rest))
}

/// One layer's output scales and biases (`O` little-endian f32 each).
type ScaleBias<'w, const O: usize> = (&'w [[u8; 4]; O], &'w [[u8; 4]; O]);

/// One layer's scales and biases from `floats`, and the rest.
fn scale_bias<const O: usize>(floats: &[u8]) -> Option<(ScaleBias<'_, O>, &[u8])> {
    let (s, rest) = rows::<4, O>(floats)?;
    let (b, rest) = rows::<4, O>(rest)?;
    Some(((s, b), rest))
}

/// The network over a checked section of the compiled sizes, borrowing it.
pub(crate) fn qmlp<'w, const I: usize, const H1: usize, const H2: usize, const A: usize>(
    section: &'w [u8],
) -> Option<QMlp<'w, I, H1, H2, A>> {
    let (muls, floats) = rows::<4, 3>(section)?;
    let [m1, m2, m3] = muls.map(f32::from_le_bytes);
    let ((s1, b1), floats) = scale_bias::<H1>(floats)?;
    let ((s2, b2), floats) = scale_bias::<H2>(floats)?;
    let ((s3, b3), bytes) = scale_bias::<A>(floats)?;
    let (w1, bytes) = rows::<I, H1>(bytes)?;
    let (w2, bytes) = rows::<H1, H2>(bytes)?;
    let (w3, _) = rows::<H2, A>(bytes)?;
    Some(QMlp {
        l1: QDense::new(m1, w1, s1, b1),
        l2: QDense::new(m2, w2, s2, b2),
        l3: QDense::new(m3, w3, s3, b3),
    })
}

/// One int8 layer as the encoder takes it.
#[derive(Debug, Clone, Copy)]
pub struct Int8Layer<'a> {
    /// The input multiplier `m` (> 0): `x_q = clamp(round(x·m), −127, 127)`.
    pub in_mul: f32,
    /// Per-output scale of the integer sum (finite).
    pub scale: &'a [f32],
    /// Per-output bias (finite).
    pub bias: &'a [f32],
    /// Row-major weights `w[o][i]`, two's-complement bytes.
    pub weights: &'a [u8],
}

/// Writes the section of `layers` for `a` into `out` (exactly
/// `4 · int8_section_words(a)` bytes); `None` if a length does not fit `a`.
pub(crate) fn write(a: &Arch, layers_in: &[Int8Layer<'_>; 3], out: &mut [u8]) -> Option<()> {
    let mut at = 0usize;
    let mut put = |bytes: &[u8]| -> Option<()> {
        out.get_mut(at..at + bytes.len())?.copy_from_slice(bytes);
        at += bytes.len();
        Some(())
    };
    for l in layers_in {
        put(&l.in_mul.to_le_bytes())?;
    }
    for (l, (i, o)) in layers_in.iter().zip(layers(a)) {
        if l.scale.len() != o || l.bias.len() != o || l.weights.len() != i.checked_mul(o)? {
            return None;
        }
        for v in l.scale.iter().chain(l.bias) {
            put(&v.to_le_bytes())?;
        }
    }
    for l in layers_in {
        put(l.weights)?;
    }
    let total = int8_section_words(a).checked_mul(4)?;
    out.get_mut(at..total)?.fill(0);
    Some(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_section_is_written_padded_and_checked() {
        // 3 → 1 → 1 → 1: 3 + 1 + 1 weight bytes, so 3 bytes of padding.
        let a = Arch {
            state: 2,
            goal: 1,
            hidden: [1, 1],
            action: 1,
        };
        assert_eq!((f32_words(&a), weight_bytes(&a)), (9, 5));
        assert_eq!(int8_section_words(&a), 11);
        let one = [1.0f32];
        let l = |w: &'static [u8]| Int8Layer {
            in_mul: 2.0,
            scale: &one,
            bias: &one,
            weights: w,
        };
        let layers = [l(&[1, 2, 3]), l(&[4]), l(&[0xFF])];
        let mut out = [0xAAu8; 44];
        write(&a, &layers, &mut out).unwrap();
        assert_eq!(&out[36..44], &[1, 2, 3, 4, 0xFF, 0, 0, 0]);
        assert_eq!(check(&a, &out), Ok(()));
        let m: QMlp<'_, 3, 1, 1, 1> = qmlp(&out).unwrap();
        assert_eq!((m.l1.in_mul(), m.l3.weights()[0][0]), (2.0, 0xFF));
        out[43] = 1;
        assert_eq!(check(&a, &out), Err(LoadError::BadPadding));
        // A layer of the wrong length is not written.
        let short = [l(&[1, 2]), l(&[4]), l(&[5])];
        assert_eq!(write(&a, &short, &mut out), None);
    }
}
