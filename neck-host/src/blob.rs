//! Model blob files on the host: read into 4-byte-aligned memory, as flash would hold them.

use std::path::Path;

use estimator_core::ModelSet;

use neck_io::DataError;

/// Blob bytes held in 4-byte-aligned memory.
#[derive(Debug, Clone)]
pub struct BlobBuf {
    words: Vec<u32>,
    len: usize,
}

impl BlobBuf {
    /// Copies `bytes` into aligned memory.
    pub fn new(bytes: &[u8]) -> Self {
        let mut words = vec![0u32; bytes.len().div_ceil(4)];
        bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..bytes.len()].copy_from_slice(bytes);
        BlobBuf {
            words,
            len: bytes.len(),
        }
    }

    /// Reads a blob file (`-`: standard input).
    pub fn read(path: &Path) -> Result<Self, DataError> {
        Ok(Self::new(&neck_io::read::read_bytes(path, "a model blob")?))
    }

    /// The bytes.
    pub fn bytes(&self) -> &[u8] {
        &bytemuck::cast_slice::<u32, u8>(&self.words)[..self.len]
    }

    /// Validates the blob with the core.
    pub fn models(&self, path: &Path) -> Result<ModelSet<'_>, DataError> {
        ModelSet::from_bytes(self.bytes())
            .map_err(|e| DataError::file(path, format!("invalid model blob: {e}")))
    }
}
