//! `ModelSet::from_bytes` on arbitrary bytes (seeded with real blobs from host-trainer).
//!
//! Each input is tried twice: as it is (what a corrupted flash or transfer delivers: the
//! prefix checks and the CRC must reject it), and with its length field and CRC repaired, so
//! that mutations reach the header decoding and the validation behind the CRC. A blob that is
//! accepted must then be usable: an estimator runs a few steps on it without panicking.
#![no_main]

use estimator_core::{Estimator, ModelSet, N_SENSORS};
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

fn try_blob(bytes: &[u8]) {
    // Copied into 4-byte-aligned memory, as a blob sits in flash.
    let mut words = vec![0u32; bytes.len().div_ceil(4)];
    bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..bytes.len()].copy_from_slice(bytes);
    let blob = &bytemuck::cast_slice::<u32, u8>(&words)[..bytes.len()];
    match ModelSet::from_bytes(blob) {
        Ok(set) => {
            let _ = format!("{:?}", set.header());
            let mut est = Estimator::new(&set);
            let c = common::centre(&set);
            let mut nan = c;
            nan[2] = f32::NAN;
            for r in [c, c, nan, [0.0; N_SENSORS], [f32::INFINITY; N_SENSORS], c] {
                let _ = est.step(&r);
            }
        }
        Err(e) => {
            let _ = e.to_string();
        }
    }
}

fuzz_target!(|data: &[u8]| {
    try_blob(data);
    if data.len() >= 16 {
        let mut fixed = data.to_vec();
        let n = fixed.len();
        fixed[8..12].copy_from_slice(&(n as u32).to_le_bytes());
        let crc = CRC.checksum(&fixed[..n - 4]);
        fixed[n - 4..].copy_from_slice(&crc.to_le_bytes());
        try_blob(&fixed);
    }
});
