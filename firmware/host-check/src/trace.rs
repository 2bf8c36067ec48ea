//! `host-check trace --run run.txt [--elf ELF --profile NAME] [--cycles OUT]`, QEMU's
//! `-singlestep -d nochain,exec[,cpu]` log on stdin: recounts the instructions of every
//! `bench_start`…`bench_end` window and checks them against the image's SysTick counts;
//! optionally, where one scenario's instructions go, per function (addr2line); with
//! `--cycles`, prices every executed instruction with the cycle model of [`crate::cycles`]
//! (the disassembly from `arm-none-eabi-objdump -d`, the data addresses from the `cpu`
//! register dumps) and writes the estimated cycles per scenario for `host-check budget`.

use std::collections::{BTreeMap, HashMap};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::cycles::{self, Insn, Kind, Model};
use crate::error::{Error, Result};
use crate::run::Run;

/// Clock of the cycle figures' times (an STM32F4 at its maximum).
const MHZ: f64 = 168.0;
/// The control period the shares are of (300 Hz).
const PERIOD_US: f64 = 1e6 / 300.0;

/// Arguments of `trace`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The image's output of the same build under `-icount` (run.txt).
    #[arg(long)]
    run: PathBuf,
    /// The image (for `--profile`).
    #[arg(long)]
    elf: Option<PathBuf>,
    /// Scenario whose instructions to attribute to functions (needs `--elf`; environment:
    /// HOST_CHECK_TOP = rows shown, HOST_CHECK_PCS = file for the per-address counts).
    #[arg(long)]
    profile: Option<String>,
    /// Estimate the cycles of every window (needs `--elf` and the trace with `-d
    /// nochain,exec,cpu`) and write them to this file (`cycles NAME INSNS ZERO_WS FLASH`).
    #[arg(long)]
    cycles: Option<PathBuf>,
    /// The board's bench (firmware/board): its scenarios are its flash `stack` lines, there
    /// are no SysTick counts to agree with, and reading stops after its traced windows.
    #[arg(long)]
    board: bool,
}

/// The board bench's scenarios, in the order it ran them (its `stack` lines of the flash
/// pass: names without a `sram:` prefix).
fn board_names(path: &Path) -> Result<Vec<String>> {
    let text = crate::error::read_text(path)?;
    Ok(text
        .lines()
        .filter_map(|l| match qemu_protocol::parse::parse_line(l) {
            Ok(Some(qemu_protocol::parse::Record::Stack { scenario, .. }))
                if !scenario.contains(':') =>
            {
                Some(scenario)
            }
            _ => None,
        })
        .collect())
}

/// Instructions executed per address.
type Hist = HashMap<u32, u64>;

/// One line of QEMU's exec log, `Trace 0: 0x7f.. [cs_base/pc/flags/cflags] symbol` (one per
/// executed translation block, one instruction each with -singlestep): the pc and the symbol.
/// `None` for other lines.
fn parse_trace_line(line: &str) -> Result<Option<(u32, &str)>> {
    let Some(rest) = line.strip_prefix("Trace ") else {
        return Ok(None);
    };
    let (Some(open), Some(close)) = (rest.find('['), rest.find(']')) else {
        return Ok(None);
    };
    let Some(pc) = rest
        .get(open + 1..close)
        .and_then(|fields| fields.split('/').nth(1))
    else {
        return Ok(None);
    };
    let pc = u32::from_str_radix(pc, 16).map_err(|_| Error::TraceLine(line.to_string()))?;
    let sym = rest.get(close + 1..).unwrap_or("").trim();
    Ok(Some((pc, sym)))
}

/// Kinds of instruction, for the cycle breakdown.
const KINDS: usize = Kind::Nop as usize + 1;

/// Cycle figures of one window: both memory cases, and per kind of instruction
/// (count, zero-wait cycles, flash cycles).
#[derive(Clone, Debug, Default)]
struct Cycles {
    zero: u64,
    flash: u64,
    by_kind: [(u64, u64, u64); KINDS],
    agu: u64,
    fp_use: u64,
    pipelined: u64,
}

/// The cycle model's inputs while a trace is read: the decoded image, the registers of the
/// pending instruction (QEMU dumps them after its `Trace` line) and the model's state.
struct Pricer {
    insns: HashMap<u32, Insn>,
    unknown: HashMap<u32, String>,
    regs: [u32; 16],
    regs_seen: bool,
    model: Model,
}

