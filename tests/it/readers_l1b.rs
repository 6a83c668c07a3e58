//! The shipped GRACE-FO L1B files parse, with every column named from the header.

use armlock::link::readers::{
    parse_l1b, read_str, FlagClass, FlagPolicy, Kind, L1bQuantity, ReadOptions,
};

const KBR: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/fixtures/doppler/KBR1B_2023-06-01_Y_04.txt"
));
const LRI: &str = include_str!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/fixtures/doppler/LRI1B_2023-06-01_Y_04.txt"
));

/// Column names straight from the header text, independently of the reader: the
/// `    - name:` lines of the `variables:` block, with their "Nth column" comments.
fn header_columns(text: &str) -> Vec<(String, usize)> {
    let mut out = Vec::new();
    let mut in_vars = false;
    let mut pending: Option<String> = None;
    for line in text.lines() {
        if line.starts_with("# End of YAML header") {
            break;
        }
        if line == "  variables:" {
            in_vars = true;
            continue;
        }
        if !in_vars {
            continue;
        }
        if let Some(name) = line
            .strip_prefix("    - ")
            .and_then(|s| s.strip_suffix(':'))
        {
            pending = Some(name.to_string());
        } else if let Some(c) = line.trim().strip_prefix("comment: ") {
            if let Some(name) = pending.take() {
                let n: usize = c
                    .chars()
                    .take_while(|c| c.is_ascii_digit())
                    .collect::<String>()
                    .parse()
                    .unwrap();
                out.push((name, n));
            }
        }
    }
    out.sort_by_key(|(_, n)| *n);
    out
}

fn records(text: &str) -> Vec<Vec<&str>> {
    text.lines()
        .skip_while(|l| !l.starts_with("# End of YAML header"))
        .skip(1)
        .map(|l| l.split_whitespace().collect())
        .collect()
}

#[test]
fn kbr1b_parses_with_header_columns() {
    let f = parse_l1b(KBR, "KBR1B").unwrap();
    let want = header_columns(KBR);
    assert_eq!(want.len(), 16);
    let got: Vec<&str> = f.header.columns.iter().map(|c| c.name.as_str()).collect();
    let want_names: Vec<&str> = want.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(got, want_names);
    assert_eq!(got[0], "gps_time");
    assert_eq!(got[15], "qualflg");
    let recs = records(KBR);
    assert_eq!(f.lines.len(), recs.len());
    assert_eq!(recs.len(), 100);
    // Values match the text, column by column, for the first and last records.
    for r in [0, recs.len() - 1] {
        for c in 0..15 {
            let v: f64 = recs[r][c].parse().unwrap();
            assert_eq!(f.data[c][r], v, "record {r} column {}", got[c]);
        }
    }
    assert!(f.qualflg.iter().all(|&q| q == 0));
    // Units and bit meanings come from the header.
    assert_eq!(f.header.columns[1].units.as_deref(), Some("m"));
    assert_eq!(f.header.columns[2].units.as_deref(), Some("m/s"));
    let b0 = f.header.flag_bits.iter().find(|b| b.first == 0).unwrap();
    assert_eq!(b0.meaning, "Phase break");
    assert_eq!(b0.class, FlagClass::PhaseBreak);
    let interp: Vec<u8> = f
        .header
        .flag_bits
        .iter()
        .filter(|b| b.class == FlagClass::Interpolated)
        .map(|b| b.first)
        .collect();
    assert_eq!(interp, vec![6, 7]);
    assert_eq!(
        f.header.get("header.global_attributes.instrument"),
        Some("KBR")
    );

    let d = read_str(KBR, "KBR1B", &ReadOptions::default()).unwrap();
    assert_eq!(d.kind, Kind::Range);
    assert_eq!(d.start_time.as_deref(), Some("2023-06-01T00:00:00 GPS"));
    assert_eq!(d.report.median_step_s, 5.0);
    assert_eq!(d.t_s[99], 495.0);
    assert_eq!(d.values[0], -404026.3387588505);
    assert!(d.report.notes.iter().any(|n| n.contains("17280")));
}

#[test]
fn lri1b_parses_and_its_header_differs() {
    let f = parse_l1b(LRI, "LRI1B").unwrap();
    let want = header_columns(LRI);
    let got: Vec<&str> = f.header.columns.iter().map(|c| c.name.as_str()).collect();
    let want_names: Vec<&str> = want.iter().map(|(n, _)| n.as_str()).collect();
    assert_eq!(got, want_names);
    // Only two of the four SNR columns are defined (the LRI's carrier-to-noise ratios).
    let snr_defined: Vec<&str> = f
        .header
        .columns
        .iter()
        .filter(|c| c.name.ends_with("_SNR") && c.defined)
        .map(|c| c.name.as_str())
        .collect();
    assert_eq!(snr_defined, vec!["K_A_SNR", "K_B_SNR"]);
    let k_a = &f.header.columns[f.header.column("K_A_SNR").unwrap()];
    assert!(k_a.long_name.contains("CNR of laser ranging"));
    assert_eq!(k_a.units.as_deref(), Some("db-Hz"));
    let iono = &f.header.columns[f.header.column("iono_corr").unwrap()];
    assert!(iono.long_name.contains("scale correction"));
    assert!(!f.header.columns[f.header.column("ant_centr_corr").unwrap()].defined);
    // LRI's "bits 1-5" has no meaning: described as a range, classified Other.
    let b15 = f.header.flag_bits.iter().find(|b| b.first == 1).unwrap();
    assert_eq!((b15.last, b15.class), (5, FlagClass::Other));

    let d = read_str(
        LRI,
        "LRI1B",
        &ReadOptions {
            l1b_quantity: L1bQuantity::RangeRate,
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(d.kind, Kind::RangeRate);
    assert_eq!(d.report.median_step_s, 2.0);
    assert_eq!(d.values[0], -0.3205874184807668);
}

/// Flags in a record: reported with its line; rejection of a record at the end is fine, one
/// inside the data leaves a gap, which is an error.
#[test]
fn flagged_records_reported_and_rejected() {
    let recs_start = KBR.lines().position(|l| l.starts_with("# End")).unwrap() + 1;
    let mut lines: Vec<String> = KBR.lines().map(str::to_string).collect();
    let last = lines.len() - 1;
    lines[last] = lines[last].replace("00000000", "10000000"); // bit 7: interpolated
    let mid = recs_start + 50;
    lines[mid] = lines[mid].replace("00000000", "00100000"); // bit 5: Other
    let text = lines.join("\n");
    let d = read_str(&text, "k", &ReadOptions::default()).unwrap();
    let b7 = d.report.flags.iter().find(|f| f.bit == 7).unwrap();
    assert_eq!((b7.count, b7.first_line), (1, Some(last + 1)));
    assert_eq!(d.report.rejected, 0);
    let rej = ReadOptions {
        flagged: FlagPolicy::Reject,
        ..Default::default()
    };
    let d = read_str(&text, "k", &rej).unwrap();
    assert_eq!((d.report.rejected, d.t_s.len()), (1, 99));
    // Now flag a record in the middle as a phase break and reject it: a gap.
    lines[mid] = lines[mid].replace("00100000", "00000001");
    let text = lines.join("\n");
    let e = read_str(&text, "k", &rej).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("k:{}", mid + 2)) && e.contains("gap"),
        "{e}"
    );
}
