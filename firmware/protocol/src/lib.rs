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
//! The board firmware (`firmware/board`, over USART2) prints some of these (`blob`, `stack`,
//! `estimate`, `sizes`, `done`) and its own:
//!
//! ```text
//! info <text>                                   (clock, cycle counter, what the firmware does)
//! refused <reason>                              (no blob accepted at boot: no estimates)
//! cycles <scenario> <flash|sram> <min> <max>    (DWT cycles of one step, over the repetitions)
//! golden rows <n> crc 0x<crc>                   (CRC-32 of the `estimate golden` lines of a pass)
//! second <n> steps <n> nominal <n> degraded <n> unreliable <n> misses <n> events <n> worst <cycles|none> mean <cycles|none> stack <bytes>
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
    /// `info <text>`: what the board firmware says about itself (not parsed).
    pub const INFO: &str = "info";
    /// `refused <reason>`: the board firmware accepted no blob at boot.
    pub const REFUSED: &str = "refused";
    /// `cycles <scenario> <flash|sram> <min> <max>`: measured cycles of one step.
    pub const CYCLES: &str = "cycles";
    /// `golden rows <n> crc 0x<crc>`: the digest of a replay of the golden stream.
    pub const GOLDEN: &str = "golden";
    /// `second …`: the board's once-a-second report.
    pub const SECOND: &str = "second";
}

/// CRC-32 (ISO-HDLC, as the blob's) of the bytes of lines, for `golden` digests: the
/// table-free bitwise form (no flash for a table; a few hundred cycles per line).
#[derive(Clone, Copy, Debug)]
pub struct Digest(u32);

impl Default for Digest {
    fn default() -> Self {
        Self::new()
    }
}

impl Digest {
    /// A digest of nothing yet.
    pub const fn new() -> Self {
        Digest(0xFFFF_FFFF)
    }

    /// Adds the bytes of a line.
    pub fn add(&mut self, line: &Line) {
        for &b in line.bytes() {
            self.0 ^= u32::from(b);
            for _ in 0..8 {
                let mask = (self.0 & 1).wrapping_neg();
                self.0 = (self.0 >> 1) ^ (0xEDB8_8320 & mask);
            }
        }
    }

    /// The CRC of what was added.
    pub const fn value(&self) -> u32 {
        !self.0
    }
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

/// `info <text>`.
pub fn info(text: &str) -> Line {
    let mut l = Line::new();
    l.w(keyword::INFO).s(text).end();
    l
}

/// `refused <reason>`.
pub fn refused(reason: &str) -> Line {
    let mut l = Line::new();
    l.w(keyword::REFUSED).s(reason).end();
    l
}

/// `cycles <scenario> <blob> <min> <max>`: `blob` says where the coefficients were read
/// (`flash` or `sram`).
pub fn cycles(scenario: &str, blob: &str, min: u32, max: u32) -> Line {
    let mut l = Line::new();
    l.w(keyword::CYCLES).w(scenario).w(blob).u(min).u(max).end();
    l
}

/// `golden rows <n> crc 0x<crc>`.
pub fn golden(rows: u32, crc: u32) -> Line {
    let mut l = Line::new();
    l.w(keyword::GOLDEN)
        .w("rows")
        .u(rows)
        .w("crc")
        .hex(crc)
        .end();
    l
}

/// The figures of a `second` line: one second of the board's loop.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Second {
    /// Seconds since the loop started (1 for the first report).
    pub n: u32,
    /// Steps in this second.
    pub steps: u32,
    /// Estimates of each status in this second.
    pub nominal: u32,
    pub degraded: u32,
    pub unreliable: u32,
    /// Deadline misses since the loop started: timer periods that ended while a step ran.
    pub misses: u32,
    /// Estimator events drained in this second.
    pub events: u32,
    /// Worst and mean cycles of a step in this second; `None`: no cycle counter.
    pub worst: Option<u32>,
    pub mean: Option<u32>,
    /// Stack high-water mark since boot, by painting (bytes).
    pub stack: u32,
}

fn cycles_or_none(l: &mut Line, c: Option<u32>) {
    match c {
        Some(c) => l.u(c),
        None => l.w("none"),
    };
}

/// `second <n> steps … stack <bytes>`.
pub fn second(s: &Second) -> Line {
    let mut l = Line::new();
    l.w(keyword::SECOND).u(s.n);
    l.w("steps").u(s.steps);
    l.w("nominal").u(s.nominal);
    l.w("degraded").u(s.degraded);
    l.w("unreliable").u(s.unreliable);
    l.w("misses").u(s.misses);
    l.w("events").u(s.events);
    l.w("worst");
    cycles_or_none(&mut l, s.worst);
    l.w("mean");
    cycles_or_none(&mut l, s.mean);
    l.w("stack").u(s.stack).end();
    l
}
