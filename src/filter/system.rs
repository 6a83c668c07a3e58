//! Discrete systems built from [`Lti`] trees: series cascades of sections and parallel banks.

use super::bilinear::discretise_zpk;
use super::section::{split, Section};
use super::Method;
use crate::error::{Error, Result};
use crate::lti::Lti;
use num_complex::Complex64;
use std::f64::consts::PI;

/// A node of the discrete tree; each node owns a contiguous run of the state vector.
#[derive(Debug, Clone)]
enum Node {
    /// A pure gain (no state).
    Gain(f64),
    /// `g` times sections in series (unit leading coefficients).
    Cascade { g: f64, secs: Vec<Section> },
    /// Children in series, with their state lengths.
    Series(Vec<(Node, usize)>),
    /// Children in parallel (outputs summed), with their state lengths.
    Parallel(Vec<(Node, usize)>),
    /// Parallel first-order branches `d_i + k_i z^-1/(1 - (1 - e_i) z^-1)` as arrays (the
    /// loop vectorises), plus `d_sum = sum d_i` and any pure-gain branches.
    Bank {
        d_sum: f64,
        k: Vec<f64>,
        e: Vec<f64>,
    },
}

impl Node {
    fn state_len(&self) -> usize {
        match self {
            Node::Gain(_) => 0,
            Node::Cascade { secs, .. } => secs.iter().map(|s| s.order()).sum(),
            Node::Series(v) | Node::Parallel(v) => v.iter().map(|c| c.1).sum(),
            Node::Bank { k, .. } => k.len(),
        }
    }

    fn feedthrough(&self) -> f64 {
        match self {
            Node::Gain(g) => *g,
            Node::Cascade { g, .. } => *g,
            Node::Series(v) => v.iter().map(|c| c.0.feedthrough()).product(),
            Node::Parallel(v) => v.iter().map(|c| c.0.feedthrough()).sum(),
            Node::Bank { d_sum, .. } => *d_sum,
        }
    }

    /// Output for input `u` without changing the state.
    fn peek(&self, x: &[f64], u: f64) -> f64 {
        match self {
            Node::Gain(g) => g * u,
            Node::Cascade { g, secs } => {
                let mut y = g * u;
                let mut i = 0;
                for s in secs {
                    y += x[i];
                    i += s.order();
                }
                y
            }
            Node::Series(v) => {
                let mut y = u;
                let mut off = 0;
                for (c, n) in v {
                    y = c.peek(&x[off..off + n], y);
                    off += n;
                }
                y
            }
            Node::Parallel(v) => {
                let mut y = 0.0;
                let mut off = 0;
                for (c, n) in v {
                    y += c.peek(&x[off..off + n], u);
                    off += n;
                }
                y
            }
            Node::Bank { d_sum, .. } => d_sum * u + sum4(x),
        }
    }

    /// One sample; leaves (gain, cascade, bank) are stepped inline, only nested series and
    /// parallel nodes recurse.
    #[inline]
    fn step(&self, x: &mut [f64], u: f64) -> f64 {
        match self {
            Node::Series(v) => {
                let mut y = u;
                let mut rest = x;
                for (c, n) in v {
                    let (mine, tail) = rest.split_at_mut(*n);
                    y = c.step_leaf(mine, y);
                    rest = tail;
                }
                y
            }
            Node::Parallel(v) => {
                let mut y = 0.0;
                let mut rest = x;
                for (c, n) in v {
                    let (mine, tail) = rest.split_at_mut(*n);
                    y += c.step_leaf(mine, u);
                    rest = tail;
                }
                y
            }
            leaf => leaf.step_leaf(x, u),
        }
    }

    #[inline(always)]
    fn step_leaf(&self, x: &mut [f64], u: f64) -> f64 {
        match self {
            Node::Gain(g) => g * u,
            Node::Cascade { g, secs } => cascade_step(*g, secs, x, u),
            Node::Bank { d_sum, k, e } => {
                let n = k.len().min(e.len()).min(x.len());
                let (x, k, e) = (&mut x[..n], &k[..n], &e[..n]);
                let acc = sum4(x);
                for i in 0..n {
                    let xi = x[i];
                    x[i] = (xi + k[i] * u) - e[i] * xi;
                }
                d_sum * u + acc
            }
            nested => nested.step(x, u),
        }
    }

