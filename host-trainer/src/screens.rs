//! The input screens the blob carries, computed robustly from the calibration data: the
//! calibrated range of each sensor (which the core widens by `range_margin` into its range
//! screen) and the ADC rails.
//!
//! - **Range**: per column, the median `m` and the robust spread `σ = 1.4826 · MAD` fence the
//!   values at `m ± FENCE_K · σ`; the range is the min/max of the values inside the fence. A
//!   value outside it does not widen the range (one absurd value, 1e30, would otherwise
//!   switch the screen off) and is reported ([`TrainWarning::RangeOutlier`]). A column whose
//!   MAD is 0 (more than half its values identical) is not fenced. The median and MAD are
//!   those of the values inside the sensor's [rails]: readings at a rail are censored
//!   (the value is beyond it), and a rail that holds a quarter of the rows would otherwise
//!   shrink the MAD until the sensor's other end of travel is fenced off as outliers (a
//!   trajectory there was then flagged invalid on clean data).
//! - **Absurd rows**: a row with a value the default core would itself reject as invalid
//!   (outside the range widened by [`estimator_core::Config::range_margin`]'s default) cannot
//!   be a calibration pose: it is left out of the fit as well.
//! - **Rails**: a column whose largest (smallest) value is attained bit for bit by at least
//!   [`rail_min_rows`] rows (2, or 5 % of the rows if more) is railed there: the sensor's ADC
//!   saturates at that value. A column of whole numbers from 0 up to at most `2^b − 1` (the
//!   smallest usual width `b` that holds it) is read as counts of a `b`-bit converter: its rails
//!   are 0 and `2^b − 1`, even if no calibration row sits on them (20 poses rarely do, and a
//!   trajectory may reach a rail the calibration never came near): a converter that reads
//!   its full scale or 0 says only that the value is beyond it. Rows where a sensor sits on its rail are not used to fit the models that
//!   read it.

use std::fmt;
use std::path::PathBuf;

use estimator_core::masks::N_SENSORS;

/// Half-width of the fence, in robust standard deviations (1.4826 · MAD). Calibration
/// columns are spread over the workspace: a uniform column reaches 1.35 of them from its
/// median, so 5 keeps every plausible value and refuses only the far-off ones.
pub const FENCE_K: f64 = 5.0;

/// Fraction of the rows (at least 2) that must share a column's extreme bit for bit for it
/// to be a rail. On a 20-pose calibration that is 2 rows; on 200 poses, 10, so that two
/// quantised readings tying at the extreme by chance are not taken for a rail.
pub const RAIL_MIN_FRACTION: f64 = 0.05;

/// Fewest rows a model is fitted on after the rows with one of its sensors on a rail are
/// left out; with fewer, it is fitted on all rows ([`TrainWarning::RailRowsKept`]).
pub const MIN_RAIL_FREE_ROWS: usize = 5;

/// Rows that must share an extreme for it to be a rail, of `n`.
pub fn rail_min_rows(n: usize) -> usize {
    ((n as f64 * RAIL_MIN_FRACTION).ceil() as usize).max(2)
}

/// Something `fit` reports without failing.
#[derive(Debug, Clone, PartialEq)]
pub enum TrainWarning {
    /// A calibration value far outside the rest of its column: it did not widen the range.
    RangeOutlier {
        /// The calibration file.
        file: PathBuf,
        /// 1-based line of the row in the file.
        line: usize,
        /// Sensor index, 0-based (`l{sensor+1}`).
        sensor: usize,
        /// The value.
        value: f64,
        /// The range the other values give.
        range: (f64, f64),
        /// The value is absurd (the core would reject it): the row was not used for fitting.
        dropped: bool,
    },
    /// Fewer than [`MIN_RAIL_FREE_ROWS`] rows have every sensor of a model off its rail: the
    /// model was fitted on all rows.
    RailRowsKept {
        /// Mask of the model (sensors left out).
        mask: u8,
        /// Rows with all its sensors off their rails.
        rail_free: usize,
    },
}

impl fmt::Display for TrainWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            TrainWarning::RangeOutlier {
                file,
                line,
                sensor,
                value,
                range,
                dropped,
            } => write!(
                f,
                "{}: row {line}, column l{}: {} is far outside the rest of the column ([{}, {}]): not used for the range screen{}",
                file.display(),
                sensor + 1,
                // 1e30, not thirty-one digits.
                if value.abs() < 1e9 { format!("{value}") } else { format!("{value:e}") },
                range.0,
                range.1,
                if *dropped { ", and the row is not used for fitting" } else { "" }
            ),
            TrainWarning::RailRowsKept { mask, rail_free } => write!(
                f,
                "the model masking {} reads a railed sensor in all but {rail_free} rows: fitted on all rows, rails included",
                neck_host::sensor_names(*mask)
            ),
        }
    }
}

