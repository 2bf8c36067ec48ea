//! The input screens the blob carries, computed robustly from the calibration data: the
//! calibrated range of each sensor (which the core widens by `range_margin` into its range
//! screen), the ADC rails and the saturation plateaus.
//!
//! - **Range**: per column, the median `m` and the robust spread `σ = 1.4826 · MAD` fence the
//!   values at `m ± FENCE_K · σ`; the range is the min/max of the values inside the fence. A
//!   value outside it does not widen the range (one absurd value, 1e30, would otherwise
//!   switch the screen off) and is reported ([`TrainWarning::RangeOutlier`]). A column whose
//!   MAD is 0 (more than half its values identical) is not fenced. The median and MAD are
//!   those of the values inside the sensor's [rails]: readings at a rail are censored
//!   (the value is beyond it), and a rail that holds a quarter of the rows would otherwise
//!   shrink the MAD until the sensor's other end of travel is fenced off as outliers (a
//!   trajectory there was then flagged invalid on clean data). For a column of counts they
//!   are those of the distinct values: a converter repeats its count on every rest, and a
//!   rest holding most rows would make the MAD a count or two (on the joint-capsule
//!   recording a fifth of the calibration rows were then dropped as absurd). A reading on a
//!   plateau (below) is inside the range whatever the fence.
//! - **Absurd rows**: a row with a value the default core would itself reject as invalid
//!   (outside the range widened by [`estimator_core::Config::range_margin`]'s default) cannot
//!   be a calibration pose: it is left out of the fit as well.
//! - **Rails**: a column whose largest (smallest) value is attained bit for bit by at least
//!   [`rail_min_rows`] rows (2, or 5 % of the rows if more) is railed there: the sensor's ADC
//!   saturates at that value. A column of whole numbers from 0 up to at most `2^b − 1` (the
//!   smallest usual width `b` that holds it) is read as counts of a `b`-bit converter: its rails
//!   are 0 and `2^b − 1`, even if no calibration row sits on them (20 poses rarely do, and a
//!   trajectory may reach a rail the calibration never came near): a converter that reads
//!   its full scale or 0 says only that the value is beyond it. Rows where a sensor sits on
//!   its rail are not used to fit the models that read it.
//! - **Plateaus**, a rail of their own kind ([`RailKind::Plateau`], [`plateau`]): a
//!   converter channel's amplifier often saturates well below the converter's full scale, on a
//!   level that differs from channel to channel and carries a count or two of jitter (a 0–1023
//!   converter resting at 624–628). Where a column of counts piles up at its top within
//!   [`PLATEAU_BAND_COUNTS`] of its largest value — at least [`rail_min_rows`] and
//!   [`PLATEAU_MIN_ROWS`] rows there, and [`PLATEAU_PILE_RATIO`] times the rows per count of
//!   the neighbouring band below it — the rail is the band's inner edge (the largest value
//!   less [`PLATEAU_BAND_COUNTS`]): a reading on the plateau says only that the length is
//!   beyond it, and is screened like a reading at a rail (left out of the pose, not a fault).
//!   Likewise at the bottom (a floor). A pile on the converter's own rail (0 or full scale,
//!   bit for bit) is that rail, not a plateau.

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

/// Width of a plateau's band, in counts below a column's largest value (above its smallest,
/// for a floor): the readings within it are on the plateau. A plateau is a level with a
/// jitter of ±1–2 counts, so the calibration's largest value may be 2 counts above the level;
/// and the level moves with the amplifier's supply and temperature: on the joint-capsule
/// recording, rows on a plateau read up to 5 counts below its common value, and levels moved
/// by up to 4 counts between the first two thirds of the recording and the last (choice B's
/// l4: 628 → 624). 5 counts below the largest value reach 3 below the level.
pub const PLATEAU_BAND_COUNTS: f64 = 5.0;

/// Width of the neighbouring band a plateau is compared with, in plateau bands
/// (`PLATEAU_BAND_COUNTS + 1` counts each), just inside the plateau's band: 24 counts, wide
/// enough to hold rows of a column spread over a few hundred counts, near enough to see the
/// density the column has at its top.
pub const PLATEAU_NEIGHBOUR_BANDS: f64 = 4.0;

/// How many times the rows per count of the neighbouring band (its rows plus one, so that an
/// empty band still counts for something on a small calibration) the plateau's band must
/// hold. A column that merely grows denser towards its top — a sensor at a turning point of
/// its length, whose density goes as one over the square root of the distance to its top —
/// holds about 3 times the neighbouring band's density there; a uniform one, 1. A plateau
/// holds far more: on the joint-capsule recording's choices 8–330 times (15–165 of 200 rows
/// within 5 counts of the top), on the `sensor-board` design's calibration 6.5–25 times,
/// while the other piles at the extremes there reach 4 (floors of a few rows at 169–174
/// counts). At 6, a 200-row column spread uniformly over 100–450 counts is never taken for a
/// plateau (2,000 draws each), one at a turning point in about 1 % of draws, where the
/// sensor's reading hardly depends on the pose and leaving its top out loses little.
pub const PLATEAU_PILE_RATIO: f64 = 6.0;

