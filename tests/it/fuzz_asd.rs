//! Property-based fuzzing of `armlock asd`'s inputs (issue 14): CSV and plain text
//! ([`armlock::spectral::input`]) and `.npz` archives (mutated bytes of a valid archive,
//! read through [`armlock::sim::output::Npz`]). `.npy` bytes are fuzzed in [`crate::fuzz`].
//! Each case asserts no panic and bounded heap (the counting allocator of
//! [`crate::output_memory`]); well-formed CSVs must read back exactly what was written.

use crate::output_memory::{LIVE, PEAK};
use armlock::spectral::input::{parse_csv, parse_lines};
use proptest::prelude::*;

/// The most heap a parse may add (bytes); the inputs are at most tens of kB.
const HEAP_BUDGET: isize = 64 << 20;

fn bounded<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let base = LIVE.get();
    PEAK.set(base);
    let out = f();
    let peak = PEAK.get() - base;
    assert!(peak < HEAP_BUDGET, "{what}: {peak} bytes of heap");
    out
}

/// A cell a hostile CSV might hold.
fn cell() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => (-1e6f64..1e6).prop_map(|v| format!("{v:e}")),
        1 => Just("nan".to_string()),
        1 => Just("-inf".to_string()),
        1 => Just("1e999".to_string()),
        1 => Just(String::new()),
        1 => Just("\"1.5\"".to_string()),
        1 => Just("\"unterminated".to_string()),
        1 => Just("\u{feff}2".to_string()),
        1 => Just("# not a comment here".to_string()),
        1 => "[ -~]{0,8}",
        1 => "\\PC{0,4}",
        1 => Just("\u{0}\u{1b}[2J".to_string()),
    ]
}

/// A header name.
fn name() -> impl Strategy<Value = String> {
    prop_oneof![
        Just("t".to_string()),
        Just("a".to_string()),
        Just("b".to_string()),
        Just("\"quoted, name\"".to_string()),
        Just(String::new()),
        "[a-z_]{1,6}",
        Just("\u{1b}x".to_string()),
    ]
}

/// A CSV text: optional BOM, a header, rows of (maybe ragged) cells, comments, line endings.
fn csv_text() -> impl Strategy<Value = String> {
    (
        any::<bool>(),
        prop::collection::vec(name(), 0..6),
        prop::collection::vec(prop::collection::vec(cell(), 0..7), 0..40),
        prop_oneof![Just("\n"), Just("\r\n"), Just("\r")],
        0usize..5,
    )
        .prop_map(|(bom, header, rows, eol, comment_every)| {
            let mut s = String::new();
            if bom {
                s.push('\u{feff}');
            }
            s.push_str(&header.join(","));
            s.push_str(eol);
            for (i, r) in rows.iter().enumerate() {
                if comment_every > 0 && i % (comment_every + 1) == 0 {
                    s.push_str("# comment");
                    s.push_str(eol);
                }
                s.push_str(&r.join(","));
                s.push_str(eol);
            }
            s
        })
}

