//! The controller as deployed: the policy blob in flash, weights read in place, the state read
//! from (and the steering written to) memory-mapped registers. Built to measure the footprint
//! of a real controller image (`ci.sh qemu` prints its `llvm-size`); it runs 1000 ticks and
//! exits.
#![no_std]
#![no_main]

use core::convert::Infallible;

use cortex_m_rt::{ExceptionFrame, entry, exception};
use dcil_core::TimeoutRule;
use dcil_core::format::{self, LoadedPolicy};
use dcil_runtime::{Actuator, Controller, ControllerConfig, Sensor, SensorLimits};

#[repr(C, align(4))]
struct Aligned<T: ?Sized>(T);

static BLOB: &Aligned<[u8]> = &Aligned(*include_bytes!("../../../tests/data/policies/maze.dcil"));

/// Where a real board's state estimate would be: here a RAM word block.
const STATE_REG: usize = 0x2000_f000;
/// Where a real board's steering command would go.
const STEER_REG: usize = 0x2000_f010;

fn exit(code: u32) -> ! {
    let block: [u32; 2] = [0x20026, code];
    // SAFETY: semihosting call 0x20 with a valid parameter block.
    unsafe { cortex_m_semihosting::syscall(0x20, &block) };
    loop {
        cortex_m::asm::wfi();
    }
}

struct Regs;

impl Sensor<3> for Regs {
    type Error = Infallible;
    fn read(&mut self, out: &mut [f32; 3]) -> Result<bool, Infallible> {
        for (k, v) in out.iter_mut().enumerate() {
            // SAFETY: a word-aligned RAM address inside the board's RAM.
            *v = unsafe { core::ptr::read_volatile((STATE_REG + 4 * k) as *const f32) };
        }
        Ok(true)
    }
}

impl Actuator<1> for Regs {
    type Error = Infallible;
    fn write(&mut self, a: &[f32; 1]) -> Result<(), Infallible> {
        // SAFETY: a word-aligned RAM address inside the board's RAM.
        unsafe { core::ptr::write_volatile(STEER_REG as *mut f32, a[0]) };
        Ok(())
    }
}

#[entry]
fn main() -> ! {
    let bytes: &[u8] = &BLOB.0;
    let Some((offset, count)) = format::weights_section(bytes) else {
        exit(2)
    };
    let Some(section) = bytes.get(offset..offset + 4 * count) else {
        exit(2)
    };
    if !(section.as_ptr() as usize).is_multiple_of(4) {
        exit(3);
    }
    // SAFETY: 4-aligned (checked), 4·count bytes in flash for the whole program; the loader
    // re-checks every value.
    let weights: &'static [f32] =
        unsafe { core::slice::from_raw_parts(section.as_ptr().cast::<f32>(), count) };
    let Ok(loaded) = format::load_in_place::<3, 2, 5, 64, 64, 1, 32>(bytes, weights) else {
        exit(2)
    };
    let loaded: LoadedPolicy<'static, 3, 2, 5, 64, 64, 1, 32> = loaded;
    let cfg = ControllerConfig {
        limits: SensorLimits {
            low: [0.0, 0.0, -7.0],
            high: [5.0, 5.0, 7.0],
        },
        stale_budget: 3,
        safe_action: [0.0],
        timeout_rule: TimeoutRule::Continue,
    };
    let mut ctl = Controller::<'_, '_, 3, 2, 5, 64, 64, 1, 32, 8>::new(&loaded, cfg);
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

#[exception]
unsafe fn HardFault(_ef: &ExceptionFrame) -> ! {
    exit(99)
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    unsafe extern "C" {
        /// Deliberately undefined: referencing it fails the link if any panic path survives.
        fn dcil_firmware_has_a_panic_path() -> !;
    }
    #[cfg(feature = "panic-check")]
    // SAFETY: never linked; see above.
    unsafe {
        dcil_firmware_has_a_panic_path()
    }
    #[cfg(not(feature = "panic-check"))]
    exit(101)
}
