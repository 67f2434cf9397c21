//! Hydrostatics and the floating equilibrium of a [`Hull`] section table.
//!
//! This module owns the upright (zero-heel) hydrostatics at a draft and trim — volume, centres
//! of buoyancy and flotation, waterplane area, metacentric radii, form coefficients, a wetted
//! surface estimate — and the equilibrium solver for a mass and LCG. It does not own the hull
//! geometry (`vessel::hull`) or the time-domain forces of the simulator.
//!
//! Conventions. x is measured from the AP (forward positive), z from the baseline. The draft
//! `draft_mid` is the waterline height at midship, x = Lpp/2. The trim is the angle θ (rad)
//! of the waterline in body coordinates, **positive bow down** (the body pitch of the simulator:
//! y to port, a positive rotation about y brings the bow down); the waterline height at x is
//! `draft_mid + (x − Lpp/2)·tan θ`, and the trim in metres is `Lpp·tan θ = T_FP − T_AP`
//! (positive bow down). LCB, LCF and KB are body-frame centroids; waterplane properties are
//! integrated along body x (exact for zero trim, within 1 − cos θ ≈ 6·10⁻⁸ at the 5415's trim).
//! Integrals along x use the strip widths `dx` of the sections (a midpoint rule).
//!
//! # The reference case against the paper's table
//!
//! Measured with `cargo test --test hull reference_case -- --nocapture` (and
//! `dtmb5415_hydrostatics_at_design_draft`, `table_matches_the_mesh`) on
//! `config/hulls/dtmb5415.toml`, 81 equally spaced stations; the pinned figures are asserted there.
//!
//! | item | paper (Silva & Maki) | here | difference and why |
//! | --- | --- | --- | --- |
//! | Lpp | 142.0 m | 142.0 m | none: an input; AP at mesh x = 0, midship x = 71 m |
//! | B | 19.06 m | Bwl 19.057 m at 6.15 m, 19.020 m at equilibrium | none at 6.15 m |
//! | T | 6.15 m | 6.0717 m at midship in equilibrium | the paper's mass at ρ 1024.81 is ∇ 8227.7 m³; the mesh holds 8386.5 m³ below 6.15 m (this table 8386.1 m³), so the ship floats 7.8 cm higher; 6.15 m would take 8588 t |
//! | displacement | 8431.8 t | 8431.8 t | none: an input (∇ = 8227.67 m³) |
//! | LCG | 70.317 m fwd of AP | LCB = 70.317 m | none: the solver trims 3.46·10⁻⁴ rad by the **stern** (4.9 cm over Lpp) because upright at 6.0717 m the LCB is 70.425 m |
//! | VCG | 7.51 m | 7.5364 m = KMt − GMT | 2.6 cm higher: KMt here is 9.4864 m (KB 3.6147 m, BMt 5.8717 m); the paper's VCG would give GMT 1.976 m; we keep GMT 1.95 m as the paper states |
//! | GMT | 1.95 m | 1.95 m | none, by construction (no free-surface correction) |
//! | kxx, kyy, kzz | 7.62, 35.50, 35.50 m | — | not this module's |
//!
//! Other figures against the shared data README (navaltoolbox's check figures for this mesh at
//! 6.15 m; SIMMAN 2014 published particulars): volume 8386.1 m³ vs 8424 ± 80 m³ (−0.45 %; the
//! exact volume of the triangulation is 8386.5 m³, so the table is 0.005 % low, its midpoint
//! rule along x); Lwl 142.26 m vs 142.18 m; Cb 0.503 vs 0.506 (SIMMAN 0.507); Cm 0.812 vs
//! 0.816 (SIMMAN 0.821; a one-off slice of the mesh at x = 71 m gave 0.814, the rest is the
//! linear interpolation between stations 1.9 m apart); wetted surface 2974 m² vs 2972.6 m² (+0.06 %;
//! girths times strip widths, no slope along x); LCB 70.305 m vs SIMMAN's −0.683 % Lpp from
//! midship = 70.03 m (the mesh itself gives 70.282 m); KMt 9.482 m vs 9.505 m implied by
//! navaltoolbox's KG 7.555 m for GMt 1.95 m (the triangulation's exact KMt is 9.485 m:
//! `Mesh::submerged`, printed by the test `table_matches_the_mesh`).

