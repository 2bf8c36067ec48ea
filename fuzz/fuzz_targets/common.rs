//! Shared by the fuzz targets: the committed real blobs and the invariants every estimate keeps.
//!
//! The blobs in `fuzz/blobs/` were written by host-trainer (20 calibration poses of the
//! simulated neck); `fuzz/regen-blobs.sh` writes them again after a format change.

use std::sync::OnceLock;

use estimator_core::{AlignedBlob, Estimate, ModelSet, Status, N_SENSORS};

const QUADRATIC_LEN: usize = include_bytes!("../blobs/quadratic.bin").len();
const LINEAR_LEN: usize = include_bytes!("../blobs/linear.bin").len();
/// Placed as firmware places a blob in flash: a 4-byte-aligned static.
static QUADRATIC: AlignedBlob<QUADRATIC_LEN> =
    AlignedBlob(*include_bytes!("../blobs/quadratic.bin"));
static LINEAR: AlignedBlob<LINEAR_LEN> = AlignedBlob(*include_bytes!("../blobs/linear.bin"));

/// The quadratic (index 0) and linear (index 1) model sets.
#[allow(dead_code)]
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
#[allow(dead_code)]
pub fn centre(set: &ModelSet<'_>) -> [f32; N_SENSORS] {
    let h = set.header();
    std::array::from_fn(|i| 0.5 * (h.range_lo[i] + h.range_hi[i]))
}

#[allow(dead_code)]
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
        e.std.iter().all(|s| !(*s < 0.0)),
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
    if e.status == Status::Nominal {
        assert_eq!(e.faulty, 0, "nominal with a faulty mask: {e:?}");
    }
    assert!(
        e.test_ratio.iter().all(|r| !(*r < 0.0)),
        "negative test ratio {:?}",
        e.test_ratio
    );
}
