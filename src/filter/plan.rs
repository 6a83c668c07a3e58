//! A [`super::DigitalFilter`]'s tree flattened into a list of leaf steps over registers: the
//! per-sample walk without recursion or slice splitting, one `match` per leaf, at any depth
//! (first measured on the two-arm loop, which inlines it: 943 -> 919 instructions per
//! sample).
//!
//! Register 0 holds the input, register 1 the output. A series of nodes passes its value
//! through fresh registers; a parallel node sums its children's outputs into one register,
//! starting from `0.0 + first` exactly as the tree walk's `y = 0.0; y += ...` does, so the
//! plan's output is the walk's bit for bit.
//!
//! Every step writes `r[dst] = r[base] + y`, without a branch on how: a series stage adds to
//! register 2, which holds `-0.0` (`-0.0 + y` is `y` for every `y`, signed zeros included),
//! a parallel node's first child to register 3 (`+0.0`), a later child to `dst` itself.
//! Chains of up to 12 sections carry their coefficients inline at their length, so one
//! `match` reaches the unrolled code (no second dispatch on the length, no pointer chase).

use super::kernels::{bank_step_with, cascade_step, chain, FirstOrderChain};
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

/// Register holding `-0.0`: the base of a series stage's write.
const NEG_ZERO: usize = 2;
/// Register holding `+0.0`: the base of a parallel node's first child.
const POS_ZERO: usize = 3;

/// A chain of `N` first-order sections with its coefficients inline.
#[derive(Debug, Clone)]
struct Fixed<const N: usize> {
    g: f64,
    k: [f64; N],
    e: [f64; N],
}

impl<const N: usize> Fixed<N> {
    fn of(c: &FirstOrderChain) -> Option<Self> {
        (c.len() == N).then(|| Fixed {
            g: c.g,
            k: std::array::from_fn(|i| c.coefficients(i)[0]),
            e: std::array::from_fn(|i| c.coefficients(i)[1]),
        })
    }
}