use super::hull::{Hull, HullError};

/// Upright hydrostatics at a draft and trim (see the module page for the conventions).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hydrostatics {
    /// Waterline height at midship x = Lpp/2 (m above baseline).
    pub draft_mid: f64,
    /// Trim angle (rad, positive bow down).
    pub trim: f64,
    /// Displaced volume ∇ (m³).
    pub volume: f64,
    /// Longitudinal centre of buoyancy (m from AP).
    pub lcb: f64,
    /// Vertical centre of buoyancy KB (m above baseline).
    pub kb: f64,
    /// Waterplane area (m²).
    pub awp: f64,
    /// Longitudinal centre of flotation (m from AP).
    pub lcf: f64,
    /// Transverse metacentric radius I_T / ∇ (m), I_T about the centreline.
    pub bmt: f64,
    /// Longitudinal metacentric radius I_L / ∇ (m), I_L about the LCF.
    pub bml: f64,
    /// Transverse metacentre above baseline KB + BMt (m).
    pub km_t: f64,
    /// Largest waterline breadth (m).
    pub bwl: f64,
    /// Waterline length (m): from `x_wl_aft` to `x_wl_fwd`, from the table's profile (or,
    /// without one, extrapolated from the stations).
    pub lwl: f64,
    /// Aft end of the waterline (m from AP).
    pub x_wl_aft: f64,
    /// Forward end of the waterline (m from AP).
    pub x_wl_fwd: f64,
    /// Block coefficient ∇ / (Lwl · Bwl · T), T = `draft_mid`.
    pub cb: f64,
    /// Midship coefficient A_M / (B_M · T) at x = Lpp/2, B_M the waterline breadth there.
    pub cm: f64,
    /// Wetted surface estimate (m²): Σ wetted girth · dx. It leaves out the longitudinal slope
    /// of the hull surface and an immersed transom's face.
    pub wetted_surface: f64,
}

/// Per-section quantities at one waterline.
struct Strip {
    x: f64,
    dx: f64,
    area: f64,
    zc: f64,
    breadth: f64,
}

fn strips(hull: &Hull, draft_mid: f64, tan_trim: f64) -> impl Iterator<Item = Strip> + '_ {
    let xm = hull.x_mid();
    hull.sections.iter().map(move |s| {
        let zw = draft_mid + (s.x - xm) * tan_trim;
        let cut = s.submerged(0.0, 1.0, zw);
        Strip {
            x: s.x,
            dx: s.dx,
            area: cut.area,
            zc: cut.z,
            breadth: 2.0 * s.half_breadth_at(zw),
        }
    })
}

/// Volume, its first moment about x = 0 and their derivatives with respect to the draft and
/// tan θ (exact for the piecewise-linear table away from its heights).
#[derive(Debug, Clone, Copy)]
struct Moments {
    volume: f64,
    mx: f64,
    dv_dt: f64,
    dv_da: f64,
    dm_dt: f64,
    dm_da: f64,
}

fn moments(hull: &Hull, draft_mid: f64, tan_trim: f64) -> Moments {
    let xm = hull.x_mid();
    let mut m = Moments {
        volume: 0.0,
        mx: 0.0,
        dv_dt: 0.0,
        dv_da: 0.0,
        dm_dt: 0.0,
        dm_da: 0.0,
    };
    for s in strips(hull, draft_mid, tan_trim) {
        let (a, b) = (s.area * s.dx, s.breadth * s.dx);
        m.volume += a;
        m.mx += s.x * a;
        m.dv_dt += b;
        m.dv_da += (s.x - xm) * b;
        m.dm_dt += s.x * b;
        m.dm_da += s.x * (s.x - xm) * b;
    }
    m
}

