//! Host side of the MCU check (scripts/mcu-check.sh):
//!
//! - `gen --sim DIR --models models.bin --out src/scenarios.rs`: builds the image's scenarios
//!   from the simulator's streams (`firmware-sim simulate --out DIR`), choosing the steps with
//!   a host run of the estimator;
//! - `compare --models models.bin --run run.txt`: runs the same scenarios on the host and
//!   compares every field of the estimates the image printed (status, stage, masks and
//!   evaluations exactly, pose and std to 1e-5 relative, and says whether the bits agree);
//! - `trace --run run.txt [--elf ELF --profile NAME]` (QEMU's `-singlestep -d nochain,exec`
//!   log on stdin): recounts the instructions of every `bench_start`…`bench_end` window and
//!   checks them against the image's SysTick counts; optionally a per-function profile;
//! - `budget --budget budget.toml --run run.txt --size size.txt --nm nm.txt [--core-nm]`:
//!   the figures against their budget; exits non-zero when one is exceeded.

use std::collections::{BTreeMap, HashMap};
use std::io::{BufRead, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

use estimator_core::{Estimate, Estimator, ModelSet, Status};
use neck_io::{ReadOptions, StreamReader};

#[path = "../../src/scenarios.rs"]
mod scenarios;

use scenarios::SCENARIOS;

type Res<T> = Result<T, String>;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = match args.first().map(String::as_str) {
        Some("gen") => gen(&Opts::parse(&args[1..])),
        Some("compare") => compare(&Opts::parse(&args[1..])),
        Some("trace") => trace(&Opts::parse(&args[1..])),
        Some("budget") => budget(&Opts::parse(&args[1..])),
        _ => Err("usage: host-check gen|compare|trace|budget [--options] (see src/main.rs)".into()),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("host-check: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// `--key value` options.
struct Opts(HashMap<String, String>);

impl Opts {
    fn parse(args: &[String]) -> Opts {
        let mut m = HashMap::new();
        let mut it = args.iter();
        while let Some(a) = it.next() {
            if let Some(k) = a.strip_prefix("--") {
                let v = it.next().cloned().unwrap_or_default();
                m.insert(k.to_string(), v);
            }
        }
        Opts(m)
    }
    fn path(&self, k: &str) -> Res<PathBuf> {
        self.0
            .get(k)
            .map(PathBuf::from)
            .ok_or_else(|| format!("missing --{k}"))
    }
    fn get(&self, k: &str) -> Option<&str> {
        self.0.get(k).map(String::as_str)
    }
}

fn read(p: &Path) -> Res<String> {
    std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))
}

fn read_blob(p: &Path) -> Res<Vec<u8>> {
    std::fs::read(p).map_err(|e| format!("{}: {e}", p.display()))
}

/// The blob at a 4-byte aligned address (as `AlignedBlob` places it on the MCU).
fn aligned(bytes: &[u8]) -> Vec<u32> {
    let mut v = vec![0u32; bytes.len().div_ceil(4)];
    bytemuck::cast_slice_mut::<u32, u8>(&mut v)[..bytes.len()].copy_from_slice(bytes);
    v
}

fn as_bytes(words: &[u32], len: usize) -> &[u8] {
    &bytemuck::cast_slice::<u32, u8>(words)[..len]
}

fn load_set<'a>(words: &'a [u32], len: usize, p: &Path) -> Res<ModelSet<'a>> {
    ModelSet::from_bytes(as_bytes(words, len)).map_err(|e| {
        format!(
            "{}: rejected by ModelSet::from_bytes: {e:?} (the blob format changed? regenerate it with firmware-sim/qemu/regen.sh)",
            p.display()
        )
    })
}

/// Host run of one scenario, exactly as the image runs it: a fresh estimator, the prefix, then
/// the measured step.
fn run_scenario(
    set: &ModelSet<'_>,
    prefix: &[[f32; 8]],
    step: &[f32; 8],
) -> (Option<Estimate>, Estimate) {
    let mut est = Estimator::new(set);
    let mut last = None;
    for r in prefix {
        last = Some(est.step(r));
    }
    (last, est.step(step))
}

