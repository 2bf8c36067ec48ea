//! The bench: the QEMU image's scenarios (firmware/qemu/src/scenarios.rs) with the blob read
//! in place from flash (5 wait states, the ART accelerator's caches) and from a copy in SRAM
//! (0 wait states), each step timed with the DWT cycle counter over `REPS` repetitions from
//! the same snapshot; the peak stack of each step, by painting; then the golden stream once,
//! every estimate printed, and its digest. Ends with `done`.
//!
//! First, per scenario, one step window and one empty window between `bench_start` and
//! `bench_end` (blob in flash), for `host-check trace --board` (scripts/board-check.sh with
//! BOARD_TRACE=1): the cycle model's estimate of this very ELF.
//!
//! Lines: `cycles <scenario> <flash|sram> <min> <max>` (not printed without a cycle counter),
//! `stack`, `estimate <scenario>` (flash) and `estimate sram:<scenario>`, `estimate golden`
//! per row, `golden rows <n> crc <crc>` (for flash and for SRAM), `sizes`, `done`.
#![no_std]
#![no_main]

use core::hint::black_box;

use cortex_m_rt::entry;
use estimator_core::{Estimate, Estimator, ModelSet};
use neck_pose_board::out::Out;
use neck_pose_board::scenarios::SCENARIOS;
use neck_pose_board::{blob, boot, config, counter::Cycles, golden, stack};
use qemu_protocol::{self as line, Digest};

/// Timed repetitions of each scenario's step.
const REPS: u32 = 16;
/// How far below the bench's frame a step's stack is painted.
const STACK_PROBE: usize = 12 * 1024;

/// Opens a traced window: `host-check trace --board` finds it by its symbol in QEMU's
/// single-step trace. Not inlined, not mangled.
#[no_mangle]
#[inline(never)]
pub extern "C" fn bench_start() {
    // Opaque to the optimiser, and different from bench_end's: the call stays, unmerged.
    black_box(0x5747_5254u32);
}

/// Closes a traced window.
#[no_mangle]
#[inline(never)]
pub extern "C" fn bench_end() {
    black_box(0x454e_4421u32);
}

/// What a traced window works on.
struct Ctx<'s, 'a> {
    est: Estimator<'s, 'a>,
    input: [f32; 8],
    out: Estimate,
}

type Body = for<'c, 's, 'a> fn(&'c mut Ctx<'s, 'a>);

/// The step, called through an opaque pointer (as in the QEMU image's windows).
fn step_body(ctx: &mut Ctx<'_, '_>) {
    ctx.out = ctx.est.step(&ctx.input);
}

/// The same window without the step: the trace subtracts it.
fn empty_body(ctx: &mut Ctx<'_, '_>) {
    black_box(ctx);
}

#[inline(never)]
fn window(body: Body, ctx: &mut Ctx<'_, '_>) {
    bench_start();
    black_box(body)(ctx);
    bench_end();
}

/// Per scenario, one step window and one empty window from the same state, before anything
/// else is measured: what `host-check trace --board` prices with the cycle model from QEMU's
/// single-step trace of this ELF (it stops reading after these windows). Not inlined: its
/// estimators must not share `main`'s frame with those of the other passes.
#[inline(never)]
fn traced_windows(set: &ModelSet<'_>) {
    for sc in SCENARIOS.iter() {
        let mut est = Estimator::with_config(set, config());
        for r in sc.prefix {
            let _ = est.step(r);
            while est.pop_event().is_some() {}
        }
        let snap = est.clone();
        let mut ctx = Ctx {
            out: est.step(&sc.step),
            est,
            input: sc.step,
        };
        ctx.est.clone_from(&snap);
        window(step_body, &mut ctx);
        ctx.est.clone_from(&snap);
        window(empty_body, &mut ctx);
        black_box(&ctx.out);
    }
}

#[entry]
fn main() -> ! {
    let Some(mut b) = boot::boot("bench") else {
        halt();
    };
    let Some(flash) = b.set.take() else {
        b.out.info("bench: no blob, nothing to measure");
        halt();
    };
    let region = blob::region();
    let len = blob::declared_len(region) as usize;
    let copy = region
        .get(..len)
        .and_then(blob::copy_to_sram)
        .and_then(|c| ModelSet::from_region(c).ok());
    traced_windows(&flash);
    let mut peak = 0;
    peak = peak.max(scenarios(&flash, "flash", b.cycles, &mut b.out));
    match copy.as_ref() {
        Some(sram) => {
            peak = peak.max(scenarios(sram, "sram", b.cycles, &mut b.out));
        }
        None => b.out.info("bench: the blob does not fit the SRAM copy"),
    }
    golden_pass(&flash, true, &mut b.out);
    if let Some(sram) = copy.as_ref() {
        golden_pass(sram, false, &mut b.out);
    }
    b.out.send(&line::sizes(&line::Sizes {
        estimator: core::mem::size_of::<Estimator>() as u32,
        modelset: core::mem::size_of::<ModelSet>() as u32,
        estimate: core::mem::size_of::<Estimate>() as u32,
        peak_stack: peak,
        test_data: (core::mem::size_of_val(golden::rows())) as u32,
    }));
    b.out.send(&line::done());
    halt();
}

/// Every scenario on `set`; returns the largest step stack. Not inlined (as
/// [`traced_windows`]).
#[inline(never)]
fn scenarios(set: &ModelSet<'_>, blob: &str, cycles: Cycles, out: &mut Out) -> u32 {
    let mut peak = 0;
    for sc in SCENARIOS.iter() {
        let mut est = Estimator::with_config(set, config());
        for r in sc.prefix {
            let _ = est.step(r);
            while est.pop_event().is_some() {}
        }
        let snap = est.clone();
        let mut e = est.step(&sc.step);
        // Two estimators on this frame, not three: the state is 3.7 KiB.
        let mut work = est;
        work.clone_from(&snap);
        let used = stack::peak(STACK_PROBE, || {
            e = work.step(&sc.step);
        });
        peak = peak.max(used);
        let (mut min, mut max) = (u32::MAX, 0);
        for _ in 0..REPS {
            work.clone_from(&snap);
            let t0 = cycles.now();
            e = work.step(&sc.step);
            if let Some(dt) = cycles.since(t0) {
                min = min.min(dt);
                max = max.max(dt);
            }
        }
        let mut name = line::Line::new();
        if blob != "flash" {
            name.s(blob).s(":");
        }
        name.s(sc.name);
        let name = core::str::from_utf8(name.bytes()).unwrap_or(sc.name);
        if cycles.present() {
            out.send(&line::cycles(sc.name, blob, min, max));
        }
        out.send(&line::stack(name, used));
        out.send(&line::estimate(name, &e));
    }
    peak
}

/// The golden stream on `set`, from a fresh estimator: the digest, and every estimate if
/// `print`. Not inlined (as [`traced_windows`]).
#[inline(never)]
fn golden_pass(set: &ModelSet<'_>, print: bool, out: &mut Out) {
    let mut est = Estimator::with_config(set, config());
    let mut digest = Digest::new();
    let rows = golden::rows();
    for r in rows {
        let e = est.step(r);
        while est.pop_event().is_some() {}
        let l = line::estimate("golden", &e);
        digest.add(&l);
        if print {
            out.send(&l);
        }
    }
    out.send(&line::golden(rows.len() as u32, digest.value()));
}

fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
