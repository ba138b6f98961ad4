//! Running observation statistics (SB3's `RunningMeanStd` and `VecNormalize`): initial count
//! 1e-4, mean 0, variance 1; normalised value `(x − μ)/sqrt(σ² + 1e-8)`, clipped. A floor on
//! the standard deviation, in the input's own units ([`RunningNorm::with_std_floor`]), keeps an
//! input that never moved in training (Fetch's base link, doors and latches: σ ≈ 0) from
//! turning a millimetre of sensor noise into ten standard deviations.
//!
//! Statistics accumulate in f64; normalisation uses an f32 snapshot through dcil-core's
//! normaliser, so what the trainer feeds its networks is bit for bit what the exported policy
//! computes from the frozen snapshot.

use dcil_core::ObsNormalizer;
use dcil_core::nn::normalize_slices;

/// Running mean and variance of observation vectors.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RunningNorm {
    mean: Vec<f64>,
    var: Vec<f64>,
    count: f64,
    clip: f32,
    /// The standard deviation's floor, in input units (0: SB3's `sqrt(σ² + 1e-8)` alone).
    #[serde(default)]
    std_floor: f64,
    mean_f32: Vec<f32>,
    inv_std_f32: Vec<f32>,
    frozen: bool,
}

impl RunningNorm {
    /// Statistics for `dim`-wide observations, clipping normalised values to ±`clip`.
    pub fn new(dim: usize, clip: f32) -> Self {
        let mut n = Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
            clip,
            std_floor: 0.0,
            mean_f32: vec![0.0; dim],
            inv_std_f32: vec![0.0; dim],
            frozen: false,
        };
        n.refresh();
        n
    }

    /// The same statistics with the standard deviation at least `floor` (input units) in every
    /// input; a floor of 0 or less (or NaN) is none.
    pub fn with_std_floor(mut self, floor: f32) -> Self {
        self.std_floor = if floor > 0.0 { f64::from(floor) } else { 0.0 };
        if !self.frozen {
            self.refresh();
        }
        self
    }

    /// An identity normaliser that never updates (for tests and ablations).
    pub fn identity(dim: usize, clip: f32) -> Self {
        let mut n = Self::new(dim, clip);
        n.inv_std_f32.fill(1.0);
        n.frozen = true;
        n
    }

    fn refresh(&mut self) {
        for ((m, s), (mu, var)) in self
            .mean_f32
            .iter_mut()
            .zip(&mut self.inv_std_f32)
            .zip(self.mean.iter().zip(&self.var))
        {
            *m = *mu as f32;
            *s = (1.0 / (var + 1e-8).sqrt().max(self.std_floor)) as f32;
        }
    }

    /// Adds one observation (Chan et al.'s parallel update with a batch of one).
    pub fn update(&mut self, x: &[f32]) {
        if self.frozen {
            return;
        }
        let tot = self.count + 1.0;
        for ((m, v), x) in self.mean.iter_mut().zip(&mut self.var).zip(x) {
            let delta = f64::from(*x) - *m;
            let new_mean = *m + delta / tot;
            let m2 = *v * self.count + delta * delta * self.count / tot;
            *m = new_mean;
            *v = m2 / tot;
        }
        self.count = tot;
        self.refresh();
    }

    /// Normalises `x` into `out` with the current snapshot.
    pub fn normalize(&self, x: &[f32], out: &mut [f32]) {
        normalize_slices(&self.mean_f32, &self.inv_std_f32, self.clip, x, out);
    }

    /// The current snapshot as dcil-core's fixed-size normaliser.
    pub fn snapshot<const N: usize>(&self) -> Option<ObsNormalizer<N>> {
        if self.mean_f32.len() != N {
            return None;
        }
        let mut n = ObsNormalizer::identity(self.clip);
        n.mean.copy_from_slice(&self.mean_f32);
        n.inv_std.copy_from_slice(&self.inv_std_f32);
        Some(n)
    }

    /// Observations seen.
    pub fn count(&self) -> f64 {
        self.count
    }
    /// The f32 means.
    pub fn mean(&self) -> &[f32] {
        &self.mean_f32
    }
    /// The f32 inverse standard deviations.
    pub fn inv_std(&self) -> &[f32] {
        &self.inv_std_f32
    }
    /// The clip bound.
    pub fn clip(&self) -> f32 {
        self.clip
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_floor_bounds_what_noise_on_a_static_input_becomes() {
        let (mut bare, mut floored) = (
            RunningNorm::new(2, 10.0),
            RunningNorm::new(2, 10.0).with_std_floor(0.01),
        );
        for k in 0..100_000 {
            // The first input moves over [0, 9]; the second never moves.
            let x = [(k % 10) as f32, 0.25];
            bare.update(&x);
            floored.update(&x);
        }
        let mut out = [0.0f32; 2];
        // 1 mm of noise on the static input: about 10 σ without the floor, 0.1 with it.
        bare.normalize(&[4.5, 0.251], &mut out);
        assert!(out[1] > 9.0, "{out:?}");
        floored.normalize(&[4.5, 0.251], &mut out);
        assert!((out[1] - 0.1).abs() < 1e-3, "{out:?}");
        // The input that moves is normalised as before, and the static one at its mean is 0.
        assert_eq!(bare.inv_std()[0], floored.inv_std()[0]);
        floored.normalize(&[4.5, 0.25], &mut out);
        assert_eq!(out[1], 0.0);
        // No floor is the old normaliser bit for bit.
        assert_eq!(
            RunningNorm::new(2, 10.0).with_std_floor(0.0),
            RunningNorm::new(2, 10.0)
        );
    }

    #[test]
    fn converges_to_sample_moments() {
        let mut n = RunningNorm::new(2, 10.0);
        for k in 0..10_000 {
            let x = (k % 10) as f32;
            n.update(&[x, 3.0]);
        }
        assert!((n.mean()[0] - 4.5).abs() < 1e-3);
        let std = 1.0 / n.inv_std()[0];
        assert!((std - 8.25f32.sqrt()).abs() < 1e-2, "{std}");
        let mut out = [0.0; 2];
        n.normalize(&[4.5, 3.0], &mut out);
        assert!(out[0].abs() < 1e-3 && out[1].abs() < 1e-3);
        n.normalize(&[1e9, 3.0], &mut out);
        assert_eq!(out[0], 10.0);
    }

    #[test]
    fn snapshot_normalises_identically() {
        let mut n = RunningNorm::new(3, 5.0);
        for k in 0..100 {
            n.update(&[k as f32, (k as f32).sin(), -2.0 * k as f32]);
        }
        let s = n.snapshot::<3>().unwrap();
        let x = [17.3, 0.2, -40.0];
        let (mut a, mut b) = ([0.0; 3], [0.0; 3]);
        n.normalize(&x, &mut a);
        s.normalize_into(&x, &mut b);
        assert_eq!(a.map(f32::to_bits), b.map(f32::to_bits));
        assert!(n.snapshot::<2>().is_none());
    }
}