/// The status word of the estimate CSV (`nominal`, `degraded`, `unreliable`).
fn status_name(s: Status) -> &'static str {
    neck_io::status_word(s)
}

/// What makes each scenario what its name says; checked on the host run.
fn property(name: &str, before: Option<&Estimate>, e: &Estimate) -> Res<()> {
    let n = e.faulty.count_ones();
    let ok = match name {
        "nominal" => e.status == Status::Nominal && e.faulty == 0,
        "one_zero_fault" => n == 1 && e.status == Status::Degraded,
        // The step on which the fault appears: the nominal test fails, so the search goes on
        // (isolated at once, or more stages searched; the detector may wait for a second look).
        "new_fault" => {
            before.is_some_and(|b| b.faulty == 0 && b.status == Status::Nominal)
                && (e.status != Status::Nominal
                    || usize::from(e.evaluations) > estimator_core::masks::STAGE_LEN[0])
        }
        "two_faults" => n == 2 && e.status == Status::Degraded,
        "three_faults" => n == 3 && e.status == Status::Degraded,
        "four_faults" => n == 4 && e.status == Status::Degraded,
        "nan_reading" => e.invalid != 0,
        // The heaviest step gen found: the influence test ends grossly inconsistent steps after
        // the 28 stage-2 models, so the staged search over all 210 is no longer what offsets
        // of the readings reach; at least five times the nominal models.
        "worst" => usize::from(e.evaluations) >= 5 * estimator_core::masks::STAGE_LEN[0],
        _ => true,
    };
    if ok {
        Ok(())
    } else {
        Err(format!(
            "scenario {name} no longer is what its name says (status {}, faulty {:#04x}, evaluations {}): the detector changed; regenerate the scenarios with firmware-sim/qemu/regen.sh (and adapt host-check gen if it fails there)",
            status_name(e.status),
            e.faulty,
            e.evaluations
        ))
    }
}

// ---------------------------------------------------------------------------------------- gen

/// A simulated stream: the readings of each row, read by neck-io's sensor stream reader (the
/// one CSV reader of the data contracts: BOM, quoting, comments; empty or `NA` is NaN).
fn read_stream(p: &Path) -> Res<Vec<[f32; 8]>> {
    let mut r = StreamReader::open(p, &ReadOptions::default()).map_err(|e| e.to_string())?;
    let mut rows = Vec::new();
    let mut readings = [0f32; 8];
    while r
        .next_row(&mut readings)
        .map_err(|e| e.to_string())?
        .is_some()
    {
        rows.push(readings);
    }
    if rows.is_empty() {
        return Err(format!("{}: no data rows after the header", p.display()));
    }
    Ok(rows)
}

struct Gen {
    name: &'static str,
    what: String,
    prefix: Vec<[f32; 8]>,
    step: [f32; 8],
}

fn window(rows: &[[f32; 8]], at: usize, prefix: usize) -> Res<(Vec<[f32; 8]>, [f32; 8])> {
    let step = *rows.get(at).ok_or("stream too short")?;
    Ok((rows[at.saturating_sub(prefix)..at].to_vec(), step))
}

