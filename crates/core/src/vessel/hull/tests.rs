//! The hull: STL parsing, the table format, the importer and the clip on hand-made shapes.

use std::path::Path;

use super::*;

fn table(rows: Vec<SectionRow>, x_aft: f64, x_fwd: f64) -> HullTable {
    HullTable {
        hull: HullHeader {
            name: "test".into(),
            lpp_m: x_fwd - x_aft,
            x_aft_m: x_aft,
            x_fwd_m: x_fwd,
        },
        source: None,
        import: None,
        profile: None,
        sections: rows,
    }
}

fn section(z: &[f64], hb: &[f64]) -> Section {
    let row = SectionRow {
        x: 0.5,
        z: z.to_vec(),
        half_breadth: hb.to_vec(),
    };
    let t = table(vec![row], 0.0, 1.0);
    Hull::from_table(&t, Path::new("test"))
        .unwrap()
        .sections
        .remove(0)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

// Rectangle B × D heeled by φ with the waterline through the centreline at draft T: the
// wall-sided closed form (area B·T, centroid y = −B² tanφ / (12 T),
// z = T/2 + B² tan²φ / (24 T)), valid while the waterline stays on the sides.
#[test]
fn rectangle_at_heel_matches_wall_sided_closed_form() {
    let (b, d, t) = (10.0, 8.0, 4.0);
    let s = section(&[0.0, d], &[b / 2.0, b / 2.0]);
    for phi_deg in [0.0_f64, 5.0, 20.0, -30.0] {
        let phi = phi_deg.to_radians();
        let cut = s.submerged(phi.sin(), phi.cos(), t * phi.cos());
        let tan = phi.tan();
        assert!(close(cut.area, b * t, 1e-9), "{phi_deg}: area {}", cut.area);
        assert!(
            close(cut.y, -b * b * tan / (12.0 * t), 1e-9),
            "{phi_deg}: y {}",
            cut.y
        );
        let zc = t / 2.0 + b * b * tan * tan / (24.0 * t);
        assert!(close(cut.z, zc, 1e-9), "{phi_deg}: z {}", cut.z);
    }
}

// V section with its apex at the keel, sides y = ±(a/h) z: the submerged part under any
// line crossing both sides is the triangle (apex, port crossing, starboard crossing).
#[test]
fn v_section_at_heel_is_the_triangle_of_its_crossings() {
    let (a, h) = (6.0, 10.0);
    let s = section(&[0.0, h], &[0.0, a]);
    let k = a / h;
    for (phi_deg, c) in [(0.0_f64, 5.0), (10.0, 5.0), (-25.0, 3.0), (15.0, 7.0)] {
        let phi = phi_deg.to_radians();
        let (ny, nz) = (phi.sin(), phi.cos());
        let zp = c / (k * ny + nz);
        let zs = c / (nz - k * ny);
        let (yp, ys) = (k * zp, -k * zs);
        let area = k * zp * zs;
        let cut = s.submerged(ny, nz, c);
        assert!(
            close(cut.area, area, 1e-9),
            "{phi_deg}: area {} vs {area}",
            cut.area
        );
        assert!(
            close(cut.y, (yp + ys) / 3.0, 1e-9),
            "{phi_deg}: y {}",
            cut.y
        );
        assert!(
            close(cut.z, (zp + zs) / 3.0, 1e-9),
            "{phi_deg}: z {}",
            cut.z
        );
    }
    // Upright: area (a/h) T², centroid 2T/3.
    let cut = s.submerged(0.0, 1.0, 4.0);
    assert!(close(cut.area, k * 16.0, 1e-12) && close(cut.z, 8.0 / 3.0, 1e-12));
}

#[test]
fn half_plane_that_misses_or_covers_the_section() {
    let s = section(&[1.0, 3.0], &[2.0, 2.0]);
    assert_eq!(s.submerged(0.0, 1.0, 0.5), SectionCut::default());
    assert_eq!(s.submerged(0.3, 1.0, -5.0), SectionCut::default());
    let full = s.submerged(0.2, 1.0, 100.0);
    assert!(close(full.area, 8.0, 1e-12) && close(full.y, 0.0, 1e-12));
    assert!(close(full.z, 2.0, 1e-12));
    // Inverted normal: the water is above the line.
    let top = s.submerged(0.0, -1.0, -2.5);
    assert!(close(top.area, 2.0, 1e-12) && close(top.z, 2.75, 1e-12));
    // Just inside the bounding box, the general clip agrees with the fast paths.
    let almost = s.clip(0.0, 1.0, 3.0 - 1e-12);
    assert!(close(almost.area, 8.0, 1e-9));
}

#[test]
fn wetted_girth_of_a_rectangle() {
    let s = section(&[0.0, 8.0], &[5.0, 5.0]);
    assert!(close(
        s.wetted_girth(0.0, 1.0, 4.0),
        10.0 + 2.0 * 4.0,
        1e-12
    ));
    assert!(close(s.wetted_girth(0.0, 1.0, 9.0), 36.0, 1e-12));
    assert_eq!(s.wetted_girth(0.0, 1.0, -1.0), 0.0);
}

#[test]
fn half_breadth_interpolates_and_is_zero_off_the_section() {
    let s = section(&[0.0, 2.0, 4.0], &[0.0, 2.0, 3.0]);
    assert!(close(s.half_breadth_at(1.0), 1.0, 1e-12));
    assert!(close(s.half_breadth_at(3.0), 2.5, 1e-12));
    assert!(close(s.half_breadth_at(4.0), 3.0, 1e-12));
    assert_eq!(s.half_breadth_at(-0.1), 0.0);
    assert_eq!(s.half_breadth_at(4.1), 0.0);
    assert_eq!(s.half_breadth_at(f64::NAN), 0.0);
}

#[test]
fn strip_widths_tile_the_hull() {
    let rows = [1.0, 2.0, 4.0, 9.0]
        .iter()
        .map(|&x| SectionRow {
            x,
            z: vec![0.0, 1.0],
            half_breadth: vec![1.0, 1.0],
        })
        .collect();
    let hull = Hull::from_table(&table(rows, 0.0, 10.0), Path::new("t")).unwrap();
    let dx: Vec<f64> = hull.sections.iter().map(|s| s.dx).collect();
    assert_eq!(dx, vec![1.5, 1.5, 3.5, 3.5]);
}

#[test]
fn validation_names_section_and_field() {
    let good = SectionRow {
        x: 1.0,
        z: vec![0.0, 1.0],
        half_breadth: vec![1.0, 1.0],
    };
    let second = SectionRow {
        x: 2.0,
        ..good.clone()
    };
    let cases: Vec<(SectionRow, &str)> = vec![
        (
            SectionRow {
                z: vec![0.0, 0.0],
                ..second.clone()
            },
            "section 1: z: not ascending",
        ),
        (
            SectionRow {
                half_breadth: vec![1.0],
                ..second.clone()
            },
            "section 1: half_breadth: 1 values but z has 2",
        ),
        (
            SectionRow {
                half_breadth: vec![1.0, -0.1],
                ..second.clone()
            },
            "section 1: half_breadth: value 1 must be finite and non-negative",
        ),
        (
            SectionRow {
                z: vec![0.0, f64::NAN],
                ..second.clone()
            },
            "section 1: z: value 1 is not finite",
        ),
        (
            SectionRow {
                x: 0.5,
                ..second.clone()
            },
            "section 1: x: 0.5 not ascending",
        ),
    ];
    for (bad, want) in cases {
        let t = table(vec![good.clone(), bad], 0.0, 10.0);
        let msg = t.validate(Path::new("h.toml")).unwrap_err().to_string();
        assert!(msg.starts_with("hull table h.toml: "), "{msg}");
        assert!(msg.contains(want), "{msg} lacks {want}");
    }
}

#[test]
fn loader_rejects_unknown_keys_and_bad_profiles() {
    let head = "[hull]\nname = \"t\"\nlpp_m = 1.0\nx_aft_m = 0.0\nx_fwd_m = 1.0\n";
    let sec = "[[section]]\nx = 0.5\nz = [0.0, 1.0]\nhalf_breadth = [1.0, 1.0]\n";
    let p = Path::new("t.toml");
    assert!(HullTable::from_toml_str(&format!("{head}{sec}"), p).is_ok());
    let msg = HullTable::from_toml_str(&format!("{head}draft = 2.0\n{sec}"), p)
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("hull table t.toml: ") && msg.contains("draft"),
        "{msg}"
    );
    let profile = "[profile]\nz = [0.0, 1.0]\nx_aft = [0.2, 0.0]\nx_fwd = [0.1, 1.0]\n";
    let msg = HullTable::from_toml_str(&format!("{head}{profile}{sec}"), p)
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("hull table t.toml: profile: value 0: x_aft 0.2"),
        "{msg}"
    );
    let msg = HullTable::from_toml_str(head, p).unwrap_err().to_string();
    assert!(msg.contains("section"), "{msg}");
}

