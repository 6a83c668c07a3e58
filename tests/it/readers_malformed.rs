//! Malformed ranging files: one clear `Error::Input` naming file and line; the CLI exits 2.

use armlock::link::doppler::{process, ChainConfig};
use armlock::link::readers::{read_file, Kind, ReadOptions};
use armlock::Error;
use std::path::{Path, PathBuf};
use std::process::Command;

const KBR: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/fixtures/doppler/KBR1B_2023-06-01_Y_04.txt"
));

fn shipped_rows(n: usize) -> Vec<String> {
    (0..n)
        .map(|i| {
            let s = i * 10;
            format!(
                "27/7/2010,{:02}:{:02}:{:02},{:.4}",
                s / 3600,
                (s / 60) % 60,
                s % 60,
                227000.0 + 0.1 * i as f64
            )
        })
        .collect()
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Reads `path` through the whole chain; returns the error's origin and message.
fn input_error(path: &Path) -> (String, String) {
    match process(Some(path), &ReadOptions::default(), &ChainConfig::default()) {
        Err(Error::Input { origin, message }) => (origin, message),
        other => panic!("{}: expected Error::Input, got {other:?}", path.display()),
    }
}

fn cli_exit(path: &Path, out: &Path) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_armlock"))
        .args(["doppler", "--in"])
        .arg(path)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn malformed_files_name_file_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let name = |p: &Path| p.display().to_string();
    let mut cases: Vec<(PathBuf, usize, &str)> = Vec::new();

    // A bad number on line 7.
    let mut rows = shipped_rows(200);
    rows[6] = "27/7/2010,00:01:00,22700x.5".into();
    cases.push((
        write(d, "bad_number.csv", &rows.join("\n")),
        7,
        "expected a number",
    ));
    // A NaN on line 9.
    let mut rows = shipped_rows(200);
    rows[8] = "27/7/2010,00:01:20,NaN".into();
    cases.push((write(d, "nan.csv", &rows.join("\n")), 9, "finite"));
    // Time going backwards at line 12.
    let mut rows = shipped_rows(200);
    rows.swap(10, 11);
    cases.push((write(d, "backwards.csv", &rows.join("\n")), 12, "backwards"));
    // A duplicated time at line 21.
    let mut rows = shipped_rows(200);
    rows[20] = rows[19].clone();
    cases.push((
        write(d, "duplicate.csv", &rows.join("\n")),
        21,
        "duplicated",
    ));
    // A gap: line 51 onwards shifted by 30 s (a 40 s step, median 10 s).
    let mut rows = shipped_rows(200);
    rows.drain(50..53);
    cases.push((write(d, "gap.csv", &rows.join("\n")), 51, "gap"));
    // Too short for the reader: 3 rows (a difference and a spline need 4).
    let rows = shipped_rows(3);
    cases.push((write(d, "short.csv", &rows.join("\n")), 3, "too short"));
    // Too short for the chain: a generic CSV at 1 Hz spanning 10 s (the FIR needs 12.8 s).
    let mut text = String::from("time_s,range_m\n");
    for i in 0..11 {
        text += &format!("{i},{}\n", 1000.0 + i as f64);
    }
    cases.push((write(d, "short_chain.csv", &text), 12, "too short"));
    // A truncated L1B header (cut before its end marker).
    let cut: String = KBR.lines().take(60).collect::<Vec<_>>().join("\n");
    cases.push((
        write(d, "truncated_KBR1B.txt", &cut),
        60,
        "truncated header",
    ));
    // A bad number in an L1B record: line 200 (the header ends at line 162).
    let mut l: Vec<String> = KBR.lines().map(str::to_string).collect();
    l[199] = l[199].replacen("738849", "7388x9", 1);
    cases.push((write(d, "bad_KBR1B.txt", &l.join("\n")), 200, "gps_time"));
    // A short L1B record (a field missing) on line 170.
    let mut l: Vec<String> = KBR.lines().map(str::to_string).collect();
    let mut f: Vec<&str> = l[169].split_whitespace().collect();
    f.remove(3);
    l[169] = f.join(" ");
    cases.push((
        write(d, "fields_KBR1B.txt", &l.join("\n")),
        170,
        "expected 16",
    ));

    for (path, line, what) in &cases {
        let (origin, message) = input_error(path);
        assert_eq!(origin, format!("{}:{line}", name(path)), "{message}");
        assert!(message.contains(what), "{}: {message}", name(path));
        let (code, stderr) = cli_exit(path, &d.join("out"));
        assert_eq!(code, 2, "{}: {stderr}", name(path));
        assert!(stderr.contains(&origin), "{stderr}");
    }
}

#[test]
fn generic_csv_units_and_columns() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("# a comment\nindex,t_ms,range_rate_km_s\n");
    for i in 0..50 {
        text += &format!("{i},{},{}\n", i * 1000, 0.001 * i as f64);
    }
    let p = write(dir.path(), "rate.csv", &text);
    let d = read_file(&p, &ReadOptions::default()).unwrap();
    assert_eq!(d.kind, Kind::RangeRate);
    assert_eq!(d.t_s[3], 3.0);
    assert!((d.values[3] - 3.0).abs() < 1e-12);
    // No unit in the name: an error naming the header line, unless --units says.
    let mut text = String::from("time,dist\n");
    for i in 0..50 {
        text += &format!("{i},{}\n", i);
    }
    let p = write(dir.path(), "nounit.csv", &text);
    let e = read_file(
        &p,
        &ReadOptions {
            range_col: Some("dist".into()),
            ..Default::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.starts_with(&format!("{}:1", p.display())) && e.contains("unit"),
        "{e}"
    );
    let d = read_file(
        &p,
        &ReadOptions {
            range_col: Some("dist".into()),
            units: Some("time=s,range=km".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!((d.kind, d.values[2]), (Kind::Range, 2000.0));
    // A named column that does not exist.
    let e = read_file(
        &p,
        &ReadOptions {
            range_col: Some("nope".into()),
            ..Default::default()
        },
    )
    .unwrap_err();
    assert!(matches!(e, Error::Input { .. }));
}
