//! GRACE-FO Level-1B RL04 ASCII products (KBR1B, LRI1B): the YAML header, the columns it
//! lists, and the quality flags with the bit meanings the header gives.

use super::time::gps_time_to_iso;
use super::{
    check_times, parse_num, FlagClass, FlagPolicy, FlagSummary, Kind, L1bQuantity, RangingData,
    ReadOptions, ReaderReport,
};
use crate::{Error, Result};
use serde::Serialize;

/// One column of an L1B product, as its header describes it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct L1bColumn {
    /// Variable name (`gps_time`, `biased_range`, ...).
    pub name: String,
    /// `long_name` from the header (empty if absent).
    pub long_name: String,
    /// `units` from the header.
    pub units: Option<String>,
    /// `comment` from the header (e.g. `3rd column`).
    pub comment: String,
    /// The header says "not defined" for this column (e.g. LRI1B's antenna-centre columns).
    pub defined: bool,
}

/// One described quality bit or bit range of an L1B `qualflg`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlagBit {
    /// First bit.
    pub first: u8,
    /// Last bit (same as `first` for one bit).
    pub last: u8,
    /// Meaning text (empty if the header gives none, e.g. LRI1B's `bits 1-5`).
    pub meaning: String,
    /// Classification.
    pub class: FlagClass,
}

/// A parsed L1B header: flat `path = value` entries (paths joined by `.`, list items as
/// `path[]`), the columns and the quality bits.
#[derive(Debug, Clone, PartialEq)]
pub struct L1bHeader {
    /// Every entry in file order: (`header.global_attributes.instrument`, `KBR`).
    pub entries: Vec<(String, String)>,
    /// Columns in file order.
    pub columns: Vec<L1bColumn>,
    /// Quality bits described in the `qualflg` variable's `flag_meanings`.
    pub flag_bits: Vec<FlagBit>,
    /// Line of `# End of YAML header`.
    pub end_line: usize,
}

impl L1bHeader {
    /// The value at a dotted path, e.g. `header.global_attributes.instrument`.
    pub fn get(&self, path: &str) -> Option<&str> {
        self.entries
            .iter()
            .find(|(k, _)| k == path)
            .map(|(_, v)| v.as_str())
    }

    /// Index of a column by name.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c.name == name)
    }
}

/// A parsed L1B product: header and records.
#[derive(Debug, Clone, PartialEq)]
pub struct L1bFile {
    /// The header.
    pub header: L1bHeader,
    /// Numeric value of every column for every record, `data[column][record]` (the `qualflg`
    /// column holds the flag byte's value).
    pub data: Vec<Vec<f64>>,
    /// Quality flag byte of every record (bit 0 = rightmost character), 0 if no `qualflg`.
    pub qualflg: Vec<u8>,
    /// File line of every record.
    pub lines: Vec<usize>,
}

const END_MARK: &str = "# End of YAML header";

fn classify_flag(meaning: &str) -> FlagClass {
    let m = meaning.to_ascii_lowercase();
    if m.contains("phase break") {
        FlagClass::PhaseBreak
    } else if m.contains("interpolated data point") {
        FlagClass::Interpolated
    } else {
        FlagClass::Other
    }
}

/// Parses `bit 0 = Phase break` / `bits 3-4 = Not defined` / `bits 1-5`.
fn parse_flag_meaning(s: &str) -> Option<FlagBit> {
    let (bits, meaning) = match s.split_once('=') {
        Some((b, m)) => (b.trim(), m.trim()),
        None => (s.trim(), ""),
    };
    let nums = bits
        .strip_prefix("bits")
        .or_else(|| bits.strip_prefix("bit"))?
        .trim();
    let (a, b) = match nums.split_once('-') {
        Some((a, b)) => (a.trim().parse().ok()?, b.trim().parse().ok()?),
        None => {
            let a = nums.parse().ok()?;
            (a, a)
        }
    };
    if a > b || b > 7 {
        return None;
    }
    Some(FlagBit {
        first: a,
        last: b,
        meaning: meaning.to_string(),
        class: classify_flag(meaning),
    })
}

fn ordinal(s: &str) -> Option<usize> {
    // "3rd column" -> 3
    let w = s.split_whitespace().next()?;
    let digits: String = w.chars().take_while(|c| c.is_ascii_digit()).collect();
    if s.contains("column") {
        digits.parse().ok()
    } else {
        None
    }
}

