//! The board firmware's checks (`firmware/board`, run by scripts/board-check.sh):
//!
//! - `stream --csv stream.csv --out golden.bin`: the stream the firmware replays from flash,
//!   as rows of eight little-endian f32, read with neck-io as every host tool reads it;
//! - `board --models models.bin --stream stream.csv --run uart.txt`: what the firmware printed
//!   over its USART under QEMU against a host run: every `estimate golden` row bit for bit,
//!   every `golden` digest, the bench's SRAM estimates equal to its flash ones, the `second`
//!   reports; with `--refused`, that the blob was refused and no estimate came out;
//! - `board-budget`: the ELF's flash (without MODELS), RAM and stack against budget.toml;
//! - `beside --log board.log --cycles cycles.txt`: a bench log captured on a board (probe-rs
//!   or the USART) beside the cycle model's estimates of the same scenarios.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use estimator_core::{Config, Estimator};
use neck_io::{ReadOptions, StreamReader};
use qemu_protocol::parse::{parse_line, EstimateLine, Record};
use qemu_protocol::{Digest, Second};

use crate::budget::parse_budget;
use crate::error::{read_text, Error, Result};
use crate::host::Blob;

/// The board's loop rate (firmware/board/src/lib.rs `LOOP_HZ`).
pub const LOOP_HZ: u32 = 300;

/// The firmware's estimator configuration (firmware/board/src/lib.rs `config`), the same
/// expression.
fn config() -> Config {
    Config::default()
        .with_sample_period_s(1.0 / LOOP_HZ as f32)
        .unwrap_or_default()
}

fn board(what: impl Into<String>) -> Error {
    Error::Board(what.into())
}

/// Reads a sensor stream with neck-io.
fn read_stream(path: &Path) -> Result<Vec<[f32; 8]>> {
    let mut reader = StreamReader::open(path, &ReadOptions::default())?;
    let mut rows = Vec::new();
    let mut r = [0f32; 8];
    while reader.next_row(&mut r)?.is_some() {
        rows.push(r);
    }
    if rows.is_empty() {
        return Err(Error::EmptyStream(path.to_path_buf()));
    }
    Ok(rows)
}

/// Arguments of `stream`.
#[derive(Debug, clap::Args)]
pub struct StreamArgs {
    /// The sensor stream CSV (tests/golden/stream.csv).
    #[arg(long)]
    csv: PathBuf,
    /// The binary the firmware embeds (firmware/board/golden.bin).
    #[arg(long)]
    out: PathBuf,
}

/// Runs `stream`.
pub fn stream(a: &StreamArgs) -> Result<()> {
    let rows = read_stream(&a.csv)?;
    let bytes: Vec<u8> = rows
        .iter()
        .flatten()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    std::fs::write(&a.out, &bytes).map_err(|source| Error::Io {
        path: a.out.clone(),
        source,
    })?;
    println!(
        "{}: {} rows of l1..l8 ({} bytes)",
        a.out.display(),
        rows.len(),
        bytes.len()
    );
    Ok(())
}

/// Arguments of `board`.
#[derive(Debug, clap::Args)]
pub struct BoardArgs {
    /// The blob QEMU loaded into the MODELS region.
    #[arg(long)]
    models: PathBuf,
    /// The stream the firmware replays (tests/golden/stream.csv).
    #[arg(long)]
    stream: PathBuf,
    /// What the firmware printed over USART2.
    #[arg(long)]
    run: PathBuf,
    /// The blob must have been refused: no estimate at all.
    #[arg(long)]
    refused: bool,
    /// At least this many `second` reports.
    #[arg(long, default_value_t = 0)]
    seconds: usize,
    /// At least this many `golden` digests.
    #[arg(long, default_value_t = 1)]
    digests: usize,
}

/// What the firmware printed, by kind.
#[derive(Debug, Default)]
struct Printed {
    blob: bool,
    refused: Vec<String>,
    errors: Vec<String>,
    golden_rows: Vec<EstimateLine>,
    estimates: HashMap<String, EstimateLine>,
    digests: Vec<(u32, u32)>,
    seconds: Vec<Second>,
    done: bool,
}

