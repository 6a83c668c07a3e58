//! `--set KEY=VALUE` edits of a design (`stages.G0.k=6`, `stages.G4.poles_hz=[0.001,0.001]`,
//! `link.tau_s=2e-3`, `stages.G3.branches[2].k=300`, `arms[1].tau_s=8.34` or
//! `arms.1.tau_s=8.34`).
//!
//! An edit is applied to the design's TOML *document*, not to the parsed structs: the text is
//! parsed to a [`toml::Table`], the dotted key is set to the value (read as a TOML value; a
//! bare word that is not one is a string), the table is written back out and read by the same
//! schema parser as a file. So an override is validated exactly like the file (unknown keys,
//! wrong types, out-of-range numbers), and the result records its overrides and its text.
//!
//! ```
//! use armlock::design::Design;
//! let d = Design::load("grace-fo").unwrap();
//! let e = d.with_overrides(&[("stages.G0.k".into(), "6".into())]).unwrap();
//! assert_eq!(e.overrides, vec![("stages.G0.k".to_string(), "6".to_string())]);
//! assert!(e.source_text.contains("k = 6"));
//! let err = d.with_overrides(&[("stages.G9.k".into(), "1".into())]).unwrap_err();
//! assert!(err.to_string().contains("no stage G9"));
//! ```

use super::Design;
use crate::{Error, Result};
use toml::{Table, Value};

/// One override, `(key, value)` as given on the command line.
pub type Override = (String, String);

/// Splits `KEY=VALUE` (the command line's form) into `(key, value)`, both trimmed.
pub fn parse_assignment(s: &str) -> Result<Override> {
    match s.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(Error::input(
            format!("--set {s}"),
            "expected KEY=VALUE, e.g. `stages.G0.k=6` or `link.tau_s=2e-3`",
        )),
    }
}

/// Reads `value` as a TOML value (`6`, `2e-3`, `[0.001, 0.001]`, `{ f_hz = 1, q = 0.7 }`,
/// `true`, `"text"`); anything that does not parse as one is taken as a bare string.
pub fn parse_value(value: &str) -> Value {
    let doc = format!("v = {value}");
    match doc.parse::<Table>() {
        Ok(mut t) if t.len() == 1 => t.remove("v").unwrap_or_else(|| Value::String(value.into())),
        _ => Value::String(value.to_string()),
    }
}

/// One segment of a key path: a table key or an array index (`branches[2]`; a numeric
/// segment under an array is an index too: `arms.1.tau_s` is `arms[1].tau_s`).
#[derive(Clone, Copy)]
enum Seg<'a> {
    Key(&'a str),
    Index(usize),
}

fn segments<'a>(key: &'a str, origin: &str) -> Result<Vec<Seg<'a>>> {
    let bad = |why: &str| Error::input(origin.to_string(), why.to_string());
    let mut out = Vec::new();
    for part in key.split('.') {
        let (name, mut rest) = part.split_once('[').map_or((part, ""), |(n, r)| (n, r));
        if name.is_empty() {
            return Err(bad("empty key segment (expected e.g. `stages.G0.k`)"));
        }
        out.push(Seg::Key(name));
        while !rest.is_empty() {
            let (idx, tail) = rest
                .split_once(']')
                .ok_or_else(|| bad("unclosed `[` in the key"))?;
            let i = idx
                .parse::<usize>()
                .map_err(|_| bad(&format!("`[{idx}]` is not an array index")))?;
            out.push(Seg::Index(i));
            rest = tail.strip_prefix('[').unwrap_or(tail);
            if !tail.is_empty() && !tail.starts_with('[') {
                return Err(bad(&format!("unexpected `{tail}` after `]`")));
            }
        }
    }
    Ok(out)
}

/// Sets `key` (dotted, with `[i]` indices) to `value` in `doc`. Missing intermediate tables
/// are created (a design may leave `[repeater]` to its defaults), except stages: a missing
/// stage is an error listing the stages.
pub fn set_key(doc: &mut Table, key: &str, value: Value) -> Result<()> {
    let origin = format!("--set {key}");
    let segs = segments(key, &origin)?;
    let mut root = Value::Table(std::mem::take(doc));
    let r = set_in(&mut root, &segs, String::new(), value, &origin);
    if let Value::Table(t) = root {
        *doc = t;
    }
    r
}

