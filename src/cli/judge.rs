//! `analyze --requirements FILE`: the file's `[requirements]` table (the judge itself is
//! the library's `armlock::verdict::judge`), and the exit code of a failed requirement.

use armlock::requirements::{Requirements, Verdict};
use armlock::Result;
use std::path::Path;

/// The process exit code when a requirement failed (docs/cli.md).
pub const REQUIREMENT_FAILED: i32 = 3;

/// The `[requirements]` table of a TOML file; an error if it has none.
pub fn load_file(p: &Path) -> Result<Requirements> {
    Requirements::load(p)
}

/// Some requirement failed: the command printed everything and exits with
/// [`REQUIREMENT_FAILED`].
#[derive(Debug)]
pub struct RequirementsFailed(pub Vec<String>, pub usize);

impl std::fmt::Display for RequirementsFailed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} of {} requirements failed: {}",
            self.0.len(),
            self.1,
            self.0.join(", ")
        )
    }
}

impl std::error::Error for RequirementsFailed {}

/// `Ok` if every verdict passed, else [`RequirementsFailed`].
pub fn outcome(vs: &[Verdict]) -> anyhow::Result<()> {
    let failed: Vec<String> = vs
        .iter()
        .filter(|v| !v.pass)
        .map(|v| v.name.clone())
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(RequirementsFailed(failed, vs.len()).into())
    }
}
