//! A [`Node`] tree flattened into a straight sequence of leaf steps over a few registers, so
//! a sample costs one pass over the leaves: no recursion, no per-level slicing (the two-arm
//! model steps three such filters per sample, with 30 states between them).
//!
//! Register 0 holds the input, register 1 the output. A series node chains its children
//! through fresh registers; a parallel node's children all read the same register and sum
//! into one, the first as `0 + y` like the tree's running sum: the same operations in the
//! same order as [`Node::step`], so the result is bit for bit the tree's.

use super::kernels::{bank_step, cascade_step, FirstOrderChain};
use super::section::Section;
use super::tree::Node;

/// Registers a program may use (deeper trees fall back to the tree walk).
pub(super) const MAX_REGS: usize = 16;

/// One leaf of the tree, with where its state lives and which registers it reads and writes.
#[derive(Debug, Clone)]
struct Op {
    leaf: Leaf,
    /// Its state variables: `x[at..at + len]`.
    at: usize,
    len: usize,
    src: usize,
    dst: usize,
    write: Write,
}

#[derive(Debug, Clone)]
enum Leaf {
    Gain(f64),
    Chain(FirstOrderChain),
    Cascade {
        g: f64,
        secs: Vec<Section>,
    },
    Bank {
        d_sum: f64,
        k: Vec<f64>,
        e: Vec<f64>,
    },
}

/// How an op's output reaches its register.
#[derive(Debug, Clone, Copy)]
enum Write {
    Set,
    /// `0 + y` (the first term of a parallel sum, as the tree's sum starts from 0).
    First,
    Add,
}

/// The flattened filter.
#[derive(Debug, Clone)]
pub(super) struct Program {
    ops: Vec<Op>,
}

impl Program {
    /// The program of `root`, or `None` if it needs more than [`MAX_REGS`] registers.
    pub(super) fn of(root: &Node) -> Option<Program> {
        let mut p = Program { ops: Vec::new() };
        let mut regs = 2;
        p.compile(root, 0, 0, 1, Write::Set, &mut regs)?;
        Some(p)
    }

    /// Appends the ops of `node` (state from `at`), reading `src`, writing `dst` by `write`.
    fn compile(
        &mut self,
        node: &Node,
        at: usize,
        src: usize,
        dst: usize,
        write: Write,
        regs: &mut usize,
    ) -> Option<()> {
        let leaf = match node {
            Node::Series(v) => {
                let (mut cur, mut off) = (src, at);
                for (i, (c, n)) in v.iter().enumerate() {
                    let last = i + 1 == v.len();
                    let out = if last {
                        dst
                    } else {
                        *regs += 1;
                        (*regs <= MAX_REGS).then_some(*regs - 1)?
                    };
                    self.compile(
                        c,
                        off,
                        cur,
                        out,
                        if last { write } else { Write::Set },
                        regs,
                    )?;
                    cur = out;
                    off += n;
                }
                if v.is_empty() {
                    // (an empty series passes its input through)
                    self.push(Leaf::Gain(1.0), at, 0, src, dst, write);
                }
                return Some(());
            }
            Node::Parallel(v) => {
                let mut off = at;
                for (i, (c, n)) in v.iter().enumerate() {
                    let w = match (i, write) {
                        (0, Write::Set) => Write::First,
                        (_, Write::Set) => Write::Add,
                        // Already summing into `dst`: `dst + (0 + a + b)` is not
                        // `dst + a + b`; sum into a fresh register first.
                        _ => return self.nested_sum(node, at, src, dst, write, regs),
                    };
                    self.compile(c, off, src, dst, w, regs)?;
                    off += n;
                }
                if v.is_empty() {
                    self.push(Leaf::Gain(0.0), at, 0, src, dst, write);
                }
                return Some(());
            }
            Node::Gain(g) => Leaf::Gain(*g),
            Node::Chain(c) => Leaf::Chain(c.clone()),
            Node::Cascade { g, secs } => Leaf::Cascade {
                g: *g,
                secs: secs.clone(),
            },
            Node::Bank { d_sum, k, e } => Leaf::Bank {
                d_sum: *d_sum,
                k: k.clone(),
                e: e.clone(),
            },
        };
        self.push(leaf, at, node.state_len(), src, dst, write);
        Some(())
    }

