//! `host-check trace --run run.txt [--elf ELF --profile NAME]`, QEMU's
//! `-singlestep -d nochain,exec` log on stdin: recounts the instructions of every
//! `bench_start`…`bench_end` window and checks them against the image's SysTick counts;
//! optionally, where one scenario's instructions go, per function (addr2line).

use std::collections::{BTreeMap, HashMap};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use crate::error::{Error, Result};
use crate::run::Run;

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

/// The windows of a trace: instructions from `bench_start` (included) to `bench_end`
/// (excluded), and their per-address counts.
#[derive(Default)]
struct Windows {
    counts: Vec<u64>,
    hists: Vec<Hist>,
    open: Option<(u64, Hist)>,
}

impl Windows {
    fn feed(&mut self, line: &str) -> Result<()> {
        let Some((pc, sym)) = parse_trace_line(line)? else {
            return Ok(());
        };
        if self.open.is_none() && sym == "bench_start" {
            self.open = Some((0, Hist::new()));
        }
        if sym == "bench_end" {
            if let Some((count, hist)) = self.open.take() {
                self.counts.push(count);
                self.hists.push(hist);
                return Ok(());
            }
        }
        if let Some((count, hist)) = &mut self.open {
            *count += 1;
            *hist.entry(pc).or_default() += 1;
        }
        Ok(())
    }
}

/// Runs `trace`.
pub fn run(a: &Args) -> Result<()> {
    let run = Run::read(&a.run)?;
    let mut w = Windows::default();
    for line in std::io::stdin().lock().lines() {
        let line = line.map_err(|source| Error::Io {
            path: "<stdin>".into(),
            source,
        })?;
        w.feed(&line)?;
    }
    // Per scenario, the image runs one step window then one empty window.
    let names = &run.order;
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
        let systick = run.insns.get(name).copied().unwrap_or(0);
        let ok = traced == systick;
        all_ok &= ok;
        println!(
            "{name:<15} {systick:>10} {traced:>10}  {}",
            if ok { "yes" } else { "NO" }
        );
    }
    if let (Some(p), Some(elf)) = (&a.profile, &a.elf) {
        let i = names
            .iter()
            .position(|n| n == p)
            .ok_or_else(|| Error::NoScenario(p.clone()))?;
        print_profile(p, &w.hists[2 * i], &w.hists[2 * i + 1], elf)?;
    }
    if all_ok {
        println!("the single-step trace of QEMU agrees with every SysTick count");
        Ok(())
    } else {
        Err(Error::TraceDisagrees)
    }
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
