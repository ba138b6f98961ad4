//! Processor in the loop: the Fetch policy and its skill chain on the MCU (the Cortex-M4F,
//! QEMU `mps2-an386`), the arm simulated by MuJoCo on the host. Each control period the host
//! sends the state over the UART and the MCU answers with the controller's tick: the action,
//! the mode, the chain's event and the instructions the tick took (`docs/firmware.md` has the
//! frames are `dcil_fetch::pil`'s; the host side is `dcil-fetch`'s example `fetch_pil`).
#![no_std]
#![no_main]

use dcil_fetch::pil::{self, Reply};
use dcil_fetch::policy::{self, ACTION, Held, Observed, STATE};
use dcil_firmware::{exit, hio, stack_used, uart};

#[cortex_m_rt::entry]
fn main() -> ! {
    #[cfg(not(feature = "int8"))]
    let bytes: &'static [u8] = &dcil_fetch::committed::BLOB.0;
    #[cfg(feature = "int8")]
    let bytes: &'static [u8] = &dcil_fetch::committed::BLOB_INT8.0;
    let words = match dcil_firmware::weight_words(bytes) {
        Ok(w) => w,
        Err(e) => exit(e as u32),
    };
    let loaded = match policy::load_in_place(bytes, words) {
        Ok(l) => l,
        Err(_) => exit(2),
    };
    let mut ctl = match policy::Controller::<'_, '_, 4>::new(&loaded, pil::controller_config()) {
        Ok(c) => c,
        Err(_) => exit(4),
    };
    uart::init();
    let (num, den) = dcil_firmware::INSTRUCTIONS_PER_TICK;
    let mut frame = [0u8; pil::STATE_LEN];
    let mut sensor = Observed([0.0; STATE]);
    let mut command = Held([0.0; ACTION]);
    let mut n = 0u64;
    loop {
        let mut cmd = [0u8];
        uart::receive(&mut cmd);
        if cmd[0] != pil::STATE_TAG {
            break;
        }
        uart::receive(&mut frame);
        sensor.0 = pil::decode_state(&frame);
        let t0 = dcil_firmware::counter();
        let r = ctl.tick(n * dcil_fetch::layout::PERIOD_US, &mut sensor, &mut command);
        let dt = u64::from(dcil_firmware::counter().wrapping_sub(t0));
        let insns = u32::try_from(dt * num / den).unwrap_or(u32::MAX);
        let (mode, event) = match r {
            Ok(r) => (pil::mode_byte(r.mode), pil::event_bytes(r.event)),
            Err(_) => (pil::mode_byte(ctl.mode()), [0, 0]),
        };
        let reply = Reply {
            action: command.0,
            mode,
            event,
            instructions: insns,
        };
        uart::send(&reply.encode());
        n += 1;
    }
    // The deepest stack of the run, for the host's report (semihosting stdout).
    if let Ok(mut out) = hio::hstdout() {
        let mut digits = [0u8; 10];
        let mut v = stack_used();
        let mut i = digits.len();
        while i > 0 {
            i -= 1;
            digits[i] = b'0' + (v % 10) as u8;
            v /= 10;
            if v == 0 {
                break;
            }
        }
        let _ = out.write_all(b"stack ");
        let _ = out.write_all(&digits[i..]);
        let _ = out.write_all(b" bytes\n");
    }
    exit(0)
}
