use super::decode::{base, reg, reg_list, words};
use super::*;

fn ins(mnem: &str, ops: &str) -> Insn {
    decode(0x1000, 4, mnem, ops).unwrap_or_else(|| panic!("{mnem} {ops}"))
}

/// Prices a straight-line sequence (each instruction followed by the next, 4 bytes each)
/// at zero wait states; registers all zero (RAM addresses are not used).
fn seq(lines: &[(&str, &str)]) -> u64 {
    let mut m = Model::default();
    let r = [0x2000_0000u32; 16];
    lines
        .iter()
        .enumerate()
        .map(|(k, (mn, ops))| {
            let pc = 0x1000 + 4 * k as u32;
            let i = decode(pc, 4, mn, ops).unwrap();
            m.price(&i, pc, &r, pc + 4).zero
        })
        .sum()
}

#[test]
fn mnemonics_with_suffixes_and_conditions() {
    assert_eq!(base("add.w"), Some(("add", Kind::Alu)));
    assert_eq!(base("movseq.w"), Some(("mov", Kind::Alu)));
    assert_eq!(base("strbeq.w"), Some(("strb", Kind::Store)));
    assert_eq!(base("bls.n"), Some(("b", Kind::Branch)));
    assert_eq!(base("ble"), Some(("b", Kind::Branch)));
    assert_eq!(base("bl"), Some(("bl", Kind::Branch)));
    assert_eq!(base("bics"), Some(("bic", Kind::Alu)));
    assert_eq!(base("ittet"), Some(("it", Kind::It)));
    assert_eq!(base("vmovgt.f32"), Some(("vmov", Kind::FpMove)));
    assert_eq!(base("vmla.f32"), Some(("vmla", Kind::FpMac)));
    assert_eq!(base("vcvt.f32.u32"), Some(("vcvt", Kind::FpArith)));
    assert_eq!(base("popge"), Some(("pop", Kind::Multi)));
    assert_eq!(base("ldrsb.w"), Some(("ldrsb", Kind::Load)));
    assert_eq!(base("orncs"), Some(("orn", Kind::Alu)));
    assert_eq!(base("frobnicate"), None);
}

#[test]
fn registers_and_lists() {
    assert_eq!(reg("r3"), Some(1 << 3));
    assert_eq!(reg("sp"), Some(1 << 13));
    assert_eq!(reg("s1"), Some(1 << 17));
    assert_eq!(reg("d1"), Some(3 << 18));
    assert_eq!(reg("#4"), None);
    assert_eq!(words(reg_list("{r4, r5, r7, lr}")), 4);
    assert_eq!(words(reg_list("{s16-s21}")), 6);
    assert_eq!(words(reg_list("{d8-d14}")), 14);
}

#[test]
fn objdump_lines() {
    let l = "     4a2:\tf8d0 1004 \tldr.w\tr1, [r0, #4]";
    assert_eq!(
        parse_objdump_line(l),
        Some((0x4a2, 4, "ldr.w", "r1, [r0, #4]"))
    );
    let l = "     404:\t480e      \tldr\tr0, [pc, #56]\t@ (440 <Reset+0x40>)";
    assert_eq!(
        parse_objdump_line(l),
        Some((0x404, 2, "ldr", "r0, [pc, #56]"))
    );
    assert_eq!(parse_objdump_line("00000400 <Reset>:"), None);
    assert_eq!(
        parse_objdump_line("     440:\t20000000 \t.word\t0x20000000"),
        None
    );
    let (map, unknown) = disassembly(
        "     4a2:\tf8d0 1004 \tldr.w\tr1, [r0, #4]\n     4a6:\tbf00      \tnop\n     4a8:\tdead      \tfrob\tr0\n",
    );
    assert_eq!(map.len(), 2);
    assert_eq!(map[&0x4a6].size, 2);
    assert_eq!(unknown, [("frob".to_string(), 0x4a8)]);
}

#[test]
fn register_dump_lines() {
    let mut r = [0; 16];
    assert!(parse_regs_line(
        "R00=00000001 R01=20000010 R02=00000000 R03=0000ffff",
        &mut r
    ));
    assert!(parse_regs_line(
        "R12=00000000 R13=203ffe00 R14=00000469 R15=000004a2",
        &mut r
    ));
    assert_eq!(
        (r[0], r[1], r[3], r[13], r[15]),
        (1, 0x2000_0010, 0xffff, 0x203f_fe00, 0x4a2)
    );
    assert!(!parse_regs_line("XPSR=61000000 -ZC- T handler", &mut r));
    assert!(!parse_regs_line("Trace 0: 0x1 [0/4a2/0/0] f", &mut r));
}

