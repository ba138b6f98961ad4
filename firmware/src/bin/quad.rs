//! The quadrotor's slalom on a microcontroller under QEMU: loads the committed quadrotor policy
//! (`dcil_quad::committed`, int8 with the `int8` feature) with its weights read in place from
//! flash, flies the whole closed-loop slalom on the MCU (the body simulated with dcil-quad's
//! dynamics), prints the skill events and the action-trace hash over semihosting, and exits
//! 0 when the chain ends, 4 when the controller settings are refused, 2 when the blob is
//! refused, 3 when its weights are not 4-aligned. Its panic handler is the same link-time
//! proof as the maze image's.
#![no_std]
#![no_main]

use dcil_core::TimeoutRule;
use dcil_firmware::{Out, exit, hio, stack_used};
use dcil_quad::{QuadPlant, policy};
use dcil_runtime::{ActionHash, ControllerConfig, Mode};

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
fn main() -> ! {
    dcil_firmware::paint_stack();
    let mut out = Out(hio::hstdout().ok());
    #[cfg(not(feature = "int8"))]
    let bytes: &'static [u8] = &dcil_quad::committed::BLOB.0;
    #[cfg(feature = "int8")]
    let bytes: &'static [u8] = &dcil_quad::committed::BLOB_INT8.0;
    let loaded = match dcil_firmware::weight_words(bytes).and_then(|w| {
        policy::load_in_place(bytes, w).map_err(|_| dcil_firmware::LoadFailure::Refused)
    }) {
        Ok(l) => l,
        Err(e) => {
            out.s("blob refused\n");
            exit(e as u32)
        }
    };

    // Instructions of one forward pass (policy evaluation), averaged over 100.
    let mut scratch = dcil_core::PolicyScratch::ZERO;
    let goal = loaded
        .skills
        .skills()
        .first()
        .map_or([0.0; policy::GOAL], |s| s.goal);
    let mut a = [0.0f32; policy::ACTION];
    dcil_firmware::start_counter();
    let t0 = dcil_firmware::counter();
    for _ in 0..100 {
        loaded
            .policy
            .act_into(loaded.skills.initial_state(), &goal, &mut scratch, &mut a);
        core::hint::black_box(&a);
    }
    let (num, den) = dcil_firmware::INSTRUCTIONS_PER_TICK;
    let dt = u64::from(dcil_firmware::counter().wrapping_sub(t0));
    let insns = u32::try_from(dt * num / den / 100).unwrap_or(u32::MAX);

    // The settings the quadrotor trains and evaluates with: every goal in order (a timeout
    // ends the chain), hover as the safe action.
    let cfg = ControllerConfig {
        limits: policy::sensor_limits(),
        stale_budget: 0,
        safe_action: [0.0, 0.0],
        timeout_rule: TimeoutRule::Stop,
        recovery: None,
    };
    let mut ctl = match policy::Controller::<'_, '_, 8>::new(&loaded, cfg) {
        Ok(c) => c,
        Err(_) => exit(4),
    };
    let mut plant = QuadPlant::new(*loaded.skills.initial_state());
    let mut hash = ActionHash::new();
    let (n, mode) = dcil_quad::plant::closed_loop(
        &mut ctl,
        &mut plant,
        10_000,
        |_, _| {},
        |r, _| {
            let Some(r) = r else { return };
            hash.add(&r.action);
            if let Some(e) = &r.event {
                out.s("event tick ")
                    .u(r.tick)
                    .s(" ")
                    .s(e.name())
                    .s(" ")
                    .u(e.index() as u32)
                    .s("\n");
            }
        },
    );
    out.s("ticks ").u(n).s("\n");
    out.s("skills reached ")
        .u(ctl.skills_reached() as u32)
        .s("\n");
    out.s("trace hash ").hex(hash.value()).s("\n");
    out.s("forward pass ")
        .u(insns)
        .s(" instructions, ")
        .u(u32::try_from(u64::from(insns) * 100 / policy::MACS as u64).unwrap_or(u32::MAX))
        .s(" per 100 MACs\n");
    out.s("stack ").u(stack_used() as u32).s(" bytes\n");
    exit(if matches!(mode, Mode::Done | Mode::Failed) {
        0
    } else {
        1
    })
}