fn unquote(s: &str) -> String {
    let s = s.trim();
    if s.len() >= 2
        && ((s.starts_with('"') && s.ends_with('"')) || (s.starts_with('\'') && s.ends_with('\'')))
    {
        s[1..s.len() - 1].to_string()
    } else {
        s.to_string()
    }
}

/// Parses the YAML header of an L1B product (a tolerant, line-based reader for the subset these
/// files use: nested `key:` maps, `key: value`, `- item` lists and `- name:` list maps).
/// Returns the header and the index of the first line after it.
pub fn parse_l1b_header(text: &str, origin: &str) -> Result<(L1bHeader, usize)> {
    let mut entries: Vec<(String, String)> = Vec::new();
    let mut stack: Vec<(usize, String)> = Vec::new();
    let mut var_order: Vec<(String, usize)> = Vec::new(); // (name, header line)
    let mut end_line = None;
    let mut n_lines = 0;
    for (i, raw) in text.lines().enumerate() {
        n_lines = i + 1;
        if raw.trim_end() == END_MARK || raw.trim().starts_with(END_MARK) {
            end_line = Some(i + 1);
            break;
        }
        if raw.trim().is_empty() || raw.trim_start().starts_with('#') {
            continue;
        }
        let indent = raw.len() - raw.trim_start_matches(' ').len();
        let content = raw.trim();
        while stack.last().is_some_and(|(ind, _)| *ind >= indent) {
            stack.pop();
        }
        let path = |stack: &Vec<(usize, String)>| {
            stack
                .iter()
                .map(|(_, k)| k.as_str())
                .collect::<Vec<_>>()
                .join(".")
        };
        let join = |p: &str, k: &str| {
            if p.is_empty() {
                k.to_string()
            } else {
                format!("{p}.{k}")
            }
        };
        if let Some(item) = content
            .strip_prefix("- ")
            .or((content == "-").then_some(""))
        {
            let item = item.trim();
            if let Some(name) = item.strip_suffix(':').filter(|n| !n.contains(": ")) {
                // A list of maps: `- gps_time:`.
                let p = path(&stack);
                if p.ends_with("variables") {
                    var_order.push((name.to_string(), i + 1));
                }
                entries.push((join(&p, name), String::new()));
                stack.push((indent, name.to_string()));
            } else {
                entries.push((format!("{}[]", path(&stack)), unquote(item)));
            }
        } else if let Some(key) = content.strip_suffix(':') {
            entries.push((join(&path(&stack), key), String::new()));
            stack.push((indent, key.to_string()));
        } else if let Some((k, v)) = content.split_once(": ") {
            entries.push((join(&path(&stack), k.trim()), unquote(v)));
        } else {
            // Tolerated: a line this subset does not describe (kept as a note-free entry).
            entries.push((format!("{}[?]", path(&stack)), content.to_string()));
        }
    }
    let end_line = end_line.ok_or_else(|| {
        Error::input(
            format!("{origin}:{n_lines}"),
            format!("truncated header: no '{END_MARK}' line (expected the YAML header of a GRACE-FO L1B product to end with it)"),
        )
    })?;
    if var_order.is_empty() {
        return Err(Error::input(
            format!("{origin}:{end_line}"),
            "the header has no 'variables' section (expected '- name:' entries naming the columns)",
        ));
    }
    let get = |p: &str| entries.iter().find(|(k, _)| k == p).map(|(_, v)| v.clone());
    // Columns: header order, checked against "Nth column" comments where present.
    let mut columns: Vec<Option<L1bColumn>> = vec![None; var_order.len()];
    for (pos, (name, hline)) in var_order.iter().enumerate() {
        let base = var_order_path(&entries, name);
        let comment = get(&format!("{base}.comment")).unwrap_or_default();
        let long_name = get(&format!("{base}.long_name")).unwrap_or_default();
        let units = get(&format!("{base}.units"));
        let idx = match ordinal(&comment) {
            Some(k) if k >= 1 && k <= var_order.len() => k - 1,
            Some(_) => {
                return Err(Error::input(
                    format!("{origin}:{hline}"),
                    format!(
                        "variable '{name}' says '{comment}', but the header has {} variables",
                        var_order.len()
                    ),
                ))
            }
            None => pos,
        };
        if columns[idx].is_some() {
            return Err(Error::input(
                format!("{origin}:{hline}"),
                format!(
                    "variable '{name}' claims column {} twice ('{comment}')",
                    idx + 1
                ),
            ));
        }
        let defined = !long_name.trim().eq_ignore_ascii_case("not defined");
        columns[idx] = Some(L1bColumn {
            name: name.clone(),
            long_name,
            units,
            comment,
            defined,
        });
    }
    let columns: Vec<L1bColumn> = columns.into_iter().flatten().collect();
    // Quality bits.
    let mut flag_bits = Vec::new();
    if let Some(q) = columns.iter().find(|c| c.name == "qualflg") {
        let base = var_order_path(&entries, &q.name);
        let key = format!("{base}.flag_meanings[]");
        for (_, v) in entries.iter().filter(|(k, _)| *k == key) {
            if let Some(b) = parse_flag_meaning(v) {
                flag_bits.push(b);
            }
        }
    }
    Ok((
        L1bHeader {
            entries,
            columns,
            flag_bits,
            end_line,
        },
        end_line,
    ))
}

