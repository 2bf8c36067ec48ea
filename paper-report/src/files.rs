//! The report's output files: staged (each written to a temporary file beside its
//! destination) and renamed into place together once the whole report has succeeded.

use std::io::Write;
use std::path::{Path, PathBuf};

use neck_io::{Output, PendingPath};

use neck_host::SimError;

enum Item {
    Written(Output),
    Drawn(PendingPath),
}

/// Output files written but not yet in place: [`Staged::commit`] renames them all; dropping
/// the set removes the temporary files, leaving the old outputs as they were.
#[derive(Default)]
pub(crate) struct Staged {
    items: Vec<(PathBuf, Item)>,
}

impl Staged {
    /// Writes `text` for `path`.
    pub(crate) fn text(&mut self, path: &Path, text: &str) -> Result<(), SimError> {
        let mut out = Output::create(path, &[])?;
        out.write_all(text.as_bytes()).map_err(|e| out.error(&e))?;
        self.items.push((path.to_path_buf(), Item::Written(out)));
        Ok(())
    }

    /// Has `draw` write `path` (it is given the temporary path to write).
    pub(crate) fn figure(
        &mut self,
        path: &Path,
        draw: impl FnOnce(&Path) -> Result<(), SimError>,
    ) -> Result<(), SimError> {
        let pending = PendingPath::new(path, &[])?;
        draw(pending.path())?;
        self.items.push((path.to_path_buf(), Item::Drawn(pending)));
        Ok(())
    }

    /// Renames every file into place, in the order staged; their paths.
    pub(crate) fn commit(self) -> Result<Vec<PathBuf>, SimError> {
        let mut done = Vec::new();
        for (path, item) in self.items {
            match item {
                Item::Written(out) => out.commit()?,
                Item::Drawn(p) => p.commit()?,
            }
            done.push(path);
        }
        Ok(done)
    }
}

#[cfg(test)]
mod tests;