fn set_in(cur: &mut Value, segs: &[Seg], path: String, value: Value, origin: &str) -> Result<()> {
    let err = |m: String| Error::input(origin.to_string(), m);
    let (seg, rest) = segs.split_first().expect("at least one segment");
    match seg {
        Seg::Key(k) => {
            if let (true, Ok(n)) = (cur.is_array(), k.parse::<usize>()) {
                let segs: Vec<Seg> = std::iter::once(Seg::Index(n))
                    .chain(rest.iter().copied())
                    .collect();
                return set_in(cur, &segs, path, value, origin);
            }
            let in_stages = path == "stages";
            let path = if path.is_empty() {
                (*k).to_string()
            } else {
                format!("{path}.{k}")
            };
            let t = cur
                .as_table_mut()
                .ok_or_else(|| err(format!("`{path}`: its parent is not a table")))?;
            if rest.is_empty() {
                t.insert((*k).to_string(), value);
                return Ok(());
            }
            if !t.contains_key(*k) {
                if in_stages {
                    let names: Vec<&str> = t.keys().map(String::as_str).collect();
                    return Err(err(format!("no stage {k} (stages: {})", names.join(", "))));
                }
                t.insert((*k).to_string(), Value::Table(Table::new()));
            }
            let next = t.get_mut(*k).expect("present");
            set_in(next, rest, path, value, origin)
        }
        Seg::Index(n) => {
            let path = format!("{path}[{n}]");
            let a = cur
                .as_array_mut()
                .ok_or_else(|| err(format!("`{path}`: not an array")))?;
            let len = a.len();
            if *n >= len {
                return Err(err(format!(
                    "`{path}`: index out of range (the array has {len} entries)"
                )));
            }
            if rest.is_empty() {
                a[*n] = value;
                return Ok(());
            }
            set_in(&mut a[*n], rest, path, value, origin)
        }
    }
}

impl Design {
    /// This design with `overrides` applied in order (see the module doc), validated like a
    /// file. The result's `source_text` is the edited document (comments are not kept),
    /// `overrides` lists this design's earlier overrides followed by these. Errors name the
    /// key and the value: `--set stages.G9.k=1: no stage G9 (stages: G0, G1, ...)`.
    pub fn with_overrides(&self, overrides: &[Override]) -> Result<Design> {
        if overrides.is_empty() {
            return Ok(self.clone());
        }
        let mut doc: Table = self.source_text.parse().map_err(|e: toml::de::Error| {
            Error::input(self.origin.clone(), format!("not a TOML table: {e}"))
        })?;
        for (k, v) in overrides {
            set_key(&mut doc, k, parse_value(v))
                .map_err(|e| rename(e, &format!("--set {k}={v}")))?;
        }
        let text = toml::to_string(&doc)
            .map_err(|e| Error::failed(format!("writing the overridden design: {e}")))?;
        let parsed = match Design::from_toml_str(&text, &self.origin) {
            Ok(d) => d,
            Err(e) => return Err(self.blame(overrides, e)),
        };
        let mut all = self.overrides.clone();
        all.extend(overrides.iter().cloned());
        Ok(Design {
            overrides: all,
            ..parsed
        })
    }

    /// The error of a set of overrides that does not validate, blamed on the first override
    /// after which the design stops validating, its message without the re-written text's
    /// line numbers (they are not the user's file's).
    fn blame(&self, overrides: &[Override], e: Error) -> Error {
        let mut doc: Table = match self.source_text.parse() {
            Ok(t) => t,
            Err(_) => return e,
        };
        for (k, v) in overrides {
            if set_key(&mut doc, k, parse_value(v)).is_err() {
                break;
            }
            let Ok(text) = toml::to_string(&doc) else {
                break;
            };
            if let Err(err) = Design::from_toml_str(&text, "") {
                return rename(err, &format!("--set {k}={v}"));
            }
        }
        e
    }
}

/// `err` re-labelled with `origin`: the key path it names (if any) is kept in the message,
/// the line/column of the re-written text and its excerpt are dropped.
fn rename(err: Error, origin: &str) -> Error {
    match err {
        Error::Input {
            origin: inner,
            message,
        } => {
            // `inner` is `file[:line:col][: key.path]`: keep the key path.
            let key = inner.split_once(": ").map(|(_, k)| k.to_string());
            let message = message.split("\n").next().unwrap_or("").to_string();
            let message = match key {
                Some(k) if !inner.starts_with("--set") => format!("{k}: {message}"),
                _ => message,
            };
            Error::input(origin.to_string(), message)
        }
        other => other,
    }
}

