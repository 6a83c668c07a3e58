//! The discrete tree of a [`super::DigitalFilter`]: how an [`Lti`] tree becomes series and
//! parallel nodes of sections (gathering products into one cascade, banking parallel
//! first-order branches, moving `(1 + z^-1)` factors between them so that every node is
//! proper), and each node's step, output and response.

use super::bilinear::discretise_zpk;
use super::kernels::{sum4, FirstOrderChain};
use super::section::{split, Section};
use super::Method;
use crate::error::{Error, Result};
use crate::lti::Lti;
use num_complex::Complex64;

/// A node of the discrete tree; each node owns a contiguous run of the state vector.
#[derive(Debug, Clone)]
pub(super) enum Node {
    /// A pure gain (no state).
    Gain(f64),
    /// `g` times sections in series (unit leading coefficients), some second order.
    Cascade { g: f64, secs: Vec<Section> },
    /// `g` times first-order sections in series, as arrays (the common case).
    Chain(FirstOrderChain),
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
    pub(super) fn state_len(&self) -> usize {
        match self {
            Node::Gain(_) => 0,
            Node::Cascade { secs, .. } => secs.iter().map(|s| s.order()).sum(),
            Node::Chain(c) => c.len(),
            Node::Series(v) | Node::Parallel(v) => v.iter().map(|c| c.1).sum(),
            Node::Bank { k, .. } => k.len(),
        }
    }

    pub(super) fn feedthrough(&self) -> f64 {
        match self {
            Node::Gain(g) => *g,
            Node::Cascade { g, .. } => *g,
            Node::Chain(c) => c.g,
            Node::Series(v) => v.iter().map(|c| c.0.feedthrough()).product(),
            Node::Parallel(v) => v.iter().map(|c| c.0.feedthrough()).sum(),
            Node::Bank { d_sum, .. } => *d_sum,
        }
    }

    /// Output for input `u` without changing the state.
    pub(super) fn peek(&self, x: &[f64], u: f64) -> f64 {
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
            // (every section first order: the state's sum)
            Node::Chain(c) => {
                let mut y = c.g * u;
                for xi in &x[..c.len()] {
                    y += xi;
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

    pub(super) fn response(&self, zm1: Complex64, w: Complex64) -> Complex64 {
        match self {
            Node::Gain(g) => Complex64::new(*g, 0.0),
            Node::Cascade { g, secs } => secs
                .iter()
                .map(|s| s.response(zm1, w))
                .product::<Complex64>()
                .scale(*g),
            Node::Chain(c) => c
                .sections()
                .map(|s| s.response(zm1, w))
                .product::<Complex64>()
                .scale(c.g),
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

    pub(super) fn sections(&self) -> usize {
        match self {
            Node::Gain(_) => 0,
            Node::Cascade { secs, .. } => secs.len(),
            Node::Chain(c) => c.len(),
            Node::Series(v) | Node::Parallel(v) => v.iter().map(|c| c.0.sections()).sum(),
            Node::Bank { k, .. } => k.len(),
        }
    }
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
    } else if let Some(c) = FirstOrderChain::of(g, &secs) {
        Node::Chain(c)
    } else {
        Node::Cascade { g, secs }
    })
}

/// Relative degree (poles minus zeros) of a node as discretised: the number of factors
/// `(1 + z^-1)` its discrete response carries (negative: `1/(1 + z^-1)` factors).
pub(super) fn rel_degree(lti: &Lti) -> i64 {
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
pub(super) fn build(
    lti: &Lti,
    fs: f64,
    method: Method,
    origin: &str,
    strip: usize,
) -> Result<Node> {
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
    // Gains and single first-order sections run as one bank of arrays: the whole sum when
    // every branch is one (bit for bit as before), else beside the other branches.
    let simple = |n: &Node| match n {
        Node::Gain(_) => true,
        Node::Chain(c) => c.len() == 1,
        _ => false,
    };
    let n_simple = kids.iter().filter(|n| simple(n)).count();
    if n_simple < 2 && n_simple < kids.len() {
        return Ok(Node::Parallel(kids.into_iter().map(child).collect()));
    }
    let (banked, mut rest): (Vec<Node>, Vec<Node>) = kids.into_iter().partition(simple);
    let (mut d_sum, mut k, mut e) = (0.0, vec![], vec![]);
    for n in &banked {
        match n {
            Node::Gain(g) => d_sum += g,
            Node::Chain(c) => {
                // g (1 + k z^-1/(..)): the state scales by g.
                let [kk, ee] = c.coefficients(0);
                d_sum += c.g;
                k.push(c.g * kk);
                e.push(ee);
            }
            _ => {}
        }
    }
    let bank = Node::Bank { d_sum, k, e };
    if rest.is_empty() {
        return Ok(bank);
    }
    rest.push(bank);
    Ok(Node::Parallel(rest.into_iter().map(child).collect()))
}
