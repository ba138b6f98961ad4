//! The controller as deployed: the policy blob in flash, weights read in place, the state read
//! from (and the steering written to) memory-mapped registers. Built to measure the footprint
//! of a real controller image (`ci.sh qemu` prints its `llvm-size`); it runs 1000 ticks and
//! exits.
#![no_std]
#![no_main]

use core::convert::Infallible;

use dcil_core::TimeoutRule;
use dcil_firmware::exit;
use dcil_maze::policy::{self, ACTION, STATE};
use dcil_runtime::{Actuator, ControllerConfig, Sensor};

/// Where a real board's state estimate and steering command would be: here a RAM block, read
/// and written as registers are.
static mut REGS: [f32; STATE + ACTION] = [0.0; STATE + ACTION];

fn reg(k: usize) -> *mut f32 {
    // A pointer into REGS (k < STATE + ACTION at every call), made without a reference.
    core::ptr::addr_of_mut!(REGS).cast::<f32>().wrapping_add(k)
}

struct Regs;

impl Sensor<STATE> for Regs {
    type Error = Infallible;
    fn read(&mut self, out: &mut [f32; STATE]) -> Result<bool, Infallible> {
        for (k, v) in out.iter_mut().enumerate() {
            // SAFETY: k < STATE: a word of REGS.
            *v = unsafe { core::ptr::read_volatile(reg(k)) };
        }
        Ok(true)
    }
}

impl Actuator<ACTION> for Regs {
    type Error = Infallible;
    fn write(&mut self, a: &[f32; ACTION]) -> Result<(), Infallible> {
        // SAFETY: the word of REGS after the state.
        unsafe { core::ptr::write_volatile(reg(STATE), a[0]) };
        Ok(())
    }
}

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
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
        recovery: None,
    };
    let mut ctl = match policy::Controller::<'_, '_, 8>::new(&loaded, cfg) {
        Ok(c) => c,
        Err(_) => exit(4),
    };
    let start = *loaded.skills.initial_state();
    for (k, v) in start.iter().enumerate() {
        // SAFETY: k < STATE: a word of REGS.
        unsafe { core::ptr::write_volatile(reg(k), *v) };
    }
    let mut regs = Regs;
    for t in 0..1000u64 {
        let mut sensor = Regs;
        let _ = ctl.tick(t * policy::PERIOD_US, &mut sensor, &mut regs);
    }
    exit(0)
}
