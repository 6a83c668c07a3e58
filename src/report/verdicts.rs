//! Requirement verdicts in the reports: the GRACE-FO design against the paper's claims as a
//! requirements file (`designs/requirements/grace-fo-paper.toml`), and the LISA designs
//! against their own tables, each judged by the one judge ([`crate::verdict::judge`]) on
//! the same analysis `armlock analyze` makes.

use super::fmt_num;
use super::page::Table;
use crate::design::Design;
use crate::requirements::{Requirements, Verdict};
use crate::run::{AnalyzeRequest, DesignSource, DopplerSource};
use crate::Result;

/// The paper's claims as requirements (the file `armlock tune` and the tests read).
const PAPER: &str = include_str!("../../designs/requirements/grace-fo-paper.toml");

/// Where [`PAPER`] lives, for errors and the page.
pub const PAPER_PATH: &str = "designs/requirements/grace-fo-paper.toml";

/// `design` judged against the paper's requirements, as `armlock analyze --requirements
/// designs/requirements/grace-fo-paper.toml` judges it (with the shipped Doppler day if
/// `doppler`, else its pulling requirement fails as not computed).
pub fn against_paper(design: &Design, doppler: bool) -> Result<Vec<Verdict>> {
    let req = AnalyzeRequest {
        design: DesignSource::Given(Box::new(design.clone())),
        doppler: if doppler {
            DopplerSource::Shipped
        } else {
            DopplerSource::None
        },
        requirements: Some(Requirements::from_toml_str(PAPER, PAPER_PATH)?),
        out: None,
        figures: false,
        ..AnalyzeRequest::default()
    };
    Ok(crate::run::analyze(&req)?.verdicts)
}

/// The verdicts as rows: requirement, verdict, measured, limit, where, margin, note.
pub fn table(vs: &[Verdict]) -> Table {
    Table {
        header: [
            "requirement",
            "verdict",
            "measured",
            "limit",
            "where (Hz)",
            "margin",
            "note",
        ]
        .map(String::from)
        .to_vec(),
        rows: vs.iter().map(row).collect(),
    }
}

fn row(v: &Verdict) -> Vec<String> {
    vec![
        v.describe(),
        if v.pass { "PASS" } else { "FAIL" }.into(),
        fmt_num(v.measured),
        fmt_num(v.limit),
        v.f.map_or(String::new(), fmt_num),
        fmt_num(v.margin),
        v.note.clone().unwrap_or_default(),
    ]
}

/// [`table`] as a markdown table (the LISA study's page is markdown).
pub fn markdown(vs: &[Verdict]) -> String {
    let t = table(vs);
    let cell = |s: &str| s.replace('|', "\\|");
    let mut s = format!(
        "| {} |\n|{}\n",
        t.header.join(" | "),
        "---|".repeat(t.header.len())
    );
    for r in &t.rows {
        let cells: Vec<String> = r.iter().map(|c| cell(c)).collect();
        s.push_str(&format!("| {} |\n", cells.join(" | ")));
    }
    s
}