/// Median of a non-empty slice (sorted copy); 0 for an empty one.
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => 0.0,
        n if n % 2 == 1 => s[n / 2],
        n => 0.5 * (s[n / 2 - 1] + s[n / 2]),
    }
}

/// The fence `median ± FENCE_K · 1.4826 · MAD` of a column; unbounded when the MAD is 0.
pub fn fence(values: &[f64]) -> (f64, f64) {
    let m = median(values);
    let dev: Vec<f64> = values.iter().map(|v| (v - m).abs()).collect();
    let sigma = 1.4826 * median(&dev);
    if sigma > 0.0 && sigma.is_finite() {
        (m - FENCE_K * sigma, m + FENCE_K * sigma)
    } else {
        (f64::NEG_INFINITY, f64::INFINITY)
    }
}

/// Calibrated ranges, the values that did not widen them, and the rows fit to train on.
#[derive(Debug, Clone)]
pub struct RangeScreen {
    /// Robust smallest value per sensor.
    pub lo: [f64; N_SENSORS],
    /// Robust largest value per sensor.
    pub hi: [f64; N_SENSORS],
    /// Values outside their column's fence.
    pub outliers: Vec<TrainWarning>,
    /// Rows without an absurd value, in order.
    pub kept: Vec<usize>,
}

/// Robust ranges of the reading columns of `readings` (`lines`: their file lines).
pub fn range_screen(file: &std::path::Path, readings: &[[f64; 8]], lines: &[usize]) -> RangeScreen {
    let margin = f64::from(estimator_core::Config::default().range_margin());
    let mut lo = [0.0; N_SENSORS];
    let mut hi = [0.0; N_SENSORS];
    let mut outside: Vec<(usize, usize)> = Vec::new();
    let (rail_lo, rail_hi) = rails(readings);
    for s in 0..N_SENSORS {
        let col: Vec<f64> = readings.iter().map(|r| r[s]).collect();
        // The fence from the values inside the rails: a reading at a rail says only that the
        // value is beyond it (censored), and where a rail holds many rows their common value
        // would make the MAD small and fence off the sensor's genuine other end.
        let free: Vec<f64> = col
            .iter()
            .copied()
            .filter(|&v| v > rail_lo[s] && v < rail_hi[s])
            .collect();
        let (a, b) = fence(if free.len() >= 2 { &free } else { &col });
        let inside = col.iter().copied().filter(|v| (a..=b).contains(v));
        (lo[s], hi[s]) = inside.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
        outside.extend(
            (0..col.len())
                .filter(|&r| !(a..=b).contains(&col[r]))
                .map(|r| (r, s)),
        );
    }
    let absurd = |r: usize, s: usize| {
        let span = hi[s] - lo[s];
        let v = readings[r][s];
        v < lo[s] - margin * span || v > hi[s] + margin * span
    };
    let dropped: Vec<bool> = (0..readings.len())
        .map(|r| (0..N_SENSORS).any(|s| absurd(r, s)))
        .collect();
    outside.sort_unstable();
    let outliers = outside
        .iter()
        .map(|&(r, s)| TrainWarning::RangeOutlier {
            file: file.to_path_buf(),
            line: lines.get(r).copied().unwrap_or(r + 2),
            sensor: s,
            value: readings[r][s],
            range: (lo[s], hi[s]),
            dropped: dropped[r],
        })
        .collect();
    RangeScreen {
        lo,
        hi,
        outliers,
        kept: (0..readings.len()).filter(|&r| !dropped[r]).collect(),
    }
}

/// Full scale `2^b − 1` of the converter a column of counts was read with: whole numbers,
/// none negative, `b` the smallest of 8, 10, 12, 14, 16, 24 that holds the largest, spread over at least a
/// tenth of that scale (a column of small whole numbers is not taken for counts).
fn adc_full_scale(col: impl Iterator<Item = f64> + Clone) -> Option<f64> {
    if !col.clone().all(|v| v >= 0.0 && v.fract() == 0.0) {
        return None;
    }
    let max = col.clone().fold(0.0, f64::max);
    let min = col.fold(f64::INFINITY, f64::min);
    [8u32, 10, 12, 14, 16, 24]
        .into_iter()
        .map(|b| f64::from((1u32 << b) - 1))
        .find(|&full| max <= full)
        .filter(|&full| max - min >= 0.1 * full)
}

