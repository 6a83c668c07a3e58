//! Streaming `.npy` column files and their packing into a `.npz`.
//!
//! Each column is written to its own raw `.npy` file (format 1.0, little-endian `f64`, 1-D)
//! whose header has a fixed size, so the shape can be patched in place at any time: while a
//! run goes on the header is patched at every checkpoint, so even a killed process leaves
//! readable column files. On close the columns are copied into a zip (stored, no
//! compression; CRC32 by the `zip` crate), which is what `numpy.load` reads as an `.npz`.

use crate::{Error, Result};
use std::fs::File;
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// Size of the fixed `.npy` header, bytes (a multiple of 64 as numpy prefers; room for any
/// `u64` length).
pub const HEADER_LEN: usize = 128;

/// The `.npy` 1.0 header of a 1-D little-endian f64 array of `len` elements, padded with
/// spaces to [`HEADER_LEN`] bytes.
pub fn header(len: u64) -> [u8; HEADER_LEN] {
    let mut h = [b' '; HEADER_LEN];
    h[..6].copy_from_slice(b"\x93NUMPY");
    h[6] = 1;
    h[7] = 0;
    let dict_len = (HEADER_LEN - 10) as u16;
    h[8..10].copy_from_slice(&dict_len.to_le_bytes());
    let dict = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': ({len},), }}");
    h[10..10 + dict.len()].copy_from_slice(dict.as_bytes());
    h[HEADER_LEN - 1] = b'\n';
    h
}

/// One column being written: a raw `.npy` file and a fixed-capacity byte buffer.
#[derive(Debug)]
pub struct Column {
    path: PathBuf,
    file: File,
    buf: Vec<u8>,
    /// Elements written to the file (not counting the buffer).
    flushed: u64,
}

impl Column {
    /// Creates `path` with a header for zero elements; `block` elements are buffered.
    pub fn create(path: &Path, block: usize) -> Result<Self> {
        let mut file = crate::io::create_new_file(path)?;
        file.write_all(&header(0)).map_err(|e| Error::io(path, e))?;
        Ok(Column {
            path: path.to_path_buf(),
            file,
            buf: Vec::with_capacity(block * 8),
            flushed: 0,
        })
    }

    /// Appends one value (to the buffer; the caller flushes when the block is full).
    #[inline(always)]
    pub fn push(&mut self, x: f64) {
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// Writes the buffer to the file.
    pub fn flush(&mut self) -> Result<()> {
        if !self.buf.is_empty() {
            self.file
                .write_all(&self.buf)
                .map_err(|e| Error::io(&self.path, e))?;
            self.flushed += (self.buf.len() / 8) as u64;
            self.buf.clear();
        }
        Ok(())
    }

    /// Flushes and patches the header with the number of elements written so far, so the
    /// file is a valid `.npy` as it stands.
    pub fn checkpoint(&mut self) -> Result<()> {
        self.flush()?;
        let io = |e| Error::io(&self.path, e);
        self.file.seek(SeekFrom::Start(0)).map_err(io)?;
        self.file.write_all(&header(self.flushed)).map_err(io)?;
        self.file.seek(SeekFrom::End(0)).map_err(io)?;
        Ok(())
    }

    /// Capacity of the buffer, bytes (constant: it never grows).
    pub fn buffer_capacity(&self) -> usize {
        self.buf.capacity()
    }

    /// The column file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }
}

/// Packs `.npy` files into the `.npz` at `dest` (stored entries, named after each file),
/// through [`crate::io::write_atomic`], so `dest` is never half-written and no temporary
/// file is left on failure.
pub fn pack_npz(dest: &Path, parts: &[PathBuf]) -> Result<()> {
    use std::io::Error as IoError;
    use zip::write::SimpleFileOptions;
    let mut names = Vec::with_capacity(parts.len());
    for part in parts {
        let name = part
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| Error::failed(format!("bad part name {}", part.display())))?;
        names.push(name.to_string());
    }
    crate::io::write_atomic(dest, |w| {
        // The latch keeps the zip writer's drop from retrying (and printing) a failed
        // write: the first error is returned instead.
        let mut latched = None;
        // Nothing is buffered yet: the zip writes to the file itself, through the latch.
        let mut zip = zip::ZipWriter::new(crate::io::Latch::new(w.get_mut(), &mut latched));
        // Large reads and writes: the copy is bound by the disk, not by calls.
        let mut buf = vec![0u8; 1 << 20];
        let result = (|| -> std::io::Result<()> {
            for (part, name) in parts.iter().zip(&names) {
                let perr = |e: IoError| IoError::new(e.kind(), format!("{}: {e}", part.display()));
                let mut src = File::open(part).map_err(perr)?;
                let size = src.metadata().map_err(perr)?.len();
                let opts = SimpleFileOptions::default()
                    .compression_method(zip::CompressionMethod::Stored)
                    .large_file(size >= u32::MAX as u64 / 2);
                zip.start_file(name.as_str(), opts)
                    .map_err(IoError::other)?;
                loop {
                    let n = src.read(&mut buf).map_err(perr)?;
                    if n == 0 {
                        break;
                    }
                    zip.write_all(&buf[..n])?;
                }
            }
            Ok(())
        })();
        let finished = zip.finish().map(|_| ());
        if let Some(e) = latched {
            return Err(e);
        }
        result?;
        finished.map_err(IoError::other)
    })
}