fn hydro_err(hull: &Hull, what: String) -> HullError {
    HullError::Hydrostatics {
        hull: hull.name.clone(),
        what,
    }
}

/// Hydrostatics at waterline height `draft_mid` (m above baseline at x = Lpp/2) and trim
/// angle `trim` (rad, positive bow down), zero heel.
pub fn hydrostatics(hull: &Hull, draft_mid: f64, trim: f64) -> Result<Hydrostatics, HullError> {
    if !draft_mid.is_finite() || !trim.is_finite() || trim.abs() >= 0.5 {
        return Err(hydro_err(
            hull,
            format!("draft {draft_mid} m and trim {trim} rad must be finite, |trim| < 0.5 rad"),
        ));
    }
    let t = trim.tan();
    let xm = hull.x_mid();
    let (mut v, mut mx, mut mz) = (0.0, 0.0, 0.0);
    let (mut awp, mut mf, mut it) = (0.0, 0.0, 0.0);
    let mut wetted = 0.0;
    let mut bwl: f64 = 0.0;
    let list: Vec<Strip> = strips(hull, draft_mid, t).collect();
    for (s, sec) in list.iter().zip(&hull.sections) {
        let a = s.area * s.dx;
        v += a;
        mx += s.x * a;
        mz += s.zc * a;
        let b = s.breadth;
        awp += b * s.dx;
        mf += s.x * b * s.dx;
        it += b * b * b / 12.0 * s.dx;
        bwl = bwl.max(b);
        let zw = draft_mid + (s.x - xm) * t;
        wetted += sec.wetted_girth(0.0, 1.0, zw) * s.dx;
    }
    if v <= 0.0 || awp <= 0.0 {
        return Err(hydro_err(
            hull,
            format!(
                "draft {draft_mid} m, trim {trim} rad: the waterline misses the hull \
                 (volume {v:.1} m³, waterplane area {awp:.1} m²)"
            ),
        ));
    }
    let lcf = mf / awp;
    let il: f64 = list
        .iter()
        .map(|s| (s.x - lcf) * (s.x - lcf) * s.breadth * s.dx)
        .sum();
    let (x_wl_aft, x_wl_fwd) = match profile_ends(hull, draft_mid, t) {
        Some(ends) => ends,
        None => station_ends(hull, &list),
    };
    let lwl = x_wl_fwd - x_wl_aft;
    // Midship section: linear between the stations that bracket x = Lpp/2.
    let j = list
        .partition_point(|s| s.x <= xm)
        .clamp(1, list.len().max(2) - 1);
    let (am, bm) = if list.len() >= 2 {
        let (p, q) = (&list[j - 1], &list[j]);
        let w = ((xm - p.x) / (q.x - p.x)).clamp(0.0, 1.0);
        (
            p.area + w * (q.area - p.area),
            p.breadth + w * (q.breadth - p.breadth),
        )
    } else {
        (list[0].area, list[0].breadth)
    };
    let kb = mz / v;
    let bmt = it / v;
    Ok(Hydrostatics {
        draft_mid,
        trim,
        volume: v,
        lcb: mx / v,
        kb,
        awp,
        lcf,
        bmt,
        bml: il / v,
        km_t: kb + bmt,
        bwl,
        lwl,
        x_wl_aft,
        x_wl_fwd,
        cb: v / (lwl * bwl * draft_mid),
        cm: am / (bm * draft_mid),
        wetted_surface: wetted,
    })
}

/// Ends of the waterline from the hull's profile: where the profile's ends at height z meet the
/// waterline `z = draft_mid + (x − Lpp/2)·tan θ` (fixed-point iteration, which converges
/// while the profile's slope dx/dz times tan θ stays below 1). `None` without a profile or
/// with the waterline off it.
fn profile_ends(hull: &Hull, draft_mid: f64, tan_trim: f64) -> Option<(f64, f64)> {
    let profile = hull.profile.as_ref()?;
    let zw = |x: f64| draft_mid + (x - hull.x_mid()) * tan_trim;
    let (mut aft, mut fwd) = profile.ends_at(draft_mid)?;
    for _ in 0..30 {
        aft = profile.ends_at(zw(aft))?.0;
        fwd = profile.ends_at(zw(fwd))?.1;
    }
    Some((aft, fwd))
}