fn read_printed(path: &Path) -> Result<Printed> {
    let text = read_text(path)?;
    let mut p = Printed::default();
    for (i, line) in text.lines().enumerate() {
        let record = parse_line(line).map_err(|source| Error::RunLine {
            path: path.to_path_buf(),
            line: i + 1,
            source,
        })?;
        match record {
            Some(Record::Blob { .. }) => p.blob = true,
            Some(Record::Refused(r)) => p.refused.push(r),
            Some(Record::Error(e)) => p.errors.push(e),
            Some(Record::Estimate(e)) if e.scenario == "golden" => p.golden_rows.push(e),
            Some(Record::Estimate(e)) => {
                p.estimates.insert(e.scenario.clone(), e);
            }
            Some(Record::Golden { rows, crc }) => p.digests.push((rows, crc)),
            Some(Record::Second(s)) => p.seconds.push(s),
            Some(Record::Done) => p.done = true,
            _ => {}
        }
    }
    Ok(p)
}

/// Every printed field of two estimates, bits of the floats included.
fn same(a: &EstimateLine, b: &EstimateLine) -> bool {
    let bits = |v: &[f32; 6]| v.map(f32::to_bits);
    (
        a.status,
        a.stage,
        a.faulty,
        a.invalid,
        a.stale,
        a.evaluations,
    ) == (
        b.status,
        b.stage,
        b.faulty,
        b.invalid,
        b.stale,
        b.evaluations,
    ) && bits(&a.pose) == bits(&b.pose)
        && bits(&a.std) == bits(&b.std)
        && bits(&a.test_ratio) == bits(&b.test_ratio)
}

/// The host's run of the stream: each row's estimate as the firmware prints it, and the
/// digest of those lines.
fn host_golden(models: &Path, rows: &[[f32; 8]]) -> Result<(Vec<EstimateLine>, u32)> {
    let blob = Blob::read(models)?;
    let set = blob.model_set(models)?;
    let mut est = Estimator::with_config(&set, config());
    let mut digest = Digest::new();
    let mut lines = Vec::with_capacity(rows.len());
    for r in rows {
        let e = est.step(r);
        while est.pop_event().is_some() {}
        let l = qemu_protocol::estimate("golden", &e);
        digest.add(&l);
        let text = String::from_utf8_lossy(l.bytes()).into_owned();
        match parse_line(&text) {
            Ok(Some(Record::Estimate(q))) => lines.push(q),
            _ => return Err(board("the host's estimate line does not parse")),
        }
    }
    Ok((lines, digest.value()))
}

