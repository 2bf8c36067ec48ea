//! What both binaries do first: paint the stack, set up the clocks, the log, the cycle
//! counter, and read the blob; every finding goes to the log.

use estimator_core::ModelSet;
use qemu_protocol::{keyword, Line};
use stm32f4xx_hal::pac;
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Rcc;

use crate::blob::{self, State};
use crate::clock::{self, Source};
use crate::counter::Cycles;
use crate::out::Out;
use crate::{stack, LOOP_HZ};

/// The board after boot.
pub struct Board {
    /// The log.
    pub out: Out,
    /// The clocks, for the peripherals still to set up.
    pub rcc: Rcc,
    /// What the clock setup found.
    pub clock: clock::Report,
    /// The cycle counter (or its absence).
    pub cycles: Cycles,
    /// What the MODELS region held: the state the application reads.
    pub blob: State,
    /// The model set, if the blob was accepted.
    pub set: Option<ModelSet<'static>>,
    /// The loop timer.
    pub tim5: pac::TIM5,
    /// What the sensor example takes (feature `neck`).
    #[cfg(feature = "neck")]
    pub neck: crate::source::Parts,
}

fn info() -> Line {
    let mut l = Line::new();
    l.w(keyword::INFO);
    l
}

/// Boots; `None` only if the peripherals were taken before (never in these binaries).
/// Not inlined, nor are the builders of its lines: their frames are gone once the loop runs.
#[inline(never)]
pub fn boot(name: &str) -> Option<Board> {
    stack::paint();
    let dp = pac::Peripherals::take()?;
    let mut cp = cortex_m::Peripherals::take()?;
    let (mut rcc, clock) = clock::setup(dp.RCC, &dp.FLASH);
    let gpioa = dp.GPIOA.split(&mut rcc);
    let mut out = Out::new(dp.USART2, gpioa.pa2, &mut rcc);
    out.send(info().w(name).w("boot").end());
    out.send(&clock_line(&clock));
    defmt::info!("clock {}", clock);

    let cycles = Cycles::probe(&mut cp.DCB, &mut cp.DWT);
    out.info(if cycles.present() {
        "cycle counter DWT CYCCNT"
    } else {
        "no cycle counter (DWT CYCCNT does not count here): cycles are reported as none"
    });

    let (state, set) = blob::load();
    match state {
        State::Accepted { bytes } => {
            out.send(&qemu_protocol::blob(bytes, blob::region().as_ptr() as u32));
        }
        State::Refused(e) => {
            defmt::error!("blob refused: {}", e);
            out.send(&blob::refused_line(&e));
        }
    }
    out.send(&loop_line());
    #[cfg(feature = "neck")]
    let neck = {
        let gpiob = dp.GPIOB.split(&mut rcc);
        let gpioc = dp.GPIOC.split(&mut rcc);
        crate::source::Parts {
            tim1: dp.TIM1,
            tim3: dp.TIM3,
            tim4: dp.TIM4,
            tim8: dp.TIM8,
            adc1: dp.ADC1,
            enc1: (gpioa.pa8, gpioa.pa9),
            // PB4 starts as the JTAG NJTRST (SWD, which probe-rs uses, does not need it).
            enc2: (gpiob.pb4.into_input(), gpiob.pb5),
            enc3: (gpiob.pb6, gpiob.pb7),
            enc4: (gpioc.pc6, gpioc.pc7),
            adc: (gpioc.pc0, gpioc.pc1, gpioc.pc2, gpioc.pc3),
        }
    };
    Some(Board {
        out,
        rcc,
        clock,
        cycles,
        blob: state,
        set,
        tim5: dp.TIM5,
        #[cfg(feature = "neck")]
        neck,
    })
}

/// The clock's `info` line.
#[inline(never)]
fn clock_line(clock: &clock::Report) -> Line {
    let mut l = info();
    l.w("clock").u(clock.sysclk_hz).w("Hz");
    match (clock.source, clock.pll) {
        (Source::Hse, true) => l.w("from the HSE crystal through the PLL"),
        (Source::Hse, false) => l.w("from the HSE crystal: the PLL did not lock, no PLL"),
        (Source::Hsi, pll) => {
            l.w("HSE not ready after")
                .u(clock::HSE_POLLS)
                .w("polls: falling back to HSI");
            l.w(if pll {
                "through the PLL"
            } else {
                "without the PLL (it did not lock)"
            })
        }
    };
    l.w("flash_acr").hex(clock.flash_acr);
    l.w(if clock.caches_on() {
        "prefetch+icache+dcache on"
    } else {
        "prefetch/caches not all on (FLASH_ACR not emulated?)"
    });
    l.end();
    l
}

/// The loop's `info` line.
#[inline(never)]
fn loop_line() -> Line {
    let mut l = info();
    l.w("loop")
        .u(LOOP_HZ)
        .w("Hz on TIM5, estimator sample period 1 /")
        .u(LOOP_HZ)
        .w("s; stack")
        .u(stack::size())
        .w("bytes painted")
        .end();
    l
}
