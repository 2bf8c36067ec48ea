//! Decoding `arm-none-eabi-objdump -d` lines into what the cycle model prices: the kind of
//! each instruction, the registers it reads and writes, its memory operand.

/// What an instruction is, for its price.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// Data processing: 1 cycle (ALU, shifts, moves, multiplies, DSP, bit fields).
    Alu,
    /// Compare or test: 1 cycle, writes no register.
    Cmp,
    /// UDIV/SDIV.
    Div,
    /// IT.
    It,
    /// LDR, LDRB, LDRH, LDRSB, LDRSH (one register).
    Load,
    /// STR, STRB, STRH (one register).
    Store,
    /// LDRD/STRD.
    Double,
    /// LDM/STM/PUSH/POP of `n` registers.
    Multi,
    /// B, BL, BX, BLX, CBZ, CBNZ.
    Branch,
    /// TBB/TBH.
    Table,
    /// VLDR/VSTR (`n` words).
    FpLoadStore,
    /// VLDM/VSTM/VPUSH/VPOP of `n` words.
    FpMulti,
    /// VADD, VSUB, VMUL, VNMUL, VABS, VNEG, VCVT: 1 cycle, a result the next may wait for.
    FpArith,
    /// VMLA and the other multiply-accumulates: 3 cycles.
    FpMac,
    /// VDIV, VSQRT: 14 cycles.
    FpDivSqrt,
    /// VMOV, VCMP, VMRS, VMSR: 1 cycle (VMOV of two core registers: `n` = 2).
    FpMove,
    /// DMB, DSB, ISB: 1 + B, priced 1 + P.
    Barrier,
    /// NOP and hints: 1.
    Nop,
}

/// A register set: bits 0..16 r0..r15, bits 16..48 s0..s31 (d*n* = s2*n*, s2*n*+1).
pub type Regs = u64;

/// How a memory instruction forms its address.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Addr {
    /// `[rN, #off]`, `[rN, #off]!` (`post` false) or `[rN], #off` (`post` true).
    Imm { base: u8, off: i32, post: bool },
    /// `[rN, rM, lsl #shift]`.
    Reg { base: u8, index: u8, shift: u8 },
    /// `[pc, #off]`: the literal's address, known statically.
    Literal(u32),
    /// LDM/STM/VLDM/VSTM/PUSH/POP from `rN`: increment after or decrement before.
    Multi { base: u8, down: bool },
}

/// One decoded instruction of the image.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Insn {
    pub size: u32,
    pub kind: Kind,
    /// Words moved (memory instructions), registers in the list.
    pub n: u32,
    /// A load (memory instructions).
    pub load: bool,
    /// Registers read and written.
    pub reads: Regs,
    pub writes: Regs,
    /// The address form of a memory instruction.
    pub addr: Option<Addr>,
    /// Registers the address is computed from.
    pub addr_regs: Regs,
}

impl Insn {
    /// Whether it writes the pc (a load of the pc is not pipelined with the next).
    pub(super) fn writes_pc(&self) -> bool {
        self.writes & (1 << 15) != 0
    }
}

/// Register number of a name (`r0`..`r15`, `sp`, `lr`, `pc`, aliases; `s0`..`s31`,
/// `d0`..`d15`) as a set.
pub(super) fn reg(name: &str) -> Option<Regs> {
    let name = name.trim().trim_end_matches('!').to_ascii_lowercase();
    let num = |s: &str| s.parse::<u32>().ok();
    let core = |n: u32| (n < 16).then(|| 1u64 << n);
    match name.as_str() {
        "sp" => core(13),
        "lr" => core(14),
        "pc" => core(15),
        "ip" => core(12),
        "fp" => core(11),
        "sl" => core(10),
        "sb" => core(9),
        _ => {
            if let Some(n) = name.strip_prefix('r').and_then(num) {
                core(n)
            } else if let Some(n) = name.strip_prefix('s').and_then(num) {
                (n < 32).then(|| 1u64 << (16 + n))
            } else if let Some(n) = name.strip_prefix('d').and_then(num) {
                (n < 16).then(|| 3u64 << (16 + 2 * n))
            } else {
                None
            }
        }
    }
}

