//! Safe output files: every file armlock writes goes through [`write_atomic`].
//!
//! The content is written to a temporary name in the same directory and renamed over the
//! target only once it is complete, so a full disk, a crash or a signal never leaves a
//! truncated file under the real name (a previous good file stays as it was). Targets that
//! are symbolic links are refused: armlock never writes through a link it did not make.

use crate::{Error, Result};
use std::fs::{File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary name `path` is written under: `NAME.PID.tmp` in the same directory (the
/// pid keeps two processes' temporaries apart).
pub fn tmp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!("{name}.{}.tmp", std::process::id()))
}

/// An error unless `path` is absent or not a symbolic link (a file armlock is about to
/// create or replace must not lead elsewhere).
pub fn refuse_symlink(path: &Path) -> Result<()> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.file_type().is_symlink() => Err(Error::input(
            path.display().to_string(),
            "is a symbolic link: armlock does not write through links (remove it or choose \
             another --out)",
        )),
        _ => Ok(()),
    }
}

/// Creates the directory `dir` (and its parents) unless it exists; an error if `dir` itself
/// is a symbolic link (for directories armlock makes inside an output folder).
pub fn create_dir(dir: &Path) -> Result<()> {
    refuse_symlink(dir)?;
    std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))
}

/// Creates `path` for writing, never following a link: refuses a symbolic link, replaces a
/// plain file (for files written in place, such as the streamed column files).
pub fn create_new_file(path: &Path) -> Result<File> {
    refuse_symlink(path)?;
    if path.exists() {
        std::fs::remove_file(path).map_err(|e| Error::io(path, e))?;
    }
    OpenOptions::new()
        .write(true)
        .read(true)
        .create_new(true)
        .open(path)
        .map_err(|e| Error::io(path, e))
}

/// Writes `path` atomically: `write` fills a buffered temporary file in the same
/// directory, which is then renamed over `path`. On any error the temporary file is
/// removed and `path` is untouched; the error names the file.
pub fn write_atomic<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
{
    write_file_atomic(path, |file| {
        let mut w = BufWriter::with_capacity(1 << 16, file);
        write(&mut w)?;
        w.flush()
    })
}

/// [`write_atomic`] of a whole byte string (one write, no buffer: a run's manifest is
/// rewritten at every checkpoint).
pub fn write_bytes_atomic(path: &Path, bytes: impl AsRef<[u8]>) -> Result<()> {
    write_file_atomic(path, |mut f| f.write_all(bytes.as_ref()))
}

/// The temporary file, rename and clean-up of [`write_atomic`], around `write`.
fn write_file_atomic<F>(path: &Path, write: F) -> Result<()>
where
    F: FnOnce(File) -> std::io::Result<()>,
{
    refuse_symlink(path)?;
    let tmp = tmp_path(path);
    let result = (|| {
        // Errors name the file the caller asked for, not its temporary.
        let file = create_new_file(&tmp).map_err(|e| match e {
            Error::Io { err, .. } => Error::io(path, err),
            other => other,
        })?;
        write(file).map_err(|e| Error::io(path, e))?;
        std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// A writer that remembers its first error in `error` and then swallows everything: for
/// writers (a zip archive) whose `Drop` would retry a failed write and print the failure;
/// the caller reports the latched error instead. Wrap an unbuffered writer (a `File`), so
/// that seeks do not flush, and fail, behind the latch's back.
pub struct Latch<'a, W: Write> {
    inner: W,
    error: &'a mut Option<std::io::Error>,
}

impl<'a, W: Write> Latch<'a, W> {
    /// Wraps `inner`, latching into `error`.
    pub fn new(inner: W, error: &'a mut Option<std::io::Error>) -> Self {
        Latch { inner, error }
    }
}

fn copy_err(e: &std::io::Error) -> std::io::Error {
    std::io::Error::new(e.kind(), e.to_string())
}

impl<W: Write> Write for Latch<'_, W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if self.error.is_some() {
            return Ok(buf.len());
        }
        self.inner.write(buf).inspect_err(|e| {
            *self.error = Some(copy_err(e));
        })
    }
    fn flush(&mut self) -> std::io::Result<()> {
        if self.error.is_some() {
            return Ok(());
        }
        self.inner.flush().inspect_err(|e| {
            *self.error = Some(copy_err(e));
        })
    }
}

impl<W: Write + std::io::Seek> std::io::Seek for Latch<'_, W> {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.inner.seek(pos)
    }
}

/// Whether `c` is shown as a `\u{..}` escape (control characters other than newline and tab).
fn hidden(c: char) -> bool {
    c.is_control() && c != '\n' && c != '\t'
}

/// `s` with `&`, `<`, `>` as entities (and `"`, `'` too when `quotes`), and hidden
/// characters as `\u{..}`: the one escaper behind the three public ones.
fn escape(s: &str, entities: bool, quotes: bool) -> String {
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '&' if entities => out.push_str("&amp;"),
            '<' if entities => out.push_str("&lt;"),
            '>' if entities => out.push_str("&gt;"),
            '"' if quotes => out.push_str("&quot;"),
            '\'' if quotes => out.push_str("&#39;"),
            c if hidden(c) => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    out
}

/// Escapes `&`, `<`, `>`, `"` and `'` for HTML or XML (SVG) text and attributes, and
/// writes control characters (NUL, ESC, ...), which XML 1.0 does not allow, as `\u{..}`.
pub fn escape_html(s: &str) -> String {
    escape(s, true, true)
}

/// Escapes text for Markdown: `&`, `<` and `>` as entities (Markdown passes raw HTML
/// through, so a name like `<script>` would be HTML in the rendered page) and control
/// characters as `\u{..}`; Markdown's own formatting characters are left alone.
pub fn escape_markdown(s: &str) -> String {
    escape(s, true, false)
}

/// `s` with every control character except newline and tab replaced by a visible `\u{..}`
/// escape: for text from input files echoed to a terminal (a NUL or an ESC would be sent
/// raw otherwise).
pub fn sanitize(s: &str) -> std::borrow::Cow<'_, str> {
    if s.chars().any(hidden) {
        std::borrow::Cow::Owned(escape(s, false, false))
    } else {
        std::borrow::Cow::Borrowed(s)
    }
}