    /// A parallel node whose sum is itself added to or chained from another: sum it into a
    /// fresh register, then move that register into `dst`.
    fn nested_sum(
        &mut self,
        node: &Node,
        at: usize,
        src: usize,
        dst: usize,
        write: Write,
        regs: &mut usize,
    ) -> Option<()> {
        *regs += 1;
        let tmp = (*regs <= MAX_REGS).then_some(*regs - 1)?;
        self.compile(node, at, src, tmp, Write::Set, regs)?;
        self.push(Leaf::Gain(1.0), at, 0, tmp, dst, write);
        Some(())
    }

    fn push(&mut self, leaf: Leaf, at: usize, len: usize, src: usize, dst: usize, write: Write) {
        self.ops.push(Op {
            leaf,
            at,
            len,
            src,
            dst,
            write,
        });
    }

    /// One sample: the output for input `u`, the state `x` advanced.
    #[inline(always)]
    pub(super) fn step(&self, x: &mut [f64], u: f64) -> f64 {
        let mut r = [0.0; MAX_REGS];
        r[0] = u;
        for op in &self.ops {
            let Some(xs) = x.get_mut(op.at..op.at + op.len) else {
                continue;
            };
            let v = r[op.src];
            let y = match &op.leaf {
                Leaf::Gain(g) => g * v,
                Leaf::Chain(c) => c.step(xs, v),
                Leaf::Cascade { g, secs } => cascade_step(*g, secs, xs, v),
                Leaf::Bank { d_sum, k, e } => bank_step(*d_sum, k, e, xs, v),
            };
            r[op.dst] = match op.write {
                Write::Set => y,
                Write::First => 0.0 + y,
                Write::Add => r[op.dst] + y,
            };
        }
        r[1]
    }
}

#[cfg(test)]
mod tests {
    use super::super::tree::build;
    use super::super::Method;
    use super::*;
    use crate::lti::Lti;
    use num_complex::Complex64;

    fn zpk(k: f64, zeros: &[f64], poles: &[Complex64]) -> Lti {
        Lti::Zpk {
            k,
            zeros: zeros.iter().map(|&z| Complex64::new(z, 0.0)).collect(),
            poles: poles.to_vec(),
        }
    }

    fn re(x: f64) -> Complex64 {
        Complex64::new(x, 0.0)
    }

    /// Trees of every shape the builder makes (chains, cascades with second-order sections,
    /// banks, mixed parallel sums, a sum inside a product inside a sum): the program gives
    /// the tree walk's output bit for bit, sample after sample, from a random input.
    #[test]
    fn the_program_steps_exactly_as_the_tree() {
        let c = Complex64::new(-30.0, 200.0);
        let lp = |p: f64| zpk(p, &[], &[re(-p)]);
        let shapes = [
            // a chain times a mixed sum (a two-pole branch beside single poles): lisa-mdal's
            Lti::Product(vec![
                zpk(2.0, &[-1.0, -3.0], &[re(-5.0), re(-7.0), re(-11.0)]),
                Lti::Sum(vec![
                    zpk(1.0, &[], &[re(-2.0), re(-40.0)]),
                    lp(3.0),
                    lp(30.0),
                    lp(300.0),
                ]),
            ]),
            // second-order sections in a branch, a sum nested in a product in a sum
            Lti::Sum(vec![
                zpk(5.0, &[-1.0], &[c, c.conj()]),
                Lti::Product(vec![
                    lp(50.0),
                    Lti::Sum(vec![lp(4.0), zpk(1.0, &[], &[c, c.conj()])]),
                ]),
                lp(9.0),
            ]),
            // a bank of single poles and a gain (the GRACE-FO shape's sum)
            Lti::Product(vec![
                lp(20.0),
                Lti::Sum(vec![Lti::gain(0.5), lp(1.0), lp(10.0), lp(100.0)]),
            ]),
        ];
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (i, lti) in shapes.iter().enumerate() {
            let root = build(lti, 1e3, Method::Bilinear, "test", 0).unwrap();
            let prog = Program::of(&root).expect("few registers");
            let n = root.state_len();
            let (mut xt, mut xp) = (vec![0.0; n], vec![0.0; n]);
            for k in 0..2000 {
                let u = next();
                let (yt, yp) = (root.step(&mut xt, u), prog.step(&mut xp, u));
                assert_eq!(yt.to_bits(), yp.to_bits(), "shape {i}, sample {k}");
            }
            assert_eq!(xt, xp, "shape {i}: states");
            assert!(xt.iter().any(|&x| x != 0.0), "shape {i}: the state moved");
        }
    }
}