fn gen(o: &Opts) -> Res<()> {
    let sim = o.path("sim")?;
    let models = o.path("models")?;
    let out = o.path("out")?;
    let bytes = read_blob(&models)?;
    let words = aligned(&bytes);
    let set = load_set(&words, bytes.len(), &models)?;
    let h = set.header();
    let stream = |n: &str| read_stream(&sim.join(format!("{n}.csv")));
    let nominal = stream("nominal")?;
    let slack = stream("slack_l3")?;
    let two = stream("two_faults")?;
    let four = stream("four_faults")?;
    const P: usize = 5; // prefix rows: the measured step runs in steady state
    let mut g = Vec::new();
    let (p, s) = window(&nominal, 1001, P)?;
    g.push(Gen {
        name: "nominal",
        what: "nominal.csv row 1001 (t = 3.34 s): all sensors healthy".into(),
        prefix: p,
        step: s,
    });
    let (p, s) = window(&slack, 1500, P)?;
    g.push(Gen {
        name: "one_zero_fault",
        what: "slack_l3.csv row 1500: l3 reads 0 (slack tendon) since row 1200".into(),
        prefix: p,
        step: s,
    });
    // A bias appears on l6 (as firmware-sim's `FaultKind::Bias`): valid but inconsistent, so the
    // search runs from stage 2 upward on this very step.
    let (p, mut s) = window(&nominal, 1001, P)?;
    let bias = 0.5 * (h.range_hi[5] - h.range_lo[5]);
    s[5] += bias;
    g.push(Gen {
        name: "new_fault",
        what: format!(
            "nominal.csv row 1001 with a bias of {bias:.3} mm on l6 appearing on this step"
        ),
        prefix: p,
        step: s,
    });
    let (p, s) = window(&two, 2400, P)?;
    g.push(Gen {
        name: "two_faults",
        what: "two_faults.csv row 2400: l2 reads 0 since 3 s, l7 frozen since 6 s".into(),
        prefix: p,
        step: s,
    });
    let (p, s) = window(&four, 2400, P)?;
    g.push(Gen {
        name: "three_faults",
        what: "four_faults.csv row 2400: l1 = 0 since 3 s, l5 = NaN since 5 s, l4 frozen since 7 s"
            .into(),
        prefix: p,
        step: s,
    });
    let (p, s) = window(&four, 3000, P)?;
    g.push(Gen {
        name: "four_faults",
        what: "four_faults.csv row 3000: as three_faults, and l8 = 0 since 9 s".into(),
        prefix: p,
        step: s,
    });
    let (p, mut s) = window(&nominal, 1001, P)?;
    s[4] = f32::NAN;
    g.push(Gen {
        name: "nan_reading",
        what: "nominal.csv row 1001 with l5 = NaN on this step (as FaultKind::Nan)".into(),
        prefix: p,
        step: s,
    });
    // Worst case: the first step after power-up (the reference pose costs one more model)
    // with sensors biased inside their valid range, the bias that makes the step evaluate the
    // most models (all 210 only when no sub-ensemble of any stage is consistent while the
    // influence test stays below the level at which it makes the estimate unreliable).
    let base = nominal[1001];
    let mut worst: Option<([f32; 8], String, u16)> = None;
    // Patterns: a few by hand, then deterministic pseudo-random ones (signs and weights).
    let mut patterns = vec![
        [1.0f32, -1.0, 1.0, -1.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, -1.0, -1.0, 1.0, -1.0, 0.0, 0.0],
        [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
    ];
    let mut x: u32 = 0x2545_f491;
    for _ in 0..200 {
        let mut p = [0.0f32; 8];
        for v in p.iter_mut() {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            *v = (x % 2001) as f32 / 1000.0 - 1.0;
        }
        patterns.push(p);
    }
    for k in 1..=50 {
        let frac = 0.02 * k as f32;
        for &pattern in &patterns {
            let mut s = base;
            for i in 0..8 {
                s[i] += pattern[i] * frac * (h.range_hi[i] - h.range_lo[i]);
            }
            let (_, e) = run_scenario(&set, &[], &s);
            if worst.as_ref().is_none_or(|w| e.evaluations > w.2) {
                worst = Some((s, format!("nominal.csv row 1001, first step after power-up, sensors offset by {frac:.2} × ({}) of their calibrated range: the most models of any offset tried ({})", pattern.map(|v| format!("{v:.2}")).join(", "), e.evaluations), e.evaluations));
            }
        }
    }
    let worst = worst.map(|(s, what, _)| (s, what));
    let (s, what) = worst.ok_or("no worst-case reading")?;
    g.push(Gen {
        name: "worst",
        what,
        prefix: vec![],
        step: s,
    });

    for sc in &g {
        let (before, e) = run_scenario(&set, &sc.prefix, &sc.step);
        property(sc.name, before.as_ref(), &e)?;
        println!(
            "{:<15} status {:<10} stage {} faulty {:#04x} evaluations {:>3}  ({})",
            sc.name,
            status_name(e.status),
            e.stage,
            e.faulty,
            e.evaluations,
            sc.what
        );
    }
    let f = |x: f32| {
        if x.is_nan() {
            "f32::NAN".to_string()
        } else {
            format!("{x:?}")
        }
    };
    let row = |r: &[f32; 8]| {
        format!(
            "[{}]",
            r.iter().map(|&x| f(x)).collect::<Vec<_>>().join(", ")
        )
    };
    let mut s = String::new();
    s.push_str("//! The image's scenarios: simulated readings (`firmware-sim simulate`), chosen and checked\n");
    s.push_str("//! with a host run of the estimator. Generated by `firmware-sim/qemu/regen.sh`; do not edit.\n\n");
    s.push_str("/// One measured step: a fresh estimator, `prefix` (not measured), then `step`.\n");
    s.push_str("pub struct Scenario {\n    /// Name printed by the image.\n    pub name: &'static str,\n    /// Where the readings come from.\n    pub what: &'static str,\n    /// Steps before the measured one.\n    pub prefix: &'static [[f32; 8]],\n    /// The measured step's readings (mm; NaN allowed).\n    pub step: [f32; 8],\n}\n\n");
    s.push_str(&format!("/// The scenarios, in the order the image runs them.\npub const SCENARIOS: [Scenario; {}] = [\n", g.len()));
    for sc in &g {
        s.push_str(&format!(
            "    Scenario {{\n        name: {:?},\n        what: {:?},\n        prefix: &[\n",
            sc.name, sc.what
        ));
        for r in &sc.prefix {
            s.push_str(&format!("            {},\n", row(r)));
        }
        s.push_str(&format!(
            "        ],\n        step: {},\n    }},\n",
            row(&sc.step)
        ));
    }
    s.push_str("];\n");
    neck_io::write_file(&out, s.as_bytes(), &[&models]).map_err(|e| e.to_string())?;
    println!("wrote {} ({} scenarios)", out.display(), g.len());
    Ok(())
}

// ------------------------------------------------------------------------------------ compare

/// What the image printed.
#[derive(Default)]
struct Run {
    insns: BTreeMap<String, u64>,
    order: Vec<String>,
    estimates: HashMap<String, Vec<String>>,
    stack: HashMap<String, u64>,
    sizes: HashMap<String, u64>,
    done: bool,
    loop_ok: bool,
}

fn parse_run(p: &Path) -> Res<Run> {
    let text = read(p)?;
    let mut r = Run::default();
    for line in text.lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        match f.as_slice() {
            ["scenario", name, "insns", n, ..] => {
                r.order.push(name.to_string());
                r.insns.insert(
                    name.to_string(),
                    n.parse().map_err(|_| format!("bad line: {line}"))?,
                );
            }
            ["estimate", name, rest @ ..] => {
                r.estimates.insert(
                    name.to_string(),
                    rest.iter().map(|s| s.to_string()).collect(),
                );
            }
            ["stack", name, n] => {
                r.stack.insert(
                    name.to_string(),
                    n.parse().map_err(|_| format!("bad line: {line}"))?,
                );
            }
            ["sizes", rest @ ..] => {
                for kv in rest.chunks(2) {
                    if let [k, v] = kv {
                        r.sizes.insert(
                            k.to_string(),
                            v.parse().map_err(|_| format!("bad line: {line}"))?,
                        );
                    }
                }
            }
            ["error", ..] => return Err(format!("the image reported: {line}")),
            ["loop", "ok"] => r.loop_ok = true,
            ["done"] => r.done = true,
            _ => {}
        }
    }
    if !r.done {
        return Err(format!(
            "{}: the image did not finish (no `done` line)",
            p.display()
        ));
    }
    Ok(r)
}

