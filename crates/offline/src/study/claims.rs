//! The paper's claims checked one by one against the study's numbers ([`claims`]): each claim
//! in PAPER.md's words, the rule that decides its verdict from the numbers, the verdict and
//! the evidence. Pure: entries in, claims out (unit-tested on hand-made entries below).

use std::fmt::Write as _;

use super::StudyConfig;
use serde::Serialize;

use super::view::View;
use crate::eval::plots::short;
use shipcast_core::frame::FrameMode;

/// A verdict on one claim.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Verdict {
    Holds,
    DoesNotHold,
    CannotTell,
}

impl Verdict {
    pub(super) fn text(self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::DoesNotHold => "does not hold",
            Verdict::CannotTell => "cannot tell",
        }
    }
}

/// One row of the claims table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Claim {
    /// The paper's claim, in PAPER.md's words.
    pub claim: String,
    /// How the verdict is decided from the numbers.
    pub rule: String,
    pub verdict: Verdict,
    /// The numbers.
    pub evidence: String,
}

pub(super) fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    crate::eval::metrics::quantile(&v, 0.5)
}

/// Share of `true` in `v` (NaN when empty).
pub(super) fn share(v: &[bool]) -> f64 {
    if v.is_empty() {
        f64::NAN
    } else {
        v.iter().filter(|&&b| b).count() as f64 / v.len() as f64
    }
}

pub(super) fn pct(x: f64) -> String {
    if x.is_finite() {
        format!("{:.0} %", 100.0 * x)
    } else {
        "–".into()
    }
}

/// Tail ratios below this (no predicted sample beyond the truth's 1 % tails) are taken as it,
/// so that |ln ratio| stays finite.
pub(super) const TAIL_FLOOR: f64 = 1e-3;

/// The PDFs' total variation distance, median over DoFs, at every size on every frame of
/// `v` at the detail probe count: the context of the "PDFs match at the smallest size" claim.
pub(super) fn tv_context(config: &StudyConfig, v: Option<&View>, small: usize) -> String {
    let m = &config.matrix;
    let Some(v) = v else { return String::new() };
    let mut parts = Vec::new();
    for frame in std::iter::once(m.frame).chain(m.compare_frame) {
        let pts: Vec<String> = m
            .runs
            .iter()
            .filter_map(|&n| {
                v.get(frame, m.detail_probes, n)
                    .map(|e| format!("{n} {}", short(median(e.pdf_tv.clone()))))
            })
            .collect();
        if !pts.is_empty() {
            parts.push(format!("{} frame: {}", frame.as_str(), pts.join(", ")));
        }
    }
    if parts.is_empty() {
        String::new()
    } else {
        format!(
            " Median TV by training runs (from {small}): {}.",
            parts.join("; ")
        )
    }
}

/// holds at ≥ 75 %, does not hold at ≤ 50 %, cannot tell between or without data.
pub(super) fn by_share(s: f64) -> Verdict {
    if !s.is_finite() {
        Verdict::CannotTell
    } else if s >= 0.75 {
        Verdict::Holds
    } else if s <= 0.5 {
        Verdict::DoesNotHold
    } else {
        Verdict::CannotTell
    }
}

pub(super) fn both(a: Verdict, b: Verdict) -> Verdict {
    match (a, b) {
        (Verdict::Holds, Verdict::Holds) => Verdict::Holds,
        (Verdict::DoesNotHold, _) | (_, Verdict::DoesNotHold) => Verdict::DoesNotHold,
        _ => Verdict::CannotTell,
    }
}

pub(super) fn ndofs(v: &View) -> usize {
    v.dofs().map_or(0, |d| d.len())
}

/// The largest and smallest sizes with a main-frame model at `probes`.
pub(super) fn size_range(config: &StudyConfig, v: &View, probes: usize) -> Option<(usize, usize)> {
    let runs: Vec<usize> = config
        .matrix
        .runs
        .iter()
        .copied()
        .filter(|&r| v.get(config.matrix.frame, probes, r).is_some())
        .collect();
    Some((*runs.first()?, *runs.last()?))
}

