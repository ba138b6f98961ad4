/// Observation normaliser frozen from training: `clamp((x − mean)·inv_std, −clip, clip)`.
///
/// It travels with the weights in the policy blob, so the device normalises exactly as the
/// trainer did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObsNormalizer<const N: usize> {
    /// Running mean at export time.
    pub mean: [f32; N],
    /// `1 / sqrt(var + 1e-8)` at export time; finite and positive.
    pub inv_std: [f32; N],
    /// Clip bound of the normalised value; finite and positive.
    pub clip: f32,
}

impl<const N: usize> ObsNormalizer<N> {
    /// The identity normaliser (mean 0, scale 1) with the given clip.
    pub const fn identity(clip: f32) -> Self {
        Self {
            mean: [0.0; N],
            inv_std: [1.0; N],
            clip,
        }
    }

    /// Whether every field is finite, `inv_std > 0` and `clip > 0`.
    pub fn is_valid(&self) -> bool {
        self.clip.is_finite()
            && self.clip > 0.0
            && self.mean.iter().all(|m| m.is_finite())
            && self.inv_std.iter().all(|s| s.is_finite() && *s > 0.0)
    }

    /// Normalises `x` into `out`.
    ///
    /// Non-finite inputs: NaN becomes `0.0` (the running mean), `+inf`/`−inf` become `±clip`.
    /// The result is always finite when the normaliser [is valid](Self::is_valid).
    #[inline]
    pub fn normalize_into(&self, x: &[f32; N], out: &mut [f32; N]) {
        normalize_slices(&self.mean, &self.inv_std, self.clip, x, out);
    }
}

/// The slice form of [`ObsNormalizer::normalize_into`], shared with the trainer.
#[inline]
pub fn normalize_slices(mean: &[f32], inv_std: &[f32], clip: f32, x: &[f32], out: &mut [f32]) {
    for (((o, x), m), s) in out.iter_mut().zip(x).zip(mean).zip(inv_std) {
        *o = normalize_value(*x, *m, *s, clip);
    }
}

/// One normalised value, with the NaN and infinity rules of [`ObsNormalizer::normalize_into`].
#[inline(always)]
pub fn normalize_value(x: f32, mean: f32, inv_std: f32, clip: f32) -> f32 {
    let v = (x - mean) * inv_std;
    if v.is_nan() {
        0.0
    } else if v > clip {
        clip
    } else if v < -clip {
        -clip
    } else {
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normalizes_and_clips() {
        let n = ObsNormalizer {
            mean: [1.0, -2.0, 0.0],
            inv_std: [2.0, 0.5, 1.0],
            clip: 5.0,
        };
        let mut out = [0.0; 3];
        n.normalize_into(&[2.0, 0.0, 100.0], &mut out);
        assert_eq!(out, [2.0, 1.0, 5.0]);
    }

    #[test]
    fn non_finite_inputs_are_sanitised() {
        let n = ObsNormalizer::<3>::identity(10.0);
        let mut out = [0.0; 3];
        n.normalize_into(&[f32::NAN, f32::INFINITY, f32::NEG_INFINITY], &mut out);
        assert_eq!(out, [0.0, 10.0, -10.0]);
    }

    #[test]
    fn validity() {
        assert!(ObsNormalizer::<2>::identity(1.0).is_valid());
        assert!(!ObsNormalizer::<2>::identity(f32::INFINITY).is_valid());
        assert!(!ObsNormalizer::<2>::identity(0.0).is_valid());
        let mut n = ObsNormalizer::<2>::identity(1.0);
        n.inv_std[1] = 0.0;
        assert!(!n.is_valid());
        n.inv_std[1] = 1.0;
        n.mean[0] = f32::NAN;
        assert!(!n.is_valid());
    }
}