fn field<'a>(v: &'a [String], key: &str, n: usize) -> Res<&'a [String]> {
    let i = v
        .iter()
        .position(|s| s == key)
        .ok_or_else(|| format!("no field {key}"))?;
    v.get(i + 1..i + 1 + n)
        .ok_or_else(|| format!("field {key} too short"))
}

fn hex(s: &str) -> Res<u32> {
    u32::from_str_radix(s.trim_start_matches("0x"), 16).map_err(|_| format!("bad hex {s}"))
}

fn compare(o: &Opts) -> Res<()> {
    let models = o.path("models")?;
    let run = parse_run(&o.path("run")?)?;
    let bytes = read_blob(&models)?;
    let words = aligned(&bytes);
    let set = load_set(&words, bytes.len(), &models)?;
    let mut bits_equal = 0;
    let mut floats = 0;
    let mut worst_rel = 0f64;
    for sc in SCENARIOS.iter() {
        let (before, e) = run_scenario(&set, sc.prefix, &sc.step);
        property(sc.name, before.as_ref(), &e)?;
        println!(
            "{:<15} {:>7} insns  {:<10} stage {} faulty {:#04x} evaluations {:>3}  {}",
            sc.name,
            run.insns.get(sc.name).copied().unwrap_or(0),
            status_name(e.status),
            e.stage,
            e.faulty,
            e.evaluations,
            sc.what
        );
        let q = run
            .estimates
            .get(sc.name)
            .ok_or_else(|| format!("the image printed no estimate for {}", sc.name))?;
        let ctx = |m: String| format!("scenario {}: {m}", sc.name);
        let exact = [
            ("status", status_name(e.status).to_string()),
            ("stage", e.stage.to_string()),
            ("faulty", format!("0x{:08x}", e.faulty)),
            ("invalid", format!("0x{:08x}", e.invalid)),
            ("stale", format!("0x{:08x}", e.stale)),
            ("evaluations", e.evaluations.to_string()),
        ];
        for (k, want) in exact {
            let got = &field(q, k, 1).map_err(ctx)?[0];
            if *got != want {
                return Err(ctx(format!("{k}: QEMU {got}, host {want}")));
            }
        }
        for (k, host) in [("pose", e.pose), ("std", e.std), ("ratio", e.test_ratio)] {
            let got = field(q, k, 6).map_err(ctx)?;
            for (d, (g, h)) in got.iter().zip(host).enumerate() {
                let g = f32::from_bits(hex(g).map_err(ctx)?);
                floats += 1;
                if g.to_bits() == h.to_bits() {
                    bits_equal += 1;
                    continue;
                }
                let rel = f64::from((g - h).abs()) / f64::from(h.abs().max(1.0));
                worst_rel = worst_rel.max(rel);
                // Same Rust code, IEEE-754 f32 on both sides, no contraction: differences
                // can only come from a different association or a libm difference.
                if rel.is_nan() || rel > 1e-5 {
                    return Err(ctx(format!(
                        "{k}[{d}]: QEMU {g}, host {h} (relative {rel:.2e})"
                    )));
                }
            }
        }
    }
    println!(
        "QEMU estimates = host estimates for {} scenarios: masks, status, stage, evaluations exact; {bits_equal} of {floats} floats bit-identical, largest relative difference {worst_rel:.1e} (tolerance 1e-5)",
        SCENARIOS.len()
    );
    Ok(())
}