/// Registers of a list `{r4, r5, lr}` or `{s16-s21}` / `{d8-d14}`.
pub(super) fn reg_list(list: &str) -> Regs {
    let mut set = 0;
    for item in list.trim_matches(|c| c == '{' || c == '}').split(',') {
        let item = item.trim();
        if let Some((a, b)) = item.split_once('-') {
            let (a, b) = (a.trim(), b.trim());
            let kind = a.chars().next().unwrap_or('r');
            let lo = a.get(1..).and_then(|s| s.parse::<u32>().ok());
            let hi = b.get(1..).and_then(|s| s.parse::<u32>().ok());
            if let (Some(lo), Some(hi)) = (lo, hi) {
                for n in lo..=hi {
                    set |= reg(&format!("{kind}{n}")).unwrap_or(0);
                }
            }
        } else {
            set |= reg(item).unwrap_or(0);
        }
    }
    set
}

/// Words a register set moves (a D register is two).
pub(super) fn words(set: Regs) -> u32 {
    set.count_ones()
}

const CONDS: [&str; 17] = [
    "eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le",
    "al",
];

/// Base mnemonics (longest first when matched), whether they take an `s` suffix, and their kind.
const BASES: &[(&str, bool, Kind)] = &[
    // data processing
    ("mov", true, Kind::Alu),
    ("movw", false, Kind::Alu),
    ("movt", false, Kind::Alu),
    ("mvn", true, Kind::Alu),
    ("add", true, Kind::Alu),
    ("addw", false, Kind::Alu),
    ("adc", true, Kind::Alu),
    ("sub", true, Kind::Alu),
    ("subw", false, Kind::Alu),
    ("sbc", true, Kind::Alu),
    ("rsb", true, Kind::Alu),
    ("neg", true, Kind::Alu),
    ("adr", false, Kind::Alu),
    ("and", true, Kind::Alu),
    ("orr", true, Kind::Alu),
    ("orn", true, Kind::Alu),
    ("eor", true, Kind::Alu),
    ("bic", true, Kind::Alu),
    ("lsl", true, Kind::Alu),
    ("lsr", true, Kind::Alu),
    ("asr", true, Kind::Alu),
    ("ror", true, Kind::Alu),
    ("rrx", true, Kind::Alu),
    ("mul", true, Kind::Alu),
    ("mla", false, Kind::Alu),
    ("mls", false, Kind::Alu),
    ("umull", false, Kind::Alu),
    ("smull", false, Kind::Alu),
    ("umlal", false, Kind::Alu),
    ("smlal", false, Kind::Alu),
    ("smlabb", false, Kind::Alu),
    ("smulbb", false, Kind::Alu),
    ("smmul", false, Kind::Alu),
    ("clz", false, Kind::Alu),
    ("rbit", false, Kind::Alu),
    ("rev", false, Kind::Alu),
    ("rev16", false, Kind::Alu),
    ("revsh", false, Kind::Alu),
    ("sxtb", false, Kind::Alu),
    ("sxth", false, Kind::Alu),
    ("uxtb", false, Kind::Alu),
    ("uxth", false, Kind::Alu),
    ("uxtab", false, Kind::Alu),
    ("uxtah", false, Kind::Alu),
    ("sxtab", false, Kind::Alu),
    ("sxtah", false, Kind::Alu),
    ("ubfx", false, Kind::Alu),
    ("sbfx", false, Kind::Alu),
    ("bfi", false, Kind::Alu),
    ("bfc", false, Kind::Alu),
    ("ssat", false, Kind::Alu),
    ("usat", false, Kind::Alu),
    ("sel", false, Kind::Alu),
    ("pkhbt", false, Kind::Alu),
    ("pkhtb", false, Kind::Alu),
    ("uqadd8", false, Kind::Alu),
    ("uqadd16", false, Kind::Alu),
    ("uqsub8", false, Kind::Alu),
    ("uadd8", false, Kind::Alu),
    ("usub8", false, Kind::Alu),
    ("qadd", false, Kind::Alu),
    ("qsub", false, Kind::Alu),
    ("mrs", false, Kind::Alu),
    ("msr", false, Kind::Alu),
    ("cmp", false, Kind::Cmp),
    ("cmn", false, Kind::Cmp),
    ("tst", false, Kind::Cmp),
    ("teq", false, Kind::Cmp),
    ("udiv", false, Kind::Div),
    ("sdiv", false, Kind::Div),
    ("it", false, Kind::It),
    ("nop", false, Kind::Nop),
    ("bkpt", false, Kind::Nop),
    ("udf", false, Kind::Nop),
    ("cpsid", false, Kind::Nop),
    ("cpsie", false, Kind::Nop),
    ("wfi", false, Kind::Barrier),
    ("dmb", false, Kind::Barrier),
    ("dsb", false, Kind::Barrier),
    ("isb", false, Kind::Barrier),
    // loads and stores
    ("ldr", false, Kind::Load),
    ("ldrb", false, Kind::Load),
    ("ldrh", false, Kind::Load),
    ("ldrsb", false, Kind::Load),
    ("ldrsh", false, Kind::Load),
    ("ldrex", false, Kind::Load),
    ("str", false, Kind::Store),
    ("strb", false, Kind::Store),
    ("strh", false, Kind::Store),
    ("strex", false, Kind::Store),
    ("ldrd", false, Kind::Double),
    ("strd", false, Kind::Double),
    ("ldm", false, Kind::Multi),
    ("ldmia", false, Kind::Multi),
    ("ldmdb", false, Kind::Multi),
    ("stm", false, Kind::Multi),
    ("stmia", false, Kind::Multi),
    ("stmdb", false, Kind::Multi),
    ("push", false, Kind::Multi),
    ("pop", false, Kind::Multi),
    // branches
    ("b", false, Kind::Branch),
    ("bl", false, Kind::Branch),
    ("bx", false, Kind::Branch),
    ("blx", false, Kind::Branch),
    ("cbz", false, Kind::Branch),
    ("cbnz", false, Kind::Branch),
    ("tbb", false, Kind::Table),
    ("tbh", false, Kind::Table),
    // FPU
    ("vldr", false, Kind::FpLoadStore),
    ("vstr", false, Kind::FpLoadStore),
    ("vldm", false, Kind::FpMulti),
    ("vldmia", false, Kind::FpMulti),
    ("vldmdb", false, Kind::FpMulti),
    ("vstm", false, Kind::FpMulti),
    ("vstmia", false, Kind::FpMulti),
    ("vstmdb", false, Kind::FpMulti),
    ("vpush", false, Kind::FpMulti),
    ("vpop", false, Kind::FpMulti),
    ("vadd", false, Kind::FpArith),
    ("vsub", false, Kind::FpArith),
    ("vmul", false, Kind::FpArith),
    ("vnmul", false, Kind::FpArith),
    ("vabs", false, Kind::FpArith),
    ("vneg", false, Kind::FpArith),
    ("vcvt", false, Kind::FpArith),
    ("vcvtr", false, Kind::FpArith),
    ("vmla", false, Kind::FpMac),
    ("vmls", false, Kind::FpMac),
    ("vnmla", false, Kind::FpMac),
    ("vnmls", false, Kind::FpMac),
    ("vfma", false, Kind::FpMac),
    ("vfms", false, Kind::FpMac),
    ("vfnma", false, Kind::FpMac),
    ("vfnms", false, Kind::FpMac),
    ("vdiv", false, Kind::FpDivSqrt),
    ("vsqrt", false, Kind::FpDivSqrt),
    ("vmov", false, Kind::FpMove),
    ("vcmp", false, Kind::FpMove),
    ("vcmpe", false, Kind::FpMove),
    ("vmrs", false, Kind::FpMove),
    ("vmsr", false, Kind::FpMove),
];

