//! Reading the image's lines back (host-check). [`parse_line`] turns one line into a
//! [`Record`]; a line of a known kind that does not have that kind's fields is an error, a line
//! of no known kind (other output) is `None`.

use std::str::{FromStr, SplitWhitespace};
use std::string::{String, ToString};

use estimator_core::Status;
use thiserror::Error;

use crate::{keyword, Second, Sizes};

/// One line of the image's output.
#[derive(Clone, Debug, PartialEq)]
pub enum Record {
    /// `blob`: the embedded blob's length and flash address.
    Blob { bytes: u32, addr: u32 },
    /// `stack`: peak stack of one scenario's step.
    Stack { scenario: String, bytes: u32 },
    /// `scenario`: one scenario's instruction count.
    Scenario(ScenarioLine),
    /// `estimate`: one scenario's estimate.
    Estimate(EstimateLine),
    /// `sizes`.
    Sizes(Sizes),
    /// `loop ok` (true) or `loop error` (false).
    Loop { ok: bool },
    /// `error <message>`.
    Error(String),
    /// `done`.
    Done,
    /// `refused <reason>`: the board accepted no blob.
    Refused(String),
    /// `cycles`: measured cycles of one scenario's step.
    Cycles {
        scenario: String,
        blob: String,
        min: u32,
        max: u32,
    },
    /// `golden`: the digest of one replay of the golden stream.
    Golden { rows: u32, crc: u32 },
    /// `second`: the board's once-a-second report.
    Second(Second),
}

/// A `scenario` line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScenarioLine {
    /// Scenario name.
    pub scenario: String,
    /// Instructions of one step.
    pub insns: u32,
    /// SysTick ticks over the step windows.
    pub ticks_step: u32,
    /// SysTick ticks over the empty windows.
    pub ticks_empty: u32,
}

/// An `estimate` line: the fields of `estimator_core::Estimate` that the image prints.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateLine {
    /// Scenario name.
    pub scenario: String,
    pub status: Status,
    pub stage: u8,
    pub faulty: u8,
    pub invalid: u8,
    pub stale: u8,
    pub evaluations: u16,
    /// From the printed bits: exact.
    pub pose: [f32; 6],
    pub std: [f32; 6],
    pub test_ratio: [f32; 6],
    /// The `readable` decimals (4 digits after the point).
    pub readable: [f64; 6],
}

/// A malformed line of a known kind.
#[derive(Clone, Debug, Error, PartialEq, Eq)]
pub enum ParseError {
    /// A fixed word is missing or wrong.
    #[error("`{kind}` line: expected `{expected}`, found `{found}`")]
    Expected {
        kind: &'static str,
        expected: &'static str,
        found: String,
    },
    /// A field is not a number of the expected form.
    #[error("`{kind}` line: `{found}` is not {what}")]
    Number {
        kind: &'static str,
        what: &'static str,
        found: String,
    },
    /// The line ends before all fields.
    #[error("`{kind}` line ends before its field `{field}`")]
    Truncated {
        kind: &'static str,
        field: &'static str,
    },
    /// Something after the last field.
    #[error("`{kind}` line: unexpected `{found}` after the last field")]
    Trailing { kind: &'static str, found: String },
}

/// The fields of one line, read in order.
struct Fields<'a> {
    kind: &'static str,
    it: SplitWhitespace<'a>,
}

