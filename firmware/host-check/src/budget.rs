//! `host-check budget --budget budget.toml --run run.txt --size size.txt --nm nm.txt
//! [--cycles cycles.txt]`: the image's figures against their budget; fails when one is exceeded
//! (goals are reported only). The cycles file is what `host-check trace --cycles` wrote.

use std::collections::{BTreeMap, HashMap};
use std::path::PathBuf;

use crate::error::{read_text, Error, Result};
use crate::run::Run;

/// Arguments of `budget`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The budget (firmware/qemu/budget.toml).
    #[arg(long)]
    budget: PathBuf,
    /// The image's output under QEMU (run.txt).
    #[arg(long)]
    run: PathBuf,
    /// `arm-none-eabi-size -A` of the image.
    #[arg(long)]
    size: PathBuf,
    /// `arm-none-eabi-nm -S -C --size-sort` of the image.
    #[arg(long)]
    nm: PathBuf,
    /// The estimated cycles per scenario (`host-check trace --cycles`).
    #[arg(long)]
    cycles: Option<PathBuf>,
}

/// Estimated cycles of one scenario: zero wait states, flash.
type ScenarioCycles = BTreeMap<String, (u64, u64)>;

/// The file `trace --cycles` writes: `cycles NAME INSNS ZERO_WS FLASH` per scenario.
fn parse_cycles(text: &str, path: &std::path::Path) -> Result<ScenarioCycles> {
    let mut m = BTreeMap::new();
    for (i, line) in text.lines().enumerate() {
        let err = || Error::CyclesLine {
            path: path.to_path_buf(),
            line: i + 1,
        };
        let f: Vec<&str> = line.split_whitespace().collect();
        match f.as_slice() {
            [] => {}
            ["cycles", name, _insns, zero, flash] => {
                let zero = zero.parse().map_err(|_| err())?;
                let flash = flash.parse().map_err(|_| err())?;
                m.insert(name.to_string(), (zero, flash));
            }
            _ => return Err(err()),
        }
    }
    Ok(m)
}

/// Runs `budget`.
pub fn run(a: &Args) -> Result<()> {
    let run = Run::read(&a.run)?;
    let limits = parse_budget(&read_text(&a.budget)?)?;
    let sizes = parse_size(&read_text(&a.size)?);
    let core = core_text(&read_text(&a.nm)?);
    let cycles = match &a.cycles {
        Some(p) => parse_cycles(&read_text(p)?, p)?,
        None => BTreeMap::new(),
    };
    let figures = figures(&run, &sizes, core, &cycles);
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
            return Err(Error::UnknownFigure(k.to_string()));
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
        Err(Error::OverBudget(failed))
    }
}

/// The measured figures, named as in budget.toml (`table.key`). A size the run does not
/// report counts as `u64::MAX`, so that its budget fails.
fn figures(
    run: &Run,
    sections: &HashMap<String, u64>,
    core_text: u64,
    cycles: &ScenarioCycles,
) -> Vec<(String, u64)> {
    let sec = |n: &str| sections.get(n).copied().unwrap_or(0);
    let size = |f: fn(&qemu_protocol::Sizes) -> u32| {
        run.sizes.as_ref().map_or(u64::MAX, |s| u64::from(f(s)))
    };
    let mut figures: Vec<(String, u64)> = Vec::new();
    for (name, n) in &run.insns {
        figures.push((format!("instructions.{name}"), *n));
    }
    let worst = run.insns.values().copied().max().unwrap_or(0);
    figures.push(("instructions.max".into(), worst));
    // Estimated cycles (docs/mcu.md, "Cycles"): zero wait states and flash.
    if !cycles.is_empty() {
        for (name, (zero, flash)) in cycles {
            figures.push((format!("cycles.{name}"), *zero));
            figures.push((format!("cycles_flash.{name}"), *flash));
        }
        let max = |f: fn(&(u64, u64)) -> u64| cycles.values().map(f).max().unwrap_or(0);
        figures.push(("cycles.max".into(), max(|c| c.0)));
        figures.push(("cycles_flash.max".into(), max(|c| c.1)));
        // The heaviest step against the nominal one, in per cent (the goal: at most 200).
        if let Some(&(nominal, _)) = cycles.get("nominal").filter(|c| c.0 > 0) {
            figures.push((
                "cycles.max_per_nominal_pct".into(),
                max(|c| c.0) * 100 / nominal,
            ));
        }
    }
    figures.push(("flash.text".into(), sec(".text") + sec(".vector_table")));
    figures.push(("flash.core_text".into(), core_text));
    // The image's own test inputs (the scenarios) are not part of a firmware's flash.
    let test_data = run.sizes.as_ref().map_or(0, |s| u64::from(s.test_data));
    figures.push(("flash.rodata_image".into(), sec(".rodata")));
    figures.push((
        "flash.rodata".into(),
        sec(".rodata").saturating_sub(test_data),
    ));
    figures.push(("ram.data_bss".into(), sec(".data") + sec(".bss")));
    figures.push(("ram.estimator".into(), size(|s| s.estimator)));
    figures.push(("ram.modelset".into(), size(|s| s.modelset)));
    figures.push(("ram.step_stack".into(), size(|s| s.peak_stack)));
    figures
}

