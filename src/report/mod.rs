//! The paper's reproduction: `armlock reproduce` and its report.

pub mod page;
