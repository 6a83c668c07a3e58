//! A [`super::DigitalFilter`]'s tree flattened into a list of leaf steps over registers: the
//! per-sample walk without recursion or slice splitting, one `match` per leaf, at any depth
//! (the two-arm loop, which inlines it: 943 -> 919 instructions per sample).
//!
//! Register 0 holds the input, register 1 the output. A series of nodes passes its value
//! through fresh registers; a parallel node sums its children's outputs into one register,
//! starting from `0.0 + first` exactly as the tree walk's `y = 0.0; y += ...` does, so the
//! plan's output is the walk's bit for bit.

use super::kernels::{bank_step, cascade_step, FirstOrderChain};
use super::section::Section;
use super::tree::Node;

/// How a step's result `y` is written to its destination register.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    /// `r = y` (a series stage).
    Set,
    /// `r = 0.0 + y` (a parallel node's first child).
    First,
    /// `r = r + y` (a parallel node's later children).
    Add,
}

/// What one step computes from its input register (the tree's leaves, moved here).
#[derive(Debug, Clone)]
enum Leaf {
    Gain(f64),
    Chain(FirstOrderChain),
    Bank {
        d_sum: f64,
        k: Vec<f64>,
        e: Vec<f64>,
    },
    Cascade {
        g: f64,
        secs: Vec<Section>,
    },
    /// The input register's value itself (a sum passed on, an empty series).
    Copy,
    /// `0.0` (an empty sum, as the walk's).
    Zero,
}

#[derive(Debug, Clone)]
struct Op {
    leaf: Leaf,
    mode: Mode,
    src: usize,
    dst: usize,
    /// The leaf's state variables: `x[at..at + len]`.
    at: usize,
    len: usize,
}

/// The flattened tree (immutable); the registers live in the filter's state.
#[derive(Debug, Clone)]
pub(super) struct Plan {
    ops: Vec<Op>,
    regs: usize,
}

impl Plan {
    /// The plan of `root` (every tree has one).
    pub(super) fn of(root: &Node) -> Plan {
        let mut p = Plan {
            ops: Vec::new(),
            regs: 2,
        };
        p.emit(root, 0, 1, Mode::Set, 0);
        p
    }

    /// Registers a state needs (input, output and the temporaries).
    pub(super) fn registers(&self) -> usize {
        self.regs
    }

    fn reg(&mut self) -> usize {
        self.regs += 1;
        self.regs - 1
    }

    fn op(&mut self, leaf: Leaf, mode: Mode, src: usize, dst: usize, at: usize, len: usize) {
        self.ops.push(Op {
            leaf,
            mode,
            src,
            dst,
            at,
            len,
        });
    }

    /// Emits `node` reading register `src`, writing `dst` in `mode`, its state at `x`.
    fn emit(&mut self, node: &Node, src: usize, dst: usize, mode: Mode, x: usize) {
        let len = node.state_len();
        match node {
            Node::Gain(g) => self.op(Leaf::Gain(*g), mode, src, dst, x, 0),
            Node::Chain(c) => self.op(Leaf::Chain(c.clone()), mode, src, dst, x, len),
            Node::Bank { d_sum, k, e } => {
                let leaf = Leaf::Bank {
                    d_sum: *d_sum,
                    k: k.clone(),
                    e: e.clone(),
                };
                self.op(leaf, mode, src, dst, x, len);
            }
            Node::Cascade { g, secs } => {
                let leaf = Leaf::Cascade {
                    g: *g,
                    secs: secs.clone(),
                };
                self.op(leaf, mode, src, dst, x, len);
            }
            Node::Series(v) => {
                let (mut from, mut off) = (src, x);
                for (i, (kid, n)) in v.iter().enumerate() {
                    if i + 1 == v.len() {
                        self.emit(kid, from, dst, mode, off);
                    } else {
                        let t = self.reg();
                        self.emit(kid, from, t, Mode::Set, off);
                        from = t;
                    }
                    off += n;
                }
                if v.is_empty() {
                    self.op(Leaf::Copy, mode, src, dst, x, 0);
                }
            }
            Node::Parallel(v) => {
                // Summed in place when the sum is the whole result, else in a temporary.
                let sum = if mode == Mode::Set { dst } else { self.reg() };
                let mut off = x;
                for (i, (kid, n)) in v.iter().enumerate() {
                    let m = if i == 0 { Mode::First } else { Mode::Add };
                    self.emit(kid, src, sum, m, off);
                    off += n;
                }
                if v.is_empty() {
                    self.op(Leaf::Zero, Mode::Set, src, sum, x, 0);
                }
                if sum != dst {
                    self.op(Leaf::Copy, mode, sum, dst, x, 0);
                }
            }
        }
    }

    /// One sample: `x` the state variables, `r` the registers ([`Plan::registers`] long).
    /// Inlined, so a caller compiled for AVX2 (the two-arm loop) runs it four lanes wide.
    #[inline(always)]
    pub(super) fn run(&self, x: &mut [f64], r: &mut [f64], u: f64) -> f64 {
        r[0] = u;
        for op in &self.ops {
            let v = r[op.src];
            let x = &mut x[op.at..op.at + op.len];
            let y = match &op.leaf {
                Leaf::Gain(g) => g * v,
                Leaf::Chain(c) => c.step(x, v),
                Leaf::Bank { d_sum, k, e } => bank_step(*d_sum, k, e, x, v),
                Leaf::Cascade { g, secs } => cascade_step(*g, secs, x, v),
                Leaf::Copy => v,
                Leaf::Zero => 0.0,
            };
            let d = &mut r[op.dst];
            *d = match op.mode {
                Mode::Set => y,
                Mode::First => 0.0 + y,
                Mode::Add => *d + y,
            };
        }
        r[1]
    }

