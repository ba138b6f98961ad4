//! Latency compensation: a controller whose sensor reads `delay` ticks late acts on the reading
//! rolled forward through the actions it commanded since, by the robot's own model of one tick
//! (a Smith predictor). With an exact model the prediction is the state as it is now; with
//! actuator error or sensor noise it is off by what they added since the reading.
//!
//! Heap-free: the last `CAP` commanded actions are an array. Until `delay` ticks have passed,
//! a delayed sensor gives its first reading (as [`crate::Degraded`] does), and the prediction
//! rolls it through the actions commanded so far.

use core::cell::Cell;

use crate::hal::{Actuator, Sensor};

/// The last actions a controller commanded, to roll a late reading forward ([`Self::predict`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Predictor<const S: usize, const A: usize, const CAP: usize> {
    actions: [[f32; A]; CAP],
    delay: usize,
    /// Actions recorded (saturating) and the slot of the next one.
    recorded: usize,
    next: usize,
}

impl<const S: usize, const A: usize, const CAP: usize> Predictor<S, A, CAP> {
    /// The predictor of a sensor on time: it gives every reading as it is.
    pub const NONE: Self = Self {
        actions: [[0.0; A]; CAP],
        delay: 0,
        recorded: 0,
        next: 0,
    };

    /// A predictor for a sensor `delay` ticks late; `None` above `CAP`.
    pub const fn new(delay: usize) -> Option<Self> {
        if delay > CAP {
            return None;
        }
        Some(Self {
            delay,
            ..Self::NONE
        })
    }

    /// The sensor's delay in ticks.
    pub const fn delay(&self) -> usize {
        self.delay
    }

    /// Records the action commanded on this tick (call once a tick, after acting).
    pub fn record(&mut self, action: &[f32; A]) {
        if let Some(slot) = self.actions.get_mut(self.next) {
            *slot = *action;
            self.next = (self.next + 1) % CAP;
        }
        self.recorded = self.recorded.saturating_add(1);
    }

    /// `reading` rolled forward by `model` (one tick of an action, in place) through the
    /// actions commanded since it was taken: the last `delay` of them, or all of them before
    /// `delay` ticks have passed, oldest first.
    pub fn predict(
        &self,
        reading: &[f32; S],
        mut model: impl FnMut(&mut [f32; S], &[f32; A]),
    ) -> [f32; S] {
        let mut s = *reading;
        let k = self.delay.min(self.recorded);
        for j in 0..k {
            // The k-th most recent action down to the most recent.
            let at = (self.next + CAP - k + j) % CAP.max(1);
            if let Some(a) = self.actions.get(at) {
                model(&mut s, a);
            }
        }
        s
    }

    /// Back to no actions recorded (a new episode).
    pub fn reset(&mut self) {
        (self.recorded, self.next) = (0, 0);
    }
}

/// A late sensor read through a [`Predictor`]: each fresh reading rolled forward by `model`
/// through the actions the paired [`RecordingActuator`] wrote since. The two share the
/// predictor through a `Cell` (the controller holds the sensor and the actuator at once).
#[derive(Debug)]
pub struct PredictedSensor<'p, Se, M, const S: usize, const A: usize, const CAP: usize> {
    /// The late sensor.
    pub inner: Se,
    /// The predictor the actuator records into.
    pub predictor: &'p Cell<Predictor<S, A, CAP>>,
    /// The robot's model of one tick.
    pub model: M,
}

impl<Se, M, const S: usize, const A: usize, const CAP: usize> Sensor<S>
    for PredictedSensor<'_, Se, M, S, A, CAP>
where
    Se: Sensor<S>,
    M: FnMut(&mut [f32; S], &[f32; A]),
{
    type Error = Se::Error;
    fn read(&mut self, out: &mut [f32; S]) -> Result<bool, Se::Error> {
        let fresh = self.inner.read(out)?;
        if fresh {
            *out = self.predictor.get().predict(out, &mut self.model);
        }
        Ok(fresh)
    }
}

/// An actuator that records every action it is given into a [`Predictor`], then writes it.
#[derive(Debug)]
pub struct RecordingActuator<'p, Ac, const S: usize, const A: usize, const CAP: usize> {
    /// The actuator.
    pub inner: Ac,
    /// The predictor its sensor reads through.
    pub predictor: &'p Cell<Predictor<S, A, CAP>>,
}

impl<Ac, const S: usize, const A: usize, const CAP: usize> Actuator<A>
    for RecordingActuator<'_, Ac, S, A, CAP>
where
    Ac: Actuator<A>,
{
    type Error = Ac::Error;
    fn write(&mut self, action: &[f32; A]) -> Result<(), Ac::Error> {
        let mut p = self.predictor.get();
        p.record(action);
        self.predictor.set(p);
        self.inner.write(action)
    }
}

#[cfg(test)]
#[allow(clippy::indexing_slicing, clippy::unwrap_used, reason = "test code")]
mod tests {
    use super::*;

    /// A point that moves by its action each tick.
    fn model(s: &mut [f32; 1], a: &[f32; 1]) {
        s[0] += a[0];
    }

    #[test]
    fn a_late_reading_rolled_through_the_actions_since_is_the_state_now() {
        for delay in 0..=4 {
            let mut p = Predictor::<1, 1, 4>::new(delay).unwrap();
            // The true states 0, 1, 3, 6, 10, … under actions 1, 2, 3, …; the sensor gives the
            // state `delay` ticks before, or the first one until then.
            let mut states = [[0.0f32]; 13];
            for t in 0..12 {
                let reading = states[t.max(delay) - delay];
                assert_eq!(
                    p.predict(&reading, model),
                    states[t],
                    "delay {delay} tick {t}"
                );
                let a = [t as f32 + 1.0];
                p.record(&a);
                let mut next = states[t];
                model(&mut next, &a);
                states[t + 1] = next;
            }
            p.reset();
            assert_eq!(p.predict(&[5.0], model), [5.0]);
        }
        assert!(Predictor::<1, 1, 4>::new(5).is_none());
        assert_eq!(
            Predictor::<1, 1, 0>::new(0).unwrap().predict(&[2.0], model),
            [2.0]
        );
    }
}