    fn response(&self, zm1: Complex64, w: Complex64) -> Complex64 {
        match self {
            Node::Gain(g) => Complex64::new(*g, 0.0),
            Node::Cascade { g, secs } => secs
                .iter()
                .map(|s| s.response(zm1, w))
                .product::<Complex64>()
                .scale(*g),
            Node::Series(v) => v.iter().map(|c| c.0.response(zm1, w)).product(),
            Node::Parallel(v) => v.iter().map(|c| c.0.response(zm1, w)).sum(),
            Node::Bank { d_sum, k, e } => {
                let mut h = Complex64::new(*d_sum, 0.0);
                for (k, e) in k.iter().zip(e) {
                    h += k / (zm1 + e);
                }
                // (the bank's branches have their zeros at z = -1: no cancellation)
                h
            }
        }
    }

    fn sections(&self) -> usize {
        match self {
            Node::Gain(_) => 0,
            Node::Cascade { secs, .. } => secs.len(),
            Node::Series(v) | Node::Parallel(v) => v.iter().map(|c| c.0.sections()).sum(),
            Node::Bank { k, .. } => k.len(),
        }
    }
}

#[inline(always)]
fn cascade_step(g: f64, secs: &[Section], x: &mut [f64], u: f64) -> f64 {
    let mut y = g * u;
    let mut i = 0;
    for s in secs {
        match *s {
            Section::First { k, e } => {
                let xi = x[i];
                let out = y + xi;
                x[i] = (xi + k * y) - e * xi;
                y = out;
                i += 1;
            }
            Section::Second { b1, b2, a1, a2 } => {
                let out = y + x[i];
                x[i] = b1 * y - a1 * out + x[i + 1];
                x[i + 1] = b2 * y - a2 * out;
                y = out;
                i += 2;
            }
        }
    }
    y
}

