//! Controller expressions over stage names, written like the paper's equation:
//! `G0 * G1^2 * (G2 + G3) * G4 * G5^2`.
//!
//! Grammar (whitespace is free between tokens):
//! ```text
//! sum     := product ('+' product)*
//! product := power ('*' power)*
//! power   := atom ('^' integer)?        integer >= 1; `A^2^3` must be written `(A^2)^3`
//! atom    := name | '(' sum ')'         name = [A-Za-z_][A-Za-z0-9_]*
//! ```
//! Limits (errors, not crashes): powers up to [`MAX_POWER`], parentheses nested up to
//! [`MAX_DEPTH`] deep, and at most [`MAX_EXPANDED_STAGES`] stage copies once every power is
//! expanded (`((G^64)^64)^64` is 262144 copies: refused here, where it once hung). The design
//! also limits the expanded order ([`MAX_EXPANDED_ORDER`], see [`Expr::expanded_order`]).
//! `^` binds tighter than `*`, which binds tighter than `+`. Parentheses are kept in the tree
//! (`(A * B) * C` is a product whose first factor is a product), so that an expression prints
//! back ([`std::fmt::Display`]) to text that parses to the same tree.

use crate::lti::Lti;
use std::fmt;

/// The largest power `^n` accepted (each power is expanded into `n` stages in series).
pub const MAX_POWER: u32 = 64;
/// The deepest nesting of parentheses accepted.
pub const MAX_DEPTH: usize = 64;
/// The most stage copies an expression may expand to (each `^n` multiplies its base's count).
pub const MAX_EXPANDED_STAGES: u64 = 2000;
/// The most poles plus zeros a controller may have once expanded (checked by the design
/// against its stages' orders): the response, the poles' polynomial and the simulation's
/// filter sections all grow with it.
pub const MAX_EXPANDED_ORDER: u64 = 2000;

/// A parsed controller expression.
///
/// ```
/// use armlock::design::Expr;
/// let e = Expr::parse("G0 * G1^2 * (G2 + G3)").unwrap();
/// assert_eq!(e.to_string(), "G0 * G1^2 * (G2 + G3)");
/// assert_eq!(e.stage_names(), vec!["G0", "G1", "G2", "G3"]);
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Expr {
    /// A stage, by name.
    Stage(String),
    /// Parallel: the sum of two or more terms.
    Sum(Vec<Expr>),
    /// Series: the product of two or more factors.
    Product(Vec<Expr>),
    /// `base^n`, `n >= 1`: `n` identical copies of `base` in series.
    Power(Box<Expr>, u32),
}

/// Why an expression did not parse: a message and the 0-based character column it points at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParseError {
    /// What was found and what was expected.
    pub message: String,
    /// 0-based column (in characters) of the offending character.
    pub column: usize,
    /// The expression text.
    pub text: String,
}

impl fmt::Display for ParseError {
    /// Shows the message, the expression and a caret under the offending character.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{} (column {})", self.message, self.column + 1)?;
        // Tabs and newlines become spaces so that the caret lines up.
        let shown: String = self
            .text
            .chars()
            .map(|c| if c.is_whitespace() { ' ' } else { c })
            .collect();
        writeln!(f, "  {shown}")?;
        write!(f, "  {}^", " ".repeat(self.column))
    }
}

impl std::error::Error for ParseError {}

impl Expr {
    /// Parses an expression. Stage names are not checked here (see
    /// [`crate::design::Design::from_toml_str`], which checks them against the design's stages).
    pub fn parse(text: &str) -> Result<Expr, ParseError> {
        let mut p = Parser {
            chars: text.chars().collect(),
            pos: 0,
            depth: 0,
            text,
        };
        p.skip_ws();
        if p.pos == p.chars.len() {
            return Err(p.error(
                "empty expression: expected stage names joined by `*`, `+`, `^n` and parentheses",
            ));
        }
        let (e, _) = p.sum()?;
        p.skip_ws();
        if let Some(c) = p.peek() {
            let what = if c == ')' {
                "unmatched `)`".to_string()
            } else {
                format!("unexpected `{c}`: expected `*`, `+`, `^` or the end of the expression")
            };
            return Err(p.error(&what));
        }
        Ok(e)
    }

