//! Simulation in the loop: one closed-loop run of a controller on a simulated plant, the one
//! loop the firmware images, `dcil eval` and the host tests share for every environment.

use crate::controller::{Controller, Mode, TickReport};
use crate::hal::{Actuator, Sensor};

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
    mut before: impl FnMut(u32, &mut P),
    mut after: impl FnMut(Option<&TickReport<A>>, &P),
) -> (u32, Mode)
where
    P: Sensor<S> + Actuator<A> + Copy,
{
    let mut n = 0u32;
    let mut mode = Mode::Ready;
    while !matches!(mode, Mode::Done | Mode::Failed | Mode::Fault(_)) && n < max_ticks {
        before(n, plant);
        let mut sensor = *plant;
        mode = match ctl.tick(u64::from(n).saturating_mul(period_us), &mut sensor, plant) {
            Ok(r) => {
                after(Some(&r), plant);
                r.mode
            }
            Err(_) => {
                after(None, plant);
                ctl.mode()
            }
        };
        n += 1;
    }
    (n, mode)
}