/// Ends of the waterline from the stations that cut it (tables without a profile): beyond
/// the last wet station the breadth is extrapolated linearly to zero, but never past the next
/// (dry) station; a wet end station reaches the hull's end.
fn station_ends(hull: &Hull, list: &[Strip]) -> (f64, f64) {
    let n = list.len();
    let wet: Vec<usize> = (0..n).filter(|&i| list[i].breadth > 0.0).collect();
    let (Some(&first), Some(&last)) = (wet.first(), wet.last()) else {
        return (hull.x_mid(), hull.x_mid());
    };
    // `inner` is the wet neighbour inward of the end station `end`, `dry` the station outward.
    let end_x = |end: usize, inner: Option<usize>, dry: Option<usize>, limit: f64| -> f64 {
        let Some(dry) = dry else { return limit };
        let (e, d) = (&list[end], &list[dry]);
        match inner.map(|i| &list[i]) {
            Some(i) if i.breadth > e.breadth => {
                let x = e.x + e.breadth * (e.x - i.x) / (i.breadth - e.breadth);
                let (lo, hi) = if d.x > e.x { (e.x, d.x) } else { (d.x, e.x) };
                x.clamp(lo, hi)
            }
            _ => 0.5 * (e.x + d.x),
        }
    };
    let aft = end_x(
        first,
        (first + 1 < n).then_some(first + 1),
        first.checked_sub(1),
        hull.x_aft,
    );
    let fwd = end_x(
        last,
        last.checked_sub(1),
        (last + 1 < n).then_some(last + 1),
        hull.x_fwd,
    );
    (aft, fwd)
}

/// The floating position for a mass and LCG, zero heel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Equilibrium {
    /// Waterline height at midship x = Lpp/2 (m above baseline).
    pub draft_mid: f64,
    /// Trim angle (rad, positive bow down).
    pub trim: f64,
    /// Trim in metres, `Lpp·tan θ = T_FP − T_AP` (positive bow down).
    pub trim_m: f64,
    /// Draft at the AP (m).
    pub draft_ap: f64,
    /// Draft at the FP (m).
    pub draft_fp: f64,
    /// Displaced volume (m³), = mass / ρ.
    pub volume: f64,
    /// LCB (m from AP), = LCG.
    pub lcb: f64,
    /// KB (m above baseline).
    pub kb: f64,
    /// BMt (m).
    pub bmt: f64,
    /// KMt = KB + BMt (m above baseline).
    pub km_t: f64,
    /// |ρ∇ − m| / m at the solution.
    pub residual_mass: f64,
    /// |LCB − LCG| / Lpp at the solution.
    pub residual_lcb: f64,
    /// All hydrostatics at the solution.
    pub hydrostatics: Hydrostatics,
}