    /// The number of stage copies once every power is expanded (saturating).
    pub fn expanded_stages(&self) -> u64 {
        self.expanded_order(&|_| 1)
    }

    /// The sum over the expanded stage copies of `order(name)` (e.g. each stage's poles plus
    /// zeros), saturating: what [`Expr::to_lti_with`] would build, without building it.
    pub fn expanded_order(&self, order: &impl Fn(&str) -> u64) -> u64 {
        match self {
            Expr::Stage(n) => order(n),
            Expr::Sum(v) | Expr::Product(v) => v
                .iter()
                .fold(0u64, |a, e| a.saturating_add(e.expanded_order(order))),
            Expr::Power(b, n) => b.expanded_order(order).saturating_mul(u64::from(*n)),
        }
    }

    /// Checks the expanded order (`order(name)`: a stage's poles plus zeros) against
    /// [`MAX_EXPANDED_ORDER`]; the error message says how large it is and the limit.
    pub fn check_expanded_order(&self, order: &impl Fn(&str) -> u64) -> Result<u64, String> {
        let n = self.expanded_order(order);
        if n > MAX_EXPANDED_ORDER {
            Err(format!(
                "the expression expands to {n} poles and zeros, at most \
                 {MAX_EXPANDED_ORDER} are supported: use fewer or smaller powers"
            ))
        } else {
            Ok(n)
        }
    }

    /// The distinct stage names used, in order of first appearance.
    pub fn stage_names(&self) -> Vec<&str> {
        let mut out: Vec<&str> = Vec::new();
        self.visit_names(&mut |n| {
            if !out.contains(&n) {
                out.push(n);
            }
        });
        out
    }

    fn visit_names<'a>(&'a self, f: &mut impl FnMut(&'a str)) {
        match self {
            Expr::Stage(n) => f(n),
            Expr::Sum(v) | Expr::Product(v) => v.iter().for_each(|e| e.visit_names(f)),
            Expr::Power(b, _) => b.visit_names(f),
        }
    }

    /// The expression as an [`Lti`] tree, with each stage looked up by `stage(name)`.
    ///
    /// `Product`s and `Sum`s are flattened (a product of products is one product: the
    /// response is the same), and `G^n` becomes `n` copies of `G` in series. Returns the first
    /// name `stage` does not know as the error.
    pub fn to_lti_with(&self, stage: &impl Fn(&str) -> Option<Lti>) -> Result<Lti, String> {
        Ok(match self {
            Expr::Stage(n) => stage(n).ok_or_else(|| n.clone())?,
            Expr::Sum(v) => {
                let mut out = Vec::with_capacity(v.len());
                for e in v {
                    match e.to_lti_with(stage)? {
                        Lti::Sum(inner) => out.extend(inner),
                        l => out.push(l),
                    }
                }
                Lti::Sum(out)
            }
            Expr::Product(v) => {
                let mut out = Vec::with_capacity(v.len());
                for e in v {
                    push_factor(&mut out, e.to_lti_with(stage)?);
                }
                Lti::Product(out)
            }
            Expr::Power(b, n) => {
                let base = b.to_lti_with(stage)?;
                let mut out = Vec::new();
                for _ in 0..*n {
                    push_factor(&mut out, base.clone());
                }
                if out.len() == 1 {
                    out.pop().expect("one factor")
                } else {
                    Lti::Product(out)
                }
            }
        })
    }

    /// The expression as an [`Lti`] tree over `design`'s stages (see [`Expr::to_lti_with`]).
    /// A name the design does not have (only possible for an expression not validated against
    /// it) gives an [`crate::Error::Input`].
    pub fn to_lti(&self, design: &super::Design) -> crate::Result<Lti> {
        self.to_lti_with(&|n| design.stage_lti(n)).map_err(|n| {
            crate::Error::input(
                design.origin.clone(),
                format!(
                    "expression `{self}`: unknown stage `{n}`; known stages: {}",
                    design.stage_names().join(", ")
                ),
            )
        })
    }
}

fn push_factor(out: &mut Vec<Lti>, l: Lti) {
    match l {
        Lti::Product(inner) => out.extend(inner),
        l => out.push(l),
    }
}

