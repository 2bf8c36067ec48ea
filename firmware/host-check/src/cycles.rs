//! The cycle model of `host-check trace`: every instruction QEMU executed in a window, priced
//! from the Cortex-M4 Technical Reference Manual (r0p1: ARM 100166_0001_00 / DDI 0439B), in two
//! memory cases.
//!
//! Sources (docs/mcu.md, "Cycles", quotes them):
//! - **Table 3-1** "Processor instruction set summary" (TRM §3.3.1): ALU, MOV, ADR, shifts,
//!   bit-field and DSP instructions 1; MUL, MLA, MLS, UMULL, SMULL, UMLAL, SMLAL 1; UDIV/SDIV
//!   "2 to 12" (early termination on the operands; priced 12, the worst); LDR 2; STR 2;
//!   LDRD/STRD and LDM/STM/PUSH/POP 1 + N (N registers, PC included); B/BL/BX/BLX 1 + P, `B<cc>`
//!   and CBZ/CBNZ 1 (not taken) or 1 + P (taken); TBB/TBH 2 + P; P the pipeline refill, "1 to
//!   3 depending on the alignment and width of the target instruction, and whether the
//!   processor manages to speculate the address early": priced [`P`] = 3, the worst; IT 1
//!   (the folding of IT into a preceding 16-bit instruction is not assumed).
//! - **§3.3.2 "Load/store timings"**: "`STR Rx,[Ry,#imm]` is always one cycle"; "`LDR PC,[any]`
//!   ... at least two cycles for the load, and three cycles for the pipeline reload"; "TBB and
//!   TBH ... at least two cycles for the load, one cycle for the add, and three cycles for the
//!   pipeline reload" (so 3 + P here); "Any load or store that generates an address dependent
//!   on the result of a preceding data processing operation stalls the pipeline for an
//!   additional cycle" (+1, [`Priced::agu`]); "`LDR Rx,[PC,#imm]` might add a cycle because of
//!   contention with the fetch unit" (+1, always); "`LDR [any]` are pipelined when possible ...
//!   if the next instruction is an LDR or STR, and the destination of the first LDR is not used
//!   to compute the address for the next instruction, then one cycle is removed from the cost
//!   of the next instruction" (the only saving the model takes; not for LDRD/STRD, which "cannot
//!   be pipelined", nor for VLDR/VSTR, for which the TRM states none).
//! - **§7.2.3 "FPU instruction set", Table 7-1** (the FPU chapter): VLDR/VSTR 2 (1 + N, one
//!   word); VLDM/VSTM/VPUSH/VPOP 1 + N (N words: a D register counts 2); VADD, VSUB, VMUL,
//!   VNMUL, VABS, VNEG, VCMP, VCVT, VMRS, VMSR, VMOV 1 (VMOV of two core registers 2); VMLA,
//!   VMLS, VNMLA, VNMLS, VFMA, VFMS, VFNMA, VFNMS 3; VDIV, VSQRT 14. And: arithmetic
//!   instructions "take one cycle longer if their result is consumed by the following
//!   instruction" (+1, [`Priced::fp_use`]).
//!
//! Memory cases:
//! - **zero wait states**: code, coefficients and stack in zero-wait memory (RAM or TCM): the
//!   table above as it stands.
//! - **flash** (an STM32F4-like part at 168 MHz: 5 wait states, ART accelerator): data loads
//!   from the flash range (below [`FLASH_END`] on mps2-an386, [`STM32F4_FLASH`] for the
//!   board firmware; `.rodata`: the blob's coefficients and tables, literal pools) go through
//!   the ART's data cache, 8 lines of 128 bits ([`DCACHE_LINES`], LRU); a miss costs the 5
//!   wait states ([`FLASH_WAIT`]) per line fetched. Instruction fetches are assumed to
//!   hit (the ART's prefetch buffer and 64-line instruction cache), which is optimistic for
//!   long straight-line code of 1-cycle 32-bit instructions and for branches to lines not in
//!   the cache. Stack and estimator state are in SRAM, zero wait states.

use std::collections::HashMap;

mod decode;
pub use decode::{decode, Addr, Insn, Kind};

