//! Where the firmware's lines go: every line (a `qemu-protocol` record) to defmt, whose global
//! logger is RTT (probe-rs prints it on silicon), and to USART2 TX (PA2, 460,800 baud, 8N1),
//! which QEMU's netduinoplus2 connects to its second `-serial` and a board to its UART header.
//! One ELF for both: RTT under QEMU is a RAM buffer nobody reads (non-blocking until a probe
//! attaches), and the USART on silicon a pin.
//!
//! Boot and bench lines are sent at once ([`Out::send`], waiting for the USART). In the loop,
//! [`Out::queue`] puts a line in a buffer that [`Out::poll`] empties while the loop waits for
//! its next period, so that writing a report never delays a step.

use embedded_hal_nb::serial::Write as _;
use qemu_protocol::Line;
use stm32f4xx_hal::gpio::PA2;
use stm32f4xx_hal::pac::USART2;
use stm32f4xx_hal::prelude::*;
use stm32f4xx_hal::rcc::Rcc;
use stm32f4xx_hal::serial::Tx;

/// Baud rate of the USART log: within 1 % of the nominal rate both from the HSI (16 MHz) and
/// from 168 MHz (APB1 at 42 MHz).
pub const BAUD: u32 = 460_800;
/// Bytes the loop's queue holds (a `second` and a `golden` line are about 170 together).
const QUEUE: usize = 1024;

/// The log's transports.
pub struct Out {
    tx: Option<Tx<USART2>>,
    queue: [u8; QUEUE],
    head: usize,
    len: usize,
    dropped: u32,
}

impl Out {
    /// USART2 on PA2 (the ODrive's and the Discovery's free UART pin; a placeholder to adapt).
    pub fn new(usart: USART2, pin: PA2, rcc: &mut Rcc) -> Out {
        Out {
            tx: usart.tx(pin, BAUD.bps(), rcc).ok(),
            queue: [0; QUEUE],
            head: 0,
            len: 0,
            dropped: 0,
        }
    }

    fn defmt(line: &Line) {
        let text = core::str::from_utf8(line.bytes()).unwrap_or("(not utf-8)");
        defmt::info!("{=str}", text.trim_end());
    }

    /// Sends one complete line to both transports, waiting for the USART.
    pub fn send(&mut self, line: &Line) {
        Self::defmt(line);
        self.flush();
        if let Some(tx) = self.tx.as_mut() {
            for &b in line.bytes() {
                let _ = nb::block!(tx.write(b));
            }
        }
    }

    /// Sends an `info` line.
    pub fn info(&mut self, text: &str) {
        self.send(&qemu_protocol::info(text));
    }

    /// Logs a line to defmt now and queues it for the USART (bytes that do not fit are dropped
    /// and counted).
    pub fn queue(&mut self, line: &Line) {
        Self::defmt(line);
        for &b in line.bytes() {
            if self.len == QUEUE {
                self.dropped += 1;
                continue;
            }
            if let Some(slot) = self.queue.get_mut((self.head + self.len) % QUEUE) {
                *slot = b;
            }
            self.len += 1;
        }
    }

    /// Writes queued bytes while the USART takes them without waiting; whether some remain.
    pub fn poll(&mut self) -> bool {
        let Some(tx) = self.tx.as_mut() else {
            self.len = 0;
            return false;
        };
        while self.len > 0 {
            let b = self.queue.get(self.head).copied().unwrap_or(b'?');
            if tx.write(b).is_err() {
                return true;
            }
            self.head = (self.head + 1) % QUEUE;
            self.len -= 1;
        }
        false
    }

    /// Writes every queued byte, waiting for the USART.
    pub fn flush(&mut self) {
        while self.poll() {}
    }

    /// Bytes dropped because the queue was full.
    pub fn dropped(&self) -> u32 {
        self.dropped
    }
}
