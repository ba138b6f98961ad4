//! The controller as deployed: the policy blob in flash, weights read in place, the state read
//! from (and the steering written to) memory-mapped registers. Built to measure the footprint
//! of a real controller image (`ci.sh qemu` prints its `llvm-size`); it runs 1000 ticks and
//! exits.
#![no_std]
#![no_main]

use core::convert::Infallible;

use cortex_m_rt::entry;
use dcil_core::TimeoutRule;
use dcil_firmware::exit;
use dcil_maze::policy::{self, ACTION, STATE};
use dcil_runtime::{Actuator, ControllerConfig, Sensor};

/// Where a real board's state estimate would be: here a RAM word block.
const STATE_REG: usize = 0x2000_f000;
/// Where a real board's steering command would go.
const STEER_REG: usize = 0x2000_f010;

struct Regs;

impl Sensor<STATE> for Regs {
    type Error = Infallible;
    fn read(&mut self, out: &mut [f32; STATE]) -> Result<bool, Infallible> {
        for (k, v) in out.iter_mut().enumerate() {
            // SAFETY: a word-aligned RAM address inside the board's RAM.
            *v = unsafe { core::ptr::read_volatile((STATE_REG + 4 * k) as *const f32) };
        }
        Ok(true)
    }
}

impl Actuator<ACTION> for Regs {
    type Error = Infallible;
    fn write(&mut self, a: &[f32; ACTION]) -> Result<(), Infallible> {
        // SAFETY: a word-aligned RAM address inside the board's RAM.
        unsafe { core::ptr::write_volatile(STEER_REG as *mut f32, a[0]) };
        Ok(())
    }
}

#[entry]
fn main() -> ! {
    let loaded = match dcil_firmware::load() {
        Ok(l) => l,
        Err(e) => exit(e as u32),
    };
    let cfg = ControllerConfig {
        limits: policy::sensor_limits(),
        stale_budget: 3,
        safe_action: [0.0],
        timeout_rule: TimeoutRule::Continue,
    };
    let mut ctl = match policy::Controller::<'_, '_, 8>::new(&loaded, cfg) {
        Ok(c) => c,
        Err(_) => exit(4),
    };
    let start = *loaded.skills.initial_state();
    for (k, v) in start.iter().enumerate() {
        // SAFETY: as in `Regs`.
        unsafe { core::ptr::write_volatile((STATE_REG + 4 * k) as *mut f32, *v) };
    }
    let mut regs = Regs;
    for t in 0..1000u64 {
        let mut sensor = Regs;
        let _ = ctl.tick(t * 200_000, &mut sensor, &mut regs);
    }
    exit(0)
}
