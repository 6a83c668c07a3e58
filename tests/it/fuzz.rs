//! Property-based fuzzing of every library parser (issue 14): design TOML and the controller
//! expression, the three ranging formats, and `.npy` bytes. Each case asserts no panic (a
//! panic fails the case) and bounded memory: the heap this thread holds at its peak while
//! parsing stays below a fixed budget above what it held before (the per-thread counting
//! allocator of [`crate::output_memory`]). About 3000 cases in all; the module runs in
//! seconds (`cargo test --release --test it fuzz::`).

use crate::output_memory::{LIVE, PEAK};
use armlock::design::{Design, Expr, MAX_EXPANDED_STAGES};
use armlock::link::readers::{read_str, Format, ReadOptions};
use armlock::sim::output::read_npy_bytes;
use proptest::prelude::*;

/// The most heap a parse may add (bytes): inputs here are at most ~100 kB, so 64 MB is a
/// bound no legitimate parse approaches and every unbounded allocation of issue 14 exceeds.
const HEAP_BUDGET: isize = 64 << 20;

/// Runs `f` and returns the peak heap it added on this thread (bytes).
fn peak_of<T>(f: impl FnOnce() -> T) -> (T, isize) {
    let base = LIVE.get();
    PEAK.set(base);
    let out = f();
    (out, PEAK.get() - base)
}

fn bounded<T>(what: &str, f: impl FnOnce() -> T) -> T {
    let (out, peak) = peak_of(f);
    assert!(peak < HEAP_BUDGET, "{what}: {peak} bytes of heap");
    out
}

/// Numbers a hostile design might hold.
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        (-1e3f64..1e3).prop_map(|v| format!("{v:?}")),
        Just("1e300".to_string()),
        Just("-1e300".to_string()),
        Just("1e-300".to_string()),
        Just("0.0".to_string()),
        Just("-0.0".to_string()),
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("1e6".to_string()),
        Just("99999999999999999999".to_string()),
        any::<i64>().prop_map(|v| v.to_string()),
    ]
}

/// Expressions over G0..G3 with powers, sums, products and parentheses (and some garbage).
fn expression() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        Just("G0".to_string()),
        Just("G1".to_string()),
        Just("G2".to_string()),
        Just("G3".to_string()),
        Just("Gx".to_string()),
    ];
    leaf.prop_recursive(5, 40, 4, |inner| {
        prop_oneof![
            (inner.clone(), 0u32..100).prop_map(|(e, n)| format!("({e})^{n}")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("{a} * {b}")),
            (inner.clone(), inner.clone()).prop_map(|(a, b)| format!("({a} + {b})")),
            (inner.clone(), "[ ()*+^0-9a-z]{0,3}").prop_map(|(a, g)| format!("{a}{g}")),
        ]
    })
}

fn design_text() -> impl Strategy<Value = String> {
    (
        expression(),
        number(),
        number(),
        number(),
        number(),
        number(),
        0usize..4,
    )
        .prop_map(|(e, k, z, p, q, tau, kind)| {
            let g1 = match kind {
                0 => format!("type = \"gain\"\nk = {k}"),
                1 => format!("type = \"zpk\"\nk = {k}\nzeros_hz = [{z}]\npoles_hz = [{p}]"),
                2 => format!("type = \"zpk\"\nk = {k}\npoles_hz = [{{ f_hz = {p}, q = {q} }}]"),
                _ => format!("type = \"parallel\"\nbranches = [{{ k = {k}, poles_hz = [{p}] }}]"),
            };
            format!(
                "controller = \"{e}\"\n[link]\ntau_s = {tau}\n[stages.G0]\ntype = \"gain\"\nk = 2.0\n\
                 [stages.G1]\n{g1}\n[stages.G2]\ntype = \"zpk\"\nzeros_hz = [0.0]\npoles_hz = [1e-3]\n\
                 [stages.G3]\ntype = \"differentiator\"\n"
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 600, ..ProptestConfig::default() })]

    #[test]
    fn expressions_parse_or_fail_cleanly(text in prop_oneof![expression(), "[ ()*+^0-9A-Za-z_]{0,60}"]) {
        if let Ok(e) = bounded(&text, || Expr::parse(&text)) {
            prop_assert!(e.expanded_stages() <= MAX_EXPANDED_STAGES);
            // It prints back to text that parses to the same tree.
            prop_assert_eq!(Expr::parse(&e.to_string()).unwrap(), e);
        }
    }

    #[test]
    fn designs_parse_or_fail_cleanly(text in design_text()) {
        let d = bounded(&text, || Design::from_toml_str(&text, "fuzz.toml"));
        if let Ok(d) = d {
            // What validated builds: the controller as a tree, in bounded memory.
            let g = bounded(&text, || d.controller_lti());
            prop_assert!(g.poles().len() as u64 <= armlock::design::MAX_EXPANDED_ORDER);
            let _ = g.eval_hz(1.0);
        }
    }
}

/// A hostile field of a ranging record.
fn field() -> impl Strategy<Value = String> {
    prop_oneof![
        number(),
        "[0-9:/.,eE+-]{0,12}",
        Just(String::new()),
        Just("\u{feff}".to_string()),
    ]
}

