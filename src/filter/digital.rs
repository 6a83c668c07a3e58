//! Discrete systems built from [`Lti`] trees: series cascades of sections and parallel banks
//! (the tree in `tree.rs`, flattened for the per-sample step in `plan.rs`, its arithmetic in
//! `kernels.rs`).

use super::kernels::{cascade_step, dot};
use super::plan::Plan;
use super::tree::{build, rel_degree, Node};
use super::Method;
use crate::error::{Error, Result};
use crate::lti::Lti;
use num_complex::Complex64;
use std::f64::consts::PI;

/// An immutable discrete system built from an [`Lti`] tree at a sample rate (see the module
/// documentation for the structure). Drive it with any number of [`DigitalFilterState`]s.
///
/// ```
/// use armlock::filter::{Method, DigitalFilter};
/// use armlock::lti::Lti;
/// use num_complex::Complex64;
/// // a 10 Hz single pole with unity DC gain, at 1 kHz
/// let w = 2.0 * std::f64::consts::PI * 10.0;
/// let lp = Lti::Zpk { k: w, zeros: vec![], poles: vec![Complex64::new(-w, 0.0)] };
/// let sys = DigitalFilter::from_lti(&lp, 1e3, Method::BilinearPrewarp).unwrap();
/// let mut st = sys.state();
/// let mut y = 0.0;
/// for _ in 0..10_000 {
///     y = sys.step(&mut st, 1.0);
/// }
/// assert!((y - 1.0).abs() < 1e-12); // DC gain exact
/// assert!((sys.response_hz(10.0).norm() - 0.5f64.sqrt()).abs() < 1e-12); // corner exact
/// ```
#[derive(Debug, Clone)]
pub struct DigitalFilter {
    root: Node,
    /// The tree flattened for the per-sample step.
    plan: Plan,
    fs: f64,
    d: f64,
    len: usize,
    /// The output is linear in the state: `free_output = sum c_i x_i` (no serial chain).
    c: Vec<f64>,
    /// The CPU has AVX2: nested trees step in their AVX2 build (same bits, fewer instructions).
    avx2: bool,
}

impl super::Process for DigitalFilter {
    type State = DigitalFilterState;

    fn state(&self) -> DigitalFilterState {
        DigitalFilter::state(self)
    }

    #[inline(always)]
    fn process(&self, st: &mut DigitalFilterState, x: f64) -> f64 {
        self.step(st, x)
    }
}

/// The mutable state of a [`DigitalFilter`] (all zeros when created).
#[derive(Debug, Clone, PartialEq)]
pub struct DigitalFilterState {
    x: Vec<f64>,
    /// The plan's registers (scratch: overwritten every sample before they are read).
    r: Vec<f64>,
}

impl DigitalFilterState {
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

impl DigitalFilter {
    /// Discretises `lti` at `fs` (Hz) with `method`.
    ///
    /// Errors (as [`Error::Input`], origin `"filter"`) for a non-positive or non-finite rate, a
    /// prewarp frequency outside `(0, fs/2)`, non-finite roots or gains, complex roots without
    /// a conjugate partner, or a product whose series part is improper.
    pub fn from_lti(lti: &Lti, fs: f64, method: Method) -> Result<DigitalFilter> {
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
        Ok(DigitalFilter {
            d: root.feedthrough(),
            len,
            plan: Plan::of(&root),
            root,
            fs,
            c,
            #[cfg(target_arch = "x86_64")]
            avx2: std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(not(target_arch = "x86_64"))]
            avx2: false,
        })
    }

    /// A fresh state (all zeros).
    pub fn state(&self) -> DigitalFilterState {
        DigitalFilterState {
            x: vec![0.0; self.len],
            r: self.plan.new_registers(),
        }
    }

    /// The direct feed-through `d` in `y[n] = d u[n] + free_output`.
    #[inline]
    pub fn feedthrough(&self) -> f64 {
        self.d
    }

    /// The output `y[n]` if `u[n] = 0`, without changing the state.
    #[inline]
    pub fn free_output(&self, st: &DigitalFilterState) -> f64 {
        dot(&self.c, &st.x)
    }

    /// One sample: returns `y[n] = d u[n] + free_output` and advances the state.
    #[inline(always)]
    pub fn step(&self, st: &mut DigitalFilterState, u: f64) -> f64 {
        match &self.root {
            // The common cases (one chain, one cascade) without the recursion.
            Node::Chain(c) => c.step(&mut st.x, u),
            Node::Cascade { g, secs } => cascade_step(*g, secs, &mut st.x, u),
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `avx2` is set only on a CPU that has it.
            _ if self.avx2 => unsafe { self.plan.step_avx2(&mut st.x, &mut st.r, u) },
            _ => self.plan.step(&mut st.x, &mut st.r, u),
        }
    }

    /// [`Self::step`] with the whole walk inlined into the caller and the first-order
    /// sections' updates fused (`x' = fnmadd(e, x, fma(k, v, x))` for `(x + k v) - e x`;
    /// second-order sections as before): for a loop compiled for AVX2 and FMA (the two-arm
    /// model's), where inlining saves the out-of-line call and its register spills. `f64::mul_add` is exact
    /// on every CPU (in software where there is no FMA unit), so the bits are the same
    /// everywhere, but not [`Self::step`]'s.
    #[inline(always)]
    pub fn step_inline_fma(&self, st: &mut DigitalFilterState, u: f64) -> f64 {
        match &self.root {
            Node::Chain(c) => c.step_with::<true>(&mut st.x, u),
            Node::Cascade { g, secs } => cascade_step(*g, secs, &mut st.x, u),
            _ => self.plan.run_with::<true>(&mut st.x, &mut st.r, u),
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