/// The paper's claims checked one by one against the study's views.
pub(super) fn claims(config: &StudyConfig, views: &[View]) -> Vec<Claim> {
    let m = &config.matrix;
    let kmin = m.probes[0];
    let c = Ctx {
        config,
        views,
        m,
        fr: m.frame,
        kmin,
        kmax: *m.probes.last().unwrap_or(&kmin),
        kd: m.detail_probes,
        ck: views.iter().find(|v| v.name.contains("course")),
        tc: views.iter().find(|v| v.name.contains("turning")),
    };
    [
        error_falls_with_probes_and_runs(&c),
        probes_9_to_27_gain_less(&c),
        runs_320_to_640(&c),
        pdfs_and_tails(&c),
        turning_is_harder(&c),
        turning_gains_less_from_probes(&c),
        turning_gains_more_from_the_frame(&c),
        actual_frame_halves_the_error(&c),
        sigma_ranks_the_errors(&c),
    ]
    .into_iter()
    .flatten()
    .collect()
}

/// What every claim reads: the study's matrix, its main frame, the probe counts compared and
/// the two scenarios' views.
#[derive(Clone, Copy)]
struct Ctx<'a> {
    config: &'a StudyConfig,
    views: &'a [View<'a>],
    m: &'a super::plan::Matrix,
    fr: FrameMode,
    kmin: usize,
    kmax: usize,
    kd: usize,
    ck: Option<&'a View<'a>>,
    tc: Option<&'a View<'a>>,
}

impl Ctx<'_> {
    /// The median over DoFs of L2(a)/L2(b) at the largest size both exist at.
    fn gain(&self, v: &View, a: (FrameMode, usize), b: (FrameMode, usize)) -> Option<(usize, f64)> {
        let n = self
            .m
            .runs
            .iter()
            .rev()
            .copied()
            .find(|&n| v.get(a.0, a.1, n).is_some() && v.get(b.0, b.1, n).is_some())?;
        let r: Vec<f64> = (0..ndofs(v))
            .filter_map(|d| Some(v.l2(a.0, a.1, n, d, false)? / v.l2(b.0, b.1, n, d, false)?))
            .collect();
        Some((n, median(r)))
    }

    /// [`Ctx::gain`] of the main frame over the comparison frame at the largest comparison
    /// probe count.
    fn frame_gain(&self, v: Option<&View>) -> Option<(usize, f64)> {
        let cf = self.m.compare_frame?;
        let k = *self.m.compare_probes.last()?;
        self.gain(v?, (self.fr, k), (cf, k))
    }
}

/// Claim 1. Error falls with probes and runs.
fn error_falls_with_probes_and_runs(c: &Ctx<'_>) -> Vec<Claim> {
    let Ctx {
        config,
        views,
        m,
        fr,
        kmin,
        kmax,
        ..
    } = *c;
    let mut out = Vec::new();
    let (mut runs_ok, mut probes_ok) = (vec![], vec![]);
    let mut ev = String::new();
    for v in views {
        let (mut r, mut p) = (vec![], vec![]);
        for &k in &m.probes {
            if let Some((lo, hi)) = size_range(config, v, k).filter(|(a, b)| a < b) {
                for d in 0..ndofs(v) {
                    if let (Some(a), Some(b)) =
                        (v.l2(fr, k, lo, d, false), v.l2(fr, k, hi, d, false))
                    {
                        r.push(b < a);
                    }
                }
            }
        }
        for &n in &m.runs {
            for d in 0..ndofs(v) {
                if kmin < kmax
                    && let (Some(a), Some(b)) =
                        (v.l2(fr, kmin, n, d, false), v.l2(fr, kmax, n, d, false))
                {
                    p.push(b < a);
                }
            }
        }
        let _ = write!(
            ev,
            "{}: L2 lower at the largest than at the smallest training set in {} of (probe count, DoF) pairs; lower with {kmax} than with {kmin} probes in {} of (size, DoF) pairs. ",
            v.name,
            pct(share(&r)),
            pct(share(&p))
        );
        runs_ok.extend(r);
        probes_ok.extend(p);
    }
    out.push(Claim {
            claim: "Error falls as probes and training runs grow".into(),
            rule: "median L2 per DoF: holds if ≥ 75 % of the comparisons fall, both for runs and for probes; does not hold at ≤ 50 %".into(),
            verdict: both(by_share(share(&runs_ok)), by_share(share(&probes_ok))),
            evidence: ev.trim().into(),
        });
    out
}

