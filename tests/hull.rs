//! The DTMB 5415 section table against its mesh and published figures, a box barge against
//! closed forms, and the reference equilibrium of the paper's mass properties.
//!
//! Two tests read the mesh itself, which does not travel with the project (it is the
//! navaltoolbox project's test data, AGPL-3.0: the project commits only the section table made
//! from it). They are ignored unless asked for: `scripts/test` runs them with
//! `cargo test --test hull -- --ignored` when `SHIPCAST_HULL_MESH` names the mesh (or it lies
//! at `../shared/data/hulls/dtmb5415.stl`, as on CI), and says so when it does not.
//!
//! `SHIPCAST_BLESS_HULL=1 SHIPCAST_HULL_MESH=… cargo test --test hull committed_table -- --ignored`
//! rewrites `config/hulls/dtmb5415.toml` from the mesh (the same library call as
//! `shipcast hull import ../shared/data/hulls/dtmb5415.stl --out config/hulls/dtmb5415.toml`).

use std::path::{Path, PathBuf};

use shipcast::vessel::hull::{Hull, HullTable, ImportOptions, import_stl, read_stl};
use shipcast::vessel::hydrostatics::{equilibrium, hydrostatics, vcg_for_gm};

const TABLE: &str = "config/hulls/dtmb5415.toml";

