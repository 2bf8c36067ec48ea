//! The firmware: boot (clocks, log, cycle counter, blob), then the 300 Hz loop for ever. The
//! source is the golden stream replayed from flash, or with feature `neck` the ADC/encoder
//! example (src/source.rs). Without a valid blob: no estimates, the reason in the log once a
//! second.
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use estimator_core::Estimator;
use neck_pose_board::{blob, boot, config, control, source};

#[entry]
fn main() -> ! {
    let Some(mut b) = boot::boot("neck-pose-board") else {
        halt();
    };
    let timer = control::start(b.tim5, &mut b.rcc);
    if !timer {
        b.out
            .info("TIM5 cannot make the loop rate from its clock: no loop");
        halt();
    }
    let Some(set) = b.set.as_ref() else {
        let line = match b.blob {
            blob::State::Refused(e) => blob::refused_line(&e),
            blob::State::Accepted { .. } => qemu_protocol::refused("no model set"),
        };
        control::idle(&mut b.out, &line);
    };
    let mut est = Estimator::with_config(set, config());
    #[cfg(not(feature = "neck"))]
    let mut src = {
        b.out.info("source: the golden stream replayed from flash");
        source::Replay::new(neck_pose_board::golden::rows())
    };
    #[cfg(feature = "neck")]
    let mut src = {
        b.out.info("source: ADC and timer encoders (src/source.rs)");
        source::AdcEncoders::new(b.neck, &mut b.rcc)
    };
    control::run(&mut est, &mut src, b.cycles, &mut b.out)
}

fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