/// Declares the inline chain variants and the conversion into them.
macro_rules! fixed_chains {
    ($($v:ident $n:literal)*) => {
        /// What one step computes from its input register (the tree's leaves, moved here).
        #[derive(Debug, Clone)]
        enum Leaf {
            Gain(f64),
            $($v(Fixed<$n>),)*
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

        impl Leaf {
            /// A chain as the inline variant of its length, if there is one.
            fn chain(c: &FirstOrderChain) -> Leaf {
                $(if let Some(f) = Fixed::<$n>::of(c) {
                    return Leaf::$v(f);
                })*
                Leaf::Chain(c.clone())
            }

            /// Is it a chain (inline or not)?
            #[cfg(test)]
            fn is_chain(&self) -> bool {
                matches!(self, Leaf::Chain(_) $(| Leaf::$v(_))*)
            }
        }

        impl Plan {
            /// One sample: `x` the state variables, `r` the registers (made by
            /// [`Plan::new_registers`]). Inlined, so a caller compiled for AVX2 runs it
            /// four lanes wide.
            #[inline(always)]
            pub(super) fn run(&self, x: &mut [f64], r: &mut [f64], u: f64) -> f64 {
                self.run_with::<false>(x, r, u)
            }

            /// [`Plan::run`], the first-order updates fused when `FMA`
            /// (`kernels::chain_any`).
            #[inline(always)]
            pub(super) fn run_with<const FMA: bool>(
                &self,
                x: &mut [f64],
                r: &mut [f64],
                u: f64,
            ) -> f64 {
                // The one bounds check per sample: every op indexes inside these (`of`).
                let (x, r) = (&mut x[..self.xlen], &mut r[..self.regs]);
                r[0] = u;
                // The value just written and where, and the previous step's input: a step
                // reading either (the next stage of a series, the next child of a sum, a
                // sibling on the same input) takes it from here, off memory, so the loop's
                // feedback path does not wait on a store and its reload. The branches repeat
                // every sample and are predicted.
                let (mut last, mut last_dst) = (u, 0);
                let (mut last_v, mut last_src) = (u, 0);
                for op in &self.ops {
                    // SAFETY: `Plan::of` checked src, dst, base < regs and
                    // at + len <= xlen (len the leaf's own), and `r`, `x` were cut to those.
                    unsafe {
                        let v = if op.src == last_dst {
                            last
                        } else if op.src == last_src {
                            last_v
                        } else {
                            *r.get_unchecked(op.src)
                        };
                        (last_v, last_src) = (v, op.src);
                        let xs = x.get_unchecked_mut(op.at..op.at + op.len);
                        let y = match &op.leaf {
                            Leaf::Gain(g) => g * v,
                            $(Leaf::$v(c) => {
                                let xs = <&mut [f64; $n]>::try_from(xs)
                                    .expect("a chain's state is as long as the chain");
                                chain::<$n, FMA>(c.g, &c.k, &c.e, xs, v)
                            })*
                            Leaf::Chain(c) => c.step_with::<FMA>(xs, v),
                            Leaf::Bank { d_sum, k, e } => {
                                bank_step_with::<FMA>(*d_sum, k, e, xs, v)
                            }
                            Leaf::Cascade { g, secs } => cascade_step(*g, secs, xs, v),
                            Leaf::Copy => v,
                            Leaf::Zero => 0.0,
                        };
                        let base = if op.base == last_dst {
                            last
                        } else {
                            *r.get_unchecked(op.base)
                        };
                        last = base + y;
                        last_dst = op.dst;
                        *r.get_unchecked_mut(op.dst) = last;
                    }
                }
                if last_dst == 1 {
                    last
                } else {
                    r[1]
                }
            }
        }
    };
}

fixed_chains!(C1 1 C2 2 C3 3 C4 4 C5 5 C6 6 C7 7 C8 8 C9 9 C10 10 C11 11 C12 12);

#[derive(Debug, Clone)]
struct Op {
    leaf: Leaf,
    /// `r[dst] = r[base] + y` (see the module doc).
    base: usize,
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
    /// State variables of the whole tree.
    xlen: usize,
}

impl Plan {
    /// The plan of `root` (every tree has one).
    pub(super) fn of(root: &Node) -> Plan {
        let mut p = Plan {
            ops: Vec::new(),
            regs: 4,
            xlen: root.state_len(),
        };
        p.emit(root, 0, 1, Mode::Set, 0);
        // What `run`'s unchecked indexing relies on, checked once here.
        let ok = |o: &Op| {
            o.src.max(o.dst).max(o.base) < p.regs
                && o.at.checked_add(o.len).is_some_and(|e| e <= p.xlen)
                && match &o.leaf {
                    Leaf::Chain(c) => c.len() == o.len,
                    Leaf::Bank { k, e, .. } => k.len() == o.len && e.len() == o.len,
                    _ => true,
                }
        };
        assert!(
            p.ops.iter().all(ok),
            "a plan indexes inside its registers and state"
        );
        p
    }

    /// A state's registers (input, output, the two signed zeros and the temporaries): zeros,
    /// but for the `-0.0` of [`NEG_ZERO`].
    pub(super) fn new_registers(&self) -> Vec<f64> {
        let mut r = vec![0.0; self.regs];
        r[NEG_ZERO] = -0.0;
        r
    }

    fn reg(&mut self) -> usize {
        self.regs += 1;
        self.regs - 1
    }

    fn op(&mut self, leaf: Leaf, mode: Mode, src: usize, dst: usize, at: usize, len: usize) {
        let base = match mode {
            Mode::Set => NEG_ZERO,
            Mode::First => POS_ZERO,
            Mode::Add => dst,
        };
        self.ops.push(Op {
            leaf,
            base,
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
            Node::Chain(c) => self.op(Leaf::chain(c), mode, src, dst, x, len),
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
    use super::super::kernels::bank_step;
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

    /// The plan run with the updates fused, in a function compiled for FMA.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma")]
    unsafe fn run_fused_in_hardware(plan: &Plan, x: &mut [f64], r: &mut [f64], u: f64) -> f64 {
        plan.run_with::<true>(x, r, u)
    }

    /// The fused form (the two-arm loop's) is the plain one to rounding, and its bits do not
    /// depend on the CPU: run where `mul_add` is one instruction and where it is software,
    /// the outputs and states agree bit for bit. The bound: each of `n` samples rounds each
    /// of the `N` state updates by at most 4 eps of the largest magnitude `M` seen, and the
    /// sections are stable (|1 - e| <= 1), so the outputs differ by at most `4 N n eps M`.
    #[test]
    fn the_fused_plan_is_the_plain_one_to_rounding_and_the_same_bits_on_any_cpu() {
        #[cfg(target_arch = "x86_64")]
        let fma = std::arch::is_x86_feature_detected!("fma");
        for lti in trees() {
            let node = build(&lti, 1e5, Method::Bilinear, "test", 0).unwrap();
            let plan = Plan::of(&node);
            let n = node.state_len();
            let (mut xa, mut xb, mut xc) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let (mut ra, mut rb, mut rc) = (
                plan.new_registers(),
                plan.new_registers(),
                plan.new_registers(),
            );
            let (mut m, mut differ) = (0.0f64, false);
            for i in 0..5000 {
                let u = (i as f64 * 0.37).sin() * 1e3 + (i % 7) as f64;
                let a = plan.run_with::<false>(&mut xa, &mut ra, u);
                let b = plan.run_with::<true>(&mut xb, &mut rb, u);
                m = xa.iter().fold(m.max(a.abs()), |m, x| m.max(x.abs()));
                let tol = 4.0 * n as f64 * (i + 1) as f64 * f64::EPSILON * m;
                assert!((a - b).abs() <= tol, "sample {i}: {a} vs {b} (tol {tol})");
                differ |= a.to_bits() != b.to_bits();
                #[cfg(target_arch = "x86_64")]
                if fma {
                    // SAFETY: FMA was detected above.
                    let c = unsafe { run_fused_in_hardware(&plan, &mut xc, &mut rc, u) };
                    assert_eq!(b.to_bits(), c.to_bits(), "sample {i}");
                    assert!(xb.iter().zip(&xc).all(|(p, q)| p.to_bits() == q.to_bits()));
                }
            }
            // (the forms do round differently: the comparison above is not vacuous)
            assert!(differ);
        }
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
            assert!(has(Leaf::is_chain) && has(|l| matches!(l, Leaf::Bank { .. })));
            if i == 1 {
                assert!(
                    has(|l| matches!(l, Leaf::Cascade { .. })) && has(|l| matches!(l, Leaf::Copy))
                );
            }
            let n = node.state_len();
            let (mut xa, mut xb, mut xc) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let (mut ra, mut rc) = (plan.new_registers(), plan.new_registers());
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
