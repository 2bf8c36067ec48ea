//! The fuzz targets' logic, shared with the regression test that replays saved inputs
//! (`estimator-core/tests/fuzz_regressions.rs` includes this file): the committed real blobs,
//! the invariants every estimate keeps, and one function per target.
//!
//! The blobs in `fuzz/blobs/` were written by host-trainer (20 calibration poses of the
//! simulated neck); `fuzz/regen-blobs.sh` writes them again after a format change.
#![allow(dead_code)]

use std::sync::OnceLock;

use estimator_core::{AlignedBlob, Config, Estimate, Estimator, ModelSet, Status, N_SENSORS};

const QUADRATIC_LEN: usize = include_bytes!("../blobs/quadratic.bin").len();
const LINEAR_LEN: usize = include_bytes!("../blobs/linear.bin").len();
/// Placed as firmware places a blob in flash: a 4-byte-aligned static.
static QUADRATIC: AlignedBlob<QUADRATIC_LEN> =
    AlignedBlob(*include_bytes!("../blobs/quadratic.bin"));
static LINEAR: AlignedBlob<LINEAR_LEN> = AlignedBlob(*include_bytes!("../blobs/linear.bin"));

/// The quadratic (index 0) and linear (index 1) model sets.
pub fn sets() -> &'static [ModelSet<'static>; 2] {
    static SETS: OnceLock<[ModelSet<'static>; 2]> = OnceLock::new();
    SETS.get_or_init(|| {
        let load = |name: &str, bytes: &'static [u8]| {
            ModelSet::from_bytes(bytes).unwrap_or_else(|e| {
                eprintln!("fuzz/blobs/{name}.bin is not a valid blob for this core ({e}): run fuzz/regen-blobs.sh");
                std::process::abort()
            })
        };
        [load("quadratic", QUADRATIC.bytes()), load("linear", LINEAR.bytes())]
    })
}

/// Middle of each sensor's calibrated range.
pub fn centre(set: &ModelSet<'_>) -> [f32; N_SENSORS] {
    let (lo, hi) = set.range();
    std::array::from_fn(|i| 0.5 * (lo[i] + hi[i]))
}

/// What every estimate must satisfy, whatever the readings: the contract of `Estimator::step`.
pub fn check(readings: &[f32; N_SENSORS], e: &Estimate) {
    assert!(
        (2..=5).contains(&e.stage),
        "stage {} outside 2..=5",
        e.stage
    );
    let trusted = e.status != Status::Unreliable;
    let finite = e.pose.iter().chain(&e.std).all(|v| v.is_finite());
    assert!(
        finite || !trusted,
        "non-finite pose {:?} / std {:?} with status {:?}",
        e.pose,
        e.std,
        e.status
    );
    assert!(
        e.std.iter().all(|s| s.is_nan() || *s >= 0.0),
        "negative std {:?}",
        e.std
    );
    for (i, r) in readings.iter().enumerate() {
        if !r.is_finite() {
            assert!(
                e.invalid & (1 << i) != 0,
                "non-finite l{} = {r} not flagged invalid",
                i + 1
            );
        }
    }
    assert_eq!(
        e.invalid & !e.faulty,
        0,
        "invalid sensor not in faulty mask: {e:?}"
    );
    assert_eq!(
        e.stale & !e.faulty,
        0,
        "stale sensor not in faulty mask: {e:?}"
    );
    assert_eq!(
        e.saturated & (e.invalid | e.stale),
        0,
        "a saturated sensor is neither invalid nor stale: {e:?}"
    );
    if e.status == Status::Nominal {
        assert_eq!(e.faulty, 0, "nominal with a faulty mask: {e:?}");
    }
    assert!(
        e.test_ratio.iter().all(|r| r.is_nan() || *r >= 0.0),
        "negative test ratio {:?}",
        e.test_ratio
    );
}