/// Claim 2. 9 → 27 probes gains much less than 1 → 3.
fn probes_9_to_27_gain_less(c: &Ctx<'_>) -> Vec<Claim> {
    let Ctx {
        config,
        views,
        m,
        fr,
        ..
    } = *c;
    let mut out = Vec::new();
    let mut ev = String::new();
    let mut verdicts = vec![];
    let ks = |a: usize| m.probes.contains(&a);
    if ks(1) && ks(3) && ks(9) && ks(27) {
        for v in views {
            let Some((_, n)) = size_range(config, v, 27) else {
                continue;
            };
            let (mut g13, mut g927) = (vec![], vec![]);
            for d in 0..ndofs(v) {
                let l = |k| v.l2(fr, k, n, d, false);
                if let (Some(a), Some(b), Some(c), Some(e)) = (l(1), l(3), l(9), l(27)) {
                    g13.push(a / b);
                    g927.push(c / e);
                }
            }
            let (a, b) = (median(g13), median(g927));
            let verdict = if !(a.is_finite() && b.is_finite()) {
                Verdict::CannotTell
            } else if a > 1.05 && b.ln() < 0.5 * a.ln() {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            };
            verdicts.push(verdict);
            let _ = write!(
                ev,
                "{} ({n} runs): median over DoFs of L2(1)/L2(3) = {}, of L2(9)/L2(27) = {}. ",
                v.name,
                short(a),
                short(b)
            );
        }
    }
    out.push(Claim {
            claim: "9 → 27 probes gains much less than 1 → 3".into(),
            rule: "at the largest size, median over DoFs of the L2 ratios: holds if 1 → 3 gains > 5 % and ln(gain 9 → 27) < ½ ln(gain 1 → 3), in every scenario".into(),
            verdict: verdicts.iter().copied().reduce(both).unwrap_or(Verdict::CannotTell),
            evidence: if ev.is_empty() { "needs the probe counts 1, 3, 9 and 27".into() } else { ev.trim().into() },
        });
    out
}

/// Claim 3. 320 → 640 runs: the gain shrinks but continues.
fn runs_320_to_640(c: &Ctx<'_>) -> Vec<Claim> {
    let Ctx { views, m, fr, .. } = *c;
    let mut out = Vec::new();
    let mut ev = String::new();
    let (mut cont, mut shrink) = (vec![], vec![]);
    let has = |r| m.runs.contains(&r);
    if has(160) && has(320) && has(640) {
        for v in views {
            let (mut c, mut s) = (vec![], vec![]);
            for &k in &m.probes {
                for d in 0..ndofs(v) {
                    let l = |n| v.l2(fr, k, n, d, false);
                    if let (Some(a), Some(b), Some(e)) = (l(160), l(320), l(640)) {
                        c.push(e < b);
                        s.push(b / e < a / b);
                    }
                }
            }
            let _ = write!(
                ev,
                "{}: L2 lower at 640 than at 320 runs in {} of (probes, DoF) pairs; the 320 → 640 gain smaller than the 160 → 320 gain in {}. ",
                v.name,
                pct(share(&c)),
                pct(share(&s))
            );
            cont.extend(c);
            shrink.extend(s);
        }
    }
    out.push(Claim {
            claim: "From 320 to 640 runs the gain shrinks but continues".into(),
            rule: "per (probes, DoF): L2(640) < L2(320) (continues) and L2(320)/L2(640) < L2(160)/L2(320) (shrinks); holds if both in ≥ 75 %".into(),
            verdict: both(by_share(share(&cont)), by_share(share(&shrink))),
            evidence: if ev.is_empty() { "needs the sizes 160, 320 and 640".into() } else { ev.trim().into() },
        });
    out
}