/// A well-formed CSV: `t,a,b`, `rows` rows of finite numbers, with comments and a BOM.
fn good_csv() -> impl Strategy<Value = (String, Vec<[f64; 3]>)> {
    (
        prop::collection::vec(prop::array::uniform3(-1e9f64..1e9), 0..200),
        any::<bool>(),
    )
        .prop_map(|(rows, bom)| {
            let mut s = String::from(if bom { "\u{feff}t, a ,b\n" } else { "t,a,b\n" });
            for (i, r) in rows.iter().enumerate() {
                if i % 17 == 3 {
                    s.push_str("# a comment line\n");
                }
                // `{:?}` round-trips an f64 exactly.
                s.push_str(&format!("{:?}, {:?},{:?}\n", r[0], r[1], r[2]));
            }
            (s, rows)
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn csv_inputs_read_or_fail_cleanly(text in csv_text(), pick in 0usize..3) {
        let channels: Vec<String> = match pick {
            0 => vec![],
            1 => vec!["a".into()],
            _ => vec!["a".into(), "zz".into()],
        };
        match bounded("csv", || parse_csv(&text, "fuzz.csv", &channels)) {
            Ok(cols) => {
                let lines = text.lines().count();
                for (n, v) in &cols {
                    prop_assert!(v.len() <= lines, "{n}: {} values from {lines} lines", v.len());
                }
                if !channels.is_empty() {
                    prop_assert_eq!(cols.len(), channels.len());
                }
            }
            Err(e) => {
                // The file is named, and nothing raw reaches the terminal.
                let m = e.to_string();
                prop_assert!(m.contains("fuzz.csv"), "{}", m);
                prop_assert!(!m.chars().any(|c| c.is_control() && c != '\n'), "{:?}", m);
            }
        }
        let _ = bounded("text", || parse_lines(&text, "fuzz.txt"));
    }

    #[test]
    fn well_formed_csvs_read_back_exactly((text, rows) in good_csv()) {
        let cols = parse_csv(&text, "good.csv", &[]).unwrap();
        // The time column is left out by default; the others in header order.
        prop_assert_eq!(cols.len(), 2);
        prop_assert_eq!(&cols[0].0, "a");
        prop_assert_eq!(&cols[1].0, "b");
        let a: Vec<f64> = rows.iter().map(|r| r[1]).collect();
        let b: Vec<f64> = rows.iter().map(|r| r[2]).collect();
        prop_assert_eq!(&cols[0].1, &a);
        prop_assert_eq!(&cols[1].1, &b);
        let t = parse_csv(&text, "good.csv", &["t".into()]).unwrap();
        let want: Vec<f64> = rows.iter().map(|r| r[0]).collect();
        prop_assert_eq!(&t[0].1, &want);
    }
}

#[test]
fn csv_errors_name_the_line_and_column() {
    let text = "t,a\n0,1\n# comment\n1,x\n";
    let e = parse_csv(text, "f.csv", &[]).unwrap_err().to_string();
    assert!(
        e.contains("f.csv:4") && e.contains("column `a`") && e.contains("`x`"),
        "{e}"
    );
    let e = parse_csv("t\n1\n", "f.csv", &[]).unwrap_err().to_string();
    assert!(e.contains("no data channels"), "{e}");
    let e = parse_lines("1\n2\nthree\n", "f.txt")
        .unwrap_err()
        .to_string();
    assert!(e.contains("f.txt:3"), "{e}");
}

/// A valid `.npz` with `t` and two channels, as bytes.
fn valid_npz() -> Vec<u8> {
    let mut buf = std::io::Cursor::new(Vec::new());
    {
        let mut w = ndarray_npy::NpzWriter::new_compressed(&mut buf);
        for (name, n) in [("t", 50usize), ("a", 50), ("b", 7)] {
            let x = ndarray::Array1::from_iter((0..n).map(|i| i as f64 * 0.5));
            w.add_array(name, &x).unwrap();
        }
        w.finish().unwrap();
    }
    buf.into_inner()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    #[test]
    fn mutated_npz_archives_read_or_fail_cleanly(
        edits in prop::collection::vec((any::<prop::sample::Index>(), any::<u8>()), 0..6),
        cut in any::<prop::sample::Index>(),
        truncate in any::<bool>(),
        size_field in any::<bool>(),
    ) {
        let mut b = valid_npz();
        for (at, v) in &edits {
            let i = at.index(b.len());
            b[i] = *v;
        }
        if size_field {
            // Forge every uncompressed-size field (local headers at offset 22, central
            // directory at offset 24) to 4 GB: the archive then claims far more than it holds.
            for (sig, off) in [(b"PK\x03\x04", 22usize), (b"PK\x01\x02", 24)] {
                let pos: Vec<usize> = b.windows(4).enumerate()
                    .filter(|(_, w)| w == sig).map(|(i, _)| i).collect();
                for p in pos {
                    if p + off + 4 <= b.len() {
                        b[p + off..p + off + 4].copy_from_slice(&u32::MAX.to_le_bytes());
                    }
                }
            }
        }
        if truncate {
            b.truncate(cut.index(b.len() + 1));
        }
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("fuzz.npz");
        std::fs::write(&path, &b).unwrap();
        bounded("npz", || {
            if let Ok(mut npz) = armlock::sim::output::Npz::open(&path) {
                for n in npz.names().to_vec() {
                    if let Ok(v) = npz.array(&n) {
                        // Nothing invented: no array longer than what was written.
                        assert!(v.len() <= 50, "{n}: {} values", v.len());
                    }
                }
            }
        });
    }
}