impl fmt::Display for Expr {
    /// Prints the expression back with single spaces around `*` and `+` and parentheses
    /// exactly where the tree needs them.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Expr::Stage(n) => write!(f, "{n}"),
            Expr::Sum(v) => {
                for (i, e) in v.iter().enumerate() {
                    if i > 0 {
                        write!(f, " + ")?;
                    }
                    if matches!(e, Expr::Sum(_)) {
                        write!(f, "({e})")?;
                    } else {
                        write!(f, "{e}")?;
                    }
                }
                Ok(())
            }
            Expr::Product(v) => {
                for (i, e) in v.iter().enumerate() {
                    if i > 0 {
                        write!(f, " * ")?;
                    }
                    if matches!(e, Expr::Sum(_) | Expr::Product(_)) {
                        write!(f, "({e})")?;
                    } else {
                        write!(f, "{e}")?;
                    }
                }
                Ok(())
            }
            Expr::Power(b, n) => {
                if matches!(**b, Expr::Stage(_)) {
                    write!(f, "{b}^{n}")
                } else {
                    write!(f, "({b})^{n}")
                }
            }
        }
    }
}

/// Whether `name` can be used as a stage name in an expression.
pub fn is_valid_name(name: &str) -> bool {
    let mut c = name.chars();
    matches!(c.next(), Some(ch) if ch.is_ascii_alphabetic() || ch == '_')
        && c.all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
}

/// The 0-based character column of the first occurrence of `name` as a whole identifier in
/// the expression `text`.
pub(crate) fn name_column(text: &str, name: &str) -> Option<usize> {
    let chars: Vec<char> = text.chars().collect();
    let ident = |c: char| c.is_ascii_alphanumeric() || c == '_';
    let mut i = 0;
    while i < chars.len() {
        if ident(chars[i]) && (i == 0 || !ident(chars[i - 1])) {
            let mut j = i;
            while j < chars.len() && ident(chars[j]) {
                j += 1;
            }
            if chars[i..j].iter().copied().eq(name.chars()) {
                return Some(i);
            }
            i = j;
        } else {
            i += 1;
        }
    }
    None
}

struct Parser<'a> {
    chars: Vec<char>,
    pos: usize,
    depth: usize,
    text: &'a str,
}

