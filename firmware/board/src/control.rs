//! The timer-driven loop: TIM5 interrupts every 1/[`LOOP_HZ`] s; each period the loop reads
//! the eight lengths from its [`SensorSource`], runs one `Estimator::step`, acts on the status
//! and drains the estimator's events.
//!
//! A deadline miss is a timer period that ended while a step (read, step, events) was still
//! running: the loop counts them and starts the next step on the next fresh period (it never
//! runs steps back to back to catch up). Once a second ([`LOOP_HZ`] periods) it reports the
//! worst and mean cycles of a step (DWT; "none" without a cycle counter), the estimates of each
//! status, the misses, the events drained and the loop's stack high-water mark (the stack is
//! painted again when the loop starts, below its frame; the boot's is printed before). When the source
//! replays a stream, every pass through it also gives a `golden` line: the CRC-32 of the
//! `estimate golden` lines of its rows, which host-check recomputes on the host; the estimator
//! is reset after each pass, so that every pass runs from power-up as the host's run does.
//!
//! TIM5: one of the four timers QEMU 7.2 emulates on netduinoplus2 (TIM2..TIM5), and free on
//! the ODrive and the Discovery (the example encoders use TIM1, TIM3, TIM4, TIM8).

use core::cell::RefCell;
use core::sync::atomic::{AtomicU32, Ordering};

use critical_section::Mutex;
use estimator_core::{Estimator, Status};
use qemu_protocol::{Digest, Second};
use stm32f4xx_hal::pac::{interrupt, Interrupt, TIM5};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Rcc;
use stm32f4xx_hal::timer::{CounterHz, Event, Flag};

use crate::counter::Cycles;
use crate::out::Out;
use crate::source::SensorSource;
use crate::{stack, LOOP_HZ};

/// Timer periods since the timer started (written by the interrupt only).
static TICKS: AtomicU32 = AtomicU32::new(0);
/// The loop timer, for its interrupt to clear the update flag.
static TIMER: Mutex<RefCell<Option<CounterHz<TIM5>>>> = Mutex::new(RefCell::new(None));

#[interrupt]
fn TIM5() {
    critical_section::with(|cs| {
        if let Ok(mut t) = TIMER.borrow(cs).try_borrow_mut() {
            if let Some(t) = t.as_mut() {
                t.clear_flags(Flag::Update);
            }
        }
    });
    TICKS.fetch_add(1, Ordering::Release);
}

/// Starts TIM5 at [`LOOP_HZ`] with its update interrupt; false if the timer cannot make that
/// rate from its clock.
#[allow(unsafe_code)]
pub fn start(tim: TIM5, rcc: &mut Rcc) -> bool {
    let mut t = tim.counter_hz(rcc);
    if t.start(LOOP_HZ.Hz()).is_err() {
        return false;
    }
    t.listen(Event::Update);
    critical_section::with(|cs| TIMER.borrow(cs).replace(Some(t)));
    // SAFETY: the TIM5 handler above only touches TIMER (through a critical section) and
    // TICKS (atomic): unmasking it cannot break a critical section of the main code.
    unsafe { cortex_m::peripheral::NVIC::unmask(Interrupt::TIM5) };
    true
}

/// Periods since [`start`].
pub fn ticks() -> u32 {
    TICKS.load(Ordering::Acquire)
}

/// Waits for a period after `seen`, writing queued log bytes meanwhile; returns the tick.
pub fn wait_tick(seen: u32, out: &mut Out) -> u32 {
    loop {
        let now = ticks();
        if now != seen {
            return now;
        }
        if !out.poll() {
            // With interrupts masked, WFI still wakes on the pending timer interrupt, which
            // then runs: no tick slips in between the check and the sleep.
            cortex_m::interrupt::free(|_| {
                if ticks() == seen {
                    cortex_m::asm::wfi();
                }
            });
        }
    }
}

/// What the loop counts over one second.
#[derive(Default)]
struct Window {
    steps: u32,
    status: [u32; 3],
    events: u32,
    worst: u32,
    sum: u64,
}

/// Runs the loop for ever: one step per period from `source`, the report once a second.
pub fn run<S: SensorSource>(
    est: &mut Estimator<'_, '_>,
    source: &mut S,
    cycles: Cycles,
    out: &mut Out,
) -> ! {
    // The boot's deepest stack, then a fresh painting below the loop's frame: the `second`
    // reports give the loop's high-water mark.
    out.send(
        qemu_protocol::Line::new()
            .w(qemu_protocol::keyword::INFO)
            .w("stack high-water at boot")
            .u(stack::high_water())
            .w("bytes; painted again for the loop")
            .end(),
    );
    stack::paint();
    let mut readings = [0f32; 8];
    let mut seen = ticks();
    let mut window = Window::default();
    let mut seconds = 0u32;
    let mut misses = 0u32;
    let mut digest = Digest::new();
    let mut last_pose = [0f32; 6];
    loop {
        let tick = wait_tick(seen, out);
        let t0 = cycles.now();
        source.read(&mut readings);
        let e = est.step(&readings);
        let dt = cycles.since(t0);
        match e.status {
            // A valid pose: the application's controller uses it (`e.faulty`: the sensors
            // isolated, to report to maintenance).
            Status::Nominal | Status::Degraded => last_pose = e.pose,
            // More faults than can be isolated: hold the last trusted pose, stop closed-loop
            // control.
            Status::Unreliable => {}
        }
        while let Some(ev) = est.pop_event() {
            defmt::info!("estimator event: {}", ev);
            window.events += 1;
        }
        if let Some((row, rows)) = source.position() {
            digest.add(&qemu_protocol::estimate("golden", &e));
            if row + 1 == rows {
                out.queue(&qemu_protocol::golden(rows as u32, digest.value()));
                digest = Digest::new();
                // Each pass of a replayed stream starts from power-up, as the host's run does.
                est.reset();
            }
        }
        let after = ticks();
        misses = misses.wrapping_add(after.wrapping_sub(tick));
        seen = after;
        window.steps += 1;
        if let Some(s) = window.status.get_mut(e.status as usize) {
            *s += 1;
        }
        if let Some(dt) = dt {
            window.worst = window.worst.max(dt);
            window.sum += u64::from(dt);
        }
        if window.steps >= LOOP_HZ {
            seconds += 1;
            let has = cycles.present();
            let w = core::mem::take(&mut window);
            out.queue(&qemu_protocol::second(&Second {
                n: seconds,
                steps: w.steps,
                nominal: w.status[0],
                degraded: w.status[1],
                unreliable: w.status[2],
                misses,
                events: w.events,
                worst: has.then_some(w.worst),
                mean: has.then(|| (w.sum / u64::from(w.steps.max(1))) as u32),
                stack: stack::high_water(),
            }));
            defmt::debug!("last trusted pose {}", last_pose);
        }
    }
}

/// Without a blob: no estimates; the reason again once a second, for a log attached late.
pub fn idle(out: &mut Out, line: &qemu_protocol::Line) -> ! {
    let mut seen = ticks();
    let mut periods = 0u32;
    loop {
        seen = wait_tick(seen, out);
        periods += 1;
        if periods >= LOOP_HZ {
            periods = 0;
            out.queue(line);
        }
    }
}
