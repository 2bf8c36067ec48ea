//! Sends the image's lines (built by `qemu-protocol`, the one definition of the output format
//! that host-check parses) to the host's stdout over semihosting.

use cortex_m_semihosting::hio;
use qemu_protocol::Line;

/// Writes one complete line (built by a `qemu_protocol` record function) to the host.
pub fn send(line: &Line) {
    if let Ok(mut out) = hio::hstdout() {
        let _ = out.write_all(line.bytes());
    }
}