/// Dot product with four independent accumulators (short latency chains, vectorises).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for j in 0..4 {
            acc[j] += x[j] * y[j];
        }
    }
    let mut tail = 0.0;
    for (x, y) in ra.iter().zip(rb) {
        tail += x * y;
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// Sum with four independent accumulators.
#[inline]
fn sum4(a: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let c = a.chunks_exact(4);
    let tail: f64 = c.remainder().iter().sum();
    for x in c {
        for j in 0..4 {
            acc[j] += x[j];
        }
    }
    (acc[0] + acc[2]) + (acc[1] + acc[3]) + tail
}

/// Wraps a node with its state length.
fn child(n: Node) -> (Node, usize) {
    let l = n.state_len();
    (n, l)
}

/// Gathers a product's leaves (through nested products) into one zpk; sums are collected
/// separately.
fn gather<'a>(
    v: &'a [Lti],
    k: &mut f64,
    zeros: &mut Vec<Complex64>,
    poles: &mut Vec<Complex64>,
    sums: &mut Vec<&'a [Lti]>,
) {
    for x in v {
        match x {
            Lti::Zpk {
                k: kk,
                zeros: z,
                poles: p,
            } => {
                *k *= kk;
                zeros.extend_from_slice(z);
                poles.extend_from_slice(p);
            }
            Lti::Product(w) => gather(w, k, zeros, poles, sums),
            Lti::Sum(w) => sums.push(w),
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn zpk_node(
    k: f64,
    zeros: &[Complex64],
    poles: &[Complex64],
    fs: f64,
    method: Method,
    origin: &str,
    excess_zeros_ok: usize,
    strip: usize,
) -> Result<Node> {
    let dz = discretise_zpk(k, zeros, poles, fs, method, origin, excess_zeros_ok, strip)?;
    let (secs, g) = split(dz);
    Ok(if secs.is_empty() {
        Node::Gain(g)
    } else {
        Node::Cascade { g, secs }
    })
}

/// Relative degree (poles minus zeros) of a node as discretised: the number of factors
/// `(1 + z^-1)` its discrete response carries (negative: `1/(1 + z^-1)` factors).
fn rel_degree(lti: &Lti) -> i64 {
    match lti {
        Lti::Zpk { zeros, poles, .. } => poles.len() as i64 - zeros.len() as i64,
        Lti::Sum(v) => {
            let mut flat = Vec::new();
            flatten_sum(v, &mut flat);
            flat.iter().map(|b| rel_degree(b)).min().unwrap_or(0)
        }
        Lti::Product(v) => v.iter().map(rel_degree).sum(),
    }
}

/// Builds the node for `lti` with `strip` factors `(1 + z^-1)` removed from its response
/// (moved to cancel excess zeros elsewhere in a product); `rel_degree(lti) >= strip`.
fn build(lti: &Lti, fs: f64, method: Method, origin: &str, strip: usize) -> Result<Node> {
    match lti {
        Lti::Zpk { k, zeros, poles } => zpk_node(*k, zeros, poles, fs, method, origin, 0, strip),
        Lti::Product(v) => {
            let (mut k, mut zeros, mut poles, mut sums) = (1.0, vec![], vec![], vec![]);
            gather(v, &mut k, &mut zeros, &mut poles, &mut sums);
            // Excess zeros of the series part borrow (1 + z^-1) factors from the parallel
            // banks' excess poles: (1 + z^-1)^-m (1 + z^-1)^m = 1 exactly, so both are
            // dropped (the series part becomes an FIR-numerator stage, the banks lose m zeros
            // at z = -1).
            let p = poles.len() as i64 - zeros.len() as i64;
            let own_strip = (strip as i64).min(p.max(0)) as usize;
            let mut need = (-p).max(0) as usize + (strip - own_strip);
            let mut sum_strip = Vec::with_capacity(sums.len());
            for s in &sums {
                let avail = rel_degree(&Lti::Sum(s.to_vec())).max(0) as usize;
                let take = avail.min(need);
                sum_strip.push(take);
                need -= take;
            }
            if need > 0 {
                return Err(Error::input(
                    origin,
                    format!(
                        "improper product: its series part has {} zeros and {} poles and its \
                         parallel stages cannot supply the missing {} pole(s): the system must \
                         be proper",
                        zeros.len(),
                        poles.len(),
                        need
                    ),
                ));
            }
            let pure = zpk_node(
                k,
                &zeros,
                &poles,
                fs,
                method,
                origin,
                (-p).max(0) as usize,
                own_strip,
            )?;
            if sums.is_empty() {
                return Ok(pure);
            }
            let mut kids = Vec::new();
            if !matches!(pure, Node::Gain(g) if g == 1.0) {
                kids.push(child(pure));
            }
            for (i, (s, st)) in sums.iter().zip(sum_strip).enumerate() {
                let o = format!("{origin} > parallel stage {i}");
                kids.push(child(build_sum(s, fs, method, &o, st)?));
            }
            Ok(if kids.len() == 1 {
                kids.pop().map(|c| c.0).unwrap_or(Node::Gain(1.0))
            } else {
                Node::Series(kids)
            })
        }
        Lti::Sum(v) => build_sum(v, fs, method, origin, strip),
    }
}

/// Flattens nested sums (a sum of sums is one sum).
fn flatten_sum<'a>(v: &'a [Lti], out: &mut Vec<&'a Lti>) {
    for b in v {
        match b {
            Lti::Sum(w) => flatten_sum(w, out),
            _ => out.push(b),
        }
    }
}

fn build_sum(v: &[Lti], fs: f64, method: Method, origin: &str, strip: usize) -> Result<Node> {
    let mut flat = Vec::new();
    flatten_sum(v, &mut flat);
    let mut kids = Vec::with_capacity(flat.len());
    for (i, b) in flat.iter().enumerate() {
        let o = format!("{origin} > branch {i}");
        if rel_degree(b) < 0 {
            return Err(Error::input(
                &o,
                "an improper parallel branch (more zeros than poles): each branch of a sum \
                 must be proper on its own",
            ));
        }
        kids.push(build(b, fs, method, &o, strip)?);
    }
    // A bank of gains and single first-order sections runs as arrays.
    let simple = kids.iter().all(|n| match n {
        Node::Gain(_) => true,
        Node::Cascade { secs, .. } => secs.len() == 1 && secs[0].order() == 1,
        _ => false,
    });
    if simple {
        let (mut d_sum, mut k, mut e) = (0.0, vec![], vec![]);
        for n in &kids {
            match n {
                Node::Gain(g) => d_sum += g,
                Node::Cascade { g, secs } => {
                    if let Section::First { k: kk, e: ee } = secs[0] {
                        // g (1 + kk z^-1/(..)): the state scales by g.
                        d_sum += g;
                        k.push(g * kk);
                        e.push(ee);
                    }
                }
                _ => {}
            }
        }
        return Ok(Node::Bank { d_sum, k, e });
    }
    Ok(Node::Parallel(kids.into_iter().map(child).collect()))
}

/// An immutable discrete system built from an [`Lti`] tree at a sample rate (see the module
/// documentation for the structure). Drive it with any number of [`SystemState`]s.
///
/// ```
/// use armlock::filter::{Method, System};
/// use armlock::lti::Lti;
/// use num_complex::Complex64;
/// // a 10 Hz single pole with unity DC gain, at 1 kHz
/// let w = 2.0 * std::f64::consts::PI * 10.0;
/// let lp = Lti::Zpk { k: w, zeros: vec![], poles: vec![Complex64::new(-w, 0.0)] };
/// let sys = System::from_lti(&lp, 1e3, Method::BilinearPrewarp).unwrap();
/// let mut st = sys.state();
/// let mut y = 0.0;
/// for _ in 0..10_000 {
///     y = sys.step(&mut st, 1.0);
/// }
/// assert!((y - 1.0).abs() < 1e-12); // DC gain exact
/// assert!((sys.response_hz(10.0).norm() - 0.5f64.sqrt()).abs() < 1e-12); // corner exact
/// ```
#[derive(Debug, Clone)]
pub struct System {
    root: Node,
    fs: f64,
    d: f64,
    len: usize,
    /// The output is linear in the state: `free_output = sum c_i x_i` (no serial chain).
    c: Vec<f64>,
    /// The root cascade's coefficients as arrays when every section is first order (the
    /// simulation's controllers): the same arithmetic as [`cascade_step`], bit for bit,
    /// without the per-section dispatch.
    first_order: Option<FirstOrderChain>,
}

/// A cascade of first-order sections `y = u + x`, `x' = x + (k u - e x)`, as arrays.
#[derive(Debug, Clone)]
struct FirstOrderChain {
    g: f64,
    k: Vec<f64>,
    e: Vec<f64>,
}

impl FirstOrderChain {
    fn of(root: &Node) -> Option<Self> {
        let Node::Cascade { g, secs } = root else {
            return None;
        };
        let mut k = Vec::with_capacity(secs.len());
        let mut e = Vec::with_capacity(secs.len());
        for s in secs {
            let Section::First { k: ki, e: ei } = *s else {
                return None;
            };
            k.push(ki);
            e.push(ei);
        }
        Some(FirstOrderChain { g: *g, k, e })
    }

    #[inline(always)]
    fn step(&self, x: &mut [f64], u: f64) -> f64 {
        let n = self.k.len().min(self.e.len()).min(x.len());
        let (x, k, e) = (&mut x[..n], &self.k[..n], &self.e[..n]);
        let mut y = self.g * u;
        for i in 0..n {
            let xi = x[i];
            let out = y + xi;
            x[i] = (xi + k[i] * y) - e[i] * xi;
            y = out;
        }
        y
    }
}

impl super::Process for System {
    type State = SystemState;

    fn state(&self) -> SystemState {
        System::state(self)
    }

    #[inline(always)]
    fn process(&self, st: &mut SystemState, x: f64) -> f64 {
        self.step(st, x)
    }
}

/// The mutable state of a [`System`] (all zeros when created).
#[derive(Debug, Clone, PartialEq)]
pub struct SystemState {
    x: Vec<f64>,
}

impl SystemState {
    /// The raw state variables (for inspection and tests).
    pub fn as_slice(&self) -> &[f64] {
        &self.x
    }

    /// The raw state variables, mutable (e.g. to set a random state in a test).
    pub fn as_mut_slice(&mut self) -> &mut [f64] {
        &mut self.x
    }

    /// Sets every state variable to zero.
    pub fn reset(&mut self) {
        self.x.fill(0.0);
    }
}

impl System {
    /// Discretises `lti` at `fs` (Hz) with `method`.
    ///
    /// Errors (as [`Error::Input`], origin `"filter"`) for a non-positive or non-finite rate, a
    /// prewarp frequency outside `(0, fs/2)`, non-finite roots or gains, complex roots without
    /// a conjugate partner, or a product whose series part is improper.
    pub fn from_lti(lti: &Lti, fs: f64, method: Method) -> Result<System> {
        let origin = "filter";
        if !(fs.is_finite() && fs > 0.0) {
            return Err(Error::input(
                origin,
                format!("sample rate {fs} Hz: expected a positive finite number"),
            ));
        }
        if let Method::PrewarpAt(f) = method {
            if !(f > 0.0 && f < fs / 2.0) {
                return Err(Error::input(
                    origin,
                    format!(
                        "prewarp frequency {f} Hz: expected a value in (0, fs/2 = {} Hz)",
                        fs / 2.0
                    ),
                ));
            }
        }
        if rel_degree(lti) < 0 {
            return Err(Error::input(
                origin,
                format!(
                    "improper system ({} more zeros than poles): a digital filter needs a \
                     proper transfer function",
                    -rel_degree(lti)
                ),
            ));
        }
        let root = build(lti, fs, method, origin, 0)?;
        let len = root.state_len();
        // Probe the output's weight on each state variable.
        let mut unit = vec![0.0; len];
        let c = (0..len)
            .map(|i| {
                unit[i] = 1.0;
                let ci = root.peek(&unit, 0.0);
                unit[i] = 0.0;
                ci
            })
            .collect();
        Ok(System {
            first_order: FirstOrderChain::of(&root),
            d: root.feedthrough(),
            len,
            root,
            fs,
            c,
        })
    }

    /// A fresh state (all zeros).
    pub fn state(&self) -> SystemState {
        SystemState {
            x: vec![0.0; self.len],
        }
    }

    /// The direct feed-through `d` in `y[n] = d u[n] + free_output`.
    #[inline]
    pub fn feedthrough(&self) -> f64 {
        self.d
    }

    /// The output `y[n]` if `u[n] = 0`, without changing the state.
    #[inline]
    pub fn free_output(&self, st: &SystemState) -> f64 {
        dot(&self.c, &st.x)
    }

    /// One sample: returns `y[n] = d u[n] + free_output` and advances the state.
    #[inline(always)]
    pub fn step(&self, st: &mut SystemState, u: f64) -> f64 {
        if let Some(c) = &self.first_order {
            return c.step(&mut st.x, u);
        }
        match &self.root {
            // The common case (one cascade) without the recursion.
            Node::Cascade { g, secs } => cascade_step(*g, secs, &mut st.x, u),
            n => n.step(&mut st.x, u),
        }
    }

    /// The exact response of the discrete system at `z = exp(i 2 pi f / fs)`.
    pub fn response_hz(&self, f: f64) -> Complex64 {
        let th = 2.0 * PI * f / self.fs;
        // z - 1 = -2 sin^2(th/2) + i sin(th), accurate for small th.
        let sh = (th / 2.0).sin();
        let zm1 = Complex64::new(-2.0 * sh * sh, th.sin());
        let w = Complex64::new(th.cos(), -th.sin());
        self.root.response(zm1, w)
    }

    /// The sample rate (Hz).
    pub fn fs(&self) -> f64 {
        self.fs
    }

    /// Number of state variables.
    pub fn order(&self) -> usize {
        self.len
    }

    /// Number of sections (first- and second-order, bank branches included).
    pub fn sections(&self) -> usize {
        self.root.sections()
    }
}