/// The windows of a trace: instructions from `bench_start` (included) to `bench_end`
/// (excluded), their per-address counts and (with a [`Pricer`]) their cycles.
#[derive(Default)]
struct Windows {
    counts: Vec<u64>,
    hists: Vec<Hist>,
    cycles: Vec<Cycles>,
    open: Option<(u64, Hist, Cycles)>,
    pricer: Option<Pricer>,
    /// The last instruction of an open window, priced when the next pc is known.
    pending: Option<u32>,
}

impl Windows {
    fn feed(&mut self, line: &str) -> Result<()> {
        if self.pending.is_some() {
            if let Some(p) = &mut self.pricer {
                if cycles::parse_regs_line(line, &mut p.regs) {
                    p.regs_seen = true;
                    return Ok(());
                }
            }
        }
        let Some((pc, sym)) = parse_trace_line(line)? else {
            return Ok(());
        };
        if let Some(prev) = self.pending.take() {
            self.price(prev, pc)?;
        }
        if self.open.is_none() && sym == "bench_start" {
            self.open = Some((0, Hist::new(), Cycles::default()));
        }
        if sym == "bench_end" {
            if let Some((count, hist, cycles)) = self.open.take() {
                self.counts.push(count);
                self.hists.push(hist);
                self.cycles.push(cycles);
                return Ok(());
            }
        }
        if let Some((count, hist, _)) = &mut self.open {
            *count += 1;
            *hist.entry(pc).or_default() += 1;
            if self.pricer.is_some() {
                self.pending = Some(pc);
            }
        }
        Ok(())
    }

    /// Prices the instruction at `pc` of the open window, followed by `next_pc`.
    fn price(&mut self, pc: u32, next_pc: u32) -> Result<()> {
        let (Some(p), Some((_, _, c))) = (&mut self.pricer, &mut self.open) else {
            return Ok(());
        };
        let Some(insn) = p.insns.get(&pc) else {
            let what = p
                .unknown
                .get(&pc)
                .map_or("no instruction in the disassembly".to_string(), |m| {
                    format!("mnemonic `{m}` not in the cycle model")
                });
            return Err(Error::Unpriced { pc, what });
        };
        let priced = p.model.price(insn, pc, &p.regs, next_pc);
        c.zero += priced.zero;
        c.flash += priced.flash;
        let k = &mut c.by_kind[insn.kind as usize];
        k.0 += 1;
        k.1 += priced.zero;
        k.2 += priced.flash;
        c.agu += u64::from(priced.agu);
        c.fp_use += u64::from(priced.fp_use);
        c.pipelined += u64::from(priced.pipelined);
        Ok(())
    }
}

/// The image's instructions from `arm-none-eabi-objdump -d`.
fn load_pricer(elf: &Path) -> Result<Pricer> {
    let tool = "arm-none-eabi-objdump";
    let out = Command::new(tool)
        .arg("-d")
        .arg(elf)
        .output()
        .map_err(|source| Error::Tool { tool, source })?;
    if !out.status.success() {
        return Err(Error::Tool {
            tool,
            source: std::io::Error::other(String::from_utf8_lossy(&out.stderr).to_string()),
        });
    }
    Ok(pricer(&String::from_utf8_lossy(&out.stdout)))
}

/// A [`Pricer`] for the disassembly `text` (objdump's output).
fn pricer(text: &str) -> Pricer {
    let (insns, unknown) = cycles::disassembly(text);
    let unknown = unknown.into_iter().map(|(m, a)| (a, m)).collect();
    Pricer {
        insns,
        unknown,
        regs: [0; 16],
        regs_seen: false,
        model: Model::default(),
    }
}

