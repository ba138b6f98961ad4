//! What the firmware images share: the embedded policy blob, loading it with its weights read
//! in place from flash, the board's instruction counter, semihosting output and exit, the
//! stack measure, and the link-time no-panic check. Boards (`build.rs` sets `cfg(board)` from
//! the target): `mps2_an386` (Cortex-M4F), `microbit` (nRF51, Cortex-M0, soft-float),
//! `riscv_virt` (QEMU's RISC-V `virt`, riscv32imac, soft-float).
#![no_std]

use dcil_core::format;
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
    #[cfg(not(feature = "int8"))]
    let bytes: &'static [u8] = &dcil_maze::committed::BLOB.0;
    #[cfg(feature = "int8")]
    let bytes: &'static [u8] = &dcil_maze::committed::BLOB_INT8.0;
    policy::load_in_place(bytes, weight_words(bytes)?).map_err(|_| LoadFailure::Refused)
}

/// The weight section of an embedded blob as the `[f32]` the in-place loaders take (an int8
/// blob's network reads the section's bytes; the loader compares this view with them).
#[inline(always)]
pub fn weight_words(bytes: &'static [u8]) -> Result<&'static [f32], LoadFailure> {
    let (offset, count) = format::weights_section(bytes).ok_or(LoadFailure::Refused)?;
    let section = bytes
        .get(offset..offset + 4 * count)
        .ok_or(LoadFailure::Refused)?;
    if !(section.as_ptr() as usize).is_multiple_of(4) {
        return Err(LoadFailure::Misaligned);
    }
    // SAFETY: `section` is 4-aligned (checked), 4·count bytes long, lives in flash for the whole
    // program, and every bit pattern is a valid f32; the loader re-checks every value.
    Ok(unsafe { core::slice::from_raw_parts(section.as_ptr().cast::<f32>(), count) })
}

/// The board's free-running counter, started by [`start_counter`]; under QEMU's
/// `-icount shift=0` one tick is [`INSTRUCTIONS_PER_TICK`] instructions.
#[cfg(board = "mps2_an386")]
pub fn counter() -> u32 {
    // SAFETY: the MPS2 FPGAIO 25 MHz counter, a read-only memory-mapped register.
    unsafe { core::ptr::read_volatile(0x4002_8018 as *const u32) }
}

/// Instructions per counter tick under `-icount shift=0` (1 ns per instruction), as a
/// fraction: the MPS2 counter runs at 25 MHz.
#[cfg(board = "mps2_an386")]
pub const INSTRUCTIONS_PER_TICK: (u64, u64) = (40, 1);

/// The MPS2 counter runs from reset.
#[cfg(board = "mps2_an386")]
pub fn start_counter() {}

/// nRF51 TIMER0, the microbit's 16 MHz timer.
#[cfg(board = "microbit")]
const TIMER0: usize = 0x4000_8000;

/// TIMER0 as a 32-bit timer at 16 MHz (prescaler 0), started.
#[cfg(board = "microbit")]
pub fn start_counter() {
    // SAFETY: TIMER0's MODE (timer), BITMODE (32 bit), PRESCALER and TASKS_START registers.
    unsafe {
        core::ptr::write_volatile((TIMER0 + 0x504) as *mut u32, 0);
        core::ptr::write_volatile((TIMER0 + 0x508) as *mut u32, 3);
        core::ptr::write_volatile((TIMER0 + 0x510) as *mut u32, 0);
        core::ptr::write_volatile(TIMER0 as *mut u32, 1);
    }
}

/// TIMER0's count, captured into CC[0].
#[cfg(board = "microbit")]
pub fn counter() -> u32 {
    // SAFETY: TIMER0's TASKS_CAPTURE[0] and CC[0] registers.
    unsafe {
        core::ptr::write_volatile((TIMER0 + 0x040) as *mut u32, 1);
        core::ptr::read_volatile((TIMER0 + 0x540) as *const u32)
    }
}

/// 16 MHz: 62.5 instructions per tick at 1 ns each.
#[cfg(board = "microbit")]
pub const INSTRUCTIONS_PER_TICK: (u64, u64) = (125, 2);

/// The RISC-V hart's retired-instruction counter: exact under QEMU's `-icount`.
#[cfg(board = "riscv_virt")]
pub fn counter() -> u32 {
    riscv::register::minstret::read() as u32
}

/// `minstret` counts instructions.
#[cfg(board = "riscv_virt")]
pub const INSTRUCTIONS_PER_TICK: (u64, u64) = (1, 1);

/// `minstret` runs from reset.
#[cfg(board = "riscv_virt")]
pub fn start_counter() {}

/// The MPS2's first CMSDK APB UART (QEMU's `-serial`): the processor-in-the-loop link.
#[cfg(board = "mps2_an386")]
pub mod uart {
    const BASE: usize = 0x4000_4000;
    const DATA: usize = BASE;
    const STATE: usize = BASE + 0x4;
    const CTRL: usize = BASE + 0x8;
    const BAUDDIV: usize = BASE + 0x10;
    const TX_FULL: u32 = 1;
    const RX_FULL: u32 = 2;

    fn read(reg: usize) -> u32 {
        // SAFETY: a register of the UART, a 32-bit memory-mapped word.
        unsafe { core::ptr::read_volatile(reg as *const u32) }
    }

    fn write(reg: usize, v: u32) {
        // SAFETY: as above.
        unsafe { core::ptr::write_volatile(reg as *mut u32, v) }
    }

    /// Transmitter and receiver on (the divider only has to be valid under QEMU).
    pub fn init() {
        write(BAUDDIV, 16);
        write(CTRL, 0b11);
    }

    /// Sends `bytes`, waiting while the transmit buffer is full.
    pub fn send(bytes: &[u8]) {
        for b in bytes {
            while read(STATE) & TX_FULL != 0 {}
            write(DATA, u32::from(*b));
        }
    }

    /// Fills `buf`, waiting for every byte.
    pub fn receive(buf: &mut [u8]) {
        for b in buf {
            while read(STATE) & RX_FULL == 0 {}
            *b = read(DATA) as u8;
        }
    }
}

/// Semihosting output (the host's stdout).
#[cfg(target_arch = "arm")]
pub use cortex_m_semihosting::hio;
/// Semihosting output (the host's stdout).
#[cfg(target_arch = "riscv32")]
pub use riscv_semihosting::hio;

/// Semihosting SYS_EXIT_EXTENDED: QEMU exits with `code`.
pub fn exit(code: u32) -> ! {
    let block: [u32; 2] = [0x20026, code];
    // SAFETY: semihosting call 0x20 with a valid parameter block.
    #[cfg(target_arch = "arm")]
    unsafe {
        cortex_m_semihosting::syscall(0x20, &block)
    };
    // SAFETY: as above.
    #[cfg(target_arch = "riscv32")]
    unsafe {
        riscv_semihosting::syscall(0x20, &block)
    };
    loop {
        core::hint::spin_loop();
    }
}

#[cfg(target_arch = "arm")]
#[cortex_m_rt::exception]
unsafe fn HardFault(_ef: &cortex_m_rt::ExceptionFrame) -> ! {
    exit(99)
}

/// A trap (an illegal instruction, a bad address) ends the run with status 99, as a HardFault
/// does on the Cortex-M boards.
#[cfg(target_arch = "riscv32")]
#[unsafe(export_name = "ExceptionHandler")]
fn exception_handler(_frame: &riscv_rt::TrapFrame) -> ! {
    exit(99)
}

/// The stack's lowest and highest address (exclusive).
fn stack_bounds() -> (usize, usize) {
    #[cfg(target_arch = "arm")]
    unsafe extern "C" {
        static _stack_start: u32;
        static _stack_end: u32;
    }
    #[cfg(target_arch = "arm")]
    let (low, high) = (
        core::ptr::addr_of!(_stack_end) as usize,
        core::ptr::addr_of!(_stack_start) as usize,
    );
    #[cfg(target_arch = "riscv32")]
    unsafe extern "C" {
        static __estack: u32;
        static __sstack: u32;
    }
    #[cfg(target_arch = "riscv32")]
    let (low, high) = (
        core::ptr::addr_of!(__estack) as usize,
        core::ptr::addr_of!(__sstack) as usize,
    );
    (low, high)
}

/// Fills the unused stack below the caller's frame with 0xCCCCCCCC, for [`stack_used`]
/// (cortex-m-rt's `paint-stack` does it before `main` on the Cortex-M boards).
#[inline(never)]
pub fn paint_stack() {
    #[cfg(target_arch = "riscv32")]
    {
        let (low, _) = stack_bounds();
        let sp: usize;
        // SAFETY: reads the stack pointer.
        unsafe { core::arch::asm!("mv {}, sp", out(reg) sp) };
        let mut p = low;
        // 256 bytes of margin below this function's own frame.
        while p + 256 < sp {
            // SAFETY: a word of the stack region below every live frame.
            unsafe { core::ptr::write_volatile(p as *mut u32, 0xCCCC_CCCC) };
            p += 4;
        }
    }
}

/// Deepest stack use so far: the painted words still untouched, counted from the bottom.
pub fn stack_used() -> usize {
    let (low, high) = stack_bounds();
    let mut p = low;
    // SAFETY: reads words inside the stack region the linker script defines.
    while p < high && unsafe { core::ptr::read_volatile(p as *const u32) } == 0xCCCC_CCCC {
        p += 4;
    }
    high - p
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

/// A line writer over semihosting without core::fmt (it would cost kilobytes of flash); a
/// missing host stream writes nothing.
pub struct Out(pub Option<hio::HostStream>);

impl Out {
    /// Writes a string.
    pub fn s(&mut self, s: &str) -> &mut Self {
        if let Some(h) = &mut self.0 {
            let _ = h.write_all(s.as_bytes());
        }
        self
    }
    /// Writes a number in decimal.
    pub fn u(&mut self, mut v: u32) -> &mut Self {
        let mut buf = [0u8; 10];
        let mut i = buf.len();
        while i > 0 {
            i -= 1;
            if let Some(d) = buf.get_mut(i) {
                *d = b'0' + (v % 10) as u8;
            }
            v /= 10;
            if v == 0 {
                break;
            }
        }
        if let (Some(h), Some(d)) = (&mut self.0, buf.get(i..)) {
            let _ = h.write_all(d);
        }
        self
    }
    /// Writes a number as `0x` and 16 hex digits.
    pub fn hex(&mut self, v: u64) -> &mut Self {
        let mut buf = [0u8; 16];
        for (k, b) in buf.iter_mut().enumerate() {
            let nib = ((v >> (60 - 4 * k)) & 0xF) as u8;
            *b = if nib < 10 {
                b'0' + nib
            } else {
                b'a' + nib - 10
            };
        }
        if let Some(h) = &mut self.0 {
            let _ = h.write_all(b"0x");
            let _ = h.write_all(&buf);
        }
        self
    }
}