/// Rails per sensor, `(rail_lo, rail_hi)`: a column's extreme shared bit for bit by at least
/// [`rail_min_rows`] rows, or the rail of the converter a column of counts comes close to;
/// else `-∞` / `+∞`.
pub fn rails(readings: &[[f64; 8]]) -> ([f64; N_SENSORS], [f64; N_SENSORS]) {
    let need = rail_min_rows(readings.len());
    let rail = |s: usize, extreme: f64, none: f64| {
        let n = readings
            .iter()
            .filter(|r| r[s].to_bits() == extreme.to_bits())
            .count();
        if n >= need {
            extreme
        } else {
            none
        }
    };
    let mut lo = [f64::NEG_INFINITY; N_SENSORS];
    let mut hi = [f64::INFINITY; N_SENSORS];
    for s in 0..N_SENSORS {
        let min = readings.iter().map(|r| r[s]).fold(f64::INFINITY, f64::min);
        let max = readings
            .iter()
            .map(|r| r[s])
            .fold(f64::NEG_INFINITY, f64::max);
        lo[s] = rail(s, min, f64::NEG_INFINITY);
        hi[s] = rail(s, max, f64::INFINITY);
        if let Some(full) = adc_full_scale(readings.iter().map(|r| r[s])) {
            lo[s] = 0.0;
            hi[s] = full;
        }
    }
    (lo, hi)
}

/// Sensors of `reading` at or beyond their rail (bit `i` = sensor `l{i+1}`), as the core
/// screens them.
pub fn railed(reading: &[f64; 8], lo: &[f64; N_SENSORS], hi: &[f64; N_SENSORS]) -> u8 {
    (0..N_SENSORS)
        .filter(|&s| reading[s] <= lo[s] || reading[s] >= hi[s])
        .fold(0, |m, s| m | 1 << s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fence_ignores_one_absurd_value() {
        let mut col: Vec<f64> = (0..20).map(|i| 100.0 + i as f64).collect();
        col.push(1e30);
        let (a, b) = fence(&col);
        assert!(a < 100.0 && b > 119.0 && b < 1e3, "{a} {b}");
    }

    #[test]
    fn a_busy_rail_does_not_fence_off_the_other_end() {
        // 12-bit counts: 8 of 20 rows at the upper rail, the others spread down to 2400.
        let r: Vec<[f64; 8]> = (0..20)
            .map(|i| {
                let mut v = [1.0 + i as f64; 8];
                v[4] = if i < 8 {
                    4095.0
                } else {
                    2400.0 + 130.0 * (i - 8) as f64
                };
                v
            })
            .collect();
        let s = range_screen(std::path::Path::new("c.csv"), &r, &[]);
        assert_eq!((s.lo[4], s.hi[4]), (2400.0, 4095.0));
        assert!(s.outliers.is_empty(), "{:?}", s.outliers);
    }

    #[test]
    fn rails_need_enough_rows_at_the_extreme() {
        let mut r: Vec<[f64; 8]> = (0..20).map(|i| [i as f64; 8]).collect();
        assert_eq!(rails(&r).1[0], f64::INFINITY);
        r[3][0] = 19.0;
        let (lo, hi) = rails(&r);
        assert_eq!(
            (lo[0], hi[0], hi[1]),
            (f64::NEG_INFINITY, 19.0, f64::INFINITY)
        );
        assert_eq!(railed(&r[3], &lo, &hi), 1);
        assert_eq!(rail_min_rows(200), 10);
    }

    #[test]
    fn counts_of_a_converter_have_its_rails() {
        let r: Vec<[f64; 8]> = (0..20)
            .map(|i| {
                let mut v = [1.5 + i as f64; 8];
                v[4] = 3000.0 + 50.0 * i as f64; // 12-bit counts up to 3950
                v[5] = 20.0 + 30.0 * i as f64; // 10-bit counts from 20
                v[6] = 2000.0 + i as f64; // 12-bit counts far from both rails
                v
            })
            .collect();
        let (lo, hi) = rails(&r);
        assert_eq!((lo[4], hi[4]), (0.0, 4095.0));
        assert_eq!((lo[5], hi[5]), (0.0, 1023.0));
        assert_eq!(
            (lo[6], hi[6]),
            (f64::NEG_INFINITY, f64::INFINITY),
            "narrow: not counts"
        );
        assert_eq!(
            (lo[0], hi[0]),
            (f64::NEG_INFINITY, f64::INFINITY),
            "not counts"
        );
    }
}
