//! The safety layer: what the controller does with bad or missing sensor data.

/// Why the controller is in its fault state.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FaultKind {
    /// A state value was NaN or infinite.
    NonFinite {
        /// The state coordinate.
        index: usize,
    },
    /// A state value was outside the configured range.
    OutOfRange {
        /// The state coordinate.
        index: usize,
    },
    /// More consecutive ticks without a fresh sample than the stale budget allows.
    Stale {
        /// Ticks without a fresh sample.
        ticks: u32,
    },
    /// The sensor returned an error.
    SensorError,
    /// The actuator returned an error.
    ActuatorError,
    /// Ticks came with time going backwards, or the clock failed.
    ClockWentBack,
    /// A tick came at the same time as the one before: the clock is frozen.
    ClockStalled,
}

/// The range each state coordinate must lie in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorLimits<const S: usize> {
    /// Lower bounds.
    pub low: [f32; S],
    /// Upper bounds.
    pub high: [f32; S],
}

impl<const S: usize> SensorLimits<S> {
    /// No range check (finite values only).
    pub const fn unbounded() -> Self {
        Self {
            low: [f32::MIN; S],
            high: [f32::MAX; S],
        }
    }

    /// The first coordinate whose bounds are NaN or not ordered (`low <= high`).
    pub fn first_invalid(&self) -> Option<usize> {
        self.low
            .iter()
            .zip(&self.high)
            .position(|(lo, hi)| lo.is_nan() || hi.is_nan() || lo > hi)
    }

    /// Checks a state: the first non-finite or out-of-range coordinate is a fault.
    pub fn check(&self, s: &[f32; S]) -> Result<(), FaultKind> {
        for (index, ((v, lo), hi)) in s.iter().zip(&self.low).zip(&self.high).enumerate() {
            if !v.is_finite() {
                return Err(FaultKind::NonFinite { index });
            }
            if v < lo || v > hi {
                return Err(FaultKind::OutOfRange { index });
            }
        }
        Ok(())
    }
}

/// Clamps `a` into `[low, high]`, replacing NaN by `safe`: the last line before the actuator.
/// (Written out rather than `f32::clamp`, which panics on a NaN bound.)
pub fn clamp_action<const A: usize>(
    a: &mut [f32; A],
    low: &[f32; A],
    high: &[f32; A],
    safe: &[f32; A],
) {
    for (((v, l), h), s) in a.iter_mut().zip(low).zip(high).zip(safe) {
        *v = if v.is_nan() {
            *s
        } else if *v < *l {
            *l
        } else if *v > *h {
            *h
        } else {
            *v
        };
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_and_clamp() {
        let l = SensorLimits {
            low: [0.0, 0.0, -7.0],
            high: [5.0, 5.0, 7.0],
        };
        assert_eq!(l.check(&[1.0, 2.0, 0.0]), Ok(()));
        assert_eq!(
            l.check(&[1.0, f32::NAN, 0.0]),
            Err(FaultKind::NonFinite { index: 1 })
        );
        assert_eq!(
            l.check(&[1.0, 2.0, 9.0]),
            Err(FaultKind::OutOfRange { index: 2 })
        );
        assert_eq!(
            SensorLimits::<1>::unbounded().check(&[f32::INFINITY]),
            Err(FaultKind::NonFinite { index: 0 })
        );
        let mut a = [f32::NAN, 3.0];
        clamp_action(&mut a, &[-1.0, -1.0], &[1.0, 1.0], &[0.0, 0.0]);
        assert_eq!(a, [0.0, 1.0]);
    }
}