fn crate_path(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The mesh, from `SHIPCAST_HULL_MESH` (`scripts/test` sets it when it finds the mesh).
fn mesh_path() -> PathBuf {
    let path = std::env::var_os("SHIPCAST_HULL_MESH")
        .map(PathBuf::from)
        .expect("SHIPCAST_HULL_MESH names the DTMB 5415 mesh (dtmb5415.stl)");
    assert!(
        path.exists(),
        "{} is missing: SHIPCAST_HULL_MESH must name the DTMB 5415 mesh (dtmb5415.stl)",
        path.display()
    );
    path
}

fn dtmb5415() -> Hull {
    Hull::load(&crate_path(TABLE)).expect("committed table loads")
}

fn rel_err(value: f64, reference: f64) -> f64 {
    (value - reference).abs() / reference.abs()
}

/// The committed table is exactly what the importer makes of the mesh today (values to the
/// table's 0.1 mm precision, plus the header with the mesh's SHA-256), so it cannot drift.
#[test]
#[ignore = "needs the DTMB 5415 mesh (SHIPCAST_HULL_MESH; scripts/test runs it when given)"]
fn committed_table_is_what_the_importer_produces() {
    let mesh = mesh_path();
    // Re-imported under the label the committed table records for its mesh (`[source] path`:
    // where the mesh came from); the mesh itself is read from SHIPCAST_HULL_MESH.
    let label = HullTable::load(&crate_path(TABLE))
        .expect("committed table loads")
        .source
        .expect("source header")
        .path;
    let fresh = import_stl(&mesh, &label, TABLE, &ImportOptions::default()).expect("import");
    if std::env::var_os("SHIPCAST_BLESS_HULL").is_some() {
        fresh.write(&crate_path(TABLE)).expect("write table");
        return;
    }
    let committed = HullTable::load(&crate_path(TABLE)).expect("committed table loads");
    assert_eq!(committed.hull, fresh.hull);
    assert_eq!(
        committed.source, fresh.source,
        "mesh or its provenance changed"
    );
    assert_eq!(committed.import, fresh.import, "import parameters changed");
    assert_eq!(committed.sections.len(), fresh.sections.len());
    for (i, (c, f)) in committed.sections.iter().zip(&fresh.sections).enumerate() {
        assert_eq!(c.x, f.x, "section {i}: x");
        assert_eq!(c.z, f.z, "section {i}: z");
        assert_eq!(c.half_breadth, f.half_breadth, "section {i}: half_breadth");
    }
    // The file's text is the writer's output too (no hand edits, no stale formatting).
    let text = std::fs::read_to_string(crate_path(TABLE)).expect("read table");
    assert_eq!(text, fresh.to_toml_string());
}

/// The mesh is mirror-symmetric: the importer's largest port/starboard difference is nil.
#[test]
fn mesh_is_symmetric() {
    let table = HullTable::load(&crate_path(TABLE)).expect("table");
    let import = table.import.expect("import header");
    assert!(import.max_asymmetry_m < 1e-4, "{}", import.max_asymmetry_m);
    let source = table.source.expect("source header");
    assert_eq!(source.triangles, 3436);
    assert_eq!(
        source.provenance,
        "DTMB 5415 bare hull, NavalToolbox/navaltoolbox-lib test data"
    );
}

/// Table against mesh: the exact figures of the triangulation below z = 6.15 m (divergence
/// theorem, `Mesh::submerged`) and the table's midpoint-rule integrals. The sections are the
/// sliced mesh itself (vertex heights), so only the quadrature along x differs.
#[test]
#[ignore = "needs the DTMB 5415 mesh (SHIPCAST_HULL_MESH; scripts/test runs it when given)"]
fn table_matches_the_mesh() {
    let mesh = read_stl(&mesh_path()).expect("mesh");
    let hull = dtmb5415();
    let m = mesh.submerged(6.15);
    let h = hydrostatics(&hull, 6.15, 0.0).expect("hydrostatics");
    let bmt_mesh = m.waterplane_i_t / m.volume;
    println!(
        "mesh below 6.15 m: volume {:.2} m³, LCB {:.3} m, KB {:.4} m, Awp {:.1} m², \
         BMt {:.4} m, KMt {:.4} m, wetted {:.1} m²",
        m.volume,
        m.x,
        m.z,
        m.waterplane_area,
        bmt_mesh,
        m.z + bmt_mesh,
        m.wetted_area
    );
    println!(
        "table:            volume {:.2} m³ ({:+.3} %), LCB {:.3} m, KB {:.4} m, Awp {:.1} m², \
         BMt {:.4} m, KMt {:.4} m, wetted {:.1} m² ({:+.2} %)",
        h.volume,
        100.0 * (h.volume / m.volume - 1.0),
        h.lcb,
        h.kb,
        h.awp,
        h.bmt,
        h.km_t,
        h.wetted_surface,
        100.0 * (h.wetted_surface / m.wetted_area - 1.0)
    );
    // Volume within 0.2 %, LCB within 5 cm, KB within 1 cm, Awp within 0.5 %, KMt within 1 cm.
    assert!(rel_err(h.volume, m.volume) < 0.002);
    assert!((h.lcb - m.x).abs() < 0.05 && (h.kb - m.z).abs() < 0.01);
    assert!(rel_err(h.awp, m.waterplane_area) < 0.005, "Awp {}", h.awp);
    assert!((h.km_t - (m.z + bmt_mesh)).abs() < 0.01, "KMt {}", h.km_t);
    // The whole hull (every section full) against the closed mesh's volume, within 0.2 %.
    let whole = mesh.submerged(1e3).volume;
    let table: f64 = hull.sections.iter().map(|s| s.full().area * s.dx).sum();
    println!("whole hull: mesh {whole:.1} m³, table {table:.1} m³");
    assert!(rel_err(table, whole) < 0.002, "{table} vs {whole}");
}

/// Published figures of the 5415 at T 6.15 m (shared data README: navaltoolbox's check
/// figures for this mesh and the SIMMAN 2014 geometry page).
#[test]
fn dtmb5415_hydrostatics_at_design_draft() {
    let hull = dtmb5415();
    let dx: f64 = hull.sections.iter().map(|s| s.dx).sum();
    assert!((dx - hull.length()).abs() < 1e-9, "strips sum to {dx}");
    let h = hydrostatics(&hull, 6.15, 0.0).expect("hydrostatics");
    println!("{h:#?}");
    // Volume 8424 m³ (navaltoolbox ± 80 m³; SIMMAN 8424.4 m³): within 1 %.
    assert!(rel_err(h.volume, 8424.0) < 0.01, "volume {}", h.volume);
    // Bwl 19.06 m within 0.5 %, Lwl 142.18 m within 1 %.
    assert!(rel_err(h.bwl, 19.06) < 0.005, "Bwl {}", h.bwl);
    assert!(rel_err(h.lwl, 142.18) < 0.01, "Lwl {}", h.lwl);
    // Cb 0.506 ± 0.01 (navaltoolbox; SIMMAN 0.507), Cm 0.816 ± 0.02 (SIMMAN 0.821).
    assert!((h.cb - 0.506).abs() < 0.01, "Cb {}", h.cb);
    assert!((h.cm - 0.816).abs() < 0.02, "Cm {}", h.cm);
    // Wetted surface 2972.6 m²: the girth estimate misses the slope along x, within 3 %.
    assert!(
        rel_err(h.wetted_surface, 2972.6) < 0.03,
        "S {}",
        h.wetted_surface
    );
    // navaltoolbox: GMt 1.95 m with KG 7.555 m, so KMt 9.505 m (KM is density-free; GMt is
    // rounded to 5 mm), within 3 cm (the triangulation's own KMt, `table_matches_the_mesh`,
    // is 2 cm lower).
    assert!((h.km_t - 9.505).abs() < 0.03, "KMt {}", h.km_t);
}

fn box_table(l: f64, b: f64, d: f64, n: usize) -> String {
    let mut t =
        format!("[hull]\nname = \"box barge\"\nlpp_m = {l:?}\nx_aft_m = 0.0\nx_fwd_m = {l:?}\n");
    for i in 0..n {
        let x = (i as f64 + 0.5) * l / n as f64;
        t.push_str(&format!(
            "\n[[section]]\nx = {x:?}\nz = [0.0, {d:?}]\nhalf_breadth = [{:?}, {:?}]\n",
            b / 2.0,
            b / 2.0
        ));
    }
    t
}

/// Box barge L × B × D at draft T: ∇ = LBT, KB = T/2, BMt = B²/(12T), BML = L²/(12T),
/// Awp = LB, LCB = LCF = L/2, Cb = Cm = 1, wetted surface L(B + 2T) (no ends).
#[test]
fn box_barge_closed_forms() {
    let (l, b, d, t, n) = (100.0, 20.0, 10.0, 4.0, 50);
    let dir = tempfile::tempdir().expect("tempdir");
    let path = dir.path().join("box.toml");
    std::fs::write(&path, box_table(l, b, d, n)).expect("write");
    let hull = Hull::load(&path).expect("box loads");
    let h = hydrostatics(&hull, t, 0.0).expect("hydrostatics");
    let close = |a: f64, r: f64| (a - r).abs() <= 1e-9 * r.abs().max(1.0);
    assert!(close(h.volume, l * b * t), "{}", h.volume);
    assert!(close(h.kb, t / 2.0), "{}", h.kb);
    assert!(close(h.bmt, b * b / (12.0 * t)), "{}", h.bmt);
    assert!(close(h.awp, l * b) && close(h.lcb, l / 2.0) && close(h.lcf, l / 2.0));
    assert!(close(h.bwl, b) && close(h.lwl, l) && close(h.cb, 1.0) && close(h.cm, 1.0));
    assert!(
        close(h.wetted_surface, l * (b + 2.0 * t)),
        "{}",
        h.wetted_surface
    );
    // BML about the LCF from strips: the midpoint rule gives (L² − dx²)/(12 T) exactly.
    let dx = l / n as f64;
    assert!(close(h.bml, (l * l - dx * dx) / (12.0 * t)), "{}", h.bml);
}

/// Box barge equilibrium with the LCG off midship. Volume is kept by rotating the waterline
/// about L/2 and the LCB moves by L² tanθ / (12 T) for the continuous box; N midpoint strips
/// of width dx integrate x(x − L/2) short by L dx²/12, so the table's LCB moves by
/// (L² − dx²) tanθ / (12 T) and tanθ = 12 T (LCG − L/2) / (L² − dx²) exactly.
#[test]
fn box_barge_equilibrium_trims_by_the_closed_form() {
    let (l, b, d, t, n, rho) = (100.0, 20.0, 10.0, 4.0, 50, 1025.0);
    let text = box_table(l, b, d, n);
    let hull = Hull::from_table(
        &HullTable::from_toml_str(&text, Path::new("box barge")).expect("box"),
        Path::new("box barge"),
    )
    .expect("box");
    let lcg = 52.0;
    let eq = equilibrium(&hull, rho * l * b * t, lcg, rho).expect("equilibrium");
    let dx = l / n as f64;
    let tan = 12.0 * t * (lcg - l / 2.0) / (l * l - dx * dx);
    assert!((eq.draft_mid - t).abs() < 1e-9, "{}", eq.draft_mid);
    assert!(
        (eq.trim.tan() - tan).abs() < 1e-12,
        "{} vs {tan}",
        eq.trim.tan()
    );
    assert!(eq.trim > 0.0, "LCG forward of midship trims bow down");
    assert!((eq.trim_m - (eq.draft_fp - eq.draft_ap)).abs() < 1e-12);
    assert!(eq.residual_mass < 1e-9 && eq.residual_lcb < 1e-9);
    // Trimmed box: BMt = B²/(12T) unchanged, KB rises to T/2 + (L² − dx²) tan²θ / (24 T)
    // (the mean of h²/2 over the strips, h = T + (x − L/2) tanθ); GMT 1 m sets the VCG.
    let kb = t / 2.0 + (l * l - dx * dx) * tan * tan / (24.0 * t);
    assert!((eq.kb - kb).abs() < 1e-9 && (eq.bmt - b * b / (12.0 * t)).abs() < 1e-9);
    let vcg = vcg_for_gm(&eq, 1.0);
    assert!(
        (vcg - (kb + b * b / (12.0 * t) - 1.0)).abs() < 1e-9,
        "{vcg}"
    );
}

#[test]
fn equilibrium_rejects_impossible_loads() {
    let text = box_table(100.0, 20.0, 10.0, 10);
    let table = HullTable::from_toml_str(&text, Path::new("box")).expect("box");
    let hull = Hull::from_table(&table, Path::new("box")).expect("box");
    let msg = equilibrium(&hull, 1025.0 * 25_000.0, 50.0, 1025.0)
        .unwrap_err()
        .to_string();
    assert!(msg.starts_with("equilibrium of box barge: mass"), "{msg}");
    assert!(equilibrium(&hull, 1e6, 150.0, 1025.0).is_err());
    assert!(equilibrium(&hull, f64::NAN, 50.0, 1025.0).is_err());
}

/// The paper's case (Silva & Maki, PAPER.md): 8431.8 t, LCG 70.317 m fwd of AP,
/// ρ 1024.81 kg/m³, GMT 1.95 m. Figures pinned here are the ones the module page of
/// `vessel::hydrostatics` reports against the paper's table.
#[test]
fn reference_case() {
    let hull = dtmb5415();
    let (mass, lcg, rho, gmt) = (8431.8e3, 70.317, 1024.81, 1.95);
    let eq = equilibrium(&hull, mass, lcg, rho).expect("equilibrium");
    let vcg = vcg_for_gm(&eq, gmt);
    println!("{eq:#?}\nVCG for GMT {gmt} m: {vcg:.4} m (paper 7.51 m)");
    // Residuals of ρ∇ = m and LCB = LCG (relative): required < 1e-6.
    assert!(eq.residual_mass < 1e-9, "{}", eq.residual_mass);
    assert!(eq.residual_lcb < 1e-9, "{}", eq.residual_lcb);
    assert!((eq.volume - mass / rho).abs() < 1e-3, "{}", eq.volume);
    // Lighter than the mesh at 6.15 m (8386 m³ there), so the draft is below 6.15 m.
    assert!(
        eq.draft_mid < 6.15 && eq.draft_mid > 6.0,
        "{}",
        eq.draft_mid
    );
    // The numbers of the module page (to their printed precision).
    let upright = hydrostatics(&hull, eq.draft_mid, 0.0).expect("upright");
    println!("upright at the same draft: LCB {:.3} m", upright.lcb);
    for (what, value, doc, tol) in [
        ("draft_mid", eq.draft_mid, 6.0717, 1e-4),
        ("trim", eq.trim, -3.46e-4, 1e-6),
        ("trim_m", eq.trim_m, -0.0491, 1e-4),
        ("kb", eq.kb, 3.6147, 1e-4),
        ("bmt", eq.bmt, 5.8717, 1e-4),
        ("km_t", eq.km_t, 9.4864, 1e-4),
        ("vcg", vcg, 7.5364, 1e-4),
        ("upright lcb", upright.lcb, 70.425, 1e-3),
    ] {
        assert!(
            (value - doc).abs() <= tol,
            "{what}: {value} vs documented {doc}"
        );
    }
}