/// The base mnemonic of `mnem` (`.w`/`.f32` qualifiers, an `s` suffix and a condition
/// stripped) and its kind.
pub(super) fn base(mnem: &str) -> Option<(&'static str, Kind)> {
    let m = mnem.split('.').next().unwrap_or("").to_ascii_lowercase();
    let mut best: Option<(&'static str, Kind)> = None;
    for &(b, s_ok, kind) in BASES {
        let Some(rest) = m.strip_prefix(b) else {
            continue;
        };
        let cond = |r: &str| r.is_empty() || CONDS.contains(&r);
        let ok = if b == "it" {
            // it, itt, ite, ittet, ...
            rest.chars().all(|c| c == 't' || c == 'e')
        } else {
            cond(rest) || (s_ok && rest.strip_prefix('s').is_some_and(cond))
        };
        if ok && best.is_none_or(|(bb, _)| b.len() > bb.len()) {
            best = Some((b, kind));
        }
    }
    best
}

/// Splits operands at top-level commas (not inside `[...]` or `{...}`).
fn split_operands(ops: &str) -> Vec<&str> {
    let mut out = Vec::new();
    let (mut depth, mut start) = (0i32, 0);
    for (i, c) in ops.char_indices() {
        match c {
            '[' | '{' => depth += 1,
            ']' | '}' => depth -= 1,
            ',' if depth == 0 => {
                out.push(ops[start..i].trim());
                start = i + 1;
            }
            _ => {}
        }
    }
    let last = ops[start..].trim();
    if !last.is_empty() {
        out.push(last);
    }
    out
}

fn regs_of(ops: &[&str]) -> Regs {
    ops.iter()
        .map(|o| {
            if o.starts_with('{') {
                reg_list(o)
            } else if o.starts_with('[') {
                o.trim_matches(|c| c == '[' || c == ']' || c == '!')
                    .split(',')
                    .filter_map(reg)
                    .fold(0, |a, b| a | b)
            } else {
                // `r1`, `r1!`, `r2, lsl #2` was split already; `lsl #2` is no register
                o.split_whitespace().filter_map(reg).fold(0, |a, b| a | b)
            }
        })
        .fold(0, |a, b| a | b)
}

fn imm(s: &str) -> Option<i32> {
    let s = s.trim().strip_prefix('#')?;
    let (neg, s) = match s.strip_prefix('-') {
        Some(r) => (true, r),
        None => (false, s),
    };
    let v = if let Some(h) = s.strip_prefix("0x") {
        i64::from_str_radix(h, 16).ok()?
    } else {
        s.parse::<i64>().ok()?
    };
    i32::try_from(if neg { -v } else { v }).ok()
}

fn index(set: Regs) -> u8 {
    set.trailing_zeros() as u8
}

/// The address form of `[...]` operand `mem` (with the operand after it, for post-index).
fn address(mem: &str, after: Option<&str>, pc: u32) -> Option<(Addr, Regs)> {
    let inner = mem.trim_end_matches('!').trim_start_matches('[');
    let inner = inner.trim_end_matches(']');
    let parts: Vec<&str> = inner.split(',').map(str::trim).collect();
    let base = reg(parts.first()?)?;
    if base == 1 << 15 {
        let off = parts.get(1).and_then(|p| imm(p)).unwrap_or(0);
        let a = ((pc + 4) & !3).wrapping_add_signed(off);
        return Some((Addr::Literal(a), 0));
    }
    let b = index(base);
    match parts.get(1) {
        None => {
            let (off, post) = match after.and_then(imm) {
                Some(o) => (o, true),
                None => (0, false),
            };
            Some((Addr::Imm { base: b, off, post }, base))
        }
        Some(p) if p.starts_with('#') => Some((
            Addr::Imm {
                base: b,
                off: imm(p)?,
                post: false,
            },
            base,
        )),
        Some(p) => {
            let ix = reg(p)?;
            let shift = parts
                .get(2)
                .and_then(|s| s.trim().strip_prefix("lsl"))
                .and_then(imm)
                .unwrap_or(0) as u8;
            Some((
                Addr::Reg {
                    base: b,
                    index: index(ix),
                    shift,
                },
                base | ix,
            ))
        }
    }
}

/// Decodes one instruction from its mnemonic and operands (objdump's text, comment removed).
/// `None` for a mnemonic the model does not know.
pub fn decode(pc: u32, size: u32, mnem: &str, ops: &str) -> Option<Insn> {
    let (b, kind) = base(mnem)?;
    let ops_v = split_operands(ops);
    let all = regs_of(&ops_v);
    let first = ops_v.first().map(|o| regs_of(&[o])).unwrap_or(0);
    let rest = ops_v.get(1..).map(regs_of).unwrap_or(0);
    let mut i = Insn {
        size,
        kind,
        n: 0,
        load: false,
        reads: all,
        writes: 0,
        addr: None,
        addr_regs: 0,
    };
    match kind {
        Kind::Alu => {
            i.writes = first;
            i.reads = rest;
            if matches!(b, "umull" | "smull" | "umlal" | "smlal") {
                let second = ops_v.get(1).map(|o| regs_of(&[o])).unwrap_or(0);
                i.writes = first | second;
                i.reads = ops_v.get(2..).map(regs_of).unwrap_or(0);
                if b.ends_with("lal") {
                    i.reads |= first | second;
                }
            }
            if ops_v.len() == 1 {
                // `lsls r0, #1`-like two-operand forms read their destination too
                i.reads |= first;
            }
        }
        Kind::Load | Kind::Store | Kind::Double | Kind::FpLoadStore => {
            let pos = ops_v.iter().position(|o| o.starts_with('['))?;
            let (addr, aregs) = address(ops_v[pos], ops_v.get(pos + 1).copied(), pc)?;
            let data = regs_of(&ops_v[..pos]);
            let writeback = ops_v[pos].ends_with('!') || ops_v.get(pos + 1).is_some();
            i.load = b.starts_with("ldr") || b == "vldr";
            i.addr = Some(addr);
            i.addr_regs = aregs;
            i.n = match kind {
                Kind::Double => 2,
                Kind::FpLoadStore => words(data).max(1),
                _ => 1,
            };
            if i.load {
                i.writes = data | if writeback { aregs & 0xffff } else { 0 };
                i.reads = aregs;
            } else {
                i.reads = data | aregs;
                i.writes = if writeback { aregs & 0xffff } else { 0 };
            }
        }
        Kind::Multi | Kind::FpMulti => {
            let (base_reg, list, wb) = if matches!(b, "push" | "pop" | "vpush" | "vpop") {
                (1u64 << 13, regs_of(&ops_v), true)
            } else {
                let base_op = ops_v.first()?;
                (
                    reg(base_op)?,
                    ops_v.get(1).map(|o| reg_list(o)).unwrap_or(0),
                    base_op.ends_with('!'),
                )
            };
            i.load = matches!(b, "pop" | "vpop") || b.starts_with("ldm") || b.starts_with("vldm");
            let down = matches!(b, "push" | "vpush") || b.ends_with("db");
            i.addr = Some(Addr::Multi {
                base: index(base_reg),
                down,
            });
            i.addr_regs = base_reg;
            i.n = words(list);
            let wbr = if wb { base_reg } else { 0 };
            if i.load {
                i.writes = list | wbr;
                i.reads = base_reg;
            } else {
                i.reads = list | base_reg;
                i.writes = wbr;
            }
        }
        Kind::Branch => {
            i.writes = 1 << 15 | if b.starts_with("bl") { 1 << 14 } else { 0 };
        }
        Kind::Table => {
            i.writes = 1 << 15;
        }
        Kind::FpArith | Kind::FpDivSqrt => {
            i.writes = first;
            i.reads = rest;
        }
        Kind::FpMac => {
            i.writes = first;
            i.reads = all;
        }
        Kind::FpMove => {
            if b == "vmov" {
                // vmov r0, r1, d0 / vmov d0, r0, r1 / vmov s0, s1, r0, r1: two words, 2 cycles
                i.n = if ops_v.len() >= 3 { 2 } else { 1 };
                let dst_count = if ops_v.len() == 4 || (ops_v.len() == 3 && first & 0xffff != 0) {
                    2
                } else {
                    1
                };
                i.writes = ops_v[..dst_count.min(ops_v.len())]
                    .iter()
                    .map(|o| regs_of(&[o]))
                    .fold(0, |a, b| a | b);
                i.reads = all & !i.writes;
            } else if b == "vmrs" {
                i.writes = first & 0xffff;
                i.reads = 0;
            } else {
                i.writes = 0;
            }
        }
        Kind::Cmp | Kind::It | Kind::Nop | Kind::Barrier | Kind::Div => {
            if kind == Kind::Div {
                i.writes = first;
                i.reads = rest;
            }
        }
    }
    Some(i)
}