// -------------------------------------------------------------------------------------- trace

fn trace(o: &Opts) -> Res<()> {
    let run = parse_run(&o.path("run")?)?;
    let profile = o.get("profile").map(str::to_string);
    let elf = o.get("elf").map(PathBuf::from);
    let stdin = std::io::stdin();
    let mut windows: Vec<u64> = Vec::new();
    let mut pcs: Vec<HashMap<u32, u64>> = Vec::new();
    let mut in_window = false;
    let mut count = 0u64;
    let mut hist: HashMap<u32, u64> = HashMap::new();
    for line in stdin.lock().lines() {
        let line = line.map_err(|e| e.to_string())?;
        // "Trace 0: 0x7f.. [cs_base/pc/flags/cflags] symbol": one line per executed
        // translation block, one instruction each with -singlestep.
        let Some(rest) = line.strip_prefix("Trace ") else {
            continue;
        };
        let Some(open) = rest.find('[') else { continue };
        let Some(close) = rest.find(']') else {
            continue;
        };
        let Some(pc) = rest[open + 1..close].split('/').nth(1) else {
            continue;
        };
        let pc = u32::from_str_radix(pc, 16).map_err(|_| format!("bad trace line: {line}"))?;
        let sym = rest[close + 1..].trim();
        if !in_window && sym == "bench_start" {
            in_window = true;
            count = 0;
            hist.clear();
        }
        if in_window && sym == "bench_end" {
            in_window = false;
            windows.push(count);
            pcs.push(std::mem::take(&mut hist));
            continue;
        }
        if in_window {
            count += 1;
            *hist.entry(pc).or_default() += 1;
        }
    }
    // Per scenario, the image runs one step window then one empty window.
    let names = &run.order;
    if windows.len() != 2 * names.len() {
        return Err(format!(
            "trace: {} windows for {} scenarios (expected 2 each): was the image run with the `trace` argument?",
            windows.len(),
            names.len()
        ));
    }
    let mut all_ok = true;
    println!(
        "{:<15} {:>10} {:>10}  agree",
        "scenario", "SysTick", "trace"
    );
    for (i, name) in names.iter().enumerate() {
        let traced = windows[2 * i] - windows[2 * i + 1];
        let systick = run.insns[name];
        let ok = traced == systick;
        all_ok &= ok;
        println!(
            "{name:<15} {systick:>10} {traced:>10}  {}",
            if ok { "yes" } else { "NO" }
        );
    }
    if let (Some(p), Some(elf)) = (profile, elf) {
        let i = names
            .iter()
            .position(|n| *n == p)
            .ok_or_else(|| format!("no scenario {p}"))?;
        print_profile(&p, &pcs[2 * i], &pcs[2 * i + 1], &elf)?;
    }
    if all_ok {
        println!("the single-step trace of QEMU agrees with every SysTick count");
        Ok(())
    } else {
        Err("instruction counts from the trace and from SysTick disagree".into())
    }
}

