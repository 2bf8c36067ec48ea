//! Line output over semihosting without `core::fmt`: plain loops and iterators only, so that the
//! image stays panic-free (the `panic-never` variant links against this very code).

use cortex_m_semihosting::hio;

/// A line being written; sent to the host's stdout by [`Line::end`].
pub struct Line {
    buf: [u8; 512],
    len: usize,
}

impl Line {
    /// An empty line.
    pub const fn new() -> Self {
        Line {
            buf: [0; 512],
            len: 0,
        }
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

    /// Sends the line and a newline to the host, and empties it.
    pub fn end(&mut self) {
        self.byte(b'\n');
        if let Ok(mut out) = hio::hstdout() {
            let _ = out.write_all(self.buf.get(..self.len).unwrap_or(&[]));
        }
        self.len = 0;
    }
}
