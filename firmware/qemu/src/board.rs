//! Board plumbing: the semihosting command line, stack painting, and the integration example
//! a board would copy (docs/mcu.md walks through it).

use estimator_core::{Estimator, ModelSet, Status};

use crate::out::send;
use crate::{counter, log, scenarios};

/// Whether the semihosting command line (`-semihosting-config …,arg=…`) contains `word`.
pub fn semihosting_arg_is(word: &[u8]) -> bool {
    const SYS_GET_CMDLINE: usize = 0x15;
    let mut buf = [0u8; 128];
    let mut block = [buf.as_mut_ptr() as usize, buf.len()];
    // SAFETY: SYS_GET_CMDLINE writes at most `block[1]` bytes into `buf` and the length back
    // into `block[1]`.
    let r = unsafe { cortex_m_semihosting::syscall1(SYS_GET_CMDLINE, block.as_mut_ptr() as usize) };
    if r != 0 {
        return false;
    }
    let len = block[1].min(buf.len());
    let line = buf.get(..len).unwrap_or(&[]);
    line.split(|&b| b == b' ' || b == 0).any(|w| w == word)
}

const PAINT: u32 = 0xA5C3_5A3C;
/// How far below the caller the stack is painted.
const PROBE_BYTES: usize = 32 * 1024;
/// Left alone just below the caller's stack pointer (the painter's own frame).
const GAP_BYTES: usize = 256;

#[inline(never)]
fn paint(bottom: usize, top: usize) {
    let mut p = bottom;
    while p < top {
        // SAFETY: unused RAM below the live stack (RAM is 4 MiB, the stack is at its top).
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

#[inline(never)]
fn lowest_touched(bottom: usize, top: usize) -> usize {
    let mut p = bottom;
    // SAFETY: the words painted by `paint`.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    p
}

/// Peak stack used by `f` below this function's frame, in bytes, by painting the stack.
#[inline(never)]
pub fn stack_peak(f: impl FnOnce()) -> u32 {
    let sp = cortex_m::register::msp::read() as usize;
    let top = sp - GAP_BYTES;
    let bottom = top - PROBE_BYTES;
    paint(bottom, top);
    f();
    let low = lowest_touched(bottom, top);
    (sp - low) as u32
}

/// What the control loop does with one estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Action {
    /// Use the pose (status nominal or degraded; `faulty` says which sensors were excluded).
    Use([f32; 6]),
    /// The estimate is unreliable: hold the last trusted pose and stop closed-loop control.
    Hold([f32; 6]),
}

/// One tick of the 300 Hz loop of an actuator board: step the estimator with the eight
/// lengths, act on `status`, drain the events.
pub fn control_tick(
    est: &mut Estimator<'_, '_>,
    readings: &[f32; 8],
    last: &mut [f32; 6],
) -> Action {
    let e = est.step(readings); // NaN readings are fine: treated as a sensor fault
    let action = match e.status {
        Status::Nominal => {
            *last = e.pose;
            Action::Use(e.pose)
        }
        // Faults isolated: the pose is still valid. Report `e.faulty` (bit i-1 = sensor li)
        // to the supervisor, e.g. to schedule maintenance of a slack tendon.
        Status::Degraded => {
            *last = e.pose;
            Action::Use(e.pose)
        }
        // More faults than can be isolated.
        Status::Unreliable => Action::Hold(*last),
    };
    while let Some(ev) = est.pop_event() {
        log::event(&ev); // isolation, re-admission, unreliable: telemetry
    }
    action
}

/// Runs the loop of [`control_tick`] for a few periods of a 300 Hz SysTick, on the nominal
/// scenario's readings, and prints `loop ok` (or an error line).
pub fn example_loop_smoke(set: &ModelSet<'_>) {
    let Some(sc) = scenarios::SCENARIOS.first() else {
        return;
    };
    let mut est = Estimator::new(set);
    let mut last = [0.0f32; 6];
    counter::periodic(300);
    let mut ok = true;
    for r in sc.prefix.iter().chain(core::iter::once(&sc.step)).take(3) {
        counter::wait_period();
        ok &= matches!(control_tick(&mut est, r, &mut last), Action::Use(_));
    }
    send(&qemu_protocol::loop_result(ok));
}