/// Instructions per (innermost, inlined) function of one window, from addr2line.
fn print_profile(
    name: &str,
    step: &HashMap<u32, u64>,
    empty: &HashMap<u32, u64>,
    elf: &Path,
) -> Res<()> {
    let mut diff: Vec<(u32, i64)> = step
        .iter()
        .map(|(&pc, &n)| (pc, n as i64 - empty.get(&pc).copied().unwrap_or(0) as i64))
        .filter(|&(_, n)| n != 0)
        .collect();
    diff.sort();
    if let Ok(path) = std::env::var("HOST_CHECK_PCS") {
        // Per-address counts, for annotating a disassembly.
        let text: String = diff.iter().map(|(pc, n)| format!("{pc:x} {n}\n")).collect();
        neck_io::write_file(Path::new(&path), text.as_bytes(), &[elf])
            .map_err(|e| e.to_string())?;
    }
    let mut child = Command::new("arm-none-eabi-addr2line")
        .args(["-f", "-C", "-i", "-a", "-e"])
        .arg(elf)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .map_err(|e| format!("arm-none-eabi-addr2line: {e}"))?;
    {
        let mut w = child.stdin.take().ok_or("addr2line stdin")?;
        for (pc, _) in &diff {
            writeln!(w, "{pc:#x}").map_err(|e| e.to_string())?;
        }
    }
    let out = child.wait_with_output().map_err(|e| e.to_string())?;
    let text = String::from_utf8_lossy(&out.stdout);
    // Output per address: "0x…" then (function, file:line) pairs, innermost first.
    let mut inner: HashMap<u32, (String, String)> = HashMap::new();
    let mut lines = text.lines().peekable();
    while let Some(l) = lines.next() {
        if let Some(h) = l.strip_prefix("0x") {
            let cur = u32::from_str_radix(h, 16).ok();
            if let (Some(pc), Some(func), Some(loc)) = (cur, lines.next(), lines.next()) {
                let loc = loc.rsplit('/').next().unwrap_or(loc).to_string();
                inner.insert(pc, (simplify(func), loc));
            }
        }
    }
    let mut by_fn: BTreeMap<String, i64> = BTreeMap::new();
    let mut total = 0;
    for (pc, n) in &diff {
        let f = inner
            .get(pc)
            .map(|(f, _)| f.clone())
            .unwrap_or_else(|| "?".into());
        *by_fn.entry(f).or_default() += n;
        total += n;
    }
    let mut v: Vec<_> = by_fn.into_iter().collect();
    v.sort_by_key(|(_, n)| -n);
    println!("\nwhere the instructions of `{name}` go ({total} in all), by innermost (inlined) function:");
    for (f, n) in v.iter().take(
        std::env::var("HOST_CHECK_TOP")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(25),
    ) {
        println!(
            "  {n:>7}  {:>5.1}%  {f}",
            100.0 * *n as f64 / total.max(1) as f64
        );
    }
    Ok(())
}