impl<'a> Fields<'a> {
    fn next(&mut self, field: &'static str) -> Result<&'a str, ParseError> {
        self.it.next().ok_or(ParseError::Truncated {
            kind: self.kind,
            field,
        })
    }

    fn expect(&mut self, word: &'static str) -> Result<(), ParseError> {
        let found = self.next(word)?;
        if found == word {
            Ok(())
        } else {
            Err(ParseError::Expected {
                kind: self.kind,
                expected: word,
                found: found.to_string(),
            })
        }
    }

    fn num<T: FromStr>(
        &mut self,
        field: &'static str,
        what: &'static str,
    ) -> Result<T, ParseError> {
        let s = self.next(field)?;
        s.parse().map_err(|_| ParseError::Number {
            kind: self.kind,
            what,
            found: s.to_string(),
        })
    }

    fn dec<T: FromStr>(&mut self, field: &'static str) -> Result<T, ParseError> {
        self.num(field, "a decimal integer in range")
    }

    /// `0x` and hex digits.
    fn hex(&mut self, field: &'static str) -> Result<u32, ParseError> {
        let s = self.next(field)?;
        s.strip_prefix("0x")
            .and_then(|h| u32::from_str_radix(h, 16).ok())
            .ok_or(ParseError::Number {
                kind: self.kind,
                what: "0x and hex digits",
                found: s.to_string(),
            })
    }

    /// A hex mask of one bit per sensor.
    fn mask(&mut self, field: &'static str) -> Result<u8, ParseError> {
        let v = self.hex(field)?;
        u8::try_from(v).map_err(|_| ParseError::Number {
            kind: self.kind,
            what: "a mask of 8 sensors",
            found: std::format!("{v:#x}"),
        })
    }

    fn floats(&mut self, field: &'static str) -> Result<[f32; 6], ParseError> {
        let mut v = [0f32; 6];
        for x in &mut v {
            *x = f32::from_bits(self.hex(field)?);
        }
        Ok(v)
    }

    fn end(mut self) -> Result<(), ParseError> {
        match self.it.next() {
            None => Ok(()),
            Some(found) => Err(ParseError::Trailing {
                kind: self.kind,
                found: found.to_string(),
            }),
        }
    }
}

fn status(kind: &'static str, word: &str) -> Result<Status, ParseError> {
    [Status::Nominal, Status::Degraded, Status::Unreliable]
        .into_iter()
        .find(|&s| crate::status_word(s) == word)
        .ok_or(ParseError::Expected {
            kind,
            expected: "nominal, degraded or unreliable",
            found: word.to_string(),
        })
}

/// One line of the image's output: `Ok(None)` for a line of no known kind (empty, or other
/// output), an error for a line of a known kind without that kind's fields.
pub fn parse_line(line: &str) -> Result<Option<Record>, ParseError> {
    let mut words = line.split_whitespace();
    let Some(first) = words.next() else {
        return Ok(None);
    };
    let kind = match first {
        keyword::BLOB => keyword::BLOB,
        keyword::STACK => keyword::STACK,
        keyword::SCENARIO => keyword::SCENARIO,
        keyword::ESTIMATE => keyword::ESTIMATE,
        keyword::SIZES => keyword::SIZES,
        keyword::LOOP => keyword::LOOP,
        keyword::DONE => keyword::DONE,
        keyword::ERROR => {
            let message = line.trim().strip_prefix(keyword::ERROR).unwrap_or("");
            return Ok(Some(Record::Error(message.trim().to_string())));
        }
        keyword::REFUSED => {
            let reason = line.trim().strip_prefix(keyword::REFUSED).unwrap_or("");
            return Ok(Some(Record::Refused(reason.trim().to_string())));
        }
        keyword::CYCLES => keyword::CYCLES,
        keyword::GOLDEN => keyword::GOLDEN,
        keyword::SECOND => keyword::SECOND,
        _ => return Ok(None),
    };
    let mut f = Fields { kind, it: words };
    let record = match kind {
        keyword::BLOB => {
            let bytes = f.dec("bytes")?;
            f.expect("bytes")?;
            f.expect("at")?;
            let addr = f.hex("addr")?;
            f.expect("ok")?;
            Record::Blob { bytes, addr }
        }
        keyword::STACK => Record::Stack {
            scenario: f.next("scenario")?.to_string(),
            bytes: f.dec("bytes")?,
        },
        keyword::SCENARIO => {
            let scenario = f.next("scenario")?.to_string();
            f.expect("insns")?;
            let insns = f.dec("insns")?;
            f.expect("ticks")?;
            Record::Scenario(ScenarioLine {
                scenario,
                insns,
                ticks_step: f.dec("ticks")?,
                ticks_empty: f.dec("ticks")?,
            })
        }
        keyword::ESTIMATE => {
            let scenario = f.next("scenario")?.to_string();
            f.expect("status")?;
            let status = status(kind, f.next("status")?)?;
            f.expect("stage")?;
            let stage = f.dec("stage")?;
            f.expect("faulty")?;
            let faulty = f.mask("faulty")?;
            f.expect("invalid")?;
            let invalid = f.mask("invalid")?;
            f.expect("stale")?;
            let stale = f.mask("stale")?;
            f.expect("evaluations")?;
            let evaluations = f.dec("evaluations")?;
            f.expect("pose")?;
            let pose = f.floats("pose")?;
            f.expect("std")?;
            let std = f.floats("std")?;
            f.expect("ratio")?;
            let test_ratio = f.floats("ratio")?;
            f.expect("readable")?;
            let mut readable = [0f64; 6];
            for x in &mut readable {
                *x = f.num("readable", "a decimal number")?;
            }
            Record::Estimate(EstimateLine {
                scenario,
                status,
                stage,
                faulty,
                invalid,
                stale,
                evaluations,
                pose,
                std,
                test_ratio,
                readable,
            })
        }
        keyword::SIZES => {
            let mut field = |name: &'static str| {
                f.expect(name)?;
                f.dec(name)
            };
            Record::Sizes(Sizes {
                estimator: field("estimator")?,
                modelset: field("modelset")?,
                estimate: field("estimate")?,
                peak_stack: field("peak_stack")?,
                test_data: field("test_data")?,
            })
        }
        keyword::LOOP => match f.next("ok")? {
            "ok" => Record::Loop { ok: true },
            "error" => Record::Loop { ok: false },
            found => {
                return Err(ParseError::Expected {
                    kind,
                    expected: "ok or error",
                    found: found.to_string(),
                })
            }
        },
        keyword::CYCLES => Record::Cycles {
            scenario: f.next("scenario")?.to_string(),
            blob: f.next("blob")?.to_string(),
            min: f.dec("min")?,
            max: f.dec("max")?,
        },
        keyword::GOLDEN => {
            f.expect("rows")?;
            let rows = f.dec("rows")?;
            f.expect("crc")?;
            Record::Golden {
                rows,
                crc: f.hex("crc")?,
            }
        }
        keyword::SECOND => {
            let n = f.dec("n")?;
            let mut field = |name: &'static str| {
                f.expect(name)?;
                f.dec(name)
            };
            let (steps, nominal, degraded, unreliable, misses, events) = (
                field("steps")?,
                field("nominal")?,
                field("degraded")?,
                field("unreliable")?,
                field("misses")?,
                field("events")?,
            );
            let mut cycles = |name: &'static str| -> Result<Option<u32>, ParseError> {
                f.expect(name)?;
                match f.next(name)? {
                    "none" => Ok(None),
                    s => s.parse().map(Some).map_err(|_| ParseError::Number {
                        kind,
                        what: "a cycle count or none",
                        found: s.to_string(),
                    }),
                }
            };
            let (worst, mean) = (cycles("worst")?, cycles("mean")?);
            f.expect("stack")?;
            Record::Second(Second {
                n,
                steps,
                nominal,
                degraded,
                unreliable,
                misses,
                events,
                worst,
                mean,
                stack: f.dec("stack")?,
            })
        }
        _ => Record::Done,
    };
    f.end()?;
    Ok(Some(record))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Line;
    use estimator_core::Estimate;

    fn text(l: &Line) -> &str {
        std::str::from_utf8(l.bytes()).unwrap()
    }

    fn read(l: &Line) -> Record {
        let t = text(l);
        assert!(t.ends_with('\n'), "{t:?}");
        parse_line(t).unwrap().unwrap()
    }

    fn estimate() -> Estimate {
        Estimate {
            pose: [1.5, -2.25, 330.125, 0.0, -0.0, 12.34567],
            std: [0.1, 0.2, 0.3, f32::INFINITY, 1e-30, 7.0],
            faulty: 0x24,
            invalid: 0x10,
            stale: 0x80,
            saturated: 0,
            stage: 3,
            status: Status::Degraded,
            test_ratio: [f32::NAN, 0.5, 1.0, 2.0, 3.0, f32::MAX],
            hypothesis_score: [0.0; 8],
            influence_score: 0.0,
            step_score: 0.0,
            search_stage: 0,
            parity_ratio: 0.0,
            reset_count: 0,
            sample: 0,
            evaluations: 210,
        }
    }

    #[test]
    fn round_trip_every_kind() {
        assert_eq!(
            read(&crate::blob(90_600, 0x0000_1c40)),
            Record::Blob {
                bytes: 90_600,
                addr: 0x1c40
            }
        );
        assert_eq!(
            read(&crate::stack("nominal", 4304)),
            Record::Stack {
                scenario: "nominal".into(),
                bytes: 4304
            }
        );
        assert_eq!(
            read(&crate::scenario("worst", 108_197, u32::MAX, 0)),
            Record::Scenario(ScenarioLine {
                scenario: "worst".into(),
                insns: 108_197,
                ticks_step: u32::MAX,
                ticks_empty: 0
            })
        );
        let s = Sizes {
            estimator: 1992,
            modelset: 1136,
            estimate: 120,
            peak_stack: 4304,
            test_data: 3000,
        };
        assert_eq!(read(&crate::sizes(&s)), Record::Sizes(s));
        assert_eq!(read(&crate::loop_result(true)), Record::Loop { ok: true });
        assert_eq!(read(&crate::loop_result(false)), Record::Loop { ok: false });
        assert_eq!(
            read(&crate::error("embedded blob rejected")),
            Record::Error("embedded blob rejected".into())
        );
        assert_eq!(read(&crate::done()), Record::Done);
    }

    #[test]
    fn round_trip_the_board_lines() {
        assert_eq!(
            read(&crate::refused("CrcMismatch stored 0x1 computed 0x2")),
            Record::Refused("CrcMismatch stored 0x1 computed 0x2".into())
        );
        assert_eq!(
            read(&crate::cycles("worst_next", "sram", 131_000, u32::MAX)),
            Record::Cycles {
                scenario: "worst_next".into(),
                blob: "sram".into(),
                min: 131_000,
                max: u32::MAX
            }
        );
        assert_eq!(
            read(&crate::golden(2400, 0xdead_beef)),
            Record::Golden {
                rows: 2400,
                crc: 0xdead_beef
            }
        );
        for (worst, mean) in [(Some(140_000), Some(52_000)), (None, None)] {
            let s = Second {
                n: 3,
                steps: 300,
                nominal: 250,
                degraded: 40,
                unreliable: 10,
                misses: 2,
                events: 4,
                worst,
                mean,
                stack: 5120,
            };
            assert_eq!(read(&crate::second(&s)), Record::Second(s));
        }
        assert_eq!(
            text(&crate::second(&Second::default())),
            "second 0 steps 0 nominal 0 degraded 0 unreliable 0 misses 0 events 0 worst none mean none stack 0 \n"
        );
        assert_eq!(parse_line(text(&crate::info("clock 168 MHz"))), Ok(None));
        assert!(parse_line("second 1 steps 300 nominal x").is_err());
        assert!(parse_line("second 1 steps 1 nominal 1 degraded 0 unreliable 0 misses 0 events 0 worst zero mean none stack 1").is_err());
        assert!(parse_line("golden rows 10 crc 12").is_err());
        assert!(parse_line("cycles nominal flash 1").is_err());
    }

    #[test]
    fn the_digest_is_crc32_iso_hdlc() {
        // The check value of CRC-32/ISO-HDLC: "123456789" gives 0xCBF43926.
        let mut l = Line::new();
        l.s("123456789");
        let mut d = crate::Digest::new();
        d.add(&l);
        assert_eq!(d.value(), 0xCBF4_3926);
        assert_eq!(crate::Digest::new().value(), 0);
    }

    #[test]
    fn round_trip_estimate_bits() {
        let e = estimate();
        let Record::Estimate(r) = read(&crate::estimate("two_faults", &e)) else {
            panic!("not an estimate");
        };
        assert_eq!(r.scenario, "two_faults");
        assert_eq!(r.status, e.status);
        assert_eq!(
            (r.stage, r.faulty, r.invalid, r.stale, r.evaluations),
            (3, 0x24, 0x10, 0x80, 210)
        );
        let bits = |v: [f32; 6]| v.map(f32::to_bits);
        assert_eq!(bits(r.pose), bits(e.pose));
        assert_eq!(bits(r.std), bits(e.std));
        assert_eq!(bits(r.test_ratio), bits(e.test_ratio));
        for (d, p) in r.readable.iter().zip(e.pose) {
            assert!((d - f64::from(p)).abs() <= 5e-5, "{d} vs {p}");
        }
        for s in [Status::Nominal, Status::Unreliable] {
            let e = Estimate { status: s, ..e };
            let Some(Record::Estimate(r)) = parse_line(text(&crate::estimate("x", &e))).unwrap()
            else {
                panic!("not an estimate");
            };
            assert_eq!(r.status, s);
        }
    }

    #[test]
    fn exact_text_of_the_lines() {
        // What scripts/mcu-check.sh greps and what docs/mcu.md shows.
        assert_eq!(
            text(&crate::blob(8, 0xab)),
            "blob 8 bytes at 0x000000ab ok\n"
        );
        assert_eq!(
            text(&crate::scenario("nominal", 24238, 24300, 60)),
            "scenario nominal insns 24238 ticks 24300 60 \n"
        );
        assert_eq!(text(&crate::loop_result(true)), "loop ok\n");
        assert_eq!(text(&crate::done()), "done\n");
        let mut l = Line::new();
        l.fix(-1.5)
            .fix(0.00004)
            .fix(f32::NAN)
            .fix(f32::NEG_INFINITY);
        assert_eq!(text(&l), "-1.5000 0.0000 nan -inf ");
    }

    #[test]
    fn full_line_drops_bytes() {
        let mut l = Line::new();
        for _ in 0..crate::LINE_CAPACITY + 10 {
            l.byte(b'x');
        }
        assert_eq!(l.bytes().len(), crate::LINE_CAPACITY);
    }

    #[test]
    fn other_lines_are_not_records() {
        assert_eq!(parse_line("").unwrap(), None);
        assert_eq!(parse_line("   ").unwrap(), None);
        assert_eq!(parse_line("qemu-system-arm: warning").unwrap(), None);
        assert_eq!(parse_line("scenarios are fine").unwrap(), None);
    }

    #[test]
    fn malformed_lines_are_errors() {
        let full = text(&crate::estimate("nominal", &estimate())).to_string();
        let words: std::vec::Vec<&str> = full.split_whitespace().collect();
        // Every truncation of every kind is an error, not a panic.
        for line in [
            full.clone(),
            text(&crate::blob(1, 2)).to_string(),
            text(&crate::scenario("a", 1, 2, 3)).to_string(),
            text(&crate::sizes(&Sizes::default())).to_string(),
            text(&crate::stack("a", 1)).to_string(),
            text(&crate::loop_result(true)).to_string(),
        ] {
            let w: std::vec::Vec<&str> = line.split_whitespace().collect();
            for n in 1..w.len() {
                let cut = w[..n].join(" ");
                assert!(parse_line(&cut).is_err(), "{cut:?} parsed");
            }
        }
        assert!(words.len() > 40);
        let bad = [
            "scenario nominal insns x ticks 1 2",
            "scenario nominal insns -1 ticks 1 2",
            "scenario nominal instructions 5 ticks 1 2",
            "scenario nominal insns 5 ticks 1 2 3",
            "stack nominal 99999999999",
            "blob 8 bytes at 0xzz ok",
            "blob 8 bytes at ab ok",
            "sizes estimator 1 modelset 2 estimate 3 peak_stack 4",
            "sizes modelset 2 estimator 1 estimate 3 peak_stack 4 test_data 5",
            "loop maybe",
            "done now",
        ];
        for line in bad {
            assert!(parse_line(line).is_err(), "{line:?} parsed");
        }
        let swap = |from: &str, to: &str| full.replacen(from, to, 1);
        assert!(matches!(
            parse_line(&swap("status degraded", "status broken")),
            Err(ParseError::Expected { .. })
        ));
        assert!(matches!(
            parse_line(&swap("faulty 0x00000024", "faulty 0x00000124")),
            Err(ParseError::Number { .. })
        ));
        assert!(matches!(
            parse_line(&swap("stage 3", "stage 300")),
            Err(ParseError::Number { .. })
        ));
        assert!(matches!(
            parse_line(&std::format!("{} extra", full.trim_end())),
            Err(ParseError::Trailing { .. })
        ));
        let e = parse_line("scenario nominal insns").unwrap_err();
        assert_eq!(
            e.to_string(),
            "`scenario` line ends before its field `insns`"
        );
    }
}