    /// [`Plan::run`] out of line (one copy for the crate).
    #[inline(never)]
    pub(super) fn step(&self, x: &mut [f64], r: &mut [f64], u: f64) -> f64 {
        self.run(x, r, u)
    }

    /// [`Plan::step`] compiled for AVX2 (the leaves' arrays four lanes wide, three-operand
    /// instructions): the same operations in the same order, so the same bits.
    ///
    /// # Safety
    /// Only on a CPU with AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    pub(super) unsafe fn step_avx2(&self, x: &mut [f64], r: &mut [f64], u: f64) -> f64 {
        self.run(x, r, u)
    }
}

#[cfg(test)]
mod tests {
    use super::super::tree::build;
    use super::super::Method;
    use super::*;
    use crate::lti::Lti;
    use num_complex::Complex64;
    use std::f64::consts::PI;

    fn zpk(k: f64, zeros_hz: &[f64], poles_hz: &[f64]) -> Lti {
        let r = |f: &f64| Complex64::new(-2.0 * PI * f, 0.0);
        Lti::Zpk {
            k,
            zeros: zeros_hz.iter().map(r).collect(),
            poles: poles_hz.iter().map(r).collect(),
        }
    }

    /// The tree walk the plan replaced: series in turn, parallel summed from 0.0.
    fn walk(node: &Node, x: &mut [f64], u: f64) -> f64 {
        match node {
            Node::Gain(g) => g * u,
            Node::Cascade { g, secs } => cascade_step(*g, secs, x, u),
            Node::Chain(c) => c.step(x, u),
            Node::Bank { d_sum, k, e } => bank_step(*d_sum, k, e, x, u),
            Node::Series(v) => {
                let (mut y, mut rest) = (u, x);
                for (c, n) in v {
                    let (mine, tail) = rest.split_at_mut(*n);
                    y = walk(c, mine, y);
                    rest = tail;
                }
                y
            }
            Node::Parallel(v) => {
                let (mut y, mut rest) = (0.0, x);
                for (c, n) in v {
                    let (mine, tail) = rest.split_at_mut(*n);
                    y += walk(c, mine, u);
                    rest = tail;
                }
                y
            }
        }
    }

    /// Trees with series inside parallel inside series, a second-order cascade, a bank and
    /// a pure gain: the LISA controller's shape and deeper ones.
    fn trees() -> Vec<Lti> {
        let bank: Vec<Lti> = (0..9)
            .map(|i| zpk(1e-3 * (i + 1) as f64, &[], &[3e-3 * 10f64.powi(i)]))
            .collect();
        let lisa = Lti::Product(vec![
            zpk(20.0, &[0.0, 36.6e-6], &[0.8e-6, 185e-6]),
            Lti::Sum(vec![zpk(1.0, &[], &[3e-3, 0.238]), Lti::Sum(bank.clone())]),
        ]);
        let w = 2.0 * PI * 40.0;
        let resonant = Lti::Zpk {
            k: w * w,
            zeros: vec![],
            poles: vec![Complex64::new(-0.1 * w, w), Complex64::new(-0.1 * w, -w)],
        };
        let deep = Lti::Sum(vec![
            Lti::Product(vec![
                zpk(3.0, &[5.0], &[0.5, 50.0]),
                Lti::Sum(vec![
                    resonant.clone(),
                    zpk(2.0, &[], &[7.0]),
                    Lti::gain(0.25),
                ]),
            ]),
            lisa.clone(),
            Lti::Product(vec![resonant, Lti::Sum(bank)]),
        ]);
        vec![lisa, deep]
    }

    /// The plan gives the tree walk's bits, portable and (where the CPU has it) AVX2.
    #[test]
    fn the_plan_is_the_tree_walk_bit_for_bit() {
        for (i, lti) in trees().into_iter().enumerate() {
            let node = build(&lti, 1e5, Method::Bilinear, "test", 0).unwrap();
            assert!(
                matches!(node, Node::Series(_) | Node::Parallel(_)),
                "{node:?}"
            );
            let plan = Plan::of(&node);
            // (what the trees exercise: the LISA shape a sum in place; the deeper one a
            // biquad cascade and a sum through a temporary, copied into its parent's sum)
            let has = |f: fn(&Leaf) -> bool| plan.ops.iter().any(|o| f(&o.leaf));
            assert!(
                has(|l| matches!(l, Leaf::Chain(_))) && has(|l| matches!(l, Leaf::Bank { .. }))
            );
            if i == 1 {
                assert!(
                    has(|l| matches!(l, Leaf::Cascade { .. })) && has(|l| matches!(l, Leaf::Copy))
                );
            }
            let n = node.state_len();
            let (mut xa, mut xb, mut xc) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let (mut ra, mut rc) = (vec![0.0; plan.registers()], vec![0.0; plan.registers()]);
            #[cfg(target_arch = "x86_64")]
            let avx2 = std::arch::is_x86_feature_detected!("avx2");
            for i in 0..5000 {
                let u = (i as f64 * 0.37).sin() * 1e3 + (i % 7) as f64;
                let a = plan.step(&mut xa, &mut ra, u);
                let b = walk(&node, &mut xb, u);
                assert_eq!(a.to_bits(), b.to_bits(), "sample {i}");
                assert!(xa.iter().zip(&xb).all(|(p, q)| p.to_bits() == q.to_bits()));
                #[cfg(target_arch = "x86_64")]
                if avx2 {
                    // SAFETY: AVX2 was detected above.
                    let c = unsafe { plan.step_avx2(&mut xc, &mut rc, u) };
                    assert_eq!(a.to_bits(), c.to_bits(), "sample {i}");
                    assert!(xa.iter().zip(&xc).all(|(p, q)| p.to_bits() == q.to_bits()));
                }
            }
        }
    }
}
