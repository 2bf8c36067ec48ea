//! The DWT cycle counter (CYCCNT), probed at run time: trace enabled first (DEMCR.TRCENA), the
//! counter started, and read twice around a delay. On silicon it counts core cycles; QEMU 7.2
//! emulates no DWT (it reads 0), and the firmware then says "no cycle counter" instead of
//! printing zeros.

use cortex_m::peripheral::{DCB, DWT};

/// The cycle counter, if the core has a running one.
#[derive(Clone, Copy, Debug)]
pub struct Cycles {
    present: bool,
}

impl Cycles {
    /// Enables trace and the counter, and checks that it counts.
    pub fn probe(dcb: &mut DCB, dwt: &mut DWT) -> Cycles {
        dcb.enable_trace();
        DWT::unlock();
        dwt.enable_cycle_counter();
        let a = DWT::cycle_count();
        cortex_m::asm::delay(64);
        let b = DWT::cycle_count();
        Cycles {
            present: DWT::has_cycle_counter() && a != b,
        }
    }

    /// Whether the counter counts.
    pub fn present(&self) -> bool {
        self.present
    }

    /// The counter now (`None` without one).
    #[inline(always)]
    pub fn now(&self) -> Option<u32> {
        self.present.then(DWT::cycle_count)
    }

    /// Cycles since `t0` (a reading of [`Cycles::now`]).
    #[inline(always)]
    pub fn since(&self, t0: Option<u32>) -> Option<u32> {
        Some(self.now()?.wrapping_sub(t0?))
    }
}