/// `table.key = value` from a small TOML file: `[table]` headers, integer values (`_`
/// separators allowed), `#` comments.
pub(crate) fn parse_budget(text: &str) -> Result<BTreeMap<String, u64>> {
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
        let err = |what| Error::BudgetLine { line: i + 1, what };
        let (k, v) = line.split_once('=').ok_or(err("expected key = value"))?;
        let v: u64 = v
            .trim()
            .replace('_', "")
            .parse()
            .map_err(|_| err("not an integer"))?;
        if table.is_empty() {
            return Err(err("key outside a [table]"));
        }
        m.insert(format!("{table}.{}", k.trim()), v);
    }
    Ok(m)
}

/// `arm-none-eabi-size -A` output: section → size (other lines are skipped).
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
    use std::path::Path;

    #[test]
    fn budget_tables_comments_and_separators() {
        let m = parse_budget(
            "# header\n[instructions]\nnominal = 24_842   # a comment\n\n[goal.instructions]\nworst=36000\n",
        )
        .unwrap();
        assert_eq!(m.len(), 2);
        assert_eq!(m["instructions.nominal"], 24842);
        assert_eq!(m["goal.instructions.worst"], 36000);
    }

    #[test]
    fn budget_errors_name_the_line() {
        let e = parse_budget("[flash]\ntext 5\n").unwrap_err();
        assert_eq!(e.to_string(), "budget line 2: expected key = value");
        let e = parse_budget("[flash]\n\ntext = 5 KiB\n").unwrap_err();
        assert_eq!(e.to_string(), "budget line 3: not an integer");
        let e = parse_budget("text = -5\n").unwrap_err();
        assert!(matches!(e, Error::BudgetLine { line: 1, .. }));
        let e = parse_budget("text = 5\n").unwrap_err();
        assert_eq!(e.to_string(), "budget line 1: key outside a [table]");
    }

    #[test]
    fn cycles_file() {
        let p = Path::new("cycles.txt");
        let m = parse_cycles("cycles nominal 24205 40000 52000\n\n", p).unwrap();
        assert_eq!(m["nominal"], (40000, 52000));
        let e = parse_cycles("cycles nominal 1 2\n", p).unwrap_err();
        assert_eq!(
            e.to_string(),
            "cycles.txt: line 1: expected `cycles NAME INSNS ZERO_WS FLASH`"
        );
        assert!(parse_cycles("cycles nominal 1 x 3\n", p).is_err());
    }

    #[test]
    fn the_repository_budget_parses() {
        let text = include_str!("../../qemu/budget.toml");
        let m = parse_budget(text).unwrap();
        assert!(m.contains_key("instructions.worst") && m.contains_key("ram.step_stack"));
    }

    #[test]
    fn size_output() {
        let text = "target/neck-pose-qemu  :\nsection              size        addr\n\
                    .vector_table        1024           0\n.text               73420        1024\n\
                    .rodata             96316       74444\n.bss                    0   536870912\n\
                    .debug_info        123456           0\nTotal              294216\n";
        let m = parse_size(text);
        assert_eq!(m[".text"], 73420);
        assert_eq!(m[".vector_table"], 1024);
        assert_eq!(m[".bss"], 0);
        assert!(!m.contains_key("Total") && !m.contains_key("section"));
        assert!(parse_size(".text x 0\n.rodata\n").is_empty());
    }

    #[test]
    fn nm_output() {
        let text = "00000400 00000010 T main\n\
                    00001000 00000100 T estimator_core::estimator::Estimator::step\n\
                    00002000 00000020 t libm::math::sqrtf\n\
                    00003000 00000040 R estimator_core::masks::TABLE\n\
                    garbage\n00004000 zz T postcard::x\n";
        assert_eq!(core_text(text), 0x120);
    }

    #[test]
    fn figures_of_a_run() {
        let t: String = [
            qemu_protocol::scenario("nominal", 100, 5, 1),
            qemu_protocol::scenario("worst", 900, 50, 1),
            qemu_protocol::sizes(&qemu_protocol::Sizes {
                estimator: 1,
                modelset: 2,
                estimate: 3,
                peak_stack: 4,
                test_data: 10,
            }),
            qemu_protocol::done(),
        ]
        .iter()
        .map(|l| std::str::from_utf8(l.bytes()).unwrap().to_string())
        .collect();
        let run = Run::parse(&t, Path::new("run.txt")).unwrap();
        let sections = HashMap::from([(".rodata".to_string(), 100), (".text".to_string(), 7)]);
        let cycles = parse_cycles(
            "cycles nominal 100 250 300\ncycles worst 900 2000 2600\n",
            Path::new("c.txt"),
        )
        .unwrap();
        let f: HashMap<_, _> = figures(&run, &sections, 3, &cycles).into_iter().collect();
        assert_eq!(f["cycles.worst"], 2000);
        assert_eq!(f["cycles_flash.nominal"], 300);
        assert_eq!(f["cycles.max"], 2000);
        assert_eq!(f["cycles_flash.max"], 2600);
        let none = figures(&run, &sections, 3, &BTreeMap::new());
        assert!(!none.iter().any(|(k, _)| k.starts_with("cycles")));
        assert_eq!(f["instructions.max"], 900);
        assert_eq!(f["flash.text"], 7);
        assert_eq!(f["flash.rodata"], 90);
        assert_eq!(f["ram.step_stack"], 4);
        assert_eq!(f["flash.core_text"], 3);
    }
}
