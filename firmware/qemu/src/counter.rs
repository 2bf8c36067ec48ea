//! Instruction counts from SysTick under `qemu-system-arm -icount shift=0`.
//!
//! With `-icount shift=0` QEMU advances virtual time by exactly 1 ns per executed instruction,
//! and the MPS2 SysTick, clocked from the 25 MHz system clock, decrements once every 40 ns:
//! 40 instructions per tick. (The DWT cycle counter reads 0 under QEMU.)

const SYST_CSR: *mut u32 = 0xE000_E010 as *mut u32;
const SYST_RVR: *mut u32 = 0xE000_E014 as *mut u32;
const SYST_CVR: *mut u32 = 0xE000_E018 as *mut u32;
const MASK: u32 = 0x00FF_FFFF;

/// Instructions per SysTick tick: 25 MHz system clock, 1 ns per instruction.
pub const INSNS_PER_TICK: u64 = 40;

/// Free-running 24-bit down-counter on the processor clock, no interrupt.
pub fn init() {
    // SAFETY: the SysTick registers of the Cortex-M private peripheral bus; nothing else uses
    // SysTick in this image.
    unsafe {
        core::ptr::write_volatile(SYST_RVR, MASK);
        core::ptr::write_volatile(SYST_CVR, 0);
        core::ptr::write_volatile(SYST_CSR, 0b101); // CLKSOURCE = processor, ENABLE
    }
}

/// Current counter value.
#[inline(always)]
pub fn now() -> u32 {
    // SAFETY: read of a SysTick register.
    unsafe { core::ptr::read_volatile(SYST_CVR) }
}

/// Ticks elapsed since `t0` (the counter counts down and wraps every 2^24 ticks).
#[inline(always)]
pub fn ticks_since(t0: u32) -> u32 {
    t0.wrapping_sub(now()) & MASK
}

/// Instructions per window: `40 · (a − b) / reps`, rounded. `a` and `b` are each within one
/// tick of the truth, so the result is within `80 / reps` of it (0.4 for 200 windows).
pub fn instructions(a: u32, b: u32, reps: u32) -> u32 {
    let reps = u64::from(reps.max(1));
    let d = u64::from(a.saturating_sub(b)) * INSNS_PER_TICK;
    ((d + reps / 2) / reps) as u32
}

/// Reprograms SysTick as a periodic `hz` tick (for the 300 Hz loop example).
pub fn periodic(hz: u32) {
    let reload = (25_000_000 / hz.max(1)).saturating_sub(1) & MASK;
    // SAFETY: as in `init`.
    unsafe {
        core::ptr::write_volatile(SYST_RVR, reload);
        core::ptr::write_volatile(SYST_CVR, 0);
        core::ptr::write_volatile(SYST_CSR, 0b101);
    }
}

/// Waits for the next period of [`periodic`] (COUNTFLAG, cleared by the read).
pub fn wait_period() {
    // SAFETY: read of a SysTick register.
    while unsafe { core::ptr::read_volatile(SYST_CSR) } & (1 << 16) == 0 {}
}
