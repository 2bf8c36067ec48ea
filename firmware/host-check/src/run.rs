//! The image's output (`run.txt`), read with qemu-protocol's parser into what the checks use.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use qemu_protocol::parse::{parse_line, EstimateLine, Record};
use qemu_protocol::Sizes;

use crate::error::{read_text, Error, Result};

/// What the image printed.
#[derive(Debug, Default)]
pub struct Run {
    /// Instructions per scenario.
    pub insns: BTreeMap<String, u64>,
    /// Scenario names in the order the image ran them.
    pub order: Vec<String>,
    /// The estimate of each scenario's step.
    pub estimates: HashMap<String, EstimateLine>,
    /// Peak stack per scenario.
    pub stack: HashMap<String, u64>,
    /// The `sizes` line.
    pub sizes: Option<Sizes>,
    /// `loop ok` was printed.
    pub loop_ok: bool,
}

impl Run {
    /// Reads the image's output from `path`.
    pub fn read(path: &Path) -> Result<Run> {
        Run::parse(&read_text(path)?, path)
    }

    /// Parses the image's output (`path` names it in errors). Fails on a malformed line, an
    /// `error` line, or a run without its `done` line.
    pub fn parse(text: &str, path: &Path) -> Result<Run> {
        let mut r = Run::default();
        let mut done = false;
        for (i, line) in text.lines().enumerate() {
            let record = parse_line(line).map_err(|source| Error::RunLine {
                path: path.to_path_buf(),
                line: i + 1,
                source,
            })?;
            match record {
                Some(Record::Scenario(s)) => {
                    r.order.push(s.scenario.clone());
                    r.insns.insert(s.scenario, u64::from(s.insns));
                }
                Some(Record::Estimate(e)) => {
                    r.estimates.insert(e.scenario.clone(), e);
                }
                Some(Record::Stack { scenario, bytes }) => {
                    r.stack.insert(scenario, u64::from(bytes));
                }
                Some(Record::Sizes(s)) => r.sizes = Some(s),
                Some(Record::Loop { ok }) => r.loop_ok = ok,
                Some(Record::Error(message)) => return Err(Error::Image(message)),
                Some(Record::Done) => done = true,
                Some(
                    Record::Blob { .. }
                    | Record::Refused(_)
                    | Record::Cycles { .. }
                    | Record::Golden { .. }
                    | Record::Second(_),
                )
                | None => {}
            }
        }
        if done {
            Ok(r)
        } else {
            Err(Error::Unfinished(path.to_path_buf()))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use qemu_protocol as line;

    fn text(lines: &[line::Line]) -> String {
        lines
            .iter()
            .map(|l| std::str::from_utf8(l.bytes()).unwrap())
            .collect()
    }

    #[test]
    fn reads_what_the_image_writes() {
        let sizes = Sizes {
            estimator: 1992,
            modelset: 1144,
            estimate: 128,
            peak_stack: 4304,
            test_data: 2315,
        };
        let t = text(&[
            line::blob(90600, 0x12b28),
            line::stack("nominal", 4144),
            line::scenario("nominal", 24238, 137331, 16140),
            line::stack("worst", 4304),
            line::scenario("worst", 108197, 557125, 16141),
            line::sizes(&sizes),
            line::loop_result(true),
            line::done(),
        ]);
        let r = Run::parse(&t, Path::new("run.txt")).unwrap();
        assert_eq!(r.order, ["nominal", "worst"]);
        assert_eq!(r.insns["worst"], 108197);
        assert_eq!(r.stack["worst"], 4304);
        assert_eq!(r.sizes, Some(sizes));
        assert!(r.loop_ok);
    }

    #[test]
    fn unfinished_error_and_malformed_runs_fail() {
        let p = Path::new("run.txt");
        let t = text(&[line::scenario("nominal", 1, 2, 3)]);
        assert!(matches!(Run::parse(&t, p), Err(Error::Unfinished(_))));
        let t = text(&[line::error("panic"), line::done()]);
        assert!(matches!(Run::parse(&t, p), Err(Error::Image(m)) if m == "panic"));
        let e =
            Run::parse("blob 1 bytes at 0x0 ok\nscenario nominal insns\ndone\n", p).unwrap_err();
        assert!(matches!(e, Error::RunLine { line: 2, .. }), "{e}");
        assert!(e.to_string().starts_with("run.txt: line 2: "), "{e}");
    }
}
