//! Simulation in the loop: one closed-loop run of a controller on a simulated plant, the one
//! loop the firmware images, `dcil eval` and the host tests share for every environment.

use crate::controller::{Controller, Mode, TickReport};
use core::cell::Cell;

use crate::hal::{Actuator, Sensor};
use crate::latency::{PredictedSensor, Predictor, RecordingActuator};

/// One closed-loop run of `ctl` on `plant`, a simulated robot that is its own sensor and
/// actuator. Each tick `n`, `before(n, plant)` may disturb the plant (a push), the sensor reads
/// a copy of it, the controller acts at time `n · period_us`, and `after` sees the tick's report
/// (`None` when the tick failed; the controller's fault state then ends the run) and the plant.
/// It ends when the chain is done, has failed or is faulted, or after `max_ticks` ticks; it
/// returns the ticks run and the final mode. Heap-free and panic-free.
#[allow(
    clippy::too_many_arguments,
    reason = "the controller, the plant, the clock and the two observers are the loop"
)]
pub fn closed_loop<
    P,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
    const D: usize,
>(
    ctl: &mut Controller<'_, '_, S, G, IN, H1, H2, A, N, D>,
    plant: &mut P,
    period_us: u64,
    max_ticks: u32,
    before: impl FnMut(u32, &mut P),
    after: impl FnMut(Option<&TickReport<A>>, &P),
) -> (u32, Mode)
where
    P: Sensor<S> + Actuator<A> + Copy,
{
    run(
        ctl,
        plant,
        period_us,
        max_ticks,
        before,
        after,
        |ctl, t, plant| {
            let mut sensor = *plant;
            ctl.tick(t, &mut sensor, plant).ok()
        },
    )
}

/// [`closed_loop`] with the plant read through `sensor`, a [`Degraded`] view of it (sensor
/// noise, a delay), as a controller on a real machine would read it: each tick the sensor's
/// plant is the plant as it is, and what the controller sees is the degraded reading.
#[allow(
    clippy::too_many_arguments,
    reason = "the controller, the plant, its sensor, the clock and the two observers are the loop"
)]
pub fn closed_loop_degraded<
    P,
    R,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
    const D: usize,
    const DL: usize,
>(
    ctl: &mut Controller<'_, '_, S, G, IN, H1, H2, A, N, D>,
    plant: &mut P,
    sensor: &mut Degraded<P, R, S, DL>,
    period_us: u64,
    max_ticks: u32,
    before: impl FnMut(u32, &mut P),
    after: impl FnMut(Option<&TickReport<A>>, &P),
) -> (u32, Mode)
where
    P: Sensor<S> + Actuator<A> + Copy,
    R: rand_core::Rng,
{
    // A predictor of no delay passes every reading through as it is.
    let none = Cell::new(Predictor::<S, A, 0>::NONE);
    closed_loop_predicted(
        ctl,
        plant,
        sensor,
        &none,
        |_: &mut [f32; S], _: &[f32; A]| {},
        period_us,
        max_ticks,
        before,
        after,
    )
}

/// [`closed_loop_degraded`] with the controller predicting past the sensor's delay: each reading
/// of `sensor` rolled forward by `model` through the actions written since ([`Predictor`]), as
/// a controller on a machine whose latency and model it knows would run.
#[allow(
    clippy::too_many_arguments,
    reason = "the controller, the plant, its sensor, the predictor and its model, the clock and the two observers are the loop"
)]
pub fn closed_loop_predicted<
    P,
    R,
    M,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
    const D: usize,
    const DL: usize,
    const CAP: usize,
>(
    ctl: &mut Controller<'_, '_, S, G, IN, H1, H2, A, N, D>,
    plant: &mut P,
    sensor: &mut Degraded<P, R, S, DL>,
    predictor: &Cell<Predictor<S, A, CAP>>,
    mut model: M,
    period_us: u64,
    max_ticks: u32,
    before: impl FnMut(u32, &mut P),
    after: impl FnMut(Option<&TickReport<A>>, &P),
) -> (u32, Mode)
where
    P: Sensor<S> + Actuator<A> + Copy,
    R: rand_core::Rng,
    M: FnMut(&mut [f32; S], &[f32; A]),
{
    run(
        ctl,
        plant,
        period_us,
        max_ticks,
        before,
        after,
        |ctl, t, plant| {
            *sensor.inner_mut() = *plant;
            let mut seen = PredictedSensor {
                inner: &mut *sensor,
                predictor,
                model: &mut model,
            };
            let mut act = RecordingActuator {
                inner: plant,
                predictor,
            };
            ctl.tick(t, &mut seen, &mut act).ok()
        },
    )
}

/// The loop both entry points run: `tick(ctl, now, plant)` is one controller tick on the
/// plant, read as the entry point reads it (`None`: the tick failed).
#[allow(
    clippy::too_many_arguments,
    reason = "the controller, the plant, the clock, the observers and the tick are the loop"
)]
fn run<
    P,
    const S: usize,
    const G: usize,
    const IN: usize,
    const H1: usize,
    const H2: usize,
    const A: usize,
    const N: usize,
    const D: usize,
