//! Controller expressions: precedence, whitespace, errors with their column, and a proptest
//! that printing an expression and parsing it back gives the same tree.

use armlock::design::{Design, Expr};
use armlock::lti::Lti;
use num_complex::Complex64;
use proptest::prelude::*;

fn s(n: &str) -> Expr {
    Expr::Stage(n.into())
}
fn pow(e: Expr, n: u32) -> Expr {
    Expr::Power(Box::new(e), n)
}
fn p(t: &str) -> Expr {
    Expr::parse(t).unwrap_or_else(|e| panic!("{t}: {e}"))
}

#[test]
fn precedence_and_grouping() {
    use Expr::{Product, Sum};
    assert_eq!(
        p("A + B * C"),
        Sum(vec![s("A"), Product(vec![s("B"), s("C")])])
    );
    assert_eq!(
        p("(A + B) * C"),
        Product(vec![Sum(vec![s("A"), s("B")]), s("C")])
    );
    assert_eq!(p("A * B^2"), Product(vec![s("A"), pow(s("B"), 2)]));
    assert_eq!(p("(A+B)^2"), pow(Sum(vec![s("A"), s("B")]), 2));
    assert_eq!(p("A^2 + B"), Sum(vec![pow(s("A"), 2), s("B")]));
    assert_eq!(
        p("A * B + C * D"),
        Sum(vec![
            Product(vec![s("A"), s("B")]),
            Product(vec![s("C"), s("D")])
        ])
    );
    assert_eq!(p("A + B + C"), Sum(vec![s("A"), s("B"), s("C")]));
    assert_eq!(p("((A))"), s("A"));
    assert_eq!(p("(A^2)^3"), pow(pow(s("A"), 2), 3));
    assert_eq!(
        p("G0 * G1^2 * (G2 + G3) * G4 * G5^2"),
        Product(vec![
            s("G0"),
            pow(s("G1"), 2),
            Sum(vec![s("G2"), s("G3")]),
            s("G4"),
            pow(s("G5"), 2)
        ])
    );
}

#[test]
fn whitespace_is_free() {
    let want = p("G0 * G1^2 * (G2 + G3)");
    for t in [
        "G0*G1^2*(G2+G3)",
        "  G0 *\tG1 ^ 2 * ( G2 +G3 )  ",
        "G0\n* G1^ 2*(G2\n+ G3)",
    ] {
        assert_eq!(p(t), want, "{t:?}");
    }
    assert_eq!(want.to_string(), "G0 * G1^2 * (G2 + G3)");
}

#[test]
fn errors_point_at_the_column() {
    // (expression, 0-based column of the offending character, a word the message must hold)
    let cases = [
        ("A * * B", 4, "unexpected `*`"),
        ("A +", 3, "end of expression"),
        ("A B", 2, "unexpected `B`"),
        ("(A + B", 0, "unclosed `(`"),
        ("A + B)", 5, "unmatched `)`"),
        ("A^", 2, "integer power"),
        ("A^0", 2, "integer power"),
        ("A^x", 2, "integer power"),
        ("A^2.5", 3, "not a decimal"),
        ("A^-1", 2, "integer power"),
        ("A^2^3", 3, "parentheses"),
        ("()", 1, "empty parentheses"),
        ("A * 3", 4, "stage name"),
        ("A - B", 2, "unexpected `-`"),
        ("", 0, "empty expression"),
        ("   ", 3, "empty expression"),
        ("A * (B + ^2)", 9, "unexpected `^`"),
        ("A^65", 2, "at most 64"),
        ("A^99999999999999999999", 2, "at most 64"),
        ("A *\t\n* B", 5, "unexpected `*`"),
    ];
    for (t, col, word) in cases {
        let e = Expr::parse(t).expect_err(t);
        assert_eq!(e.column, col, "{t:?}: {e}");
        assert!(e.message.contains(word), "{t:?}: {}", e.message);
        // The display shows the expression and a caret under the column.
        let shown = e.to_string();
        let lines: Vec<&str> = shown.lines().collect();
        assert_eq!(lines[1], format!("  {}", t.replace(['\t', '\n'], " ")));
        assert_eq!(lines[2], format!("  {}^", " ".repeat(col)));
    }
}

#[test]
fn nesting_is_limited_not_a_stack_overflow() {
    let ok = format!("{}A{}", "(".repeat(64), ")".repeat(64));
    assert_eq!(p(&ok), s("A"));
    let deep = format!("{}A{}", "(".repeat(100_000), ")".repeat(100_000));
    let e = Expr::parse(&deep).unwrap_err();
    assert_eq!(e.column, 64);
    assert!(e.message.contains("nested too deep"));
    assert_eq!(p("A^64"), pow(s("A"), 64));
}

#[test]
fn stage_names_in_order_of_appearance() {
    assert_eq!(p("B * A^2 * (B + C)").stage_names(), vec!["B", "A", "C"]);
}

#[test]
fn to_lti_expands_powers_and_flattens() {
    let g = |k: f64| Lti::gain(k);
    let stage = |n: &str| match n {
        "A" => Some(g(2.0)),
        "B" => Some(g(3.0)),
        "C" => Some(g(5.0)),
        _ => None,
    };
    let l = p("A * B^2 * (A + C)").to_lti_with(&stage).unwrap();
    assert_eq!(
        l,
        Lti::Product(vec![g(2.0), g(3.0), g(3.0), Lti::Sum(vec![g(2.0), g(5.0)])])
    );
    let one = Complex64::new(0.0, 1.0);
    assert_eq!(l.eval(one).re, 2.0 * 9.0 * 7.0);
    assert_eq!(
        p("(A + B)^2").to_lti_with(&stage).unwrap().eval(one).re,
        25.0
    );
    assert_eq!(p("A * Z").to_lti_with(&stage), Err("Z".to_string()));
}

#[test]
fn unknown_stage_names_it_and_lists_known_ones() {
    let text = "controller = \"G0 * G7^2\"\n[stages.G0]\ntype = \"gain\"\nk = 1\n[stages.G1]\ntype = \"differentiator\"\n";
    let e = Design::from_toml_str(text, "u.toml").unwrap_err();
    let armlock::Error::Input { origin, message } = &e else {
        panic!("{e:?}")
    };
    // Column 20 of line 1 is the `G` of `G7` inside the string.
    assert_eq!(origin, "u.toml:1:20: controller");
    assert!(message.contains("unknown stage `G7`"), "{message}");
    assert!(message.contains("known stages: G0, G1"), "{message}");
}

/// Random expression trees in the parser's canonical form (sums and products of >= 2 terms).
fn tree() -> impl Strategy<Value = Expr> {
    let leaf = prop::sample::select(vec!["G0", "G1", "G2", "stage_3", "_x", "LongName9"])
        .prop_map(|n| Expr::Stage(n.to_string()));
    leaf.prop_recursive(5, 40, 4, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 2..4).prop_map(Expr::Sum),
            prop::collection::vec(inner.clone(), 2..4).prop_map(Expr::Product),
            (inner, 1u32..5).prop_map(|(e, n)| Expr::Power(Box::new(e), n)),
        ]
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]
    #[test]
    fn display_parses_back_to_the_same_tree(e in tree()) {
        let text = e.to_string();
        let back = Expr::parse(&text).map_err(|err| TestCaseError::fail(format!("{text}: {err}")))?;
        prop_assert_eq!(back, e);
    }
}
