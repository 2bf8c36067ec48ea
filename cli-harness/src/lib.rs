//! cli-harness: what the malformed-input and corpus tests of the two binaries
//! (`host-trainer/tests/`, `firmware-sim/tests/`) share: a binary under test ([`Cli`]) with its
//! scratch directories, runs that must never panic, the check that an error is one readable
//! line with exit code 2, and CSV text edited line by line or cell by cell.
#![deny(missing_docs)]

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

/// A binary under test.
#[derive(Clone, Copy, Debug)]
pub struct Cli {
    /// Its path (`env!("CARGO_BIN_EXE_<name>")`).
    pub bin: &'static str,
    /// Its name, as its error lines start (`<name>: error: `).
    pub name: &'static str,
    /// The test target's scratch folder (`env!("CARGO_TARGET_TMPDIR")`).
    pub tmp: &'static str,
    /// Prefix of this test file's scratch directories (unique per test file, as test files
    /// run in parallel).
    pub tag: &'static str,
}

impl Cli {
    /// A fresh, empty scratch directory `<tag>-<name>` of its own.
    pub fn scratch(&self, name: &str) -> PathBuf {
        let d = Path::new(self.tmp).join(format!("{}-{name}", self.tag));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("create a scratch directory");
        d
    }

    /// Runs the binary with `args`; asserts that it did not panic; returns its exit code and
    /// stderr.
    pub fn run(&self, args: &[&dyn AsRef<OsStr>]) -> (Option<i32>, String) {
        let out = Command::new(self.bin)
            .args(args.iter().map(|a| a.as_ref()))
            .env("RUST_BACKTRACE", "1")
            .output()
            .unwrap_or_else(|e| panic!("run {}: {e}", self.name));
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(
            !stderr.contains("panicked") && !stderr.contains("backtrace"),
            "panic: {stderr}"
        );
        (out.status.code(), stderr)
    }

    /// Runs the binary; asserts exit code 2 and a single readable stderr line starting with
    /// `<name>: error: `, which it returns.
    pub fn fails(&self, args: &[&dyn AsRef<OsStr>]) -> String {
        let (code, stderr) = self.run(args);
        assert_eq!(code, Some(2), "exit code; stderr: {stderr}");
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "one line on stderr: {stderr:?}");
        assert!(
            lines[0].starts_with(&format!("{}: error: ", self.name)),
            "{stderr}"
        );
        assert!(
            lines[0].len() < 400,
            "a readable line: {} chars",
            lines[0].len()
        );
        lines[0].to_string()
    }
}

/// Writes `bytes` to `dir/name`; its path.
pub fn write(dir: &Path, name: &str, bytes: impl AsRef<[u8]>) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, bytes).expect("write a test file");
    p
}

/// `text` with each 1-based line `n` replaced by `f(n, line)`, every line ended by `\n`.
pub fn edit_lines(text: &str, f: impl Fn(usize, &str) -> String) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| f(i + 1, l) + "\n")
        .collect()
}

/// `text` (CSV with `,`) with cell `col` (0-based) of line `row` (1-based) replaced by `v`.
pub fn with_cell(text: &str, row: usize, col: usize, v: &str) -> String {
    edit_lines(text, |n, l| {
        if n != row {
            return l.into();
        }
        let mut c: Vec<&str> = l.split(',').collect();
        c[col] = v;
        c.join(",")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_cells_are_edited_in_place() {
        let t = "a,b\n1,2\n3,4\n";
        assert_eq!(with_cell(t, 2, 1, "x"), "a,b\n1,x\n3,4\n");
        assert_eq!(
            edit_lines(t, |n, l| format!("{n}:{l}")),
            "1:a,b\n2:1,2\n3:3,4\n"
        );
    }
}
