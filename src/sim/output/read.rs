//! Reading run files back: `.npy` arrays, `.npz` archives and run directories, beside the
//! writer ([`super::RunWriter`]) so both sides of the format live together.
//!
//! The `.npy` parser takes 1-D little-endian `f8` or `f4` arrays (format 1.0 to 3.0, C or
//! Fortran order, which are the same for 1-D) and does not trust the header: the shape is
//! checked against the bytes the file (or the archive entry) really holds before anything is
//! allocated, so a 200-byte file claiming 1e11 elements is an error, not a 800 GB request.
//!
//! ```
//! # fn main() -> armlock::Result<()> {
//! use armlock::sim::output::{npy_header, read_npy_bytes};
//! let mut bytes = npy_header(2).to_vec();
//! bytes.extend(1.5f64.to_le_bytes());
//! bytes.extend((-2.0f64).to_le_bytes());
//! assert_eq!(read_npy_bytes(&bytes, "demo.npy")?, vec![1.5, -2.0]);
//! bytes.truncate(bytes.len() - 8); // the header still says 2
//! assert!(read_npy_bytes(&bytes, "demo.npy").is_err());
//! # Ok(()) }
//! ```

use super::Manifest;
use crate::{Error, Result};
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// Longest `.npy` header accepted (numpy writes 64 to a few hundred bytes).
const MAX_HEADER: usize = 1 << 16;

/// Element type of a `.npy` array.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Dtype {
    F8,
    F4,
}

impl Dtype {
    fn size(self) -> u64 {
        match self {
            Dtype::F8 => 8,
            Dtype::F4 => 4,
        }
    }
}

/// The value of `key` in a numpy header dict (`{'descr': '<f8', 'shape': (3,), ...}`): the
/// text from after `'key':` to the next top-level comma or closing brace.
fn dict_value<'a>(dict: &'a str, key: &str) -> Option<&'a str> {
    let pat_a = format!("'{key}'");
    let pat_b = format!("\"{key}\"");
    let at = dict.find(&pat_a).or_else(|| dict.find(&pat_b))?;
    let rest = dict[at + pat_a.len()..].trim_start().strip_prefix(':')?;
    let mut depth = 0i32;
    for (i, c) in rest.char_indices() {
        match c {
            '(' | '[' => depth += 1,
            ')' | ']' => depth -= 1,
            ',' | '}' if depth == 0 => return Some(rest[..i].trim()),
            _ => {}
        }
    }
    None
}

/// Parses a header dict into the element type and the 1-D length.
fn parse_header(dict: &str, origin: &str) -> Result<(Dtype, u64)> {
    let bad = |what: String| Error::input(origin, what);
    let descr = dict_value(dict, "descr")
        .ok_or_else(|| bad("the .npy header has no 'descr'".into()))?
        .trim_matches(|c| c == '\'' || c == '"');
    let dtype = match descr {
        "<f8" | "f8" => Dtype::F8,
        "<f4" | "f4" => Dtype::F4,
        d => {
            return Err(bad(format!(
                "element type `{d}`: expected little-endian floats (<f8 or <f4)"
            )))
        }
    };
    let shape =
        dict_value(dict, "shape").ok_or_else(|| bad("the .npy header has no 'shape'".into()))?;
    let inner = shape
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| bad(format!("shape `{shape}`: expected a tuple such as (1000,)")))?;
    let dims: Vec<&str> = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect();
    if dims.len() != 1 {
        return Err(bad(format!(
            "shape `{shape}`: expected a 1-D array (one series)"
        )));
    }
    let n: u64 = dims[0]
        .parse()
        .map_err(|_| bad(format!("shape `{shape}`: the length is not a whole number")))?;
    Ok((dtype, n))
}

/// Reads one 1-D float array from `r`, which holds `size` bytes (the file's or the archive
/// entry's size). `origin` names it in errors.
pub fn read_npy_from(mut r: impl Read, size: u64, origin: &str) -> Result<Vec<f64>> {
    let io = |e: std::io::Error| Error::input(origin, format!("cannot read the .npy: {e}"));
    let mut pre = [0u8; 8];
    if size < 10 {
        return Err(Error::input(
            origin,
            format!("{size} bytes: too short for a .npy file"),
        ));
    }
    r.read_exact(&mut pre).map_err(io)?;
    if &pre[..6] != b"\x93NUMPY" {
        return Err(Error::input(
            origin,
            "not a .npy file (no \\x93NUMPY magic)",
        ));
    }
    let (hlen, prefix) = match pre[6] {
        1 => {
            let mut b = [0u8; 2];
            r.read_exact(&mut b).map_err(io)?;
            (u16::from_le_bytes(b) as usize, 10u64)
        }
        2 | 3 => {
            let mut b = [0u8; 4];
            r.read_exact(&mut b).map_err(io)?;
            (u32::from_le_bytes(b) as usize, 12u64)
        }
        v => {
            return Err(Error::input(
                origin,
                format!(".npy format version {v}: expected 1, 2 or 3"),
            ))
        }
    };
    if hlen > MAX_HEADER || prefix + hlen as u64 > size {
        return Err(Error::input(
            origin,
            format!("the .npy header claims {hlen} bytes, but the file holds {size}"),
        ));
    }
    let mut head = vec![0u8; hlen];
    r.read_exact(&mut head).map_err(io)?;
    let dict = std::str::from_utf8(&head)
        .map_err(|_| Error::input(origin, "the .npy header is not text"))?;
    let (dtype, n) = parse_header(dict, origin)?;
    let have = size - prefix - hlen as u64;
    let need = n.checked_mul(dtype.size());
    if need.is_none_or(|b| b > have) {
        return Err(Error::input(
            origin,
            format!(
                "the .npy header claims {n} elements ({} bytes), but only {have} bytes of data \
                 follow: truncated or corrupt",
                need.map_or("too many".to_string(), |b| b.to_string())
            ),
        ));
    }
    let need = need.unwrap_or(0) as usize;
    // Grow with the bytes actually read: a forged size (an archive entry's header) cannot
    // make this allocate up front.
    let mut raw = Vec::with_capacity(need.min(1 << 20));
    r.by_ref()
        .take(need as u64)
        .read_to_end(&mut raw)
        .map_err(io)?;
    if raw.len() < need {
        return Err(Error::input(
            origin,
            format!(
                "the .npy data ends after {} of {need} bytes: truncated",
                raw.len()
            ),
        ));
    }
    Ok(match dtype {
        Dtype::F8 => raw
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap_or([0; 8])))
            .collect(),
        Dtype::F4 => raw
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap_or([0; 4])) as f64)
            .collect(),
    })
}