/// Shortens a demangled path: drops generic arguments (`<f32 as Mul>::mul` stays readable).
fn simplify(f: &str) -> String {
    let f = f
        .strip_suffix(|c: char| c.is_ascii_hexdigit())
        .map_or(f, |_| f);
    let f = match f.rfind("::h") {
        Some(i) if f[i + 3..].chars().all(|c| c.is_ascii_hexdigit()) && f.len() - i == 19 => {
            &f[..i]
        }
        _ => f,
    };
    f.to_string()
}

// ------------------------------------------------------------------------------------- budget

fn budget(o: &Opts) -> Res<()> {
    let run = parse_run(&o.path("run")?)?;
    let limits = parse_budget(&read(&o.path("budget")?)?)?;
    let sizes = parse_size(&read(&o.path("size")?)?);
    let nm = read(&o.path("nm")?)?;
    let core = core_text(&nm);
    let sec = |n: &str| sizes.get(n).copied().unwrap_or(0);
    let worst = run.insns.values().copied().max().unwrap_or(0);
    let mut figures: Vec<(String, u64)> = Vec::new();
    for (name, n) in &run.insns {
        figures.push((format!("instructions.{name}"), *n));
    }
    figures.push(("instructions.max".into(), worst));
    figures.push(("flash.text".into(), sec(".text") + sec(".vector_table")));
    figures.push(("flash.core_text".into(), core));
    // The image's own test inputs (the scenarios) are not part of a firmware's flash.
    let test_data = run.sizes.get("test_data").copied().unwrap_or(0);
    figures.push(("flash.rodata_image".into(), sec(".rodata")));
    figures.push((
        "flash.rodata".into(),
        sec(".rodata").saturating_sub(test_data),
    ));
    figures.push(("ram.data_bss".into(), sec(".data") + sec(".bss")));
    figures.push((
        "ram.estimator".into(),
        run.sizes.get("estimator").copied().unwrap_or(u64::MAX),
    ));
    figures.push((
        "ram.modelset".into(),
        run.sizes.get("modelset").copied().unwrap_or(u64::MAX),
    ));
    figures.push((
        "ram.step_stack".into(),
        run.sizes.get("peak_stack").copied().unwrap_or(u64::MAX),
    ));
    let mut failed = Vec::new();
    let mut missed = Vec::new();
    println!(
        "{:<24} {:>9} {:>9} {:>9}",
        "figure", "measured", "budget", "goal"
    );
    for (k, v) in &figures {
        let limit = limits.get(k.as_str()).copied();
        let goal = limits.get(format!("goal.{k}").as_str()).copied();
        let over = limit.is_some_and(|l| *v > l);
        let short = goal.is_some_and(|g| *v > g);
        let show = |x: Option<u64>| x.map_or("-".to_string(), |l| l.to_string());
        println!(
            "{k:<24} {v:>9} {:>9} {:>9}{}{}",
            show(limit),
            show(goal),
            if over { "  OVER BUDGET" } else { "" },
            if short { "  (goal not met)" } else { "" }
        );
        if over {
            failed.push(k.clone());
        }
        if short {
            missed.push(k.clone());
        }
    }
    for k in limits.keys() {
        let k = k.strip_prefix("goal.").unwrap_or(k);
        if !figures.iter().any(|(f, _)| f == k) {
            return Err(format!("budget names {k}, which is not measured"));
        }
    }
    if !missed.is_empty() {
        println!(
            "goals not met (reported, not enforced; see docs/mcu.md): {}",
            missed.join(", ")
        );
    }
    if !run.loop_ok {
        failed.push("loop example".into());
    }
    if failed.is_empty() {
        println!("all figures within budget");
        Ok(())
    } else {
        Err(format!("over budget: {}", failed.join(", ")))
    }
}