/// Runs `trace`.
pub fn run(a: &Args) -> Result<()> {
    let run = Run::read(&a.run)?;
    let mut w = Windows::default();
    if a.cycles.is_some() {
        let elf = a.elf.as_ref().ok_or(Error::CyclesNeedElf)?;
        w.pricer = Some(load_pricer(elf)?);
    }
    let board = if a.board {
        Some(board_names(&a.run)?)
    } else {
        None
    };
    for line in std::io::stdin().lock().lines() {
        let line = line.map_err(|source| Error::Io {
            path: "<stdin>".into(),
            source,
        })?;
        w.feed(&line)?;
        if board
            .as_ref()
            .is_some_and(|n| w.open.is_none() && w.counts.len() == 2 * n.len())
        {
            break;
        }
    }
    // Per scenario, the image runs one step window then one empty window.
    let names = board.as_ref().unwrap_or(&run.order);
    if w.counts.len() != 2 * names.len() {
        return Err(Error::TraceWindows {
            windows: w.counts.len(),
            scenarios: names.len(),
        });
    }
    let mut all_ok = true;
    println!(
        "{:<15} {:>10} {:>10}  agree",
        "scenario", "SysTick", "trace"
    );
    for (name, pair) in names.iter().zip(w.counts.chunks_exact(2)) {
        let traced = pair[0].saturating_sub(pair[1]);
        // The board has no SysTick count: the trace's count stands alone.
        let systick = match board {
            Some(_) => traced,
            None => run.insns.get(name).copied().unwrap_or(0),
        };
        let ok = traced == systick;
        all_ok &= ok;
        println!(
            "{name:<15} {systick:>10} {traced:>10}  {}",
            if ok { "yes" } else { "NO" }
        );
    }
    if let Some(path) = &a.cycles {
        if !w.pricer.as_ref().is_some_and(|p| p.regs_seen) {
            return Err(Error::NoRegisters);
        }
        print_cycles(names, &w.counts, &w.cycles, path)?;
        if let Some(p) = &a.profile {
            if let Some(i) = names.iter().position(|n| n == p) {
                print_kinds(p, &w.cycles[2 * i], &w.cycles[2 * i + 1]);
            }
        }
    }
    if let (Some(p), Some(elf)) = (&a.profile, &a.elf) {
        let i = names
            .iter()
            .position(|n| n == p)
            .ok_or_else(|| Error::NoScenario(p.clone()))?;
        print_profile(p, &w.hists[2 * i], &w.hists[2 * i + 1], elf)?;
    }
    if all_ok {
        if board.is_some() {
            println!("board bench: every window traced (no SysTick count here: that column repeats the trace's)");
        } else {
            println!("the single-step trace of QEMU agrees with every SysTick count");
        }
        Ok(())
    } else {
        Err(Error::TraceDisagrees)
    }
}

/// The cycle table (step window minus empty window, per scenario), and the file for `budget`.
fn print_cycles(names: &[String], counts: &[u64], cycles: &[Cycles], path: &Path) -> Result<()> {
    println!(
        "\ncycle model (docs/mcu.md): zero wait states | flash (5 ws, ART data cache); at {MHZ} MHz, share of a 300 Hz period"
    );
    println!(
        "{:<15} {:>8} {:>9} {:>9} {:>8} {:>8} {:>6} {:>6}",
        "scenario", "insns", "cyc 0ws", "cyc flash", "us 0ws", "us flash", "% 0ws", "% fl"
    );
    let mut text = String::new();
    for (i, name) in names.iter().enumerate() {
        let insns = counts[2 * i].saturating_sub(counts[2 * i + 1]);
        let (s, e) = (&cycles[2 * i], &cycles[2 * i + 1]);
        let zero = s.zero.saturating_sub(e.zero);
        let flash = s.flash.saturating_sub(e.flash);
        let us = |c: u64| c as f64 / MHZ;
        println!(
            "{name:<15} {insns:>8} {zero:>9} {flash:>9} {:>8.1} {:>8.1} {:>6.1} {:>6.1}",
            us(zero),
            us(flash),
            100.0 * us(zero) / PERIOD_US,
            100.0 * us(flash) / PERIOD_US,
        );
        text.push_str(&format!("cycles {name} {insns} {zero} {flash}\n"));
    }
    neck_io::write_file(path, text.as_bytes(), &[])?;
    Ok(())
}