fn var_order_path(entries: &[(String, String)], name: &str) -> String {
    entries
        .iter()
        .map(|(k, _)| k)
        .find(|k| k.ends_with(&format!("variables.{name}")))
        .cloned()
        .unwrap_or_else(|| format!("header.variables.{name}"))
}

fn parse_flag_string(s: &str) -> Option<u8> {
    if s.is_empty() || s.len() > 8 || !s.chars().all(|c| c == '0' || c == '1') {
        return None;
    }
    u8::from_str_radix(s, 2).ok()
}

/// Parses a whole GRACE-FO L1B RL04 ASCII product (header and records).
pub fn parse_l1b(text: &str, origin: &str) -> Result<L1bFile> {
    let text = super::strip_bom(text);
    let (header, end) = parse_l1b_header(text, origin)?;
    let nc = header.columns.len();
    let q_i = header.column("qualflg");
    let names: Vec<&str> = header.columns.iter().map(|c| c.name.as_str()).collect();
    let mut data = vec![Vec::new(); nc];
    let mut qualflg = Vec::new();
    let mut lines = Vec::new();
    for (i, raw) in text.lines().enumerate().skip(end) {
        let ln = i + 1;
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let f: Vec<&str> = line.split_whitespace().collect();
        if f.len() != nc {
            return Err(Error::input(
                format!("{origin}:{ln}"),
                format!(
                    "{} fields, expected {nc} as named in the header ({})",
                    f.len(),
                    names.join(" ")
                ),
            ));
        }
        let mut q = 0u8;
        for (c, s) in f.iter().enumerate() {
            if Some(c) == q_i {
                q = parse_flag_string(s).ok_or_else(|| {
                    Error::input(
                        format!("{origin}:{ln}"),
                        format!(
                            "qualflg is '{s}', expected an 8-character bit string like 00000000"
                        ),
                    )
                })?;
                data[c].push(q as f64);
            } else {
                data[c].push(parse_num(s, origin, ln, names[c])?);
            }
        }
        qualflg.push(q);
        lines.push(ln);
    }
    Ok(L1bFile {
        header,
        data,
        qualflg,
        lines,
    })
}