>(
    ctl: &mut Controller<'_, '_, S, G, IN, H1, H2, A, N, D>,
    plant: &mut P,
    period_us: u64,
    max_ticks: u32,
    mut before: impl FnMut(u32, &mut P),
    mut after: impl FnMut(Option<&TickReport<A>>, &P),
    mut tick: impl FnMut(
        &mut Controller<'_, '_, S, G, IN, H1, H2, A, N, D>,
        u64,
        &mut P,
    ) -> Option<TickReport<A>>,
) -> (u32, Mode) {
    let mut n = 0u32;
    let mut mode = Mode::Ready;
    while !matches!(mode, Mode::Done | Mode::Failed | Mode::Fault(_)) && n < max_ticks {
        before(n, plant);
        let report = tick(ctl, u64::from(n).saturating_mul(period_us), plant);
        after(report.as_ref(), plant);
        mode = report.map_or_else(|| ctl.mode(), |r| r.mode);
        n += 1;
    }
    (n, mode)
}

/// A sensor as the real world delivers it, for simulation in the loop: `inner`'s reading with
/// Gaussian noise of std `sigma[i]` on coordinate i (dcil-core's draws from `rng`, the same
/// as `dcil eval --goal-noise/--state-noise` makes), `D` ticks late: until `D` readings have
/// come, the first one. Heap-free: the delay line is an array of `D` readings.
#[derive(Debug, Clone)]
pub struct Degraded<Se, R, const S: usize, const D: usize> {
    inner: Se,
    rng: R,
    sigma: [f32; S],
    line: [[f32; S]; D],
    /// The first reading (what a delayed sensor gives until D readings have come).
    first: [f32; S],
    /// Readings so far (saturating), and the next slot of the line.
    seen: usize,
    next: usize,
}

impl<Se, R, const S: usize, const D: usize> Degraded<Se, R, S, D> {
    /// `inner` degraded by noise of std `sigma` per coordinate and a delay of `D` ticks.
    pub const fn new(inner: Se, rng: R, sigma: [f32; S]) -> Self {
        Self {
            inner,
            rng,
            sigma,
            line: [[0.0; S]; D],
            first: [0.0; S],
            seen: 0,
            next: 0,
        }
    }

    /// The sensor it degrades.
    pub fn inner_mut(&mut self) -> &mut Se {
        &mut self.inner
    }
}

impl<Se: Sensor<S>, R: rand_core::Rng, const S: usize, const D: usize> Sensor<S>
    for Degraded<Se, R, S, D>
{
    type Error = Se::Error;
    fn read(&mut self, out: &mut [f32; S]) -> Result<bool, Se::Error> {
        let fresh = self.inner.read(out)?;
        if !fresh {
            return Ok(false);
        }
        if self.sigma.iter().any(|&s| s > 0.0) {
            let mut z = [0.0f32; S];
            dcil_core::rng::fill_normal(&mut self.rng, &mut z);
            for ((v, z), s) in out.iter_mut().zip(z).zip(self.sigma) {
                *v += s * z;
            }
        }
        // The line holds the last D readings; the one D ticks old goes out (none when D = 0).
        let now = *out;
        if self.seen == 0 {
            self.first = now;
        }
        if let Some(slot) = self.line.get_mut(self.next) {
            *out = if self.seen >= D { *slot } else { self.first };
            *slot = now;
            self.next = (self.next + 1) % D;
        }
        self.seen = self.seen.saturating_add(1);
        Ok(true)
    }
}

#[cfg(test)]
#[allow(clippy::indexing_slicing, reason = "test code")]
mod tests {
    use super::*;
    use core::convert::Infallible;
    use rand_core::SeedableRng;

    /// A sensor that reads 0, 1, 2, … in its one coordinate.
    struct Counter(f32);

    impl Sensor<1> for Counter {
        type Error = Infallible;
        fn read(&mut self, out: &mut [f32; 1]) -> Result<bool, Infallible> {
            out[0] = self.0;
            self.0 += 1.0;
            Ok(true)
        }
    }

    fn readings<const D: usize>(sigma: f32, n: usize) -> [f32; 8] {
        let rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(3);
        let mut s = Degraded::<_, _, 1, D>::new(Counter(0.0), rng, [sigma]);
        let mut got = [0.0; 8];
        for g in got.iter_mut().take(n) {
            let mut out = [0.0];
            assert_eq!(s.read(&mut out), Ok(true));
            *g = out[0];
        }
        got
    }

    #[test]
    fn a_delay_of_d_ticks_gives_the_reading_of_d_ticks_before_and_the_first_until_then() {
        assert_eq!(
            readings::<0>(0.0, 5),
            [0.0, 1.0, 2.0, 3.0, 4.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            readings::<1>(0.0, 5),
            [0.0, 0.0, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(
            readings::<3>(0.0, 6),
            [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 0.0, 0.0]
        );
    }

    #[test]
    fn noise_is_seeded_and_has_its_std() {
        assert_eq!(readings::<0>(0.5, 8), readings::<0>(0.5, 8));
        let rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(9);
        let mut s = Degraded::<_, _, 1, 0>::new(Counter(0.0), rng, [0.1]);
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        for k in 0..20_000 {
            let mut out = [0.0];
            let _ = s.read(&mut out);
            let e = f64::from(out[0]) - f64::from(k as f32);
            (sum, sq) = (sum + e, sq + e * e);
        }
        let (mean, var) = (sum / 20_000.0, sq / 20_000.0);
        assert!(
            mean.abs() < 0.005 && (var.sqrt() - 0.1).abs() < 0.005,
            "{mean} {var}"
        );
    }
}