/// `section.key = value` from a small TOML file (tables of integers, `_` separators allowed).
fn parse_budget(text: &str) -> Res<BTreeMap<String, u64>> {
    let mut m = BTreeMap::new();
    let mut table = String::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        if let Some(t) = line.strip_prefix('[').and_then(|l| l.strip_suffix(']')) {
            table = t.trim().to_string();
            continue;
        }
        let (k, v) = line
            .split_once('=')
            .ok_or_else(|| format!("budget line {}: expected key = value", i + 1))?;
        let v: u64 = v
            .trim()
            .replace('_', "")
            .parse()
            .map_err(|_| format!("budget line {}: not an integer", i + 1))?;
        m.insert(format!("{table}.{}", k.trim()), v);
    }
    Ok(m)
}

/// `arm-none-eabi-size -A` output: section → size.
fn parse_size(text: &str) -> HashMap<String, u64> {
    text.lines()
        .filter_map(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            match f.as_slice() {
                [name, size, _addr] if name.starts_with('.') => {
                    Some((name.to_string(), size.parse().ok()?))
                }
                _ => None,
            }
        })
        .collect()
}

/// Bytes of `.text` in functions of the core and the crates it pulls in
/// (`arm-none-eabi-nm -S -C --size-sort` output; code inlined into the image's own functions is
/// not counted here).
fn core_text(nm: &str) -> u64 {
    const CORE: [&str; 8] = [
        "estimator_core",
        "postcard",
        "serde",
        "crc",
        "libm",
        "heapless",
        "bytemuck",
        "fmaxf",
    ];
    nm.lines()
        .filter_map(|l| {
            let mut f = l.splitn(4, ' ');
            let (_addr, size, kind, name) = (f.next()?, f.next()?, f.next()?, f.next()?);
            if !matches!(kind, "T" | "t") {
                return None;
            }
            let size = u64::from_str_radix(size, 16).ok()?;
            CORE.iter().any(|c| name.contains(c)).then_some(size)
        })
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_csv(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("host-check-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn stream_with_bom_quotes_comments_and_missing_cells() {
        let p = temp_csv(
            "spreadsheet.csv",
            "\u{feff}t,note,l1,l2,l3,l4,l5,l6,l7,l8\r\n\
             # exported from a spreadsheet\r\n\
             0.0,\"a, quoted note\",1,2,3,4,5,6,7,8\r\n\
             \r\n\
             0.01,x, 1.5 ,NA,,4,5,6,7,NaN\r\n",
        );
        let rows = read_stream(&p).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert_eq!(rows[1][0], 1.5);
        assert!(rows[1][1].is_nan() && rows[1][2].is_nan() && rows[1][7].is_nan());
        assert_eq!(rows[1][3..7], [4.0, 5.0, 6.0, 7.0]);
    }

    #[test]
    fn stream_errors_name_file_row_and_column() {
        let p = temp_csv(
            "bad.csv",
            "l1,l2,l3,l4,l5,l6,l7,l8\n1,2,3,4,5,6,7,8\n1,2,x,4,5,6,7,8\n",
        );
        let e = read_stream(&p).unwrap_err();
        assert!(
            e.contains("bad.csv") && e.contains("row 3") && e.contains("column l3"),
            "{e}"
        );
        let p = temp_csv("no_l8.csv", "l1,l2,l3,l4,l5,l6,l7\n1,2,3,4,5,6,7\n");
        let e = read_stream(&p).unwrap_err();
        assert!(e.contains("no_l8.csv") && e.contains("l8"), "{e}");
        let p = temp_csv("header_only.csv", "l1,l2,l3,l4,l5,l6,l7,l8\n");
        assert!(read_stream(&p).unwrap_err().contains("no data rows"));
    }
}
