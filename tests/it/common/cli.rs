//! Running the `armlock` binary from a test.
use std::process::{Command, Output};

/// A command for the `armlock` binary this test build made.
pub fn armlock() -> Command {
    Command::new(env!("CARGO_BIN_EXE_armlock"))
}

/// Runs `cmd` (made by [`armlock`], with `args` already added), which must succeed: its output.
pub fn succeed(cmd: &mut Command, args: &[&str]) -> Output {
    let o = cmd.output().unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    o
}
