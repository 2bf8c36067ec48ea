//! Small synthetic blobs for the core's unit tests: no trainer, no simulator.
//!
//! The synthetic neck has one degree of freedom `p`. Sensor `i` reads `r_i = o_i + b_i·p`, and
//! the blob's standardisation is exactly `(o_i, b_i)` (small integers and powers of two), so
//! every standardised reading of a consistent sample is `z_i = p`, bit for bit. Every model,
//! reading `k` sensors, predicts `POSE0 + C·(Σ_u z_u)/k`: on consistent readings all 210 models
//! agree on the pose `POSE0 + C·p` (up to the rounding of `C/k`), and a fault of `δ` (in
//! standardised units) on one sensor moves exactly the models that read it, by `C·δ/k`.
//! A quadratic blob has the same linear part and zero products. The influence table is
//! [`Influence::inert`]: the detection is the paper's variance test alone.

use crate::blob::{encode, n_coefficients, Header, Layout, ModelSet, MAX_HEADER_LEN};
use crate::ensemble::{Ensemble, StageCache};
use crate::features::{ModelKind, N_DOF};
use crate::influence::{Influence, Table};
use crate::masks::{FIRST_STAGE, LAST_STAGE, MASKS, N_MODELS, N_SENSORS, N_STAGES};

/// Pose at `p = 0` (mm, deg).
pub(crate) const POSE0: [f32; N_DOF] = [1.0, -2.0, 150.0, 0.5, -0.25, 4.0];
/// Pose change per unit of `p`.
pub(crate) const C: [f32; N_DOF] = [1.0, -2.0, 0.5, 3.0, -1.0, 0.25];
/// Variance threshold of every stage and pose component (mm², deg²).
pub(crate) const THRESHOLD: f32 = 1e-3;

/// Reading of sensor `i` at `z_i = 0` (the standardisation offset).
pub(crate) fn offset(i: usize) -> f32 {
    10.0 + i as f32
}

/// Reading change of sensor `i` per unit of `z_i` (the standardisation scale).
pub(crate) fn scale(i: usize) -> f32 {
    [1.0, 2.0, 4.0][i % 3]
}

/// The pose at `p`.
pub(crate) fn pose(p: f32) -> [f32; N_DOF] {
    core::array::from_fn(|d| POSE0[d] + C[d] * p)
}

/// Consistent readings at `p`.
pub(crate) fn readings(p: f32) -> [f32; N_SENSORS] {
    core::array::from_fn(|i| offset(i) + scale(i) * p)
}

/// Readings at `p` with a fault of `dz` standardised units on sensor `sensor`.
pub(crate) fn biased(p: f32, sensor: usize, dz: f32) -> [f32; N_SENSORS] {
    let mut r = readings(p);
    r[sensor] += scale(sensor) * dz;
    r
}

/// A valid header of the synthetic neck (calibrated for `p` in −1..=1).
pub(crate) fn header(kind: ModelKind) -> Header {
    Header {
        n_sensors: N_SENSORS as u8,
        kind,
        first_stage: FIRST_STAGE,
        last_stage: LAST_STAGE,
        layout: Layout::FeatureMajorDof6,
        n_models: N_MODELS as u16,
        n_coefficients: n_coefficients(kind) as u32,
        offset: core::array::from_fn(offset),
        scale: core::array::from_fn(scale),
        range_lo: core::array::from_fn(|i| offset(i) - scale(i)),
        range_hi: core::array::from_fn(|i| offset(i) + scale(i)),
        rail_lo: [f32::NEG_INFINITY; N_SENSORS],
        rail_hi: [f32::INFINITY; N_SENSORS],
        threshold: [[THRESHOLD; N_DOF]; N_STAGES],
        accuracy: [[0.01; N_DOF]; N_STAGES],
        false_alarm_rate: 1e-3,
        threshold_scale: 1.0,
        train_rows: 20,
        seed: 7,
        influence: Influence::inert(),
        parity: crate::parity::Parity::inert(),
    }
}

/// The coefficients of the 210 synthetic models, in blob order.
pub(crate) fn coefficients(kind: ModelKind) -> Vec<f32> {
    let mut out = Vec::with_capacity(n_coefficients(kind));
    for &mask in &MASKS {
        let k = N_SENSORS - mask.count_ones() as usize;
        out.extend_from_slice(&POSE0);
        for _ in 0..k {
            out.extend(C.iter().map(|c| c / k as f32));
        }
        for _ in k + 1..kind.n_features(k) {
            out.extend_from_slice(&[0.0; N_DOF]);
        }
    }
    // The influence test's exclusion tables: inert, like the header's.
    for _ in 0..N_SENSORS {
        out.extend(Table::INERT.values());
    }
    // The parity check's forward model: zeros, its calibration inert.
    out.extend([0.0; crate::parity::PARITY_COEFFICIENTS]);
    assert_eq!(out.len(), n_coefficients(kind));
    out
}

/// An encoded blob in 4-byte aligned storage.
pub(crate) struct Blob {
    words: Vec<u32>,
    len: usize,
}

impl Blob {
    /// Encodes `header` and `coefficients` (panics on an encoder error: test setup).
    pub(crate) fn encode(header: &Header, coefficients: &[f32]) -> Blob {
        let mut buf = vec![0u8; MAX_HEADER_LEN + 16 + 4 * coefficients.len()];
        let len = encode(header, coefficients, &mut buf).expect("encode");
        Blob::from_bytes(&buf[..len])
    }

    /// Copies bytes into aligned storage.
    pub(crate) fn from_bytes(bytes: &[u8]) -> Blob {
        let mut words = vec![0u32; bytes.len().div_ceil(4)];
        bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..bytes.len()].copy_from_slice(bytes);
        Blob {
            words,
            len: bytes.len(),
        }
    }

    /// The blob's bytes.
    pub(crate) fn bytes(&self) -> &[u8] {
        &bytemuck::cast_slice::<u32, u8>(&self.words)[..self.len]
    }

    /// The blob's bytes, to corrupt.
    pub(crate) fn bytes_mut(&mut self) -> &mut [u8] {
        &mut bytemuck::cast_slice_mut::<u32, u8>(&mut self.words)[..self.len]
    }

    /// The validated model set.
    pub(crate) fn set(&self) -> ModelSet<'_> {
        ModelSet::from_bytes(self.bytes()).expect("valid synthetic blob")
    }
}

/// The synthetic blob of a kind.
pub(crate) fn blob(kind: ModelKind) -> Blob {
    Blob::encode(&header(kind), &coefficients(kind))
}

/// One step's ensemble on `readings`, with the blob's thresholds and the prediction of model 0
/// as the reference pose (what the estimator does on its first step).
pub(crate) fn ensemble<'s, 'a>(
    set: &'s ModelSet<'a>,
    readings: &[f32; N_SENSORS],
) -> Ensemble<'s, 'a> {
    let z = set.standardised(readings);
    let inv_threshold = set.header().threshold.map(|t| t.map(|t| 1.0 / t));
    Ensemble {
        set,
        z,
        reference: set.prediction(0, &z),
        inv_threshold,
        // A test's ensemble lives as long as the test: its cache may too.
        cache: std::boxed::Box::leak(std::boxed::Box::new(StageCache::new())),
        evaluations: 0,
    }
}

/// `|a − b| ≤ tol` componentwise.
pub(crate) fn close(a: &[f32; N_DOF], b: &[f32; N_DOF], tol: f32) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}
