//! Output files that are never lost nor half-written.
//!
//! - A regular file is written to a temporary file in the same directory (same extension,
//!   e.g. `.estimates.X3fa9q.csv`) and renamed over the destination only on
//!   [`Output::commit`]: an error, or a dropped [`Output`], leaves the old file as it was and
//!   no partial file. An existing output is replaced (a symbolic link's target is replaced,
//!   the link is kept).
//! - `-` is standard output, and special files (`/dev/null`, a named pipe) are written
//!   directly.
//! - An output that is one of the inputs (the same file after resolving links, or a hard
//!   link to it) is refused before anything is written ([`check_not_input`]).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{DataError, ErrorKind};
use crate::read::is_dash;

/// The name standard output goes by in messages.
pub const STDOUT_NAME: &str = "<stdout>";

/// Whether `a` and `b` are the same existing file (links resolved).
pub fn same_file(a: &Path, b: &Path) -> bool {
    if is_dash(a) || is_dash(b) {
        return false;
    }
    let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) else {
        return false;
    };
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        ma.dev() == mb.dev() && ma.ino() == mb.ino()
    }
    #[cfg(not(unix))]
    {
        let _ = (ma, mb);
        matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
    }
}

/// Refuses `output` when it is one of `inputs`.
pub fn check_not_input(output: &Path, inputs: &[&Path]) -> Result<(), DataError> {
    match inputs.iter().find(|i| same_file(output, i)) {
        Some(input) => Err(DataError::new(
            output,
            None,
            None,
            ErrorKind::SameAsInput {
                input: input.to_path_buf(),
            },
        )),
        None => Ok(()),
    }
}

enum Target {
    Stdout(BufWriter<std::io::StdoutLock<'static>>),
    Direct(BufWriter<File>),
    Atomic {
        file: BufWriter<tempfile::NamedTempFile>,
        dest: PathBuf,
    },
}

/// An output being written: see the module documentation.
pub struct Output {
    name: PathBuf,
    target: Target,
}

impl std::fmt::Debug for Output {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Output")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

impl Output {
    /// Starts writing `path` (`-`: standard output), after checking it is none of `inputs`.
    pub fn create(path: &Path, inputs: &[&Path]) -> Result<Output, DataError> {
        if is_dash(path) {
            return Ok(Output {
                name: PathBuf::from(STDOUT_NAME),
                target: Target::Stdout(BufWriter::new(std::io::stdout().lock())),
            });
        }
        check_not_input(path, inputs)?;
        let name = path.to_path_buf();
        let meta = std::fs::metadata(path).ok();
        if let Some(m) = &meta {
            if m.is_dir() {
                return Err(DataError::new(
                    path,
                    None,
                    None,
                    ErrorKind::IsDirectory {
                        expected: "an output file",
                    },
                ));
            }
            if !m.is_file() {
                let f = std::fs::OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(|e| DataError::io(path, "write", &e))?;
                return Ok(Output {
                    name,
                    target: Target::Direct(BufWriter::new(f)),
                });
            }
        }
        // Replace a link's target, not the link.
        let dest = match &meta {
            Some(_) => path
                .canonicalize()
                .map_err(|e| DataError::io(path, "write", &e))?,
            None => path.to_path_buf(),
        };
        let dir = match dest.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let file_name = dest
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let (stem, ext) = match file_name.rsplit_once('.') {
            Some((s, e)) if !s.is_empty() => (s.to_string(), format!(".{e}")),
            _ => (file_name.clone(), String::new()),
        };
        let prefix = format!(".{stem}.");
        let mut b = tempfile::Builder::new();
        b.prefix(&prefix).suffix(&ext);
        #[cfg(unix)]
        let perms = {
            use std::os::unix::fs::PermissionsExt;
            meta.as_ref()
                .map_or(std::fs::Permissions::from_mode(0o644), |m| m.permissions())
        };
        #[cfg(unix)]
        b.permissions(perms);
        let tmp = b
            .tempfile_in(&dir)
            .map_err(|e| DataError::io(path, "write", &e))?;
        Ok(Output {
            name,
            target: Target::Atomic {
                file: BufWriter::new(tmp),
                dest,
            },
        })
    }

    /// The output's name in messages.
    pub fn name(&self) -> &Path {
        &self.name
    }

    /// A write error on this output.
    pub fn error(&self, e: &std::io::Error) -> DataError {
        DataError::io(&self.name, "write", e)
    }

    /// Finishes: flushes, and renames a temporary file into place.
    pub fn commit(self) -> Result<(), DataError> {
        let name = self.name;
        let err = |e: &std::io::Error| DataError::io(&name, "write", e);
        match self.target {
            Target::Stdout(mut w) => w.flush().map_err(|e| err(&e)),
            Target::Direct(mut w) => w.flush().map_err(|e| err(&e)),
            Target::Atomic { file, dest } => {
                let tmp = file.into_inner().map_err(|e| err(e.error()))?;
                tmp.persist(&dest).map_err(|e| err(&e.error))?;
                Ok(())
            }
        }
    }
}

impl Write for Output {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &mut self.target {
            Target::Stdout(w) => w.write(buf),
            Target::Direct(w) => w.write(buf),
            Target::Atomic { file, .. } => file.write(buf),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match &mut self.target {
            Target::Stdout(w) => w.flush(),
            Target::Direct(w) => w.flush(),
            Target::Atomic { file, .. } => file.flush(),
        }
    }
}

/// Writes `bytes` to `path` as an [`Output`]: all or nothing.
pub fn write_file(path: &Path, bytes: &[u8], inputs: &[&Path]) -> Result<(), DataError> {
    let mut out = Output::create(path, inputs)?;
    out.write_all(bytes).map_err(|e| out.error(&e))?;
    out.commit()
}

/// A temporary path beside `dest` (same extension) for a writer that wants a path (e.g. a
/// plotting backend); [`PendingPath::commit`] renames it over `dest`, dropping it removes it.
#[derive(Debug)]
pub struct PendingPath {
    tmp: tempfile::TempPath,
    dest: PathBuf,
}

impl PendingPath {
    /// A temporary path for `dest`, after checking `dest` is none of `inputs`.
    pub fn new(dest: &Path, inputs: &[&Path]) -> Result<PendingPath, DataError> {
        match Output::create(dest, inputs)?.target {
            Target::Atomic { file, dest } => {
                let tmp = file
                    .into_inner()
                    .map_err(|e| DataError::io(&dest, "write", e.error()))?;
                Ok(PendingPath {
                    tmp: tmp.into_temp_path(),
                    dest,
                })
            }
            _ => Err(DataError::file(
                dest,
                "expected a regular file path (not `-` or a special file)",
            )),
        }
    }

    /// The temporary path to write.
    pub fn path(&self) -> &Path {
        &self.tmp
    }

    /// Renames the written file into place.
    pub fn commit(self) -> Result<(), DataError> {
        let dest = self.dest;
        self.tmp
            .persist(&dest)
            .map_err(|e| DataError::io(&dest, "write", &e.error))
    }
}
