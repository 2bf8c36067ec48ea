//! The one definition of what the QEMU image (`firmware/qemu/src/main.rs`) prints over
//! semihosting and `host-check` reads back. One record per line, fields separated by one space
//! (every field is followed by a space; the line ends with `\n`):
//!
//! ```text
//! blob <bytes> bytes at 0x<addr> ok
//! stack <scenario> <bytes>
//! scenario <scenario> insns <count> ticks <ticks of the step windows> <ticks of the empty windows>
//! estimate <scenario> status <word> stage <n> faulty 0x.. invalid 0x.. stale 0x.. evaluations <n> pose <6 × hex f32 bits> std <6 × hex> ratio <6 × hex> readable <6 × decimal>
//! sizes estimator <bytes> modelset <bytes> estimate <bytes> peak_stack <bytes> test_data <bytes>
//! loop ok                  (or `loop error`)
//! error <message>          (the image gave up; it exits with a failure)
//! done
//! ```
//!
//! The writers ([`Line`] and the functions that build each record) are what the image links:
//! no `core::fmt`, no allocation, plain loops and iterators only, so that the image stays
//! panic-free (the `panic-never` variant links against this very code). The parser ([`parse`],
//! feature `std`) is what host-check uses; its tests write records with these writers and read
//! them back.
#![no_std]

#[cfg(feature = "std")]
extern crate std;

#[cfg(feature = "std")]
pub mod parse;

use estimator_core::{Estimate, Status};

/// First word of each line kind.
pub mod keyword {
    /// `blob <bytes> bytes at 0x<addr> ok`: the embedded blob was accepted.
    pub const BLOB: &str = "blob";
    /// `stack <scenario> <bytes>`: peak stack of one step, by painting.
    pub const STACK: &str = "stack";
    /// `scenario <scenario> insns <n> ticks <a> <b>`: the instruction count of one step.
    pub const SCENARIO: &str = "scenario";
    /// `estimate <scenario> …`: every field of the step's estimate.
    pub const ESTIMATE: &str = "estimate";
    /// `sizes …`: type sizes, peak stack, flash taken by the test data.
    pub const SIZES: &str = "sizes";
    /// `loop ok` / `loop error`: the 300 Hz loop example.
    pub const LOOP: &str = "loop";
    /// `error <message>`.
    pub const ERROR: &str = "error";
    /// `done`: the last line of a complete run.
    pub const DONE: &str = "done";
}

/// Capacity of a [`Line`] in bytes (the longest record, `estimate`, is about 330).
pub const LINE_CAPACITY: usize = 512;

/// A line being written. Bytes beyond [`LINE_CAPACITY`] are dropped (never a panic).
pub struct Line {
    buf: [u8; LINE_CAPACITY],
    len: usize,
}

impl Default for Line {
    fn default() -> Self {
        Self::new()
    }
}

impl Line {
    /// An empty line.
    pub const fn new() -> Self {
        Line {
            buf: [0; LINE_CAPACITY],
            len: 0,
        }
    }

    /// What has been written so far.
    pub fn bytes(&self) -> &[u8] {
        self.buf.get(..self.len).unwrap_or(&[])
    }

    /// One byte (dropped when the line is full).
    pub fn byte(&mut self, b: u8) -> &mut Self {
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = b;
            self.len += 1;
        }
        self
    }

    /// Text.
    pub fn s(&mut self, s: &str) -> &mut Self {
        for &b in s.as_bytes() {
            self.byte(b);
        }
        self
    }

    /// Text, then a space.
    pub fn w(&mut self, s: &str) -> &mut Self {
        self.s(s).byte(b' ')
    }

    /// Decimal, then a space.
    pub fn u(&mut self, n: u32) -> &mut Self {
        self.dec(u64::from(n), 1).byte(b' ')
    }

    /// Decimal with at least `min_digits` digits.
    fn dec(&mut self, mut n: u64, min_digits: usize) -> &mut Self {
        let mut tmp = [0u8; 20];
        let mut used = 0;
        for slot in tmp.iter_mut().rev() {
            *slot = b'0' + (n % 10) as u8;
            n /= 10;
            used += 1;
            if n == 0 && used >= min_digits {
                break;
            }
        }
        for &b in tmp.iter().skip(tmp.len().saturating_sub(used)) {
            self.byte(b);
        }
        self
    }

    /// `0x` and 8 hex digits, then a space.
    pub fn hex(&mut self, n: u32) -> &mut Self {
        self.s("0x");
        for i in (0..8).rev() {
            let d = ((n >> (4 * i)) & 0xf) as u8;
            self.byte(if d < 10 { b'0' + d } else { b'a' + d - 10 });
        }
        self.byte(b' ')
    }

    /// Fixed-point decimal with 4 digits after the point, then a space.
    pub fn fix(&mut self, x: f32) -> &mut Self {
        const SCALE: u64 = 10_000;
        if x.is_nan() {
            return self.w("nan");
        }
        if x.is_infinite() {
            return self.w(if x > 0.0 { "inf" } else { "-inf" });
        }
        if x.is_sign_negative() {
            self.byte(b'-');
        }
        // `as` saturates: a huge value prints as u64::MAX, never panics.
        let scaled = (f64::from(x.abs()) * SCALE as f64 + 0.5) as u64;
        self.dec(scaled / SCALE, 1).byte(b'.');
        self.dec(scaled % SCALE, 4).byte(b' ')
    }

    /// Ends the line (`\n`); [`Line::bytes`] is then the complete record.
    pub fn end(&mut self) -> &mut Self {
        self.byte(b'\n')
    }
}