#[test]
fn ascii_stl_errors_name_the_line() {
    let p = Path::new("m.stl");
    let text = "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 1 0 x\n";
    let msg = parse_stl(text.as_bytes(), p).unwrap_err().to_string();
    assert_eq!(msg, "mesh m.stl: line 5: vertex z is not a number: 'x'");
    let truncated = "solid t\n facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n";
    let msg = parse_stl(truncated.as_bytes(), p).unwrap_err().to_string();
    assert!(msg.contains("line 4: file ends inside a solid"), "{msg}");
    let msg = parse_stl(b"hello", p).unwrap_err().to_string();
    assert!(msg.contains("not an STL file"), "{msg}");
}

#[test]
fn ascii_and_binary_stl_read_the_same_triangle() {
    let text = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                vertex 0 1 0.5\nendloop\nendfacet\nendsolid t\n";
    let a = parse_stl(text.as_bytes(), Path::new("a.stl")).unwrap();
    let mut bin = vec![0u8; 80];
    bin.extend_from_slice(&1u32.to_le_bytes());
    for v in [
        0.0f32, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.5,
    ] {
        bin.extend_from_slice(&v.to_le_bytes());
    }
    bin.extend_from_slice(&[0, 0]);
    let b = parse_stl(&bin, Path::new("b.stl")).unwrap();
    assert_eq!(a, b);
    bin.push(0);
    assert!(parse_stl(&bin, Path::new("b.stl")).is_err());
}