/// Where one scenario's cycles go, per kind of instruction (step minus empty window).
fn print_kinds(name: &str, step: &Cycles, empty: &Cycles) {
    const NAMES: [&str; KINDS] = [
        "ALU, shifts, multiplies",
        "compare, test",
        "UDIV/SDIV",
        "IT",
        "LDR (one register)",
        "STR (one register)",
        "LDRD/STRD",
        "LDM/STM/PUSH/POP",
        "branches",
        "TBB/TBH",
        "VLDR/VSTR",
        "VLDM/VSTM/VPUSH/VPOP",
        "VADD/VSUB/VMUL/VCVT/VABS/VNEG",
        "VMLA/VMLS/VFMA (3)",
        "VDIV/VSQRT (14)",
        "VMOV/VCMP/VMRS",
        "barriers",
        "NOP, BKPT",
    ];
    println!("\nwhere the cycles of `{name}` go, by kind of instruction:");
    println!(
        "  {:<32} {:>8} {:>9} {:>9}",
        "kind", "insns", "cyc 0ws", "cyc flash"
    );
    for (k, label) in NAMES.iter().enumerate() {
        let (n, z, f) = step.by_kind[k];
        let (en, ez, ef) = empty.by_kind[k];
        let n = n.saturating_sub(en);
        if n == 0 {
            continue;
        }
        println!(
            "  {label:<32} {n:>8} {:>9} {:>9}",
            z.saturating_sub(ez),
            f.saturating_sub(ef)
        );
    }
    println!(
        "  stalls: {} address-generation (+1), {} FP results used at once (+1); {} loads/stores pipelined after an LDR (-1)",
        step.agu.saturating_sub(empty.agu),
        step.fp_use.saturating_sub(empty.fp_use),
        step.pipelined.saturating_sub(empty.pipelined)
    );
}

/// Instructions per (innermost, inlined) function of one window, from addr2line.
fn print_profile(name: &str, step: &Hist, empty: &Hist, elf: &Path) -> Result<()> {
    let mut diff: Vec<(u32, i64)> = step
        .iter()
        .map(|(&pc, &n)| (pc, n as i64 - empty.get(&pc).copied().unwrap_or(0) as i64))
        .filter(|&(_, n)| n != 0)
        .collect();
    diff.sort();
    if let Ok(path) = std::env::var("HOST_CHECK_PCS") {
        // Per-address counts, for annotating a disassembly.
        let text: String = diff.iter().map(|(pc, n)| format!("{pc:x} {n}\n")).collect();
        neck_io::write_file(Path::new(&path), text.as_bytes(), &[elf])?;
    }
    let tool = "arm-none-eabi-addr2line";
    let err = |source| Error::Tool { tool, source };
    let mut child = Command::new(tool)
        .args(["-f", "-C", "-i", "-a", "-e"])
        .arg(elf)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .map_err(err)?;
    if let Some(mut w) = child.stdin.take() {
        for (pc, _) in &diff {
            writeln!(w, "{pc:#x}").map_err(err)?;
        }
    }
    let out = child.wait_with_output().map_err(err)?;
    let inner = innermost_functions(&String::from_utf8_lossy(&out.stdout));
    let mut by_fn: BTreeMap<String, i64> = BTreeMap::new();
    let mut total = 0;
    for (pc, n) in &diff {
        let f = inner.get(pc).cloned().unwrap_or_else(|| "?".into());
        *by_fn.entry(f).or_default() += n;
        total += n;
    }
    let mut v: Vec<_> = by_fn.into_iter().collect();
    v.sort_by_key(|(_, n)| -n);
    let top = std::env::var("HOST_CHECK_TOP")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(25);
    println!("\nwhere the instructions of `{name}` go ({total} in all), by innermost (inlined) function:");
    for (f, n) in v.iter().take(top) {
        println!(
            "  {n:>7}  {:>5.1}%  {f}",
            100.0 * *n as f64 / total.max(1) as f64
        );
    }
    Ok(())
}

/// `addr2line -f -C -i -a` output: per address a `0x…` line, then (function, file:line) pairs,
/// innermost first. Address → innermost function.
fn innermost_functions(text: &str) -> HashMap<u32, String> {
    let mut inner = HashMap::new();
    let mut lines = text.lines();
    while let Some(l) = lines.next() {
        if let Some(h) = l.strip_prefix("0x") {
            let pc = u32::from_str_radix(h, 16).ok();
            if let (Some(pc), Some(func), Some(_loc)) = (pc, lines.next(), lines.next()) {
                inner.insert(pc, simplify(func));
            }
        }
    }
    inner
}

