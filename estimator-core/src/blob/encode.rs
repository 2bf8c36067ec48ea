//! The blob writer (host tools, feature `host`): host-trainer writes blobs with it, so that
//! writer and reader share the one definition of the format in this crate.

use super::{align4, ModelSet, CRC, FORMAT_VERSION, MAGIC, PREFIX_LEN};
use crate::blob::Header;
use crate::error::{Error, Result};

/// Upper bound of the serialised header, for sizing buffers.
pub const MAX_HEADER_LEN: usize = 2048;

/// Writes a blob of `header` and `coefficients` into `out`; returns its length.
/// Used by host-trainer, so that writer and reader share this one definition.
pub fn encode(header: &Header, coefficients: &[f32], out: &mut [u8]) -> Result<usize> {
    ModelSet::check_header(header)?;
    if coefficients.len() != header.n_coefficients as usize {
        return Err(Error::CoefficientCount {
            found: coefficients.len() as u32,
            expected: header.n_coefficients,
        });
    }
    if let Some(index) = coefficients.iter().position(|c| !c.is_finite()) {
        return Err(Error::NonFiniteCoefficient {
            index: index as u32,
        });
    }
    let too_small = |needed: usize| Error::BufferTooSmall {
        needed: needed as u32,
    };
    let header_len = {
        let dst = out
            .get_mut(PREFIX_LEN..)
            .ok_or(too_small(PREFIX_LEN + MAX_HEADER_LEN))?;
        match postcard::to_slice(header, dst) {
            Ok(s) => s.len(),
            Err(_) => return Err(too_small(PREFIX_LEN + MAX_HEADER_LEN)),
        }
    };
    let coef_start = align4(PREFIX_LEN + header_len);
    let total = coef_start + 4 * coefficients.len() + 4;
    if out.len() < total {
        return Err(too_small(total));
    }
    let put = |out: &mut [u8], at: usize, b: &[u8]| {
        if let Some(d) = out.get_mut(at..at + b.len()) {
            d.copy_from_slice(b);
        }
    };
    put(out, 0, &MAGIC);
    put(out, 4, &FORMAT_VERSION.to_le_bytes());
    put(out, 6, &(header_len as u16).to_le_bytes());
    put(out, 8, &(total as u32).to_le_bytes());
    for pad in out
        .iter_mut()
        .take(coef_start)
        .skip(PREFIX_LEN + header_len)
    {
        *pad = 0;
    }
    for (i, c) in coefficients.iter().enumerate() {
        put(out, coef_start + 4 * i, &c.to_le_bytes());
    }
    let crc = CRC.checksum(out.get(..total - 4).unwrap_or(&[]));
    put(out, total - 4, &crc.to_le_bytes());
    Ok(total)
}