// A closed unit cube: exact submerged volume and wetted area below z = 0.25.
#[test]
fn mesh_submerged_volume_of_a_cube() {
    let v = |i: usize| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64];
    // Outward-oriented faces as quads (counter-clockwise seen from outside).
    let quads = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    let mut triangles = Vec::new();
    for q in quads {
        triangles.push([v(q[0]), v(q[1]), v(q[2])]);
        triangles.push([v(q[0]), v(q[2]), v(q[3])]);
    }
    let mesh = Mesh { triangles };
    let m = mesh.submerged(0.25);
    assert!(close(m.volume, 0.25, 1e-12), "{m:?}");
    assert!(close(m.x, 0.5, 1e-12) && close(m.z, 0.125, 1e-12), "{m:?}");
    assert!(close(m.wetted_area, 1.0 + 4.0 * 0.25, 1e-12), "{m:?}");
    // Unit square waterplane: area 1, I about y = 0 is ∫₀¹ y² dy = 1/3.
    assert!(close(m.waterplane_area, 1.0, 1e-12), "{m:?}");
    assert!(close(m.waterplane_i_t, 1.0 / 3.0, 1e-12), "{m:?}");
}

proptest::proptest! {
    // The two sides of any line split the section: areas and first moments add up.
    #[test]
    fn both_sides_of_a_line_make_the_whole(
        ang in 0.0f64..std::f64::consts::TAU, c in -12.0f64..12.0
    ) {
        let s = section(&[0.0, 1.0, 3.0, 6.0, 9.0], &[0.0, 2.5, 4.0, 4.5, 3.0]);
        let (ny, nz) = (ang.cos(), ang.sin());
        let a = s.submerged(ny, nz, c);
        let b = s.submerged(-ny, -nz, -c);
        let f = s.full();
        proptest::prop_assert!((a.area + b.area - f.area).abs() < 1e-9);
        proptest::prop_assert!((a.area * a.y + b.area * b.y - f.area * f.y).abs() < 1e-8);
        proptest::prop_assert!((a.area * a.z + b.area * b.z - f.area * f.z).abs() < 1e-8);
    }

    // The ASCII STL reader never panics on arbitrary text.
    #[test]
    fn stl_reader_never_panics(text in "(solid|facet|normal|outer|loop|vertex|endloop|endfacet|endsolid| |\n|1|-2.5|x){0,60}") {
        let _ = parse_stl(text.as_bytes(), Path::new("p.stl"));
    }
}