/// Runs `board`.
pub fn check(a: &BoardArgs) -> Result<()> {
    let p = read_printed(&a.run)?;
    if let Some(e) = p.errors.first() {
        return Err(Error::Image(e.clone()));
    }
    if a.refused {
        let Some(reason) = p.refused.first() else {
            return Err(board("the blob was not refused"));
        };
        let estimates = p.golden_rows.len() + p.estimates.len() + p.digests.len();
        let stepped: u32 = p.seconds.iter().map(|s| s.steps).sum();
        if p.blob || estimates > 0 || stepped > 0 {
            return Err(board(format!(
                "blob refused ({reason}) but {estimates} estimates and {stepped} steps"
            )));
        }
        println!(
            "blob refused at boot: {reason} ({} times); no estimate, no step",
            p.refused.len()
        );
        return Ok(());
    }
    if let Some(r) = p.refused.first() {
        return Err(board(format!("the blob was refused: {r}")));
    }
    if !p.blob {
        return Err(board("no `blob` line: the firmware did not accept a blob"));
    }
    let rows = read_stream(&a.stream)?;
    let (host, crc) = host_golden(&a.models, &rows)?;
    if !p.golden_rows.is_empty() {
        if p.golden_rows.len() != host.len() {
            return Err(board(format!(
                "{} golden estimates printed, the stream has {} rows",
                p.golden_rows.len(),
                host.len()
            )));
        }
        if let Some(i) = (0..host.len()).find(|&i| !same(&p.golden_rows[i], &host[i])) {
            return Err(board(format!(
                "golden row {i}: firmware {:?}, host {:?}",
                p.golden_rows[i], host[i]
            )));
        }
        println!(
            "golden stream: {} rows, every estimate bit-identical to the host's (status, stage, masks, evaluations, pose, std, ratios)",
            host.len()
        );
    }
    if p.digests.len() < a.digests {
        return Err(board(format!(
            "{} golden digests printed, at least {} expected",
            p.digests.len(),
            a.digests
        )));
    }
    for &(n, c) in &p.digests {
        if (n as usize, c) != (host.len(), crc) {
            return Err(board(format!(
                "golden digest: firmware {n} rows crc {c:#010x}, host {} rows crc {crc:#010x}",
                host.len()
            )));
        }
    }
    println!(
        "golden digests: {} of {} rows, crc {crc:#010x} = the host's",
        p.digests.len(),
        host.len()
    );
    let mut sram = 0;
    for (name, e) in &p.estimates {
        if let Some(flash) = name.strip_prefix("sram:") {
            let f = p
                .estimates
                .get(flash)
                .ok_or_else(|| board(format!("{name} without {flash}")))?;
            if !same(e, f) {
                return Err(board(format!(
                    "{flash}: the estimate from the SRAM copy differs from flash's"
                )));
            }
            sram += 1;
        }
    }
    if sram > 0 {
        println!("bench: {sram} scenarios, the SRAM copy's estimates = flash's, bit for bit");
    }
    if p.seconds.len() < a.seconds {
        return Err(board(format!(
            "{} `second` reports, at least {} expected",
            p.seconds.len(),
            a.seconds
        )));
    }
    for s in &p.seconds {
        let status = s.nominal + s.degraded + s.unreliable;
        if s.steps != LOOP_HZ || status != s.steps {
            return Err(board(format!(
                "second {}: {} steps, {status} statuses (expected {LOOP_HZ})",
                s.n, s.steps
            )));
        }
    }
    if let Some(last) = p.seconds.last() {
        let show = |c: Option<u32>| c.map_or("none".to_string(), |c| c.to_string());
        println!(
            "loop: {} second reports of {LOOP_HZ} steps; last: nominal {} degraded {} unreliable {}, misses {}, events {}, cycles worst {} mean {}, stack high-water {} B",
            p.seconds.len(),
            last.nominal,
            last.degraded,
            last.unreliable,
            last.misses,
            last.events,
            show(last.worst),
            show(last.mean),
            last.stack
        );
    }
    Ok(())
}

/// Arguments of `board-budget`.
#[derive(Debug, clap::Args)]
pub struct BudgetArgs {
    /// firmware/board/budget.toml.
    #[arg(long)]
    budget: PathBuf,
    /// `arm-none-eabi-size -A -x` of the firmware ELF.
    #[arg(long)]
    size: PathBuf,
    /// The firmware's USART output under QEMU (its `second` lines: stack high-water mark).
    #[arg(long)]
    run: PathBuf,
    /// The bench's USART output under QEMU (its `sizes` line: step stack, state).
    #[arg(long)]
    bench: PathBuf,
}

/// Sections of `size -A -x`: name, size, address.
fn sections(text: &str) -> Vec<(String, u64, u64)> {
    let hex = |s: &str| u64::from_str_radix(s.trim_start_matches("0x"), 16).ok();
    text.lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            match f.as_slice() {
                [name, size, addr] if name.starts_with('.') => {
                    Some((name.to_string(), hex(size)?, hex(addr)?))
                }
                _ => None,
            }
        })
        .collect()
}