#[test]
fn decoded_operands() {
    let i = ins("ldr.w", "r1, [r0, #4]");
    assert_eq!(
        i.addr,
        Some(Addr::Imm {
            base: 0,
            off: 4,
            post: false
        })
    );
    assert_eq!((i.writes, i.addr_regs), (1 << 1, 1));
    let i = ins("ldr", "r2, [r1], #4");
    assert_eq!(
        i.addr,
        Some(Addr::Imm {
            base: 1,
            off: 4,
            post: true
        })
    );
    assert_eq!(i.writes, 0b110);
    let i = ins("ldr.w", "r0, [r1, r2, lsl #2]");
    assert_eq!(
        i.addr,
        Some(Addr::Reg {
            base: 1,
            index: 2,
            shift: 2
        })
    );
    let i = decode(0x402, 2, "ldr", "r0, [pc, #56]").unwrap();
    assert_eq!(i.addr, Some(Addr::Literal(0x404 + 56)));
    let i = ins("vldmia", "r0!, {s0-s5}");
    assert_eq!((i.n, i.load, i.kind), (6, true, Kind::FpMulti));
    let i = ins("vstr", "d8, [sp, #8]");
    assert_eq!((i.n, i.load), (2, false));
    let i = ins("vmla.f32", "s0, s2, s4");
    assert_eq!(i.reads, (1 << 16) | (1 << 18) | (1 << 20));
    let i = ins("vmov", "r0, r1, d0");
    assert_eq!((i.n, i.writes), (2, 0b11));
    let i = ins("push", "{r4, r5, r7, lr}");
    assert_eq!((i.n, i.load), (4, false));
}

#[test]
fn prices_of_table_3_1_and_7_1() {
    assert_eq!(seq(&[("adds", "r0, #1")]), 1);
    assert_eq!(seq(&[("mla", "r0, r1, r2, r3")]), 1);
    assert_eq!(seq(&[("udiv", "r0, r1, r2")]), DIV);
    assert_eq!(seq(&[("ldr", "r0, [r1]")]), 2);
    assert_eq!(seq(&[("str", "r0, [r1, #4]")]), 1);
    assert_eq!(seq(&[("str", "r0, [r1, r2]")]), 2);
    assert_eq!(seq(&[("ldrd", "r0, r1, [r2]")]), 3);
    assert_eq!(seq(&[("push", "{r4, r5, r6, r7, lr}")]), 6);
    assert_eq!(seq(&[("vldr", "s0, [r0, #4]")]), 2);
    assert_eq!(seq(&[("vstr", "s0, [r0]")]), 2);
    assert_eq!(seq(&[("vpush", "{d8-d9}")]), 5);
    assert_eq!(seq(&[("vmla.f32", "s0, s2, s4")]), 3);
    assert_eq!(seq(&[("vfma.f32", "s0, s2, s4")]), 3);
    assert_eq!(seq(&[("vadd.f32", "s0, s2, s4")]), 1);
    assert_eq!(seq(&[("vdiv.f32", "s0, s2, s4")]), 14);
    assert_eq!(seq(&[("vmov", "s0, r0")]), 1);
    assert_eq!(seq(&[("vmov", "r0, r1, d0")]), 2);
    assert_eq!(seq(&[("vmrs", "APSR_nzcv, fpscr")]), 1);
    assert_eq!(seq(&[("itt", "eq")]), 1);
}

#[test]
fn branches_taken_and_not() {
    let mut m = Model::default();
    let r = [0; 16];
    let b = decode(0x100, 2, "bne.n", "120 <f+0x20>").unwrap();
    assert_eq!(m.price(&b, 0x100, &r, 0x102).zero, 1);
    assert_eq!(m.price(&b, 0x100, &r, 0x120).zero, 1 + P);
    let bl = decode(0x100, 4, "bl", "400 <f>").unwrap();
    assert_eq!(m.price(&bl, 0x100, &r, 0x400).zero, 1 + P);
    let pop = decode(0x100, 2, "pop", "{r4, r5, r7, pc}").unwrap();
    assert_eq!(m.price(&pop, 0x100, &r, 0x468).zero, 1 + 4 + P);
    let tbb = decode(0x100, 4, "tbb", "[pc, r3]").unwrap();
    assert_eq!(m.price(&tbb, 0x100, &r, 0x108).zero, 3 + P);
}