/// Warns once per process on stderr when a design read from a file carries a preset's name
/// but not its content (e.g. an edited copy made with `design show grace-fo > mine.toml`):
/// every output would otherwise call the user's design by the preset's name.
pub(super) fn warn_if_shadowing_preset(d: &Design) {
    use std::sync::atomic::{AtomicBool, Ordering};
    static WARNED: AtomicBool = AtomicBool::new(false);
    let Some(p) = Design::preset(&d.name) else {
        return;
    };
    if same_content(d, &p) || WARNED.swap(true, Ordering::Relaxed) {
        return;
    }
    eprintln!(
        "warning: {} is named `{}` like the preset but differs from it; give it its own name \
         (`armlock design new NAME --from {}`) so runs and reports do not call it `{}`",
        d.origin, d.name, d.name, d.name
    );
}

/// Whether two designs describe the same system (names, origins, texts aside).
fn same_content(a: &Design, b: &Design) -> bool {
    let strip = |d: &Design| Design {
        origin: String::new(),
        source_text: String::new(),
        overrides: Vec::new(),
        ..d.clone()
    };
    strip(a) == strip(b)
}

/// A copy of design text `text` with its top-level `name` and `description` replaced, every
/// other line (comments included) as it was. Keys that are missing are added at the top.
pub fn renamed_text(text: &str, name: &str, description: &str) -> String {
    let quote = |s: &str| Value::String(s.to_string()).to_string();
    let (mut seen_name, mut seen_desc, mut in_root) = (false, false, true);
    let mut out = String::with_capacity(text.len() + 64);
    for line in text.split_inclusive('\n') {
        let t = line.trim_start();
        if t.starts_with('[') {
            in_root = false;
        }
        let key = t.split('=').next().map(str::trim).unwrap_or("");
        if in_root
            && !t.starts_with('#')
            && t.contains('=')
            && (key == "name" || key == "description")
        {
            let v = if key == "name" { name } else { description };
            if key == "name" {
                seen_name = true;
            } else {
                seen_desc = true;
            }
            out.push_str(&format!("{key} = {}\n", quote(v)));
            continue;
        }
        out.push_str(line);
    }
    let mut head = String::new();
    if !seen_name {
        head.push_str(&format!("name = {}\n", quote(name)));
    }
    if !seen_desc {
        head.push_str(&format!("description = {}\n", quote(description)));
    }
    head + &out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_parse_as_toml_or_strings() {
        assert_eq!(parse_value("6"), Value::Integer(6));
        assert_eq!(parse_value("2e-3"), Value::Float(2e-3));
        assert_eq!(parse_value("zpk"), Value::String("zpk".into()));
        assert!(parse_value("[0.001, 0.001]").is_array());
    }

    /// An array of tables is indexed either way; a wrong index names the array's length.
    #[test]
    fn arms_are_indexed_with_brackets_or_a_numeric_segment() {
        let d = Design::preset("lisa-mdal-e-2.5gm").unwrap();
        for key in ["arms[1].tau_s", "arms.1.tau_s"] {
            let e = d.with_overrides(&[(key.into(), "8.34".into())]).unwrap();
            assert_eq!(e.arms[1].tau_s, 8.34, "{key}");
            assert_eq!(e.arms[0].tau_s, d.arms[0].tau_s, "{key}");
        }
        let err = d
            .with_overrides(&[("arms.2.tau_s".into(), "1".into())])
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("arms[2]") && err.contains("2 entries"),
            "{err}"
        );
    }

    #[test]
    fn renamed_text_keeps_comments_and_only_renames() {
        let (_, text) = super::super::PRESETS[0];
        let t = renamed_text(text, "mine", "my design");
        let d = Design::from_toml_str(&t, "mine.toml").unwrap();
        assert_eq!(
            (d.name.as_str(), d.description.as_str()),
            ("mine", "my design")
        );
        assert_eq!(t.matches('#').count(), text.matches('#').count());
        let p = Design::preset("grace-fo").unwrap();
        // Renamed back, the copy is the preset again: no warning for an unedited copy.
        let back = Design::from_toml_str(&renamed_text(&t, &p.name, &p.description), "x.toml");
        assert!(same_content(&back.unwrap(), &p));
        assert!(!same_content(&d, &p));
        assert_eq!(d.stages, p.stages);
        assert_eq!(d.link, p.link);
    }
}