/// Fewest rows in a plateau's band, besides [`rail_min_rows`]: on a 20-pose calibration a
/// column spread uniformly over 450 counts has a second row within 5 counts of its largest in
/// a quarter of the draws, a third in about 3 % (with [`PLATEAU_PILE_RATIO`], 1.5–3 % of
/// 20-row uniform columns are taken for a plateau: a small calibration decides little).
pub const PLATEAU_MIN_ROWS: usize = 3;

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
    let learnt = learnt_rails(readings);
    for (s, rail) in learnt.iter().enumerate() {
        let col: Vec<f64> = readings.iter().map(|r| r[s]).collect();
        // The fence from the values inside the rails: a reading at a rail says only that the
        // value is beyond it (censored), and where a rail holds many rows their common value
        // would make the MAD small and fence off the sensor's genuine other end.
        let mut free: Vec<f64> = col
            .iter()
            .copied()
            .filter(|&v| v > rail.lo.value && v < rail.hi.value)
            .collect();
        // A converter's counts repeat on every rest: where a rest holds most rows, their
        // common value would make the MAD a count or two and fence off the sensor's travel.
        // Its fence is that of the values it takes, each once.
        if adc_full_scale(col.iter().copied()).is_some() {
            free.sort_by(f64::total_cmp);
            free.dedup();
        }
        let (a, b) = fence(if free.len() >= 2 { &free } else { &col });
        // A reading on a plateau is one of the sensor's own (within a few counts of the
        // column's extreme): inside the range, whatever the fence of the others.
        let on_plateau = |v: f64| {
            let at = |r: &Rail, beyond: bool| matches!(r.kind, RailKind::Plateau { .. }) && beyond;
            at(&rail.hi, v >= rail.hi.value) || at(&rail.lo, v <= rail.lo.value)
        };
        let kept = |v: f64| (a..=b).contains(&v) || on_plateau(v);
        let inside = col.iter().copied().filter(|&v| kept(v));
        (lo[s], hi[s]) = inside.fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(v), h.max(v)));
        outside.extend((0..col.len()).filter(|&r| !kept(col[r])).map(|r| (r, s)));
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

/// What a sensor's rail on one side is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RailKind {
    /// No rail: `±∞`.
    None,
    /// The column's extreme, shared bit for bit by at least [`rail_min_rows`] rows.
    Shared,
    /// The converter's own rail (0 or its full scale) of a column of counts.
    Converter,
    /// The inner edge of a saturation plateau (or floor) of a column of counts
    /// ([`plateau`]); `rows`: the calibration rows on it.
    Plateau {
        /// Calibration rows on the plateau (at or beyond the rail).
        rows: usize,
    },
}

/// One side's rail of a sensor: its value and kind.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rail {
    /// The rail: a reading at or beyond it is saturated (`±∞`: none).
    pub value: f64,
    /// How it was learnt.
    pub kind: RailKind,
}

/// The learnt rails of one sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorRails {
    /// Lower rail (a reading `≤` it is saturated).
    pub lo: Rail,
    /// Upper rail (a reading `≥` it is saturated).
    pub hi: Rail,
}

/// The saturation plateau at the top of a column of counts (`top`) or at its bottom: the
/// rail at the inner edge of its band and the rows on it, or `None`. The rule (module docs):
/// the rows within [`PLATEAU_BAND_COUNTS`] of the column's extreme number at least
/// [`rail_min_rows`] and [`PLATEAU_MIN_ROWS`], and at least [`PLATEAU_PILE_RATIO`] times
/// what the band would hold at the density (rows plus one, per count) of the neighbouring
/// band ([`PLATEAU_NEIGHBOUR_BANDS`] bands inside it).
pub fn plateau(col: &[f64], top: bool) -> Option<(f64, usize)> {
    // Mirrored, the bottom is a top.
    let v: Vec<f64> = col.iter().map(|&x| if top { x } else { -x }).collect();
    let n = v.len();
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    if n == 0 || !(max - min).is_finite() {
        return None;
    }
    let band = PLATEAU_BAND_COUNTS + 1.0; // counts in the band, its edges included
    let edge = max - PLATEAU_BAND_COUNTS;
    let neighbour = PLATEAU_NEIGHBOUR_BANDS * band;
    let on = v.iter().filter(|&&x| x >= edge).count();
    let near = v
        .iter()
        .filter(|&&x| x < edge && x >= edge - neighbour)
        .count();
    let density = (near + 1) as f64 / neighbour;
    let piled = on >= rail_min_rows(n).max(PLATEAU_MIN_ROWS)
        && on as f64 >= PLATEAU_PILE_RATIO * density * band;
    piled.then_some((if top { edge } else { -edge }, on))
}