/// Shortens a demangled name: drops the `::h<16 hex digits>` hash suffix.
fn simplify(f: &str) -> String {
    match f.rfind("::h") {
        Some(i)
            if f.len() - i == 19
                && f.get(i + 3..)
                    .is_some_and(|h| h.chars().all(|c| c.is_ascii_hexdigit())) =>
        {
            f.get(..i).unwrap_or(f).to_string()
        }
        _ => f.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trace_lines() {
        let l = "Trace 0: 0x7f3c40000100 [00000000/000004a2/00000000/ff200000] bench_start";
        assert_eq!(parse_trace_line(l).unwrap(), Some((0x4a2, "bench_start")));
        let l = "Trace 0: 0x7f3c40000100 [00000000/00010000/00000000/ff200000] ";
        assert_eq!(parse_trace_line(l).unwrap(), Some((0x10000, "")));
        assert_eq!(parse_trace_line("IN: main").unwrap(), None);
        assert_eq!(parse_trace_line("Trace 0: no brackets").unwrap(), None);
        assert_eq!(parse_trace_line("Trace ][").unwrap(), None);
        assert!(parse_trace_line("Trace 0: 0x1 [0/zz/0/0] f").is_err());
    }

    #[test]
    fn windows_count_from_start_to_end() {
        let t = |pc: u32, sym: &str| format!("Trace 0: 0x1 [0/{pc:x}/0/0] {sym}");
        let mut w = Windows::default();
        for l in [
            t(1, "main"),
            t(2, "bench_start"),
            t(3, "step"),
            t(3, "step"),
            t(4, "bench_end"),
            t(5, "main"),
            t(2, "bench_start"),
            t(4, "bench_end"),
        ] {
            w.feed(&l).unwrap();
        }
        assert_eq!(w.counts, [3, 1]);
        assert_eq!(w.hists[0][&3], 2);
    }

    #[test]
    fn windows_price_with_the_registers_after_each_trace_line() {
        let dis = "     100:\tf000 f800 \tbl\t200 <bench_start>\n\
                   \x20    200:\t4770      \tbx\tlr\n\
                   \x20    104:\ted90 0a00 \tvldr\ts0, [r0]\n\
                   \x20    108:\tdead      \tfrob\tr0\n";
        let t = |pc: u32, sym: &str| format!("Trace 0: 0x1 [0/{pc:x}/0/0] {sym}");
        let regs = "R00=00001000 R01=00000000 R02=00000000 R03=00000000\n\
                    R04=00000000 R05=00000000 R06=00000000 R07=00000000\n\
                    R08=00000000 R09=00000000 R10=00000000 R11=00000000\n\
                    R12=00000000 R13=20000000 R14=00000104 R15=00000000\n\
                    XPSR=61000000 -ZC- T handler";
        let mut w = Windows {
            pricer: Some(pricer(dis)),
            ..Windows::default()
        };
        // bench_start: bx lr (taken), vldr from flash (a miss, r0 = 0x1000), then bench_end
        for l in [
            t(0x200, "bench_start"),
            regs.into(),
            t(0x104, "main"),
            regs.into(),
            t(0x108, "bench_end"),
        ] {
            for line in l.lines() {
                w.feed(line).unwrap();
            }
        }
        assert_eq!(w.counts, [2]);
        let c = &w.cycles[0];
        assert_eq!(c.zero, (1 + cycles::P) + 2);
        assert_eq!(c.flash, c.zero + cycles::FLASH_WAIT);
        assert!(w.pricer.as_ref().unwrap().regs_seen);
        // an executed instruction the model does not know is an error naming it
        let mut w = Windows {
            pricer: Some(pricer(dis)),
            ..Windows::default()
        };
        w.feed(&t(0x200, "bench_start")).unwrap();
        w.feed(&t(0x108, "main")).unwrap();
        let e = w.feed(&t(0x10a, "main")).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cycle model: the instruction at 0x108: mnemonic `frob` not in the cycle model"
        );
    }

    #[test]
    fn addr2line_output() {
        let text = "0x000004a2\nestimator_core::estimator::Estimator::step::h0123456789abcdef\n/src/estimator.rs:10\n\
                    0x000004a4\n<f32 as core::ops::Mul>::mul\nlib.rs:3\nouter\nlib.rs:9\n0x000004a6\n";
        let m = innermost_functions(text);
        assert_eq!(m[&0x4a2], "estimator_core::estimator::Estimator::step");
        assert_eq!(m[&0x4a4], "<f32 as core::ops::Mul>::mul");
        assert_eq!(m.len(), 2);
        assert_eq!(simplify("f::hxyz"), "f::hxyz");
    }
}
