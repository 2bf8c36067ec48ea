//! The golden stream (tests/golden/stream.csv: 8 s at 300 Hz of a simulated neck with a slack
//! tendon that recovers, a frozen sensor, a NaN burst and a second slack tendon), in flash as
//! rows of eight f32: `golden.bin`, written from the CSV by
//! `host-check stream --csv tests/golden/stream.csv --out firmware/board/golden.bin`
//! (neck-io's reader, as every host tool reads it; scripts/board-check.sh checks it is
//! current).

use estimator_core::AlignedBlob;

const LEN: usize = include_bytes!("../golden.bin").len();
static BYTES: AlignedBlob<LEN> = AlignedBlob(*include_bytes!("../golden.bin"));

/// The stream's rows (l1..l8 in mm, NaN where a reading is missing).
pub fn rows() -> &'static [[f32; 8]] {
    bytemuck::try_cast_slice(BYTES.bytes()).unwrap_or(&[])
}