/// The rails of every sensor and how each was learnt ([`RailKind`]): a column's extreme
/// shared bit for bit by at least [`rail_min_rows`] rows; for a column of counts, the rails
/// of its converter (0 and full scale), where a saturation [`plateau`] (or floor) inside them
/// does not take their place.
pub fn learnt_rails(readings: &[[f64; 8]]) -> [SensorRails; N_SENSORS] {
    let need = rail_min_rows(readings.len());
    let none = |value: f64| Rail {
        value,
        kind: RailKind::None,
    };
    let shared = |col: &[f64], extreme: f64, other: f64| {
        let n = col
            .iter()
            .filter(|v| v.to_bits() == extreme.to_bits())
            .count();
        if n >= need {
            Rail {
                value: extreme,
                kind: RailKind::Shared,
            }
        } else {
            none(other)
        }
    };
    std::array::from_fn(|s| {
        let col: Vec<f64> = readings.iter().map(|r| r[s]).collect();
        let min = col.iter().copied().fold(f64::INFINITY, f64::min);
        let max = col.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let Some(full) = adc_full_scale(col.iter().copied()) else {
            return SensorRails {
                lo: shared(&col, min, f64::NEG_INFINITY),
                hi: shared(&col, max, f64::INFINITY),
            };
        };
        // A pile on the converter's own rail is that rail (it reads its full scale bit for
        // bit, with no jitter), not a plateau.
        let side = |top: bool, rail: f64| {
            let extreme = if top { max } else { min };
            match plateau(&col, top) {
                Some((value, rows)) if extreme != rail => Rail {
                    value,
                    kind: RailKind::Plateau { rows },
                },
                _ => Rail {
                    value: rail,
                    kind: RailKind::Converter,
                },
            }
        };
        SensorRails {
            lo: side(false, 0.0),
            hi: side(true, full),
        }
    })
}