/// The TRM's own worked figures (§3.3.2) for pipelined loads, the one published cycle
/// count of known sequences the model is checked against.
#[test]
fn trm_load_store_examples() {
    // "LDR R0,[R1]; LDR R1,[R2] - normally three cycles total"
    assert_eq!(seq(&[("ldr", "r0, [r1]"), ("ldr", "r1, [r2]")]), 3);
    // "LDR R0,[R1,R2]; STR R0,[R3,#20] - normally three cycles total"
    assert_eq!(seq(&[("ldr", "r0, [r1, r2]"), ("str", "r0, [r3, #20]")]), 3);
    // "LDR R0,[R1,R2]; STR R1,[R3,R2] - normally three cycles total"
    assert_eq!(seq(&[("ldr", "r0, [r1, r2]"), ("str", "r1, [r3, r2]")]), 3);
    // "LDR R0,[R1,R5]; LDR R1,[R2]; LDR R2,[R3,#4] - normally four cycles total"
    assert_eq!(
        seq(&[
            ("ldr", "r0, [r1, r5]"),
            ("ldr", "r1, [r2]"),
            ("ldr", "r2, [r3, #4]")
        ]),
        4
    );
    // the destination of the first used for the address of the next: not pipelined
    assert_eq!(seq(&[("ldr", "r0, [r1]"), ("ldr", "r1, [r0]")]), 4);
}

#[test]
fn hazards() {
    // address from the preceding data-processing result: +1
    assert_eq!(seq(&[("adds", "r0, #24"), ("vldr", "s0, [r0]")]), 1 + 3);
    // FP result consumed by the next instruction: +1
    assert_eq!(
        seq(&[("vmul.f32", "s0, s1, s2"), ("vadd.f32", "s3, s3, s0")]),
        1 + 2
    );
    assert_eq!(
        seq(&[("vmul.f32", "s0, s1, s2"), ("vadd.f32", "s3, s3, s4")]),
        2
    );
    // a chain of multiply-accumulates into different registers: no stall
    assert_eq!(
        seq(&[
            ("vldr", "s8, [r0]"),
            ("vmla.f32", "s0, s8, s9"),
            ("vmla.f32", "s1, s8, s10"),
            ("vmla.f32", "s0, s11, s12"),
        ]),
        2 + 3 + 3 + 3
    );
}

#[test]
fn flash_data_cache() {
    let mut m = Model::default();
    let mut r = [0u32; 16];
    r[0] = 0x1_0000; // in flash
    let i = ins("vldr", "s0, [r0]");
    let p = m.price(&i, 0x1000, &r, 0x1004);
    assert_eq!((p.zero, p.flash), (2, 2 + FLASH_WAIT));
    // same 16-byte line: hit
    let i = ins("vldr", "s1, [r0, #12]");
    assert_eq!(m.price(&i, 0x1004, &r, 0x1008).flash, 2);
    // 9 other lines evict it (8 lines, LRU)
    for k in 1..=8 {
        let i = ins("vldr", &format!("s2, [r0, #{}]", 16 * k));
        assert_eq!(m.price(&i, 0x1008, &r, 0x100c).flash, 2 + FLASH_WAIT);
    }
    let i = ins("vldr", "s1, [r0, #4]");
    assert_eq!(m.price(&i, 0x1004, &r, 0x1008).flash, 2 + FLASH_WAIT);
    // RAM: no wait states
    r[1] = 0x2000_0000;
    let i = ins("ldr", "r2, [r1]");
    let p = m.price(&i, 0x1010, &r, 0x1014);
    assert_eq!(p.flash, p.zero);
    // ldm of 6 words across two lines from flash: two misses
    r[3] = 0x2_0008;
    let i = ins("ldmia", "r3!, {r4, r5, r6, r7, r8, r9}");
    let p = m.price(&i, 0x1014, &r, 0x1018);
    assert_eq!(p.flash - p.zero, 2 * FLASH_WAIT);
}
