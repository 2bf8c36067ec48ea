//! The stack high-water mark, by painting: at boot every word between the bottom of the stack
//! and a little below the stack pointer is written with [`PAINT`]; the lowest word that no
//! longer holds it is the deepest the stack has been.
//!
//! Where the stack is: cortex-m-rt's `_stack_start` is its top. flip-link puts the stack below
//! the statics, so its bottom is the start of RAM (memory.x's `_board_ram_start`); linked
//! without flip-link the stack sits above them and its bottom is the end of the statics
//! (`__sheap`). Whichever lies below the stack pointer is the bottom.

const PAINT: u32 = 0xA5C3_5A3C;
/// Left unpainted just below the painter's stack pointer (its own frame).
const GAP_BYTES: usize = 256;

extern "C" {
    static _stack_start: u32;
    static _board_ram_start: u32;
    static __sheap: u32;
}

/// Top (highest address, exclusive) and bottom of the stack.
fn bounds() -> (usize, usize) {
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let ram = core::ptr::addr_of!(_board_ram_start) as usize;
    let heap = core::ptr::addr_of!(__sheap) as usize;
    let sp = cortex_m::register::msp::read() as usize;
    let bottom = if heap < sp && heap > ram { heap } else { ram };
    (top, bottom)
}

/// Stack size in bytes (from its bottom to its top).
pub fn size() -> u32 {
    let (top, bottom) = bounds();
    top.saturating_sub(bottom) as u32
}

#[allow(unsafe_code)]
#[inline(never)]
fn paint_range(bottom: usize, top: usize) {
    let mut p = bottom;
    while p < top {
        // SAFETY: [bottom, top) is stack memory below the live stack pointer (callers keep
        // GAP_BYTES below it): no live data is there, and nothing else aliases it.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

#[allow(unsafe_code)]
#[inline(never)]
fn lowest_touched(bottom: usize, top: usize) -> usize {
    let mut p = bottom;
    // SAFETY: reads of stack memory between the stack's bottom and top, 4-aligned.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    p
}

/// Paints the unused stack (call once, early in `main`).
#[inline(never)]
pub fn paint() {
    let (_, bottom) = bounds();
    let sp = cortex_m::register::msp::read() as usize;
    paint_range(bottom & !3, sp.saturating_sub(GAP_BYTES) & !3);
}

/// The deepest the stack has been since [`paint`], in bytes below its top.
pub fn high_water() -> u32 {
    let (top, bottom) = bounds();
    let sp = cortex_m::register::msp::read() as usize;
    let low = lowest_touched(bottom & !3, sp.saturating_sub(GAP_BYTES) & !3);
    top.saturating_sub(low) as u32
}

/// Peak stack used by `f` below this function's frame, in bytes: paints `probe` bytes below
/// the stack pointer, runs `f`, finds the lowest word it changed. (It repaints that part of
/// the stack: use it in the bench, not together with [`high_water`].)
#[inline(never)]
pub fn peak(probe: usize, f: impl FnOnce()) -> u32 {
    let (_, bottom) = bounds();
    let sp = cortex_m::register::msp::read() as usize;
    let top = sp.saturating_sub(GAP_BYTES) & !3;
    let low_end = top.saturating_sub(probe).max(bottom);
    paint_range(low_end, top);
    f();
    let low = lowest_touched(low_end, top);
    sp.saturating_sub(low) as u32
}