impl Parser<'_> {
    fn error(&self, message: &str) -> ParseError {
        self.error_at(self.pos, message)
    }

    fn error_at(&self, column: usize, message: &str) -> ParseError {
        ParseError {
            message: message.to_string(),
            column,
            text: self.text.to_string(),
        }
    }

    fn peek(&self) -> Option<char> {
        self.chars.get(self.pos).copied()
    }

    fn skip_ws(&mut self) {
        while self.peek().is_some_and(char::is_whitespace) {
            self.pos += 1;
        }
    }

    /// The error for an expression part starting at `column` that expands to `count` copies.
    fn too_many(&self, column: usize, count: u64) -> ParseError {
        let count = if count == u64::MAX {
            "more than 1.8e19".to_string()
        } else {
            count.to_string()
        };
        self.error_at(
            column,
            &format!(
                "expression too large: it expands to {count} stage copies, at most \
                 {MAX_EXPANDED_STAGES} are supported"
            ),
        )
    }

    /// Adds `more` copies to `total`, or the error at `column` past [`MAX_EXPANDED_STAGES`].
    fn add_count(&self, total: u64, more: u64, column: usize) -> Result<u64, ParseError> {
        let t = total.saturating_add(more);
        if t > MAX_EXPANDED_STAGES {
            Err(self.too_many(column, t))
        } else {
            Ok(t)
        }
    }

    // Each level returns its subtree and its expanded stage count, so the limit is checked
    // as the text is read (no repeated walks of the tree).
    fn sum(&mut self) -> Result<(Expr, u64), ParseError> {
        let (first, mut count) = self.product()?;
        let mut terms = vec![first];
        loop {
            self.skip_ws();
            if self.peek() == Some('+') {
                self.pos += 1;
                self.skip_ws();
                let at = self.pos;
                let (t, c) = self.product()?;
                count = self.add_count(count, c, at)?;
                terms.push(t);
            } else {
                break;
            }
        }
        Ok((
            if terms.len() == 1 {
                terms.pop().expect("one term")
            } else {
                Expr::Sum(terms)
            },
            count,
        ))
    }

    fn product(&mut self) -> Result<(Expr, u64), ParseError> {
        let (first, mut count) = self.power()?;
        let mut factors = vec![first];
        loop {
            self.skip_ws();
            if self.peek() == Some('*') {
                self.pos += 1;
                self.skip_ws();
                let at = self.pos;
                let (f, c) = self.power()?;
                count = self.add_count(count, c, at)?;
                factors.push(f);
            } else {
                break;
            }
        }
        Ok((
            if factors.len() == 1 {
                factors.pop().expect("one factor")
            } else {
                Expr::Product(factors)
            },
            count,
        ))
    }

    fn power(&mut self) -> Result<(Expr, u64), ParseError> {
        let (base, count) = self.atom()?;
        self.skip_ws();
        if self.peek() != Some('^') {
            return Ok((base, count));
        }
        self.pos += 1;
        self.skip_ws();
        let start = self.pos;
        while self.peek().is_some_and(|c| c.is_ascii_digit()) {
            self.pos += 1;
        }
        if start == self.pos {
            return Err(self.error("expected an integer power >= 1 after `^`"));
        }
        let digits: String = self.chars[start..self.pos].iter().collect();
        let n: u32 = match digits.parse::<u64>() {
            Ok(0) => return Err(self.error_at(start, "expected an integer power >= 1 after `^`")),
            Ok(n) if n <= u64::from(MAX_POWER) => n as u32,
            _ => {
                return Err(self.error_at(
                    start,
                    &format!("power too large: at most {MAX_POWER} is supported"),
                ))
            }
        };
        if self.peek() == Some('.') {
            return Err(self.error("expected an integer power >= 1 after `^`, not a decimal"));
        }
        self.skip_ws();
        if self.peek() == Some('^') {
            return Err(self.error("a power of a power needs parentheses: write `(A^2)^3`"));
        }
        let total = count.saturating_mul(u64::from(n));
        if total > MAX_EXPANDED_STAGES {
            return Err(self.too_many(start, total));
        }
        Ok((Expr::Power(Box::new(base), n), total))
    }

    fn atom(&mut self) -> Result<(Expr, u64), ParseError> {
        self.skip_ws();
        match self.peek() {
            None => Err(self.error("unexpected end of expression: expected a stage name or `(`")),
            Some('(') => {
                let open = self.pos;
                if self.depth == MAX_DEPTH {
                    return Err(self.error(&format!(
                        "parentheses nested too deep: at most {MAX_DEPTH} levels are supported"
                    )));
                }
                self.depth += 1;
                self.pos += 1;
                self.skip_ws();
                if self.peek() == Some(')') {
                    return Err(self.error("empty parentheses: expected a stage name or `(`"));
                }
                let e = self.sum()?;
                self.skip_ws();
                match self.peek() {
                    Some(')') => {
                        self.pos += 1;
                        self.depth -= 1;
                        Ok(e)
                    }
                    None => Err(self.error_at(open, "unclosed `(`")),
                    Some(c) => {
                        Err(self.error(&format!("unexpected `{c}`: expected `*`, `+`, `^` or `)`")))
                    }
                }
            }
            Some(c) if c.is_ascii_alphabetic() || c == '_' => {
                let start = self.pos;
                while self
                    .peek()
                    .is_some_and(|c| c.is_ascii_alphanumeric() || c == '_')
                {
                    self.pos += 1;
                }
                Ok((Expr::Stage(self.chars[start..self.pos].iter().collect()), 1))
            }
            Some(c) => Err(self.error(&format!("unexpected `{c}`: expected a stage name or `(`"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn s(n: &str) -> Expr {
        Expr::Stage(n.into())
    }

    #[test]
    fn precedence() {
        assert_eq!(
            Expr::parse("A + B * C").unwrap(),
            Expr::Sum(vec![s("A"), Expr::Product(vec![s("B"), s("C")])])
        );
        assert_eq!(
            Expr::parse("A * B^2").unwrap(),
            Expr::Product(vec![s("A"), Expr::Power(Box::new(s("B")), 2)])
        );
    }

    #[test]
    fn error_column() {
        let e = Expr::parse("A * * B").unwrap_err();
        assert_eq!(e.column, 4);
        assert!(e.to_string().ends_with("\n      ^"), "{e}");
    }
}