/// Runs `board-budget`.
pub fn budget(a: &BudgetArgs) -> Result<()> {
    const FLASH: std::ops::Range<u64> = 0x0800_0000..0x080E_0000;
    const MODELS: std::ops::Range<u64> = 0x080E_0000..0x0810_0000;
    const RAM: std::ops::Range<u64> = 0x2000_0000..0x2002_0000;
    let limits = parse_budget(&read_text(&a.budget)?)?;
    let secs = sections(&read_text(&a.size)?);
    let sum = |r: &std::ops::Range<u64>| -> u64 {
        secs.iter()
            .filter(|(_, size, addr)| *size > 0 && r.contains(addr))
            .map(|(_, size, _)| size)
            .sum()
    };
    let data = secs
        .iter()
        .filter(|(n, ..)| n == ".data")
        .map(|(_, s, _)| s)
        .sum::<u64>();
    let run = read_printed(&a.run)?;
    let bench = read_text(&a.bench)?;
    let sizes = bench
        .lines()
        .find_map(|l| match parse_line(l) {
            Ok(Some(Record::Sizes(s))) => Some(s),
            _ => None,
        })
        .ok_or_else(|| board("the bench printed no `sizes` line"))?;
    let figures = [
        // .data's initial values are in flash too (its load address).
        ("flash.firmware", sum(&FLASH) + data),
        ("flash.models", sum(&MODELS)),
        ("ram.static", sum(&RAM)),
        (
            "ram.stack_high_water",
            run.seconds
                .iter()
                .map(|s| u64::from(s.stack))
                .max()
                .unwrap_or(u64::MAX),
        ),
        ("step.stack", u64::from(sizes.peak_stack)),
        ("step.state", u64::from(sizes.estimator)),
    ];
    println!("{:<24} {:>9} {:>9}", "figure", "measured", "budget");
    let mut over = Vec::new();
    let mut pending_over = Vec::new();
    for &(k, v) in &figures {
        let pending = limits.get(format!("pending.{k}").as_str()).copied();
        match (limits.get(k).copied(), pending) {
            (Some(l), _) => {
                println!(
                    "{k:<24} {v:>9} {l:>9}{}",
                    if v > l { "  OVER BUDGET" } else { "" }
                );
                if v > l {
                    over.push(k.to_string());
                }
            }
            (None, Some(l)) => {
                println!(
                    "{k:<24} {v:>9} {l:>9}  pending{}",
                    if v > l {
                        ": over, not enforced yet"
                    } else {
                        ""
                    }
                );
                if v > l {
                    pending_over.push(k.to_string());
                }
            }
            (None, None) => {
                println!("{k:<24} {v:>9}         -  NO BUDGET");
                over.push(k.to_string());
            }
        }
    }
    for k in limits.keys() {
        let k = k.strip_prefix("pending.").unwrap_or(k);
        if !figures.iter().any(|(f, _)| *f == k) {
            return Err(Error::UnknownFigure(k.to_string()));
        }
    }
    if !pending_over.is_empty() {
        println!(
            "pending limits exceeded (reported, not enforced; budget.toml says why): {}",
            pending_over.join(", ")
        );
    }
    if over.is_empty() {
        println!("all board figures within budget");
        Ok(())
    } else {
        Err(Error::OverBudget(over))
    }
}

/// Arguments of `beside`.
#[derive(Debug, clap::Args)]
pub struct BesideArgs {
    /// A bench log captured on a board: probe-rs's defmt output or the USART's lines (its
    /// `cycles` records, wherever they start on a line).
    #[arg(long)]
    log: PathBuf,
    /// The cycle model's estimates (`host-check trace --cycles`, scripts/mcu-check.sh's
    /// firmware/qemu/target/mcu/cycles.txt).
    #[arg(long)]
    cycles: PathBuf,
}

/// The `cycles` records of a captured log, wherever they start on a line (probe-rs puts a
/// level and location around defmt's text): (scenario, blob) → (min, max).
fn measured_cycles(log: &str) -> HashMap<(String, String), (u32, u32)> {
    let mut measured = HashMap::new();
    for line in log.lines() {
        let Some(at) = line.find("cycles ") else {
            continue;
        };
        if let Ok(Some(Record::Cycles {
            scenario,
            blob,
            min,
            max,
        })) = parse_line(&line[at..])
        {
            measured.insert((scenario, blob), (min, max));
        }
    }
    measured
}

