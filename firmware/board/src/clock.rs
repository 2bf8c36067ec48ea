//! The clock tree: 168 MHz from the HSE crystal through the PLL, flash wait states for it,
//! prefetch and the ART accelerator's instruction and data caches on.
//!
//! Every wait has a bound. The HSE is started and polled for its ready bit at most
//! [`HSE_POLLS`] times (at least 12 ms at the reset clock, 16 MHz: the crystal's start-up time
//! is 2 ms typical); the PLL is tried once in its reset configuration from the HSI, polled at
//! most [`PLL_POLLS`] times. Only what answered is then handed to the HAL's `freeze`, which
//! waits for those ready bits again (set by then). Without a crystal the firmware runs on the
//! internal oscillator (HSI, 16 MHz, ±1 %) through the PLL at 168 MHz; if the PLL does not lock
//! either, on the HSI itself at 16 MHz. [`Report`] says which, and the boot log prints it.
//!
//! Under QEMU 7.2 (netduinoplus2) the clock controller is not emulated: its ready bits read 0,
//! so both probes time out and the firmware runs on "HSI, 16 MHz" (QEMU's CPU speed does not
//! depend on it).

use stm32f4xx_hal::pac::{FLASH, RCC};
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::{Config, Rcc, RccExt};

/// The HSE crystal of the ODrive v3, the VESC and the STM32F4DISCOVERY.
pub const HSE_HZ: u32 = 8_000_000;
/// The core clock aimed at: the STM32F405's maximum.
pub const SYSCLK_HZ: u32 = 168_000_000;
/// Polls of the HSE ready bit before falling back to the HSI.
pub const HSE_POLLS: u32 = 200_000;
/// Polls of the PLL ready bit before running without the PLL.
pub const PLL_POLLS: u32 = 200_000;

/// Which oscillator drives the core.
#[derive(Clone, Copy, Debug, PartialEq, Eq, defmt::Format)]
pub enum Source {
    /// The HSE crystal.
    Hse,
    /// The internal 16 MHz RC oscillator: no crystal answered.
    Hsi,
}

/// What the clock setup found and did.
#[derive(Clone, Copy, Debug, defmt::Format)]
pub struct Report {
    /// The oscillator used.
    pub source: Source,
    /// The PLL locked (the core runs at [`SYSCLK_HZ`]); otherwise the core runs at the
    /// oscillator's frequency.
    pub pll: bool,
    /// The core clock the HAL computed (Hz).
    pub sysclk_hz: u32,
    /// FLASH_ACR after the setup: latency (bits 0..3), PRFTEN (8), ICEN (9), DCEN (10).
    pub flash_acr: u32,
}

impl Report {
    /// Prefetch, instruction cache and data cache are all on.
    pub fn caches_on(&self) -> bool {
        self.flash_acr & 0x700 == 0x700
    }
}

/// Starts the HSE and waits for it at most [`HSE_POLLS`] polls; turns it off again if it did
/// not start.
fn start_hse(rcc: &RCC) -> bool {
    rcc.cr().modify(|_, w| w.hseon().set_bit());
    let ready = (0..HSE_POLLS).any(|_| rcc.cr().read().hserdy().bit_is_set());
    if !ready {
        rcc.cr().modify(|_, w| w.hseon().clear_bit());
    }
    ready
}

/// Whether the PLL locks: switched on in its reset configuration (HSI / 16 × 192 / 2 =
/// 96 MHz, not used as the core clock), polled at most [`PLL_POLLS`] times, switched off again
/// (the HAL programs it).
fn pll_locks(rcc: &RCC) -> bool {
    rcc.cr().modify(|_, w| w.pllon().set_bit());
    let locked = (0..PLL_POLLS).any(|_| rcc.cr().read().pllrdy().bit_is_set());
    rcc.cr().modify(|_, w| w.pllon().clear_bit());
    // Unlocked within a few cycles of PLLON going low; bounded all the same.
    let _ = (0..PLL_POLLS).any(|_| rcc.cr().read().pllrdy().bit_is_clear());
    locked
}

/// Sets up the clocks (see the module documentation); `flash` is read for the report. Not
/// inlined: a single-step trace leaves its polls out by its address range.
#[inline(never)]
pub fn setup(rcc: RCC, flash: &FLASH) -> (Rcc, Report) {
    let hse = start_hse(&rcc);
    let pll = pll_locks(&rcc);
    let config = match (hse, pll) {
        (true, true) => Config::hse(HSE_HZ.Hz()).sysclk(SYSCLK_HZ.Hz()),
        (true, false) => Config::hse(HSE_HZ.Hz()),
        (false, true) => Config::hsi().sysclk(SYSCLK_HZ.Hz()),
        (false, false) => Config::hsi(),
    };
    // The HAL sets the flash latency for the new clock with PRFTEN, ICEN and DCEN.
    let rcc = rcc.freeze(config);
    let report = Report {
        source: if hse { Source::Hse } else { Source::Hsi },
        pll,
        sysclk_hz: rcc.clocks.sysclk().raw(),
        flash_acr: flash.acr().read().bits(),
    };
    (rcc, report)
}