/// Pipeline refill after a taken branch (Table 3-1: 1 to 3): the worst.
pub const P: u64 = 3;
/// Worst case of UDIV/SDIV (Table 3-1: 2 to 12).
pub const DIV: u64 = 12;
/// Flash wait states at 168 MHz (STM32F4: 5 wait states at 2.7-3.6 V above 150 MHz).
pub const FLASH_WAIT: u64 = 5;
/// Lines of the ART accelerator's data cache (128 bits each).
pub const DCACHE_LINES: usize = 8;
/// End of the code memory of QEMU's mps2-an386 (memory.x `FLASH`: 4 MiB at 0), where the
/// image's `.text` and `.rodata` (the blob) are; RAM starts at 0x2000_0000.
pub const FLASH_END: u32 = 0x0040_0000;
/// The STM32F405's flash (firmware/board/memory.x: sectors 0-11, 1 MiB at 0x0800_0000), where
/// the board firmware's code, constants and blob are.
pub const STM32F4_FLASH: core::ops::Range<u32> = 0x0800_0000..0x0810_0000;
/// The price of one executed instruction in both memory cases, and its parts.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Priced {
    /// Zero wait states.
    pub zero: u64,
    /// With flash (zero + wait states of data-cache misses).
    pub flash: u64,
    /// Address-generation stall (+1 included in `zero`).
    pub agu: bool,
    /// FP result consumed by this instruction (+1 included in `zero`).
    pub fp_use: bool,
    /// Pipelined after an LDR (−1 included in `zero`).
    pub pipelined: bool,
}

/// The executed instructions' state the pricing needs between two instructions.
#[derive(Clone, Debug, Default)]
pub struct Model {
    /// LRU of the data cache's lines (most recent last).
    lines: Vec<u32>,
    prev: Option<Insn>,
}

impl Model {
    /// Prices `insn` executed at `pc` with core registers `r` (before it), followed by the
    /// instruction at `next_pc`.
    pub fn price(&mut self, insn: &Insn, pc: u32, r: &[u32; 16], next_pc: u32) -> Priced {
        // Any instruction that changes the flow (a branch taken, pop {pc}, ldr pc, ...)
        // refills the pipeline; a conditional branch not taken does not.
        let taken = next_pc != pc.wrapping_add(insn.size);
        let prev = self.prev.take();
        let mut p = Priced::default();
        let base = match insn.kind {
            Kind::Alu | Kind::Cmp | Kind::It | Kind::Nop => 1,
            Kind::Div => DIV,
            // LDR Rx,[PC,#imm] "might add a cycle": it does here
            Kind::Load => 2 + u64::from(matches!(insn.addr, Some(Addr::Literal(_)))),
            Kind::Store => match insn.addr {
                Some(Addr::Reg { .. }) => 2,
                _ => 1,
            },
            Kind::Double | Kind::Multi | Kind::FpMulti | Kind::FpLoadStore => 1 + u64::from(insn.n),
            Kind::Branch => 1,
            // 2 for the load, 1 for the add (§3.3.2)
            Kind::Table => 3,
            Kind::FpArith => 1,
            Kind::FpMac => 3,
            Kind::FpDivSqrt => 14,
            Kind::FpMove => u64::from(insn.n.max(1)),
            Kind::Barrier => 1 + P,
        };
        let mut cycles = base + if taken { P } else { 0 };
        if let Some(prev) = &prev {
            let mem = insn.addr.is_some();
            if mem && matches!(prev.kind, Kind::Alu) && prev.writes & insn.addr_regs & 0xffff != 0 {
                cycles += 1;
                p.agu = true;
            } else if matches!(insn.kind, Kind::Load | Kind::Store)
                && prev.kind == Kind::Load
                && !prev.writes_pc()
                && prev.writes & insn.addr_regs == 0
                && cycles > 1
            {
                cycles -= 1;
                p.pipelined = true;
            }
            if matches!(prev.kind, Kind::FpArith | Kind::FpMac | Kind::FpDivSqrt)
                && prev.writes & insn.reads & !0xffff != 0
            {
                cycles += 1;
                p.fp_use = true;
            }
        }
        p.zero = cycles;
        p.flash = cycles + self.flash_wait(insn, r);
        self.prev = Some(insn.clone());
        p
    }

