//! Benchmarks (divan). Run with `cargo bench`.

fn main() {
    divan::main();
}