/// The status word of an `estimate` line (the words of the estimate CSV).
pub fn status_word(s: Status) -> &'static str {
    match s {
        Status::Nominal => "nominal",
        Status::Degraded => "degraded",
        Status::Unreliable => "unreliable",
    }
}

/// `blob <bytes> bytes at 0x<addr> ok`.
pub fn blob(bytes: u32, addr: u32) -> Line {
    let mut l = Line::new();
    l.w(keyword::BLOB)
        .u(bytes)
        .w("bytes")
        .w("at")
        .hex(addr)
        .s("ok");
    l.end();
    l
}

/// `stack <scenario> <bytes>`.
pub fn stack(scenario: &str, bytes: u32) -> Line {
    let mut l = Line::new();
    l.w(keyword::STACK).w(scenario).u(bytes).end();
    l
}

/// `scenario <scenario> insns <n> ticks <step> <empty>`: the instructions of one step, and the
/// SysTick ticks of the step windows and of the empty windows they were computed from.
pub fn scenario(scenario: &str, insns: u32, ticks_step: u32, ticks_empty: u32) -> Line {
    let mut l = Line::new();
    l.w(keyword::SCENARIO).w(scenario).w("insns").u(insns);
    l.w("ticks").u(ticks_step).u(ticks_empty).end();
    l
}

/// `estimate <scenario> status … readable …`: the floats as their bits (exact), then the pose
/// again as decimals for a reader.
pub fn estimate(scenario: &str, e: &Estimate) -> Line {
    let mut l = Line::new();
    l.w(keyword::ESTIMATE).w(scenario);
    l.w("status").w(status_word(e.status));
    l.w("stage").u(u32::from(e.stage));
    l.w("faulty").hex(u32::from(e.faulty));
    l.w("invalid").hex(u32::from(e.invalid));
    l.w("stale").hex(u32::from(e.stale));
    l.w("evaluations").u(u32::from(e.evaluations));
    l.w("pose");
    for &p in &e.pose {
        l.hex(p.to_bits());
    }
    l.w("std");
    for &s in &e.std {
        l.hex(s.to_bits());
    }
    l.w("ratio");
    for &r in &e.test_ratio {
        l.hex(r.to_bits());
    }
    l.w("readable");
    for &p in &e.pose {
        l.fix(p);
    }
    l.end();
    l
}

/// The figures of a `sizes` line (bytes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Sizes {
    /// `size_of::<Estimator>()`.
    pub estimator: u32,
    /// `size_of::<ModelSet>()`.
    pub modelset: u32,
    /// `size_of::<Estimate>()`.
    pub estimate: u32,
    /// The largest `stack` figure.
    pub peak_stack: u32,
    /// Flash taken by the scenarios (inputs of the test image, not of a firmware).
    pub test_data: u32,
}

/// `sizes estimator <n> modelset <n> estimate <n> peak_stack <n> test_data <n>`.
pub fn sizes(s: &Sizes) -> Line {
    let mut l = Line::new();
    l.w(keyword::SIZES);
    l.w("estimator").u(s.estimator);
    l.w("modelset").u(s.modelset);
    l.w("estimate").u(s.estimate);
    l.w("peak_stack").u(s.peak_stack);
    l.w("test_data").u(s.test_data);
    l.end();
    l
}

/// `loop ok` or `loop error`.
pub fn loop_result(ok: bool) -> Line {
    let mut l = Line::new();
    l.w(keyword::LOOP).s(if ok { "ok" } else { "error" }).end();
    l
}

/// `error <message>`.
pub fn error(message: &str) -> Line {
    let mut l = Line::new();
    l.w(keyword::ERROR).s(message).end();
    l
}

/// `done`.
pub fn done() -> Line {
    let mut l = Line::new();
    l.s(keyword::DONE).end();
    l
}