/// Solves ρ∇ = `mass_kg` and LCB = `lcg_m` (m from AP) for the draft at midship and the trim
/// (Newton in two dimensions with the exact derivatives of the table: ∂∇/∂T = Awp, …; started
/// from the upright draft found by bisection). LCB = LCG in body coordinates neglects the lever
/// (KB − KG)·sin θ, which is 1.3 mm at the 5415's trim of 3.4·10⁻⁴ rad.
pub fn equilibrium(
    hull: &Hull,
    mass_kg: f64,
    lcg_m: f64,
    rho: f64,
) -> Result<Equilibrium, HullError> {
    let err = |what: String| HullError::Equilibrium {
        hull: hull.name.clone(),
        what,
    };
    if !(mass_kg.is_finite() && mass_kg > 0.0 && rho.is_finite() && rho > 0.0) {
        return Err(err(format!(
            "mass {mass_kg} kg and density {rho} kg/m³ must be finite and positive"
        )));
    }
    if !(lcg_m.is_finite() && lcg_m > hull.x_aft && lcg_m < hull.x_fwd) {
        return Err(err(format!(
            "LCG {lcg_m} m must lie on the hull ({} … {} m from AP)",
            hull.x_aft, hull.x_fwd
        )));
    }
    let v0 = mass_kg / rho;
    let zlo = hull
        .sections
        .iter()
        .map(|s| s.z_min())
        .fold(f64::INFINITY, f64::min);
    let zhi = hull
        .sections
        .iter()
        .map(|s| s.z_max())
        .fold(f64::NEG_INFINITY, f64::max);
    let v_full = moments(hull, zhi, 0.0).volume;
    if v0 >= v_full {
        return Err(err(format!(
            "mass {mass_kg} kg needs {v0:.1} m³ at ρ {rho}, the whole hull displaces {v_full:.1} m³"
        )));
    }
    // Upright draft by bisection.
    let (mut lo, mut hi) = (zlo, zhi);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if moments(hull, mid, 0.0).volume < v0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (mut t, mut a) = (0.5 * (lo + hi), 0.0_f64);
    let scale_m = v0 * hull.lpp;
    let resid = |m: &Moments| -> (f64, f64) { (m.volume - v0, m.mx - v0 * lcg_m) };
    let norm = |r: (f64, f64)| (r.0 / v0).abs().max((r.1 / scale_m).abs());
    let mut m = moments(hull, t, a);
    let mut r = resid(&m);
    for _ in 0..100 {
        if norm(r) < 1e-13 {
            break;
        }
        let det = m.dv_dt * m.dm_da - m.dv_da * m.dm_dt;
        if !(det.is_finite() && det.abs() > 0.0) {
            return Err(err(format!(
                "singular waterplane at draft {t:.4} m, tan trim {a:.3e}"
            )));
        }
        let dt = -(r.0 * m.dm_da - m.dv_da * r.1) / det;
        let da = -(m.dv_dt * r.1 - r.0 * m.dm_dt) / det;
        // Backtrack if the full step makes the residual worse (kinks of the table).
        let mut step = 1.0;
        loop {
            let (t1, a1) = (t + step * dt, a + step * da);
            let m1 = moments(hull, t1, a1);
            let r1 = resid(&m1);
            if norm(r1) < norm(r) || step < 1e-6 {
                (t, a, m, r) = (t1, a1, m1, r1);
                break;
            }
            step *= 0.5;
        }
        if a.abs() > 0.45 {
            return Err(err(format!(
                "trim ran past {:.1}°: is LCG {lcg_m} m within reach of the buoyancy?",
                a.atan().to_degrees()
            )));
        }
    }
    let residual_mass = (r.0 / v0).abs();
    let residual_lcb = (r.1 / v0 / hull.lpp).abs();
    if residual_mass > 1e-9 || residual_lcb > 1e-9 {
        return Err(err(format!(
            "no convergence: relative residuals mass {residual_mass:.2e}, LCB {residual_lcb:.2e}"
        )));
    }
    let trim = a.atan();
    let h = hydrostatics(hull, t, trim)?;
    let xm = hull.x_mid();
    Ok(Equilibrium {
        draft_mid: t,
        trim,
        trim_m: hull.lpp * a,
        draft_ap: t - xm * a,
        draft_fp: t + (hull.lpp - xm) * a,
        volume: h.volume,
        lcb: h.lcb,
        kb: h.kb,
        bmt: h.bmt,
        km_t: h.km_t,
        residual_mass: ((rho * h.volume - mass_kg) / mass_kg).abs(),
        residual_lcb: ((h.lcb - lcg_m) / hull.lpp).abs(),
        hydrostatics: h,
    })
}

/// The VCG (m above baseline) that gives transverse metacentric height `gmt` (m) at this
/// equilibrium: KMt − GMt (no free-surface correction).
pub fn vcg_for_gm(equilibrium: &Equilibrium, gmt: f64) -> f64 {
    equilibrium.km_t - gmt
}
