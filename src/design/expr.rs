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
//! `^` binds tighter than `*`, which binds tighter than `+`. Parentheses are kept in the tree
//! (`(A * B) * C` is a product whose first factor is a product), so that an expression prints
//! back ([`std::fmt::Display`]) to text that parses to the same tree.

use crate::lti::Lti;
use std::fmt;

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
        writeln!(f, "  {}", self.text)?;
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
            text,
        };
        p.skip_ws();
        if p.pos == p.chars.len() {
            return Err(p.error(
                "empty expression: expected stage names joined by `*`, `+`, `^n` and parentheses",
            ));
        }
        let e = p.sum()?;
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

    fn sum(&mut self) -> Result<Expr, ParseError> {
        let mut terms = vec![self.product()?];
        loop {
            self.skip_ws();
            if self.peek() == Some('+') {
                self.pos += 1;
                terms.push(self.product()?);
            } else {
                break;
            }
        }
        Ok(if terms.len() == 1 {
            terms.pop().expect("one term")
        } else {
            Expr::Sum(terms)
        })
    }

    fn product(&mut self) -> Result<Expr, ParseError> {
        let mut factors = vec![self.power()?];
        loop {
            self.skip_ws();
            if self.peek() == Some('*') {
                self.pos += 1;
                factors.push(self.power()?);
            } else {
                break;
            }
        }
        Ok(if factors.len() == 1 {
            factors.pop().expect("one factor")
        } else {
            Expr::Product(factors)
        })
    }

    fn power(&mut self) -> Result<Expr, ParseError> {
        let base = self.atom()?;
        self.skip_ws();
        if self.peek() != Some('^') {
            return Ok(base);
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
        let n: u32 = match digits.parse() {
            Ok(n) if n >= 1 => n,
            _ => return Err(self.error_at(start, "expected an integer power >= 1 after `^`")),
        };
        if self.peek() == Some('.') {
            return Err(self.error("expected an integer power >= 1 after `^`, not a decimal"));
        }
        self.skip_ws();
        if self.peek() == Some('^') {
            return Err(self.error("a power of a power needs parentheses: write `(A^2)^3`"));
        }
        Ok(Expr::Power(Box::new(base), n))
    }

    fn atom(&mut self) -> Result<Expr, ParseError> {
        self.skip_ws();
        match self.peek() {
            None => Err(self.error("unexpected end of expression: expected a stage name or `(`")),
            Some('(') => {
                let open = self.pos;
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
                Ok(Expr::Stage(self.chars[start..self.pos].iter().collect()))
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
