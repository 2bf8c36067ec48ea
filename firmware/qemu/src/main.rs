//! estimator-core on a Cortex-M4F (QEMU `mps2-an386`): validates the embedded blob at boot, runs
//! the fixed scenarios of `scenarios.rs` through `Estimator::step`, and prints per scenario
//!
//! `stack`, `scenario` and `estimate` lines, then `sizes …`, `loop ok` and `done`, and exits
//! through semihosting. The lines are defined, written and parsed in one place: the
//! `qemu-protocol` crate (`protocol/src/lib.rs`), which host-check reads them with.
//!
//! How a count is taken: every measured step runs between calls of [`bench_start`] and
//! [`bench_end`]. With `-icount shift=0` one instruction is one virtual nanosecond and SysTick
//! (25 MHz) ticks every 40 instructions; the image reads SysTick around `REPS` windows of the
//! step and around `REPS` windows with an empty body (same code path otherwise) and prints
//! `round(40 · (ticks_step − ticks_empty) / REPS)`: the instructions executed between
//! `bench_start` and `bench_end` because of the step, exact to well under one instruction
//! (quantisation ±80 instructions over `REPS` = 200 windows). Before every window the
//! estimator is restored from a snapshot taken after the scenario's prefix, so each window
//! runs the very same step. `host-check trace` recounts the same windows independently from
//! QEMU's single-step execution trace (`-singlestep -d nochain,exec`, no icount, no SysTick).
//!
//! Started with the semihosting argument `trace`, the image runs each window once and skips
//! the stack measurement (to keep that trace short).
#![no_std]
#![no_main]

mod board;
mod counter;
mod log;
mod out;
mod scenarios;

use core::hint::black_box;

use cortex_m_rt::entry;
use cortex_m_semihosting::debug;
use estimator_core::{AlignedBlob, Estimate, Estimator, ModelSet};

use out::send;
use qemu_protocol as line;
use scenarios::SCENARIOS;

/// Windows per measurement.
const REPS: u32 = 200;

/// The model blob, in flash, 4-byte aligned: the core reads its coefficients in place.
static BLOB: AlignedBlob<{ include_bytes!("../models.bin").len() }> =
    AlignedBlob(*include_bytes!("../models.bin"));

/// Written by [`bench_start`] / [`bench_end`] (so their bodies differ and nothing merges them).
static mut MARK: u32 = 0;

/// Opens a measured window. `#[inline(never)]` and `#[no_mangle]`: an external counter can put
/// a breakpoint (or a trace filter) on it.
#[no_mangle]
#[inline(never)]
pub extern "C" fn bench_start() {
    // SAFETY: single-threaded, no interrupts; a volatile store to our own static.
    unsafe { core::ptr::write_volatile(core::ptr::addr_of_mut!(MARK), 0x5747_5254) }
}

/// Closes a measured window.
#[no_mangle]
#[inline(never)]
pub extern "C" fn bench_end() {
    // SAFETY: as in `bench_start`.
    unsafe { core::ptr::write_volatile(core::ptr::addr_of_mut!(MARK), 0x454e_4421) }
}

/// What a window works on.
pub struct Ctx<'s, 'a> {
    est: Estimator<'s, 'a>,
    input: [f32; 8],
    out: Estimate,
}

type Body = for<'c, 's, 'a> fn(&'c mut Ctx<'s, 'a>);

/// The step under test. Called through an opaque pointer so that `Estimator::step` stays one
/// function (its size is then the core's, in `nm`).
fn step_body<'s, 'a>(ctx: &mut Ctx<'s, 'a>) {
    type Step<'s, 'a> = fn(&mut Estimator<'s, 'a>, &[f32; 8]) -> Estimate;
    let step = black_box(Estimator::step as Step<'s, 'a>);
    ctx.out = step(&mut ctx.est, &ctx.input);
}

/// The same window without the step: its count is subtracted.
fn empty_body(ctx: &mut Ctx<'_, '_>) {
    black_box(ctx);
}

/// One window: `bench_start`, the body, `bench_end`.
#[inline(never)]
fn window(body: Body, ctx: &mut Ctx<'_, '_>) {
    bench_start();
    black_box(body)(ctx);
    bench_end();
}

/// Restores the estimator from the snapshot.
#[inline(never)]
fn restore<'s, 'a>(ctx: &mut Ctx<'s, 'a>, snap: &Estimator<'s, 'a>) {
    ctx.est.clone_from(snap);
}

/// SysTick ticks over `reps` (restore + window) rounds.
fn measure<'s, 'a>(ctx: &mut Ctx<'s, 'a>, snap: &Estimator<'s, 'a>, body: Body, reps: u32) -> u32 {
    let t0 = counter::now();
    for _ in 0..reps {
        restore(ctx, snap);
        window(body, ctx);
    }
    counter::ticks_since(t0)
}

fn fail(what: &str) -> ! {
    send(&line::error(what));
    debug::exit(debug::EXIT_FAILURE);
    #[allow(clippy::empty_loop)]
    loop {}
}

/// Flash taken by the scenarios (inputs of this test image, not of a firmware).
fn test_data_bytes() -> u32 {
    let mut n = core::mem::size_of_val(&SCENARIOS);
    for sc in SCENARIOS.iter() {
        n += core::mem::size_of_val(sc.prefix) + sc.name.len() + sc.what.len();
    }
    n as u32
}

#[entry]
fn main() -> ! {
    let trace = board::semihosting_arg_is(b"trace");
    counter::init();
    let Ok(set) = ModelSet::from_bytes(BLOB.bytes()) else {
        fail("embedded blob rejected by ModelSet::from_bytes (regenerate it: firmware/qemu/regen.sh)");
    };
    send(&line::blob(
        BLOB.bytes().len() as u32,
        BLOB.bytes().as_ptr() as u32,
    ));
    let mut peak_stack = 0u32;
    for sc in SCENARIOS.iter() {
        let mut est = Estimator::new(&set);
        for r in sc.prefix {
            let _ = est.step(r);
            while let Some(ev) = est.pop_event() {
                log::event(&ev);
            }
        }
        let snap = est;
        let mut ctx = Ctx {
            est: snap.clone(),
            input: sc.step,
            // Overwritten by every window's step; a step of a copy fills it meanwhile.
            out: snap.clone().step(&sc.step),
        };
        if !trace {
            let used = board::stack_peak(|| {
                restore(&mut ctx, &snap);
                window(step_body, &mut ctx);
            });
            peak_stack = peak_stack.max(used);
            send(&line::stack(sc.name, used));
        }
        let reps = if trace { 1 } else { REPS };
        let a = measure(&mut ctx, &snap, step_body, reps);
        let b = measure(&mut ctx, &snap, empty_body, reps);
        let insns = counter::instructions(a, b, reps);
        send(&line::scenario(sc.name, insns, a, b));
        send(&line::estimate(sc.name, &ctx.out));
        while let Some(ev) = ctx.est.pop_event() {
            log::event(&ev);
        }
    }
    send(&line::sizes(&line::Sizes {
        estimator: core::mem::size_of::<Estimator>() as u32,
        modelset: core::mem::size_of::<ModelSet>() as u32,
        estimate: core::mem::size_of::<Estimate>() as u32,
        peak_stack,
        test_data: test_data_bytes(),
    }));
    if !trace {
        board::example_loop_smoke(&set);
    }
    send(&line::done());
    debug::exit(debug::EXIT_SUCCESS);
    #[allow(clippy::empty_loop)]
    loop {}
}

#[cfg(not(feature = "panic-never"))]
#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    fail("panic");
}

#[cfg(feature = "panic-never")]
use panic_never as _;
