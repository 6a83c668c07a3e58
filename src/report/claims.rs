//! The ledger of the paper's claims: every number the paper states, the value this build
//! computes for it and the verdict, for the frequency-domain part ([`freq_claims`]) and the
//! simulations ([`sim_claims`]), and the Doppler pulling estimate. The paper's numbers are
//! quoted here and nowhere else in the report.

use super::freq::FreqResults;
use super::metrics::*;
use super::page::{Claim, Verdict};
use super::runs::*;
use super::{fmt_num, unavailable_claim};

/// The figures of merit of docs/model.md section 2, against the paper's claims.
pub fn freq_claims(fr: &FreqResults) -> Vec<Claim> {
    let m = &fr.analysis.delayed.margins;
    let name = &fr.design.name;
    let mut out = Vec::new();
    let nan = f64::NAN;
    let lo = m.lower_ugf;
    out.push(Claim {
        quantity: "lower unity-gain frequency".into(),
        paper: "about 35 mHz".into(),
        ours: format!("{} mHz", fmt_num(lo.map(|c| c.f * 1e3).unwrap_or(nan))),
        verdict: Verdict::judge(35e-3, lo.map(|c| c.f).unwrap_or(nan), 0.2),
        note: format!("{name}, exact delay; tolerance 20 %"),
    });
    out.push(Claim {
        quantity: "phase margin at the lower UGF".into(),
        paper: "54 deg".into(),
        ours: format!(
            "{} deg",
            fmt_num(lo.map(|c| c.phase_margin_deg).unwrap_or(nan))
        ),
        verdict: Verdict::judge(54.0, lo.map(|c| c.phase_margin_deg).unwrap_or(nan), 0.1),
        note: "180 deg - |arg L| at the crossing; tolerance 10 %".into(),
    });
    let pk = m.open_loop_peak;
    out.push(Claim {
        quantity: "open-loop gain peak".into(),
        paper: "about 50 dB near 2 Hz".into(),
        ours: format!("{} dB at {} Hz", fmt_num(pk.db), fmt_num(pk.f)),
        verdict: Verdict::judge(50.0, pk.db, 0.1),
        note: format!(
            "max |L| in {}-{} Hz; {} dB above the paper's number (docs/model.md: the paper's text and Table II disagree)",
            m.band.0,
            m.band.1,
            fmt_num(pk.db - 50.0)
        ),
    });
    let s200 = m
        .controller_slopes
        .iter()
        .find(|s| (s.f - 200.0).abs() < 1e-9)
        .map(|s| s.slope)
        .unwrap_or(nan);
    let s500 = m
        .controller_slopes
        .iter()
        .find(|s| (s.f - 500.0).abs() < 1e-9)
        .map(|s| s.slope)
        .unwrap_or(nan);
    out.push(Claim {
        quantity: "controller slope near 200 Hz".into(),
        paper: "f^-0.5".into(),
        ours: format!("f^{} at 200 Hz, f^{} at 500 Hz", fmt_num(s200), fmt_num(s500)),
        verdict: Verdict::judge(-0.5, s200, 0.2),
        note: "d ln|G| / d ln f of the master controller; the f^-0.5 slope is reached only above about 500 Hz".into(),
    });
    let first_null = fr.lp.nulls(1e4).first().copied().unwrap_or(nan);
    out.push(Claim {
        quantity: "first arm null".into(),
        paper: "555 Hz".into(),
        ours: format!("{} Hz", fmt_num(first_null)),
        verdict: Verdict::judge(555.0, first_null, 0.01),
        note: "1/tau".into(),
    });
    let up = m.upper_ugf.map(|c| c.f).unwrap_or(nan);
    out.push(Claim {
        quantity: "nulls bridged below the upper UGF".into(),
        paper: "first null and about four more (five) below about 3 kHz".into(),
        ours: format!("{} nulls below an upper UGF of {} Hz", m.nulls_bridged, fmt_num(up)),
        verdict: if m.nulls_bridged == 5 && Verdict::judge(3e3, up, 0.15) == Verdict::Agrees {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: format!(
            "upper UGF = the last crossing |L| = 1; the paper's figure differs by {} null(s) and {} Hz",
            5i64 - m.nulls_bridged as i64,
            fmt_num(up - 3e3)
        ),
    });
    let cm = m.closed_loop_min;
    out.push(Claim {
        quantity: "closed-loop minimum (deepest suppression)".into(),
        paper: "about -50 dB near 2 Hz".into(),
        ours: format!("{} dB at {} Hz", fmt_num(cm.db), fmt_num(cm.f)),
        verdict: Verdict::judge(-50.0, cm.db, 0.1),
        note: "min |1/(1+L)|".into(),
    });
    let ne = m.peak_noise_enhancement;
    out.push(Claim {
        quantity: "noise enhancement at the nulls".into(),
        paper: "< 3 dB".into(),
        ours: format!("{} dB at {} Hz", fmt_num(ne.db), fmt_num(ne.f)),
        verdict: if ne.db < 3.0 {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: format!(
            "max |1/(1+L)|; exceeds the paper's bound by {} dB",
            fmt_num(ne.db - 3.0)
        ),
    });
    let mp = m.min_phase_margin;
    out.push(Claim {
        quantity: "minimum phase margin (at the first null)".into(),
        paper: "20 deg".into(),
        ours: format!(
            "{} deg at {} Hz",
            fmt_num(mp.map(|c| c.phase_margin_deg).unwrap_or(nan)),
            fmt_num(mp.map(|c| c.f).unwrap_or(nan))
        ),
        verdict: Verdict::judge(20.0, mp.map(|c| c.phase_margin_deg).unwrap_or(nan), 0.25),
        note: "smallest margin over all crossings; tolerance 25 %".into(),
    });
    let st = fr.analysis.delayed.stable();
    out.push(Claim {
        quantity: format!("closed-loop stability of {name}"),
        paper: "stable (implied)".into(),
        ours: match st {
            Some(true) => "stable (Nyquist, exact delay)".into(),
            Some(false) => "UNSTABLE (Nyquist, exact delay)".into(),
            None => "Nyquist test refused".into(),
        },
        verdict: if st == Some(true) {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: "encirclements of -1 over all frequencies".into(),
    });
    let t2 = &fr.table2_analysis;
    let pole = t2.delayed.growing_poles.poles.first();
    out.push(Claim {
        quantity: "Table II read literally (stage 1 pole 70 mHz)".into(),
        paper: "the paper's design (stable, implied)".into(),
        ours: match (t2.delayed.stable(), pole) {
            (Some(false), Some(p)) => format!(
                "UNSTABLE: growing pole pair at {} mHz, e-folding {} s",
                fmt_num(p.f_hz * 1e3),
                fmt_num(p.efold_s)
            ),
            (Some(true), _) => "stable".into(),
            _ => "see analysis".into(),
        },
        verdict: if t2.delayed.stable() == Some(true) { Verdict::Agrees } else { Verdict::Differs },
        note: format!(
            "Found while preparing this project: the literal Table II is closed-loop unstable; reading the pole as 700 mHz ({name}) gives a stable loop with a lower UGF of {} mHz and {} deg margin, matching the paper's 35 mHz and 54 deg. table2's own lower UGF: {} mHz.",
            fmt_num(lo.map(|c| c.f * 1e3).unwrap_or(nan)),
            fmt_num(lo.map(|c| c.phase_margin_deg).unwrap_or(nan)),
            fmt_num(t2.delayed.margins.lower_ugf.map(|c| c.f * 1e3).unwrap_or(nan)),
        ),
    });
    if let Some(e) = &fr.analysis.econ {
        let cs: Vec<String> = e.margins.crossings.iter().map(|c| fmt_num(c.f)).collect();
        out.push(Claim {
            quantity: "economized loop crossings".into(),
            paper: "stage 2 alone carries the loop through unity gain near 200 Hz".into(),
            ours: format!("{} Hz", cs.join(", ")),
            verdict: Verdict::judge(200.0, e.margins.upper_ugf.map(|c| c.f).unwrap_or(nan), 0.3),
            note: "G_econ * T_econ, rational arm".into(),
        });
    }
    let dom = fr
        .analysis
        .budget_dominant
        .iter()
        .map(|(f, n, v)| format!("{} at {} Hz ({} Hz/rtHz)", n, fmt_num(*f), fmt_num(*v)))
        .collect::<Vec<_>>()
        .join("; ");
    let gain_limited = fr
        .analysis
        .budget_dominant
        .iter()
        .all(|(_, n, _)| n == "master_laser");
    out.push(Claim {
        quantity: "locked noise gain-limited everywhere".into(),
        paper: "gain-limited everywhere".into(),
        ours: format!("dominant source: {dom}"),
        verdict: if gain_limited { Verdict::Agrees } else { Verdict::Differs },
        note: "noise budget of the high-fidelity loop (docs/model.md section 3): where the loop gain is highest, the repeater's residual noise through G/(1+L) exceeds the gain limit".into(),
    });
    out
}

/// The Doppler pulling estimate (eq. 3) `p` (Hz) against the paper's 74 MHz.
pub fn pulling_claim(p: f64) -> Claim {
    Claim {
        quantity: "Doppler pulling estimate (eq. 3)".into(),
        paper: "about 74 MHz".into(),
        ours: format!("{} MHz", fmt_num(p * 1e-6)),
        verdict: Verdict::judge(74e6, p, 0.25),
        note: "round-trip Doppler through G/(1+L), RMS by Parseval (no spectral settings); the paper's PSD estimate depends on its resolution".into(),
    }
}

/// The Doppler pulling estimate claim, when no Doppler is available.
pub fn pulling_unavailable() -> Claim {
    unavailable_claim("Doppler pulling estimate (eq. 3)", "about 74 MHz")
}

/// The results' claims (paper section on simulations).
pub fn sim_claims(s: &SimResults, n: &SimNumbers) -> Vec<Claim> {
    let mut out = Vec::new();
    let q = if s.plan.hifi_slow_s < 500.0 {
        " (quick run)"
    } else {
        ""
    };
    if s.with_doppler {
        out.push(Claim {
            quantity: "lock transient".into(),
            paper: "about 80 MHz".into(),
            ours: format!(
                "{} MHz (locking at the data's first sample)",
                fmt_num(n.econ_lock_transient_hz * 1e-6)
            ),
            verdict: Verdict::judge(80e6, n.econ_lock_transient_hz, 0.25),
            note: format!(
                "depends on the Doppler rate at lock: {} MHz across one orbit in the ensemble; {} MHz when locking {} s into the data",
                ensemble_range(&n.lock_ensemble),
                n.lock_ensemble
                    .iter()
                    .find(|x| x.0 == s.plan.paper_lock_s)
                    .map_or("n/a".into(), |x| fmt_num(x.1 * 1e-6)),
                fmt_num(s.plan.paper_lock_s)
            ),
        });
        out.push(Claim {
            quantity: "Doppler pulling oscillation".into(),
            paper: "about 35 MHz".into(),
            ours: format!(
                "{} MHz half peak-to-peak, RMS {} MHz",
                fmt_num(n.pulling_half_pp_hz * 1e-6),
                fmt_num(n.pulling_rms_hz * 1e-6)
            ),
            verdict: Verdict::judge(35e6, n.pulling_half_pp_hz, 0.25),
            note: format!(
                "economized run after the first 20 %; correlation with the round-trip Doppler {}",
                fmt_num(n.pulling_doppler_correlation)
            ),
        });
        out.push(Claim {
            quantity: "pulling period".into(),
            paper: "the orbital period, about 5.4 ks".into(),
            ours: n
                .pulling_period_s
                .map_or("fewer than two periods in the run".into(), |p| {
                    format!("{} s", fmt_num(p))
                }),
            verdict: n
                .pulling_period_s
                .map_or(Verdict::Qualitative, |p| Verdict::judge(5400.0, p, 0.1)),
            note: "mean interval between upward mean crossings".into(),
        });
        let (lo, hi) = n.beat_range_hz;
        out.push(Claim {
            quantity: "master beat note after the transient".into(),
            paper: "within +-6 MHz (about 4 MHz peak-to-peak)".into(),
            ours: format!(
                "{} to {} MHz ({} MHz peak-to-peak)",
                fmt_num(lo * 1e-6),
                fmt_num(hi * 1e-6),
                fmt_num((hi - lo) * 1e-6)
            ),
            verdict: if lo >= -6e6 && hi <= 6e6 {
                Verdict::Agrees
            } else {
                Verdict::Differs
            },
            note: "economized run after the first 20 %".into(),
        });
    } else {
        for (qn, p) in [
            ("lock transient", "about 80 MHz"),
            ("Doppler pulling oscillation", "about 35 MHz"),
            ("pulling period", "the orbital period, about 5.4 ks"),
            (
                "master beat note after the transient",
                "within +-6 MHz (about 4 MHz peak-to-peak)",
            ),
        ] {
            out.push(unavailable_claim(qn, p));
        }
    }
    let (lmax, lf) = n.locked_max_1_100;
    out.push(Claim {
        quantity: "locked noise from 1 to 100 Hz".into(),
        paper: "below 100 Hz/rtHz".into(),
        ours: format!("at most {} Hz/rtHz (at {} Hz)", fmt_num(lmax), fmt_num(lf)),
        verdict: if lmax < 100.0 {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: format!("high-fidelity runs, stitched spectra{q}"),
    });
    let sr = n.suppression_1hz;
    out.push(Claim {
        quantity: "suppression near 1 Hz".into(),
        paper: "about two orders of magnitude".into(),
        ours: format!(
            "factor {} measured (prediction {}), {} bins",
            fmt_num(sr.measured),
            fmt_num(sr.predicted),
            sr.bins
        ),
        verdict: Verdict::judge(100.0, sr.measured, 0.5),
        note: format!(
            "ASD free / locked, 0.8-1.25 Hz, same seed; measured/predicted = {} (standard error {} %)",
            fmt_num(sr.measured / sr.predicted),
            fmt_num(100.0 * sr.ln_std)
        ),
    });
    let (r, nb) = n.econ_over_hifi;
    let ma = s.model_agreement;
    out.push(Claim {
        quantity: "economized vs high-fidelity model below 10 Hz".into(),
        paper: "the models agree (docs/model.md: to about 0.7 dB and 14 deg)".into(),
        ours: format!(
            "discrete closed loops |1/(1+L)| differ by at most {} dB (at {} Hz) and {} deg (at {} Hz), {}-{} Hz",
            fmt_num(ma.max_db.0),
            fmt_num(ma.max_db.1),
            fmt_num(ma.max_deg.0),
            fmt_num(ma.max_deg.1),
            fmt_num(ma.f_lo_hz),
            fmt_num(ma.f_hi_hz)
        ),
        verdict: if ma.max_db.0 <= 0.7 * 1.5 && ma.max_deg.0 <= 14.0 * 1.5 {
            Verdict::Agrees
        } else {
            Verdict::Differs
        },
        note: format!(
            "the loops as simulated (discrete sections, whole-sample delays), {} log-spaced points; docs/model.md: dropping stage 3 changes the loop by up to about 0.7 dB and 14 deg below 10 Hz (agreement: within 1.5x of that). In the time domain, with all sources on, the locked ASD ratio econ/hifi is {} ({} dB) over {} bins in 0.1-3 Hz: not the models' agreement, because the economized model has no repeater and so lacks the repeater residual that dominates the high-fidelity locked noise near 1-3 Hz (noise budget); there it sits on the gain limit, below the high-fidelity model",
            ma.points,
            fmt_num(r),
            fmt_num(20.0 * r.log10()),
            nb
        ),
    });
    out.push(Claim {
        quantity: "simulation speed".into(),
        paper: "high-fidelity model about 30x slower than real time (Simulink)".into(),
        ours: format!(
            "high-fidelity {}x real time ({} Msample/s), economized {}x real time",
            fmt_num(1.0 / n.slowdown_hifi),
            fmt_num(n.hifi_samples_per_s * 1e-6),
            fmt_num(1.0 / n.slowdown_econ)
        ),
        verdict: Verdict::Qualitative,
        note: "wall-clock time of the runs in this report, one core each".into(),
    });
    let g = n.table2;
    out.push(Claim {
        quantity: "table2 in the time domain".into(),
        paper: "(the paper's design, stable implied)".into(),
        ours: format!(
            "{} at {} s; measured e-folding {} s vs predicted {} s",
            if g.diverged {
                "diverges, stopped by the guard rail"
            } else {
                "grows"
            },
            fmt_num(g.stopped_s),
            fmt_num(g.efold_measured_s),
            fmt_num(g.efold_predicted_s)
        ),
        verdict: if g.diverged {
            Verdict::Differs
        } else {
            Verdict::Qualitative
        },
        note: "the literal Table II is unstable (docs/model.md section 2)".into(),
    });
    out
}

fn ensemble_range(e: &[(f64, f64)]) -> String {
    if e.is_empty() {
        return "n/a".into();
    }
    let (a, b) = min_max(&e.iter().map(|x| x.1).collect::<Vec<_>>());
    format!("{} to {}", fmt_num(a * 1e-6), fmt_num(b * 1e-6))
}