/// Runs `beside`.
pub fn beside(a: &BesideArgs) -> Result<()> {
    let measured = measured_cycles(&read_text(&a.log)?);
    if measured.is_empty() {
        return Err(board(format!(
            "{}: no `cycles` lines (a bench log from a board with a cycle counter)",
            a.log.display()
        )));
    }
    let model = read_text(&a.cycles)?;
    println!(
        "{:<15} {:>12} {:>12} {:>12} {:>12}  (min over the repetitions; model: host-check trace --cycles)",
        "scenario", "board flash", "model flash", "board sram", "model 0 ws"
    );
    for l in model.lines() {
        let f: Vec<&str> = l.split_whitespace().collect();
        let ["cycles", name, _insns, zero, flash] = f.as_slice() else {
            continue;
        };
        let got = |b: &str| {
            measured
                .get(&(name.to_string(), b.to_string()))
                .map_or("-".to_string(), |c| c.0.to_string())
        };
        println!(
            "{name:<15} {:>12} {flash:>12} {:>12} {zero:>12}",
            got("flash"),
            got("sram")
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use estimator_core::{Estimate, Status};

    fn estimate_line(e: &Estimate, name: &str) -> EstimateLine {
        let l = qemu_protocol::estimate(name, e);
        match parse_line(std::str::from_utf8(l.bytes()).unwrap()) {
            Ok(Some(Record::Estimate(q))) => q,
            other => panic!("{other:?}"),
        }
    }

    fn estimate() -> Estimate {
        Estimate {
            pose: [1.0, 2.0, 300.0, 4.0, 5.0, 6.0],
            std: [0.1; 6],
            faulty: 0x04,
            invalid: 0x04,
            stale: 0,
            saturated: 0,
            stage: 2,
            status: Status::Degraded,
            test_ratio: [0.5; 6],
            hypothesis_score: [0.0; 8],
            influence_score: 0.0,
            step_score: 0.0,
            search_stage: 0,
            parity_ratio: 0.0,
            reset_count: 0,
            sample: 0,
            evaluations: 28,
        }
    }

    #[test]
    fn estimates_compare_bit_for_bit() {
        let e = estimate();
        let a = estimate_line(&e, "golden");
        assert!(same(&a, &estimate_line(&e, "golden")));
        let mut f = estimate();
        f.pose[2] = f32::from_bits(300f32.to_bits() + 1);
        assert!(!same(&a, &estimate_line(&f, "golden")));
        let mut f = estimate();
        f.std[0] = -0.1;
        assert!(!same(&a, &estimate_line(&f, "golden")));
        let mut f = estimate();
        f.stale = 1;
        assert!(!same(&a, &estimate_line(&f, "golden")));
    }

    #[test]
    fn size_sections_are_read_in_hex() {
        let text = "target/neck-pose-board  :\nsection               size         addr\n\
                    .vector_table        0x188    0x8000000\n.text              0x1e6f0    0x8000188\n\
                    .data                 0x38   0x2001fbb0\n.defmt                 0xe          0x0\n\
                    Total             0x22541b\n";
        let s = sections(text);
        assert_eq!(s.len(), 4);
        assert_eq!(s[1], (".text".to_string(), 0x1e6f0, 0x0800_0188));
        assert_eq!(s[2], (".data".to_string(), 0x38, 0x2001_fbb0));
    }

    #[test]
    fn cycles_are_found_in_a_probe_rs_log() {
        let log = "0.000123 INFO  info clock 168000000 Hz from the HSE crystal through the PLL\n\
                   0.5 INFO  cycles nominal flash 52100 52380\n\
                   └─ neck_pose_board::out::{impl#0}::defmt @ src/out.rs:57\n\
                   cycles nominal sram 45800 45810 \n\
                   0.6 INFO  cycles worst flash 1 2 3\n";
        let m = measured_cycles(log);
        assert_eq!(m.len(), 2);
        assert_eq!(m[&("nominal".into(), "flash".into())], (52100, 52380));
        assert_eq!(m[&("nominal".into(), "sram".into())], (45800, 45810));
    }

    #[test]
    fn a_refused_run_is_read() {
        let dir = std::env::temp_dir().join(format!("host-check-board-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("uart.txt");
        let text: String = [
            qemu_protocol::info("clock 16000000 Hz"),
            qemu_protocol::refused("crc mismatch -> no estimates"),
            qemu_protocol::refused("crc mismatch -> no estimates"),
        ]
        .iter()
        .map(|l| String::from_utf8_lossy(l.bytes()).into_owned())
        .collect();
        std::fs::write(&p, text).unwrap();
        let r = read_printed(&p).unwrap();
        assert_eq!(r.refused.len(), 2);
        assert!(!r.blob && r.golden_rows.is_empty() && r.digests.is_empty());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