/// One record of each ranging format, with hostile fields.
fn ranging_text() -> impl Strategy<Value = (String, usize)> {
    (
        prop::collection::vec((field(), field(), field()), 0..12),
        0usize..4,
        any::<bool>(),
    )
        .prop_map(|(rows, fmt, newline)| {
            let mut s = String::new();
            if fmt == 1 {
                s.push_str("time_s,range_m\n");
            }
            for (i, (a, b, c)) in rows.iter().enumerate() {
                let line = match fmt {
                    0 => format!("27/7/2010,00:00:{:02},{c}", i % 60),
                    1 => format!("{a},{c}"),
                    2 => format!("{a}/{b}/2010,{b}:{a},{c}"),
                    _ => format!("{a},{b},{c}"),
                };
                s.push_str(&line);
                s.push('\n');
            }
            if !newline {
                s.pop();
            }
            (s, fmt)
        })
}

fn opts(fmt: usize) -> ReadOptions {
    ReadOptions {
        format: [Format::Shipped, Format::Csv, Format::Auto, Format::L1b][fmt % 4],
        ..Default::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 800, ..ProptestConfig::default() })]

    #[test]
    fn ranging_texts_read_or_fail_cleanly((text, fmt) in ranging_text()) {
        for f in [fmt, 2] {
            if let Ok(d) = bounded(&text, || read_str(&text, "fuzz.csv", &opts(f))) {
                prop_assert_eq!(d.t_s.len(), d.values.len());
                prop_assert!(d.t_s.windows(2).all(|w| w[1] > w[0]));
            }
        }
    }
}

const KBR: &str = include_str!("../../fixtures/doppler/KBR1B_2023-06-01_Y_04.txt");

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// The L1B fixture cut, spliced or overwritten at random places.
    #[test]
    fn mutated_l1b_reads_or_fails_cleanly(
        cut in 0usize..KBR.len(),
        at in 0usize..KBR.len(),
        junk in "[ -~\n]{0,40}",
        mode in 0usize..3,
    ) {
        let floor = |i: usize| (0..=i).rev().find(|&j| KBR.is_char_boundary(j)).unwrap_or(0);
        let (cut, at) = (floor(cut), floor(at.min(cut)));
        let text = match mode {
            0 => KBR[..cut].to_string(),
            1 => format!("{}{junk}{}", &KBR[..at], &KBR[at..]),
            _ => format!("{}{junk}{}", &KBR[..at], &KBR[cut..]),
        };
        let _ = bounded("l1b", || read_str(&text, "fuzz.txt", &opts(3)));
        let _ = bounded("l1b auto", || read_str(&text, "fuzz.txt", &opts(2)));
    }
}

/// A `.npy` file: version, dtype, shape and data length all chosen by the strategy.
fn npy_bytes() -> impl Strategy<Value = Vec<u8>> {
    (
        0u8..4,
        prop_oneof![
            Just("<f8"),
            Just("<f4"),
            Just(">f8"),
            Just("<i8"),
            Just("|u1"),
            Just("<c16")
        ],
        prop_oneof![
            Just("(3,)".to_string()),
            Just("()".to_string()),
            Just("(100000000000,)".to_string()),
            Just("(18446744073709551615,)".to_string()),
            Just("(2, 3)".to_string()),
            Just("(-1,)".to_string()),
            (0u64..64).prop_map(|n| format!("({n},)")),
            "[(),0-9 ]{0,12}",
        ],
        any::<bool>(),
        prop::collection::vec(any::<u8>(), 0..300),
        any::<u16>(),
    )
        .prop_map(|(ver, dtype, shape, fortran, data, hlen_noise)| {
            let dict = format!(
                "{{'descr': '{dtype}', 'fortran_order': {}, 'shape': {shape}, }}",
                if fortran { "True" } else { "False" }
            );
            let mut b = b"\x93NUMPY".to_vec();
            b.push(ver);
            b.push(0);
            let hlen = if hlen_noise % 7 == 0 {
                hlen_noise as usize
            } else {
                dict.len()
            };
            if ver >= 2 {
                b.extend_from_slice(&(hlen as u32).to_le_bytes());
            } else {
                b.extend_from_slice(&(hlen as u16).to_le_bytes());
            }
            b.extend_from_slice(dict.as_bytes());
            b.extend_from_slice(&data);
            b
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 800, ..ProptestConfig::default() })]

    #[test]
    fn npy_bytes_read_or_fail_cleanly(b in prop_oneof![npy_bytes(), prop::collection::vec(any::<u8>(), 0..64)]) {
        if let Ok(v) = bounded("npy", || read_npy_bytes(&b, "fuzz.npy")) {
            // Nothing is invented: the values fit in the bytes given.
            prop_assert!(v.len() <= b.len());
        }
    }
}

/// The budget check can fail: a 100 MB allocation inside `peak_of` is seen.
#[test]
fn the_heap_counter_sees_a_large_allocation() {
    let (v, peak) = peak_of(|| vec![1u8; 100 << 20]);
    assert_eq!(v.len(), 100 << 20);
    assert!(peak > HEAP_BUDGET, "{peak}");
}