/// The `step` target: one control byte, then 32 bytes (8 little-endian f32) per step.
/// - bit 0: linear blob instead of quadratic;
/// - bit 1: short timers (stale after the minimum of 8 repeats, any change counting as
///   motion, re-admission after 4 clean samples at 300 Hz), so the stale and re-admission
///   paths are reached within a short input;
/// - bit 2: each f32 is an offset from the middle of the sensor's calibrated range (arbitrary
///   bits still: NaN, ±inf, subnormals, huge), so small values give plausible readings.
pub fn step_input(data: &[u8]) {
    let Some((&ctl, rest)) = data.split_first() else {
        return;
    };
    let set = &sets()[usize::from(ctl & 1)];
    let mut config = Config::default();
    if ctl & 2 != 0 {
        config = config
            .with_stale_s(1e-3)
            .and_then(|c| c.with_moving_fraction(0.0))
            .and_then(|c| c.with_readmit_s(4.0 / 300.0))
            .unwrap_or(config);
    }
    let base = if ctl & 4 != 0 {
        centre(set)
    } else {
        [0.0; N_SENSORS]
    };
    let mut est = Estimator::with_config(set, config);
    for chunk in rest.chunks_exact(4 * N_SENSORS) {
        let mut r = base;
        for (v, b) in r.iter_mut().zip(chunk.chunks_exact(4)) {
            *v += f32::from_bits(u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        }
        let e = est.step(&r);
        check(&r, &e);
        while est.pop_event().is_some() {}
    }
}

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

fn try_blob(bytes: &[u8]) {
    // Copied into 4-byte-aligned memory, as a blob sits in flash.
    let mut words = vec![0u32; bytes.len().div_ceil(4)];
    bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..bytes.len()].copy_from_slice(bytes);
    let blob = &bytemuck::cast_slice::<u32, u8>(&words)[..bytes.len()];
    match ModelSet::from_bytes(blob) {
        Ok(set) => {
            let _ = format!("{:?} {:?} {}", set.range(), set.rails(), set.seed());
            let mut est = Estimator::new(&set);
            let c = centre(&set);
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

/// The `from_bytes` target. Each input is tried twice: as it is (what a corrupted flash or
/// transfer delivers: the prefix checks and the CRC must reject it), and with its length field
/// and CRC repaired, so that mutations reach the header decoding and the validation behind the
/// CRC. A blob that is accepted must then be usable: an estimator runs a few steps on it
/// without panicking.
pub fn from_bytes_input(data: &[u8]) {
    try_blob(data);
    if data.len() >= 16 {
        let mut fixed = data.to_vec();
        let n = fixed.len();
        fixed[8..12].copy_from_slice(&(n as u32).to_le_bytes());
        let crc = CRC.checksum(&fixed[..n - 4]);
        fixed[n - 4..].copy_from_slice(&crc.to_le_bytes());
        try_blob(&fixed);
    }
}

/// Bytes copied into 4-byte-aligned memory, as a flash sector is.
fn aligned(bytes: &[u8]) -> Vec<u32> {
    let mut words = vec![0u32; bytes.len().div_ceil(4)];
    bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..bytes.len()].copy_from_slice(bytes);
    words
}

/// What tells two accepted model sets apart cheaply.
fn fingerprint(s: &ModelSet<'_>) -> String {
    format!(
        "{:?} {:?} {} {} {:?}",
        s.range(),
        s.rails(),
        s.seed(),
        s.train_rows(),
        s.kind()
    )
}

/// `from_region` on `region` must agree with `from_bytes` on the blob the region declares at
/// its start: accepted by both with the same model set, or refused by both with the same error
/// (a region that declares no usable length is judged as a whole, like `from_bytes` would).
fn check_region(region: &[u8]) {
    let words = aligned(region);
    let region = &bytemuck::cast_slice::<u32, u8>(&words)[..region.len()];
    let declared = region
        .get(8..12)
        .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize);
    let blob = match declared {
        Some(t) if t >= 16 && t <= region.len() => &region[..t],
        _ => region,
    };
    match (ModelSet::from_region(region), ModelSet::from_bytes(blob)) {
        (Ok(a), Ok(b)) => {
            assert_eq!(fingerprint(&a), fingerprint(&b));
            try_blob(blob);
        }
        (Err(a), Err(b)) => assert_eq!(a, b),
        (a, b) => panic!("from_region {:?}, from_bytes {:?}", a.err(), b.err()),
    }
}

/// The `from_region` target: the input as a whole region (the prefix, CRC and length checks
/// on arbitrary bytes), then the committed real blob at the start of a region whose tail is
/// the input (erased flash or anything else after the blob must not matter: accepted as the
/// blob alone), then the input's length field and CRC repaired at the start of a region with
/// a 0xFF tail, so that mutations reach the header and the validation behind the CRC.
pub fn from_region_input(data: &[u8]) {
    check_region(data);
    let (ctl, tail) = data.split_first().map_or((0, data), |(c, t)| (*c, t));
    let real = if ctl & 1 == 0 {
        QUADRATIC.bytes()
    } else {
        LINEAR.bytes()
    };
    let mut region = real.to_vec();
    region.extend_from_slice(tail);
    let words = aligned(&region);
    let r = &bytemuck::cast_slice::<u32, u8>(&words)[..region.len()];
    let set = ModelSet::from_region(r).expect("a real blob with any tail after it");
    assert_eq!(
        fingerprint(&set),
        fingerprint(&sets()[usize::from(ctl & 1)])
    );
    check_region(&region);
    if data.len() >= 16 {
        let mut fixed = data.to_vec();
        let n = fixed.len();
        fixed[8..12].copy_from_slice(&(n as u32).to_le_bytes());
        let crc = CRC.checksum(&fixed[..n - 4]);
        fixed[n - 4..].copy_from_slice(&crc.to_le_bytes());
        fixed.extend_from_slice(&[0xFF; 64]);
        check_region(&fixed);
    }
}
