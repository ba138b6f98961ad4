//! What both firmware images share: the embedded policy blob, loading it with its weights read
//! in place from flash, exiting QEMU with a status, and the link-time no-panic check.
#![no_std]

use cortex_m_rt::{ExceptionFrame, exception};
use dcil_core::format;
use dcil_maze::committed::BLOB;
use dcil_maze::policy;

/// The maze policy type of the embedded blob (the committed maze policy, `dcil_maze::committed`).
pub type Loaded = policy::Loaded<'static>;

/// Why the embedded blob could not be loaded (the image's exit status).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LoadFailure {
    /// The blob is refused (status 2).
    Refused = 2,
    /// Its weight section is not 4-aligned (status 3).
    Misaligned = 3,
}

/// Loads the embedded blob, its weights used in place from flash. Inlined, so the loaded
/// policy is built where the caller keeps it (no copy of it on the stack).
#[inline(always)]
pub fn load() -> Result<Loaded, LoadFailure> {
    let bytes: &'static [u8] = &BLOB.0;
    let (offset, count) = format::weights_section(bytes).ok_or(LoadFailure::Refused)?;
    let section = bytes
        .get(offset..offset + 4 * count)
        .ok_or(LoadFailure::Refused)?;
    if !(section.as_ptr() as usize).is_multiple_of(4) {
        return Err(LoadFailure::Misaligned);
    }
    // SAFETY: `section` is 4-aligned (checked), 4·count bytes long, lives in flash for the whole
    // program, and every bit pattern is a valid f32; the loader re-checks every value.
    let weights: &'static [f32] =
        unsafe { core::slice::from_raw_parts(section.as_ptr().cast::<f32>(), count) };
    policy::load_in_place(bytes, weights).map_err(|_| LoadFailure::Refused)
}

/// Semihosting SYS_EXIT_EXTENDED: QEMU exits with `code`.
pub fn exit(code: u32) -> ! {
    let block: [u32; 2] = [0x20026, code];
    // SAFETY: semihosting call 0x20 with a valid parameter block.
    unsafe { cortex_m_semihosting::syscall(0x20, &block) };
    loop {
        cortex_m::asm::wfi();
    }
}

#[exception]
unsafe fn HardFault(_ef: &ExceptionFrame) -> ! {
    exit(99)
}

/// With `panic-check`, the handler calls a symbol that does not exist, so an image links only
/// if the optimiser removed every panic path.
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