/// Rails per sensor, `(rail_lo, rail_hi)`, as [`learnt_rails`] finds them; `-∞` / `+∞` where
/// none.
pub fn rails(readings: &[[f64; 8]]) -> ([f64; N_SENSORS], [f64; N_SENSORS]) {
    let r = learnt_rails(readings);
    (r.map(|s| s.lo.value), r.map(|s| s.hi.value))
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

    /// A column of 200 whole counts: `share` of them on a plateau at `level` with ±2 counts
    /// of jitter, the others spread evenly over 170..=600 (with a count of noise).
    fn plateau_column(level: f64, share: f64) -> Vec<f64> {
        let mut x: u64 = 0x2545_f491_4f6c_dd1d;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        (0..200)
            .map(|i| {
                if (i as f64) < share * 200.0 {
                    level + (next() % 5) as f64 - 2.0
                } else {
                    (170.0 + 430.0 * (i as f64 / 200.0) + (next() % 3) as f64 - 1.0).round()
                }
            })
            .collect()
    }

    fn rows_of(col: &[f64], s: usize) -> Vec<[f64; 8]> {
        col.iter()
            .enumerate()
            .map(|(i, &v)| {
                // The other columns: mm, no rails.
                let mut r = [50.0 + 0.1 * i as f64; 8];
                r[s] = v;
                r
            })
            .collect()
    }

    #[test]
    fn a_plateau_with_jitter_is_a_rail_at_its_inner_edge() {
        let col = plateau_column(626.0, 0.3);
        let max = col.iter().copied().fold(f64::MIN, f64::max);
        assert_eq!(max, 628.0);
        let r = learnt_rails(&rows_of(&col, 2))[2];
        assert_eq!(r.hi.value, max - PLATEAU_BAND_COUNTS);
        assert_eq!(r.hi.kind, RailKind::Plateau { rows: 60 });
        assert_eq!(r.lo.kind, RailKind::Converter, "{r:?}");
        assert_eq!(r.lo.value, 0.0);
        // Every reading of the plateau, its jitter included, is on the rail.
        let (lo, hi) = rails(&rows_of(&col, 2));
        let on = rows_of(&col, 2)
            .iter()
            .filter(|row| railed(row, &lo, &hi) == 1 << 2)
            .count();
        assert_eq!(on, 60);
        // The same at the bottom: a floor at 172.
        let floor: Vec<f64> = col.iter().map(|v| 800.0 - v).collect();
        let r = learnt_rails(&rows_of(&floor, 0))[0];
        assert_eq!(r.lo.kind, RailKind::Plateau { rows: 60 });
        assert_eq!(r.lo.value, 800.0 - max + PLATEAU_BAND_COUNTS);
        assert_eq!(r.hi.kind, RailKind::Converter);
    }

    #[test]
    fn uniform_sparse_or_denser_tops_are_no_plateau() {
        let converter = |col: &[f64]| {
            let r = learnt_rails(&rows_of(col, 5))[5];
            assert_eq!(
                (r.lo.kind, r.hi.kind),
                (RailKind::Converter, RailKind::Converter),
                "{r:?}"
            );
            assert_eq!((r.lo.value, r.hi.value), (0.0, 1023.0));
        };
        // Spread evenly.
        converter(&plateau_column(626.0, 0.0));
        // A sparse top: 8 rows spread over the top 40 counts, above an even column.
        let mut sparse = plateau_column(626.0, 0.0);
        for (k, v) in sparse.iter_mut().take(8).enumerate() {
            *v = 600.0 + 5.0 * k as f64;
        }
        converter(&sparse);
        // Denser towards the top, as a sensor at a turning point of its length.
        let turning: Vec<f64> = (0..200)
            .map(|i| (620.0 - 450.0 * (i as f64 / 200.0).powi(2)).round())
            .collect();
        converter(&turning);
        // Too few rows: a plateau share of 4 % of the rows.
        converter(&plateau_column(626.0, 0.04));
        // A smaller share is still one where it is far above the band below.
        assert!(plateau(&plateau_column(626.0, 0.06), true).is_some());
    }

    #[test]
    fn a_pile_on_the_converters_rail_is_that_rail() {
        let mut col = plateau_column(626.0, 0.0);
        for v in col.iter_mut().take(30) {
            *v = 1023.0;
        }
        let r = learnt_rails(&rows_of(&col, 1))[1];
        assert_eq!((r.hi.kind, r.hi.value), (RailKind::Converter, 1023.0));
        // Not counts: the bit-for-bit rule, no plateau.
        let mm: Vec<f64> = plateau_column(626.0, 0.3)
            .iter()
            .map(|v| v * 0.1 + 0.05)
            .collect();
        let r = learnt_rails(&rows_of(&mm, 1))[1];
        assert_eq!(r.hi.kind, RailKind::None, "{r:?}");
    }

    #[test]
    fn the_real_recordings_choice_c_has_the_plateaus_its_readme_describes() {
        // data/joint-capsule/README.md: l1, l5, l6, l8 on their plateau in 76, 75, 56 and
        // 81 % of the stream (within 3 counts of the channel's maximum over both files).
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/joint-capsule/choice-c");
        let calib = neck_io::Calibration::read(&dir.join("calib.csv")).expect("calib.csv");
        let stream = neck_io::Calibration::read(&dir.join("stream.csv")).expect("stream.csv");
        let r = learnt_rails(&calib.readings);
        for (s, share) in [(0, 0.76), (4, 0.75), (5, 0.56), (7, 0.81)] {
            let RailKind::Plateau { rows } = r[s].hi.kind else {
                panic!("l{}: no plateau: {:?}", s + 1, r[s]);
            };
            let top = calib
                .readings
                .iter()
                .chain(&stream.readings)
                .map(|v| v[s])
                .fold(f64::MIN, f64::max);
            // The inner edge lies below the README's band (3 counts under the maximum).
            assert!(
                r[s].hi.value <= top - 3.0 && r[s].hi.value >= top - 8.0,
                "l{}: {:?}",
                s + 1,
                r[s]
            );
            assert!(rows >= 50, "l{}: {rows}", s + 1);
            let on = stream
                .readings
                .iter()
                .filter(|v| v[s] >= r[s].hi.value)
                .count();
            let got = on as f64 / stream.len() as f64;
            assert!(
                got >= share,
                "l{}: {got} of the stream on the plateau",
                s + 1
            );
            assert_eq!(r[s].lo.kind, RailKind::Converter, "l{}", s + 1);
        }
        // l3 and l4 reach no plateau in the calibration.
        for s in [2, 3] {
            assert_eq!(
                (r[s].lo.kind, r[s].hi.kind),
                (RailKind::Converter, RailKind::Converter),
                "l{}",
                s + 1
            );
        }
    }

    #[test]
    fn a_rest_holding_most_rows_does_not_fence_off_a_converters_travel() {
        // 10-bit counts: 120 of 200 rows rest at 590 ± 1, the others travel over 300..=580.
        let col: Vec<f64> = (0..200)
            .map(|i| {
                if i < 120 {
                    589.0 + (i % 3) as f64
                } else {
                    300.0 + 3.5 * (i - 120) as f64
                }
                .round()
            })
            .collect();
        let r = rows_of(&col, 3);
        let s = range_screen(std::path::Path::new("c.csv"), &r, &[]);
        assert_eq!((s.lo[3], s.hi[3]), (300.0, 591.0));
        assert!(s.outliers.is_empty(), "{:?}", s.outliers.first());
        assert_eq!(s.kept.len(), 200);
    }
}