/// Reads an L1B product as ranging data (`biased_range` or `range_rate`, see
/// [`ReadOptions::l1b_quantity`]), with flag report and optional rejection.
pub fn read_l1b(text: &str, origin: &str, opts: &ReadOptions) -> Result<RangingData> {
    let text = super::strip_bom(text);
    let f = parse_l1b(text, origin)?;
    let h = &f.header;
    let need = |name: &str| {
        h.column(name).ok_or_else(|| {
            Error::input(
                format!("{origin}:{}", h.end_line),
                format!("the header names no '{name}' column (expected GRACE-FO L1B KBR1B/LRI1B variables)"),
            )
        })
    };
    let ti = need("gps_time")?;
    let (vi, kind) = match opts.l1b_quantity {
        L1bQuantity::Range => (need("biased_range")?, Kind::Range),
        L1bQuantity::RangeRate => (need("range_rate")?, Kind::RangeRate),
    };
    // Flag report: every described bit, plus set bits the header does not describe.
    let mut flags = Vec::new();
    let mut reject_mask = 0u8;
    for bit in 0..8u8 {
        let desc = h
            .flag_bits
            .iter()
            .find(|b| (b.first..=b.last).contains(&bit));
        let count = f.qualflg.iter().filter(|q| *q & (1 << bit) != 0).count();
        if desc.is_none() && count == 0 {
            continue;
        }
        let first_line = f
            .qualflg
            .iter()
            .position(|q| q & (1 << bit) != 0)
            .map(|i| f.lines[i]);
        let (meaning, class) = match desc {
            Some(d) if !d.meaning.is_empty() => (d.meaning.clone(), d.class),
            _ => ("(not described)".to_string(), FlagClass::Other),
        };
        if class != FlagClass::Other {
            reject_mask |= 1 << bit;
        }
        flags.push(FlagSummary {
            bit,
            meaning,
            class,
            count,
            first_line,
        });
    }
    let records = f.lines.len();
    let keep: Vec<bool> = f
        .qualflg
        .iter()
        .map(|q| opts.flagged == FlagPolicy::Use || q & reject_mask == 0)
        .collect();
    let pick = |v: &[f64]| -> Vec<f64> {
        v.iter()
            .zip(&keep)
            .filter(|(_, k)| **k)
            .map(|(x, _)| *x)
            .collect()
    };
    let gps = pick(&f.data[ti]);
    let values = pick(&f.data[vi]);
    let lines: Vec<usize> = f
        .lines
        .iter()
        .zip(&keep)
        .filter(|(_, k)| **k)
        .map(|(l, _)| *l)
        .collect();
    let rejected = records - gps.len();
    let (med, max) = check_times(&gps, &lines, origin, opts.min_samples).map_err(|e| {
        if rejected > 0 {
            match e {
                Error::Input { origin, message } => Error::input(
                    origin,
                    format!(
                        "{message} ({rejected} flagged records were rejected by the flag policy)"
                    ),
                ),
                e => e,
            }
        } else {
            e
        }
    })?;
    let mut notes = Vec::new();
    if let Some(n) = h.get("header.dimensions.num_records") {
        if n.trim().parse::<usize>().ok() != Some(records) {
            notes.push(format!(
                "header says num_records {n}, the file holds {records} records (a cut file?)"
            ));
        }
    }
    if let Some(e) = h.get("header.non-standard_attributes.epoch_time") {
        if !e.starts_with("2000-01-01T12:00:00") {
            notes.push(format!(
                "header epoch_time is {e}; gps_time was read as seconds since 2000-01-01 12:00:00 GPS"
            ));
        }
    }
    let undefined: Vec<&str> = h
        .columns
        .iter()
        .filter(|c| !c.defined)
        .map(|c| c.name.as_str())
        .collect();
    if !undefined.is_empty() {
        notes.push(format!(
            "columns not defined by the header: {}",
            undefined.join(", ")
        ));
    }
    notes.push(format!(
        "{} from '{}' (no light-time or antenna-centre corrections applied)",
        if kind == Kind::Range {
            "range"
        } else {
            "range rate"
        },
        h.columns[vi].name
    ));
    let product = h
        .get("header.global_attributes.title")
        .map(str::to_string)
        .unwrap_or_else(|| "GRACE-FO Level-1B".to_string());
    let g0 = gps[0];
    Ok(RangingData {
        t_s: gps.iter().map(|g| g - g0).collect(),
        kind,
        values,
        lines,
        source: origin.to_string(),
        start_time: Some(gps_time_to_iso(g0)),
        report: ReaderReport {
            format: format!("{product} (L1B RL04 ASCII)"),
            records,
            used: records - rejected,
            median_step_s: med,
            max_step_s: max,
            columns: h
                .columns
                .iter()
                .map(|c| match &c.units {
                    Some(u) => format!("{} [{u}]", c.name),
                    None => c.name.clone(),
                })
                .collect(),
            flags,
            rejected,
            notes,
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flag_meanings() {
        let b = parse_flag_meaning("bits 3-4 = Not defined").unwrap();
        assert_eq!((b.first, b.last, b.class), (3, 4, FlagClass::Other));
        let b = parse_flag_meaning("bit 0 = Phase break").unwrap();
        assert_eq!(b.class, FlagClass::PhaseBreak);
        let b = parse_flag_meaning("bits 1-5").unwrap();
        assert_eq!((b.first, b.last, b.meaning.as_str()), (1, 5, ""));
        assert_eq!(parse_flag_string("00000101"), Some(5));
        assert_eq!(parse_flag_string("0000010x"), None);
    }
}