/// [`read_npy_from`] over bytes in memory.
pub fn read_npy_bytes(bytes: &[u8], origin: &str) -> Result<Vec<f64>> {
    read_npy_from(bytes, bytes.len() as u64, origin)
}

/// Reads a 1-D float `.npy` file.
pub fn read_npy(path: &Path) -> Result<Vec<f64>> {
    let f = File::open(path).map_err(|e| Error::io(path, e))?;
    let size = f.metadata().map_err(|e| Error::io(path, e))?.len();
    read_npy_from(
        std::io::BufReader::new(f),
        size,
        &path.display().to_string(),
    )
}

/// An open `.npz` archive of 1-D float arrays.
#[derive(Debug)]
pub struct Npz {
    path: PathBuf,
    zip: zip::ZipArchive<File>,
    /// Entry names without `.npy`, in archive order.
    names: Vec<String>,
}

impl Npz {
    /// Opens `path` and lists its arrays.
    pub fn open(path: &Path) -> Result<Self> {
        let f = File::open(path).map_err(|e| Error::io(path, e))?;
        let zip = zip::ZipArchive::new(f).map_err(|e| {
            Error::input(
                path.display().to_string(),
                format!("not a readable .npz: {e}"),
            )
        })?;
        let names = (0..zip.len())
            .filter_map(|i| zip.name_for_index(i))
            .map(|n| n.strip_suffix(".npy").unwrap_or(n).to_string())
            .collect();
        Ok(Npz {
            path: path.to_path_buf(),
            zip,
            names,
        })
    }

    /// The arrays' names (without `.npy`), in archive order.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// The array `name` (an error naming the file and the available arrays if absent).
    pub fn array(&mut self, name: &str) -> Result<Vec<f64>> {
        let fname = self.path.display().to_string();
        let i = self.names.iter().position(|n| n == name).ok_or_else(|| {
            Error::input(
                &fname,
                format!("no array `{name}`: available {}", self.names.join(", ")),
            )
        })?;
        let origin = format!("{fname}: {name}");
        let entry = self
            .zip
            .by_index(i)
            .map_err(|e| Error::input(&origin, format!("cannot read the entry: {e}")))?;
        let size = entry.size();
        read_npy_from(entry, size, &origin)
    }
}

/// A finished run directory (`run.npz` and `manifest.json`, as [`super::RunWriter`] leaves
/// them), read back.
#[derive(Debug)]
pub struct RunData {
    /// The run's manifest.
    pub manifest: Manifest,
    npz: Npz,
}

impl RunData {
    /// Opens `dir/manifest.json` and `dir/run.npz`.
    pub fn load(dir: &Path) -> Result<Self> {
        let mp = dir.join("manifest.json");
        let text = std::fs::read_to_string(&mp).map_err(|e| Error::io(&mp, e))?;
        let manifest: Manifest = serde_json::from_str(&text).map_err(|e| {
            Error::input(
                format!("{}:{}:{}", mp.display(), e.line(), e.column()),
                format!("not a run manifest: {e}"),
            )
        })?;
        let npz = Npz::open(&dir.join("run.npz"))?;
        Ok(RunData { manifest, npz })
    }

    /// The saved arrays' names (`t` and the channels).
    pub fn names(&self) -> &[String] {
        self.npz.names()
    }

    /// The array `name` (`t` or a channel of [`crate::sim::sink::CHANNELS`]).
    pub fn channel(&mut self, name: &str) -> Result<Vec<f64>> {
        self.npz.array(name)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_values() {
        let d = "{'descr': '<f4', 'fortran_order': False, 'shape': (12,), }";
        assert_eq!(parse_header(d, "x").unwrap(), (Dtype::F4, 12));
        assert!(parse_header("{'descr': '<f8', 'shape': (3, 4), }", "x").is_err());
        assert!(parse_header("{'descr': '>f8', 'shape': (3,), }", "x").is_err());
        assert!(parse_header("{'descr': '<f8', 'shape': (), }", "x").is_err());
    }
}