/// Claim 4. PDFs match at 10 runs for course-keeping; tails converge with more data.
fn pdfs_and_tails(c: &Ctx<'_>) -> Vec<Claim> {
    let Ctx {
        config,
        views,
        m,
        fr,
        kd,
        ..
    } = *c;
    let mut out = Vec::new();
    let small = m.runs[0];
    let ck = views.iter().find(|v| v.name.contains("course"));
    let (verdict, ev) = match ck.and_then(|v| v.get(fr, kd, small)) {
        Some(e) => {
            let worst = e.pdf_tv.iter().copied().fold(f64::NAN, f64::max);
            let med = median(e.pdf_tv.clone());
            (
                if worst <= 0.2 {
                    Verdict::Holds
                } else if med > 0.2 {
                    Verdict::DoesNotHold
                } else {
                    Verdict::CannotTell
                },
                format!(
                    "course-keeping, {kd} probes, {small} runs: total variation distance between the PDFs of truth and prediction, per DoF: {} (median {}).",
                    e.dofs
                        .names
                        .iter()
                        .zip(&e.pdf_tv)
                        .map(|(n, t)| format!("{n} {}", short(*t)))
                        .collect::<Vec<_>>()
                        .join(", "),
                    short(med)
                ) + &tv_context(config, ck, small),
            )
        }
        None => (
            Verdict::CannotTell,
            "no course-keeping model at the smallest size".into(),
        ),
    };
    out.push(Claim {
            claim: "PDFs match even at 10 runs for course-keeping".into(),
            rule: "total variation distance TV = ½ Σ |p − q| Δ of the 50-bin histograms (0 same, 1 disjoint): holds if TV ≤ 0.2 for every DoF, does not hold if the median TV > 0.2".into(),
            verdict,
            evidence: ev,
        });
    let mut ev = String::new();
    let mut vs = vec![];
    for v in views {
        // The main frame decides; the comparison frame is shown beside it.
        for frame in std::iter::once(fr).chain(m.compare_frame) {
            let pts: Vec<(usize, f64)> = m
                .detail_runs
                .iter()
                .filter_map(|&n| {
                    v.get(frame, kd, n).map(|e| {
                        let logs = e
                            .tail_ratio
                            .iter()
                            .map(|t| t.max(TAIL_FLOOR).ln().abs())
                            .collect();
                        (n, median(logs))
                    })
                })
                .collect();
            if pts.len() < 2 {
                continue;
            }
            let first = pts[0].1;
            let last = pts[pts.len() - 1].1;
            if frame == fr {
                vs.push(if last < first {
                    Verdict::Holds
                } else {
                    Verdict::DoesNotHold
                });
            }
            let _ = write!(
                ev,
                "{}, {} frame: median over DoFs of |ln(tail ratio)| {}. ",
                v.name,
                frame.as_str(),
                pts.iter()
                    .map(|(n, x)| format!("{n} runs {}", short(*x)))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
        }
    }
    out.push(Claim {
            claim: "Tails converge with more data".into(),
            rule: format!("tail ratio = share of predicted samples outside the truth's 0.5–99.5 % range over the truth's (1 = tails as heavy as the truth's); a ratio below {TAIL_FLOOR} (no predicted sample in the tails) counts as {TAIL_FLOOR}; holds if the median over DoFs of |ln ratio| at the largest detail size ({} probes, {} frame) is below that at the smallest, in every scenario", kd, fr.as_str()),
            verdict: vs.into_iter().reduce(both).unwrap_or(Verdict::CannotTell),
            evidence: if ev.is_empty() { "needs two detail sizes".into() } else { ev.trim().into() },
        });
    out
}

/// Claim 5. Turning circles are harder: larger errors.
fn turning_is_harder(c: &Ctx<'_>) -> Vec<Claim> {
    let Ctx {
        config,
        fr,
        kd,
        ck,
        tc,
        ..
    } = *c;
    let mut out = Vec::new();
    let (verdict, ev) = match (ck, tc) {
        (Some(c), Some(t)) => {
            let n = size_range(config, c, kd)
                .zip(size_range(config, t, kd))
                .map(|(a, b)| a.1.min(b.1));
            match n.and_then(|n| Some((n, c.get(fr, kd, n)?, t.get(fr, kd, n)?))) {
                Some((n, ec, et)) => {
                    // The five DoFs both share (yaw and yaw rate differ).
                    let mut harder = vec![];
                    let mut parts = vec![];
                    for d in 0..5.min(ec.dofs.len()) {
                        let a = ec.lstm[d].l2.median / ec.truth_std[d];
                        let b = et.lstm[d].l2.median / et.truth_std[d];
                        harder.push(b > a);
                        parts.push(format!("{} {} vs {}", ec.dofs.names[d], short(a), short(b)));
                    }
                    (
                        by_share(share(&harder)),
                        format!(
                            "{kd} probes, {n} runs, median L2 over the truth's std, course-keeping vs turning: {}.",
                            parts.join(", ")
                        ),
                    )
                }
                None => (Verdict::CannotTell, "no common size".into()),
            }
        }
        _ => (Verdict::CannotTell, "needs both scenarios".into()),
    };
    out.push(Claim {
            claim: "Turning circles are harder: larger errors".into(),
            rule: "L2 relative to the truth's standard deviation on u, v, heave, roll, pitch: holds if larger for the turning circle on ≥ 75 % of them".into(),
            verdict,
            evidence: ev,
        });
    out
}

/// Claim 6. Turning circles: a smaller gain from probes.
fn turning_gains_less_from_probes(c: &Ctx<'_>) -> Vec<Claim> {
    let Ctx {
        fr,
        kmin,
        kmax,
        ck,
        tc,
        ..
    } = *c;
    let mut out = Vec::new();
    let g = |v: Option<&View>| v.and_then(|v| c.gain(v, (fr, kmin), (fr, kmax)));
    let (verdict, ev) = match (g(ck), g(tc)) {
        (Some((nc, a)), Some((nt, b))) => (
            if b < a {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            format!(
                "median over DoFs of L2({kmin} probes)/L2({kmax} probes): course-keeping {} ({nc} runs), turning {} ({nt} runs).",
                short(a),
                short(b)
            ),
        ),
        _ => (
            Verdict::CannotTell,
            "needs both scenarios and two probe counts".into(),
        ),
    };
    out.push(Claim {
            claim: "Turning circles: a smaller gain from probes".into(),
            rule: format!("holds if the turning circle's median L2({kmin})/L2({kmax}) at the largest size is below course-keeping's"),
            verdict,
            evidence: ev,
        });
    out
}

/// Claim 7. Turning circles: knowing the actual frame helps far more there.
fn turning_gains_more_from_the_frame(c: &Ctx<'_>) -> Vec<Claim> {
    let Ctx { ck, tc, .. } = *c;
    let mut out = Vec::new();
    let (verdict, ev) = match (c.frame_gain(ck), c.frame_gain(tc)) {
        (Some((nc, a)), Some((nt, b))) => (
            if b > 1.25 * a {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            },
            format!(
                "median over DoFs of L2(estimated)/L2(actual): course-keeping {} ({nc} runs), turning {} ({nt} runs).",
                short(a),
                short(b)
            ),
        ),
        _ => (
            Verdict::CannotTell,
            "needs the comparison frame in both scenarios".into(),
        ),
    };
    out.push(Claim {
            claim: "Turning circles: knowing the actual frame helps far more there".into(),
            rule: "holds if the turning circle's error ratio estimated/actual frame exceeds course-keeping's by more than 25 %".into(),
            verdict,
            evidence: ev,
        });
    out
}

/// Claim 7b. With the actual frame the error is roughly half.
fn actual_frame_halves_the_error(c: &Ctx<'_>) -> Vec<Claim> {
    let Ctx { views, .. } = *c;
    let mut out = Vec::new();
    let mut ev = String::new();
    let mut vs = vec![];
    for v in views {
        if let Some((n, r)) = c.frame_gain(Some(v)) {
            vs.push(if (1.5..=3.0).contains(&r) {
                Verdict::Holds
            } else {
                Verdict::DoesNotHold
            });
            let _ = write!(ev, "{} ({n} runs): {}. ", v.name, short(r));
        }
    }
    out.push(Claim {
            claim: "With the actual frame the error is roughly half".into(),
            rule: "median over DoFs of L2(estimated)/L2(actual) at the largest common size: holds if between 1.5 and 3, in every scenario".into(),
            verdict: vs.into_iter().reduce(both).unwrap_or(Verdict::CannotTell),
            evidence: if ev.is_empty() { "needs the comparison frame".into() } else { ev.trim().into() },
        });
    out
}

/// Claim 8. Uncertainty larger where the prediction is worse.
fn sigma_ranks_the_errors(c: &Ctx<'_>) -> Vec<Claim> {
    let Ctx {
        config,
        views,
        fr,
        kd,
        ..
    } = *c;
    let mut out = Vec::new();
    let mut ev = String::new();
    let mut all = vec![];
    for v in views {
        let Some((_, n)) = size_range(config, v, kd) else {
            continue;
        };
        let Some(e) = v.get(fr, kd, n) else { continue };
        let parts: Vec<String> = e
            .dofs
            .names
            .iter()
            .zip(e.sigma_l2_spearman.iter().zip(&e.sigma_worst_over_median))
            .map(|(name, (r, w))| {
                format!(
                    "{name} ρ {} (worst/median σ̄ {})",
                    r.map_or("–".into(), short),
                    w.map_or("–".into(), short)
                )
            })
            .collect();
        all.extend(
            e.sigma_l2_spearman
                .iter()
                .map(|r| r.is_some_and(|r| r > 0.3)),
        );
        let _ = write!(
            ev,
            "{} ({kd} probes, {n} runs): {}. ",
            v.name,
            parts.join(", ")
        );
    }
    out.push(Claim {
            claim: "The uncertainty is larger where the prediction is worse".into(),
            rule: "Spearman ρ over validation voyages between a voyage's mean σ and its L2, per DoF: holds if ρ > 0.3 for ≥ 75 % of the DoFs of both scenarios".into(),
            verdict: by_share(share(&all)),
            evidence: ev.trim().into(),
        });
    out
}

#[cfg(test)]
mod tests;
