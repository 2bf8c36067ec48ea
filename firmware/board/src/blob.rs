//! The model blob in its own flash sector (memory.x `MODELS`: sector 11, 128 KiB at
//! 0x080E0000), read in place by `ModelSet::from_region`: the length comes from the blob's
//! header, the rest of the sector (0xFF once erased; 0x00 under QEMU) is not read, and the
//! blob gets every check of `from_bytes` (magic, version, length, CRC-32, header, counts,
//! alignment, finite numbers).
//!
//! At boot a missing, corrupt or wrong-version blob gives [`State::Refused`] with the reason:
//! the firmware says why over its log and produces no estimate; it never panics.

use core::sync::atomic::{AtomicBool, Ordering};

use estimator_core::{Error, ModelSet};
use qemu_protocol::Line;

extern "C" {
    static _models_start: u8;
    static _models_length: u8;
}

/// The MODELS region of memory.x as bytes.
#[allow(unsafe_code)]
pub fn region() -> &'static [u8] {
    let start = core::ptr::addr_of!(_models_start);
    let len = core::ptr::addr_of!(_models_length) as usize;
    // SAFETY: memory.x defines `_models_start` and `_models_length` as the origin and length
    // of the MODELS region: 128 KiB of flash, mapped and readable for the life of the program.
    // The ELF places nothing there and this firmware never programs or erases flash, so the
    // bytes do not change while the slice lives ('static) and no `&mut` to them exists. u8
    // needs no alignment. The one unsafe block of the blob's path (the core keeps
    // forbid(unsafe_code)).
    unsafe { core::slice::from_raw_parts(start, len) }
}

/// What the firmware found in the MODELS region at boot: what the application reads to know
/// whether it gets estimates.
#[derive(Clone, Copy, Debug, PartialEq, defmt::Format)]
pub enum State {
    /// A valid blob of this many bytes: estimates are produced.
    Accepted { bytes: u32 },
    /// No valid blob: no estimate is produced, the log says why.
    Refused(Error),
}

/// The length the blob at the start of `bytes` declares (bytes 8..12 of its prefix; 0 if
/// there is none).
pub fn declared_len(bytes: &[u8]) -> u32 {
    bytes
        .get(8..12)
        .and_then(|b| b.try_into().ok())
        .map_or(0, u32::from_le_bytes)
}

/// Validates the blob at the start of the MODELS region.
pub fn load() -> (State, Option<ModelSet<'static>>) {
    match ModelSet::from_region(region()) {
        Ok(set) => (
            State::Accepted {
                bytes: declared_len(region()),
            },
            Some(set),
        ),
        Err(e) => (State::Refused(e), None),
    }
}

/// The `refused` line for a refused blob: the reason in words, then its figures.
pub fn refused_line(e: &Error) -> Line {
    let mut l = Line::new();
    l.w(qemu_protocol::keyword::REFUSED);
    match *e {
        Error::Truncated { needed, found } => l
            .w("truncated: needs")
            .u(needed)
            .w("bytes, the region holds")
            .u(found),
        Error::TrailingBytes { expected, found } => l
            .w("trailing bytes: declares")
            .u(expected)
            .w("holds")
            .u(found),
        Error::BadMagic => l.w("bad magic: no blob (erased or never flashed)"),
        Error::UnsupportedVersion { found, supported } => l
            .w("unsupported version")
            .u(u32::from(found))
            .w("this firmware reads")
            .u(u32::from(supported)),
        Error::CrcMismatch { stored, computed } => l
            .w("crc mismatch: stored")
            .hex(stored)
            .w("computed")
            .hex(computed),
        Error::HeaderInvalid => l.w("header invalid"),
        Error::Misaligned => l.w("misaligned"),
        Error::NonFiniteCoefficient { index } => l.w("non-finite coefficient").u(index),
        _ => l.w("invalid blob (see the defmt log)"),
    };
    l.w("-> no estimates").end();
    l
}

/// Room for the SRAM copy of the blob (bytes): a quadratic blob is about 90.6 KB.
pub const SRAM_COPY_BYTES: usize = 100 * 1024;

static mut SRAM_COPY: [u32; SRAM_COPY_BYTES / 4] = [0; SRAM_COPY_BYTES / 4];
static SRAM_COPY_TAKEN: AtomicBool = AtomicBool::new(false);

/// Copies `blob` into SRAM (0 wait states, the bench's comparison with flash); `None` if it
/// does not fit or the buffer was handed out already.
#[allow(unsafe_code)]
pub fn copy_to_sram(blob: &[u8]) -> Option<&'static [u8]> {
    if blob.len() > SRAM_COPY_BYTES || SRAM_COPY_TAKEN.swap(true, Ordering::AcqRel) {
        return None;
    }
    // SAFETY: SRAM_COPY_TAKEN hands the buffer out once: this is the only reference to it
    // ever made, so it is unique for 'static.
    let words: &'static mut [u32; SRAM_COPY_BYTES / 4] =
        unsafe { &mut *core::ptr::addr_of_mut!(SRAM_COPY) };
    let bytes: &'static mut [u8] = bytemuck::cast_slice_mut(&mut words[..]);
    let dst = bytes.get_mut(..blob.len())?;
    dst.copy_from_slice(blob);
    Some(dst)
}
