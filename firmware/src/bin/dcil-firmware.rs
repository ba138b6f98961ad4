//! dcil on a microcontroller under QEMU (the Cortex-M4F `mps2-an386`, the Cortex-M0 `microbit`,
//! RISC-V `virt`): loads the embedded policy blob with its
//! weights read in place from flash, runs the whole closed-loop maze run on the MCU (the car
//! simulated with dcil-maze's dynamics), prints the skill events and the action-trace
//! hash over semihosting, and exits with a status: 0 when the run ends, 4 when the controller
//! settings are refused, 2 when the blob is
//! refused, 3 when its weights are not 4-aligned.
//!
//! The panic handler calls a symbol that does not exist, so the image links only if the
//! optimiser removed every panic path: nothing in the controller's tick (nor the loader, the
//! chain or the dynamics) can panic.
#![no_std]
#![no_main]

use dcil_core::TimeoutRule;
use dcil_firmware::{Out, exit, hio, stack_used};
use dcil_maze::{DEMO_PUSH, MazePlant, policy};
use dcil_runtime::{ActionHash, ControllerConfig, Mode};

fn event_line(out: &mut Out, tick: u32, e: &dcil_core::ChainEvent) {
    out.s("event tick ")
        .u(tick)
        .s(" ")
        .s(e.name())
        .s(" ")
        .u(e.index() as u32)
        .s("\n");
}

/// One closed-loop run of the chain on the simulated car, pushed by `push` if given: its ticks,
/// final mode, skills reached and action-trace hash. Every chain event is printed (with
/// `prefix`), except that a pushed run prints only its re-entries. Not inlined, so the two runs
/// share one stack frame.
#[inline(never)]
fn episode(
    loaded: &dcil_firmware::Loaded,
    cfg: ControllerConfig<{ policy::STATE }, { policy::ACTION }>,
    push: Option<dcil_maze::Push>,
    out: &mut Out,
    prefix: &str,
) -> (u32, Mode, u32, u64) {
    let mut ctl = match policy::Controller::<'_, '_, 8>::new(loaded, cfg) {
        Ok(c) => c,
        Err(_) => exit(4),
    };
    let mut plant = MazePlant::new(*loaded.skills.initial_state());
    let mut hash = ActionHash::new();
    let (n, mode) = dcil_maze::plant::closed_loop(
        &mut ctl,
        &mut plant,
        10_000,
        |n, plant| {
            if let Some(p) = push
                && p.tick == n
            {
                plant.push(p.delta);
            }
        },
        |r, _| {
            let Some(r) = r else { return };
            hash.add(&r.action);
            match &r.event {
                Some(dcil_core::ChainEvent::ReEntered { from, to }) if push.is_some() => {
                    out.s(prefix)
                        .s("event tick ")
                        .u(r.tick)
                        .s(" re-entered ")
                        .u(*from as u32)
                        .s(" ")
                        .u(*to as u32)
                        .s("\n");
                }
                Some(e) if push.is_none() => event_line(out, r.tick, e),
                _ => {}
            }
        },
    );
    (n, mode, ctl.skills_reached() as u32, hash.value())
}

#[cfg_attr(target_arch = "arm", cortex_m_rt::entry)]
#[cfg_attr(target_arch = "riscv32", riscv_rt::entry)]
fn main() -> ! {
    dcil_firmware::paint_stack();
    let mut out = Out(hio::hstdout().ok());
    let loaded = match dcil_firmware::load() {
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

    let cfg = ControllerConfig {
        limits: policy::sensor_limits(),
        stale_budget: 0,
        safe_action: [0.0],
        timeout_rule: TimeoutRule::Continue,
        recovery: None,
    };
    let (n, mode, reached, hash) = episode(&loaded, cfg, None, &mut out, "");
    out.s("ticks ").u(n).s("\n");
    out.s("skills reached ").u(reached).s("\n");
    out.s("trace hash ").hex(hash).s("\n");
    let first_ok = matches!(mode, Mode::Done | Mode::Failed);

    // The pushed episode: the car pushed once (`DEMO_PUSH`), chain recovery on.
    let cfg = ControllerConfig {
        recovery: Some(dcil_runtime::DEFAULT_RECOVERY),
        ..cfg
    };
    let (n, mode, _, hash) = episode(&loaded, cfg, Some(DEMO_PUSH), &mut out, "pushed ");
    out.s("pushed ticks ").u(n).s(match mode {
        Mode::Done => " mode Done\n",
        Mode::Failed => " mode Failed\n",
        _ => " mode Fault\n",
    });
    out.s("pushed trace hash ").hex(hash).s("\n");
    out.s("forward pass ")
        .u(insns)
        .s(" instructions, ")
        .u(u32::try_from(u64::from(insns) * 100 / policy::MACS as u64).unwrap_or(u32::MAX))
        .s(" per 100 MACs\n");
    out.s("stack ").u(stack_used() as u32).s(" bytes\n");
    exit(if first_ok && matches!(mode, Mode::Done | Mode::Failed) {
        0
    } else {
        1
    })
}