    /// Wait states of the data loads of `insn` from flash (data-cache misses).
    fn flash_wait(&mut self, insn: &Insn, r: &[u32; 16]) -> u64 {
        if !insn.load {
            return 0;
        }
        let Some(addr) = insn.addr else { return 0 };
        let reg = |n: u8| r.get(usize::from(n)).copied().unwrap_or(0);
        let start = match addr {
            Addr::Imm { base, off, post } => {
                if post {
                    reg(base)
                } else {
                    reg(base).wrapping_add_signed(off)
                }
            }
            Addr::Reg { base, index, shift } => reg(base).wrapping_add(reg(index) << shift),
            Addr::Literal(a) => a,
            Addr::Multi { base, down } => {
                if down {
                    reg(base).wrapping_sub(4 * insn.n)
                } else {
                    reg(base)
                }
            }
        };
        let mut wait = 0;
        for w in 0..insn.n.max(1) {
            let a = start.wrapping_add(4 * w);
            if a >= FLASH_END && !STM32F4_FLASH.contains(&a) {
                continue;
            }
            let line = a >> 4;
            if let Some(i) = self.lines.iter().position(|&l| l == line) {
                self.lines.remove(i);
            } else {
                wait += FLASH_WAIT;
                if self.lines.len() == DCACHE_LINES {
                    self.lines.remove(0);
                }
            }
            self.lines.push(line);
        }
        wait
    }
}

/// One line of `arm-none-eabi-objdump -d`: `   4a2:\tf8d0 1004 \tldr.w\tr1, [r0, #4]\t@ ...`
/// → (address, size in bytes, mnemonic, operands without the comment). `None` for other lines
/// (labels, headers) and for data (`.word`).
pub fn parse_objdump_line(line: &str) -> Option<(u32, u32, &str, &str)> {
    let mut f = line.split('\t');
    let addr = f.next()?.trim().strip_suffix(':')?;
    let addr = u32::from_str_radix(addr, 16).ok()?;
    let raw = f.next()?.trim();
    let size: u32 = raw
        .split_whitespace()
        .map(|g| u32::try_from(g.len() / 2).unwrap_or(0))
        .sum();
    let mnem = f.next()?.trim();
    if mnem.starts_with('.') || mnem.is_empty() {
        return None;
    }
    let ops = f.next().unwrap_or("");
    let ops = ops
        .split('@')
        .next()
        .unwrap_or("")
        .split(';')
        .next()
        .unwrap_or("");
    Some((addr, size, mnem, ops.trim()))
}

/// The decoded instructions of a disassembly by address, and the instructions whose mnemonic
/// the model does not know (an error only if one is executed in a window).
pub fn disassembly(text: &str) -> (HashMap<u32, Insn>, Vec<(String, u32)>) {
    let mut map = HashMap::new();
    let mut unknown: Vec<(String, u32)> = Vec::new();
    for line in text.lines() {
        let Some((addr, size, mnem, ops)) = parse_objdump_line(line) else {
            continue;
        };
        match decode(addr, size, mnem, ops) {
            Some(i) => {
                map.insert(addr, i);
            }
            None => unknown.push((mnem.to_string(), addr)),
        }
    }
    (map, unknown)
}

/// Core registers from a line of QEMU's `-d cpu` dump (`R00=00000000 R01=...`), into `r`.
/// Returns whether the line was one.
pub fn parse_regs_line(line: &str, r: &mut [u32; 16]) -> bool {
    if !line.starts_with('R') || line.as_bytes().get(3) != Some(&b'=') {
        return false;
    }
    for field in line.split_whitespace() {
        let Some((name, value)) = field.split_once('=') else {
            continue;
        };
        let (Some(n), Ok(v)) = (
            name.strip_prefix('R').and_then(|n| n.parse::<usize>().ok()),
            u32::from_str_radix(value, 16),
        ) else {
            continue;
        };
        if let Some(slot) = r.get_mut(n) {
            *slot = v;
        }
    }
    true
}

#[cfg(test)]
mod tests;
