//! Lab notes on mesh geometry (`type triSurface` in `system/geometryDict`): the water column of
//! `cases/damBreakCylinder` given as a closed STL seeds exactly the particles of the same box;
//! the cylinder obstacle keeps the fluid out and is sampled into boundary particles; the case
//! restarts bit for bit; and bad surfaces are errors naming the file.

mod common;
use common::*;
use sphwater::case::Case;
use sphwater::geometry::Solid;

#[test]
fn mesh_column_seeds_the_box_lattice_and_the_cylinder_stays_dry() {
    let (_t, dir) = copy_case("damBreakCylinder");
    let case = Case::open(&dir).expect("case");
    let setup = case.solver_setup();
    let (mesh_ps, _) = case.geometry.seed(setup.spacing, setup.rho0);
    // the same column as a box
    let (_t2, dir2) = copy_case("damBreakCylinder");
    let gd = dir2.join("system/geometryDict");
    let text = std::fs::read_to_string(&gd).unwrap().replace(
        "type        triSurface;     // fluid seeded on the lattice inside the surface\n        file        \"water.stl\";",
        "type box; min (0 0 0); max (0.1461 0.292 0.146);",
    );
    std::fs::write(&gd, text).unwrap();
    let case2 = Case::open(&dir2).expect("box case");
    let (box_ps, _) = case2.geometry.seed(setup.spacing, setup.rho0);
    println!(
        "seeded from water.stl: {} particles; from the equal box: {}",
        mesh_ps.len(),
        box_ps.len()
    );
    assert_eq!(mesh_ps.x, box_ps.x);
    let Solid::Mesh(cyl) = &case.geometry.obstacles[0].1 else {
        panic!("the cylinder is a mesh")
    };
    println!(
        "cylinder.stl: {} triangles, volume {:.6} m³ (π r² h = {:.6})",
        cyl.triangles.len(),
        cyl.signed_volume(),
        std::f64::consts::PI * 0.03f64.powi(2) * 0.12
    );
    assert!(
        (cyl.signed_volume() / (std::f64::consts::PI * 0.03f64.powi(2) * 0.12) - 1.0).abs() < 0.01
    );
    // boundary samples of the cylinder (owner 1): each at the centroid of the cylinder's part
    // of its lattice cell, so inside the cylinder (to the quadrature's 0.5 mm), and within the
    // wall layers of it
    let stepper = sphwater::solver::new_stepper(setup.clone(), mesh_ps);
    let b = stepper.boundary().expect("boundary particles");
    let on_cyl: Vec<_> = (0..b.len()).filter(|&i| b.owner[i] == 1).collect();
    let radius = |x: &sphwater::math::Vec3| ((x.x - 0.38).powi(2) + (x.z - 0.073).powi(2)).sqrt();
    let (lo, hi) = on_cyl.iter().fold((f32::MAX, 0.0f32), |(lo, hi), &i| {
        let r = radius(&b.x[i]);
        (lo.min(r), hi.max(r))
    });
    println!(
        "{} boundary samples on the cylinder, at radii {:.1}–{:.1} mm (r = 30 mm)",
        on_cyl.len(),
        1e3 * lo,
        1e3 * hi
    );
    assert!(on_cyl.len() > 100);
    for &i in &on_cyl {
        let x = b.x[i];
        assert!(
            radius(&x) < 0.03 + 5e-4 && x.y < 0.12 + 5e-4,
            "sample {x:?} outside the cylinder"
        );
    }
}

#[test]
fn mesh_case_runs_writes_loads_and_restarts_bit_for_bit() {
    let setup = |end: &str| {
        let (tmp, dir) = copy_case("damBreakCylinder");
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", end);
        set_entry(&cd, "writeInterval", "0.002");
        (tmp, dir)
    };
    let (_a, straight) = setup("0.004");
    solve(&straight);
    let (_b, split) = setup("0.002");
    solve(&split);
    let cd = split.join("system/controlDict");
    set_entry(&cd, "endTime", "0.004");
    set_entry(&cd, "startFrom", "latestTime");
    assert!(solve(&split).restarted);
    for f in ["positions", "U", "rho", "p", "origId"] {
        let a = std::fs::read(straight.join("0.004/lagrangian/water").join(f)).unwrap();
        let b = std::fs::read(split.join("0.004/lagrangian/water").join(f)).unwrap();
        assert!(a == b, "{f} differs after the restart");
    }
    // every step for the loads and probes, every 10th step for the heights
    for (f, min_rows) in [
        ("postProcessing/cylinderLoad/0/force.dat", 20),
        ("postProcessing/probes/0/p", 20),
        ("postProcessing/height/0/height.dat", 3),
    ] {
        let text = std::fs::read_to_string(straight.join(f)).unwrap();
        let rows = text.lines().filter(|l| !l.starts_with('#')).count();
        println!("{f}: {rows} rows (at least {min_rows})");
        assert!(rows >= min_rows);
    }
}

#[test]
fn open_or_missing_surfaces_are_errors_naming_the_file() {
    let (_t, dir) = copy_case("damBreakCylinder");
    let stl = dir.join("constant/triSurface/cylinder.stl");
    let text = std::fs::read_to_string(&stl).unwrap();
    // drop the first facet: a hole
    let start = text.find("  facet").unwrap();
    let end = text[start..].find("endfacet").unwrap() + start + "endfacet\n".len();
    std::fs::write(&stl, format!("{}{}", &text[..start], &text[end..])).unwrap();
    let err = Case::open(&dir).unwrap_err().to_string();
    println!("{err}");
    assert!(
        err.contains("system/geometryDict:")
            && err.contains("cylinder.stl")
            && err.contains("open")
    );
    std::fs::remove_file(&stl).unwrap();
    let err = Case::open(&dir).unwrap_err().to_string();
    println!("{err}");
    assert!(
        err.contains("system/geometryDict:")
            && err.contains("cylinder.stl")
            && err.contains("constant/triSurface")
    );
}

/// Reliability v3, item 7: an STL whose exporter spells some zero coordinates `-0` is one
/// closed box, welded by value (the bit-pattern weld split `-0` from `0` and refused the box
/// as "open (a hole)").
#[test]
fn stl_vertices_spelled_minus_zero_weld_with_zero() {
    let t = tempfile::tempdir().unwrap();
    let corners = |i: usize| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64];
    // the unit cube's twelve outward triangles, by corner index (bit 0 x, bit 1 y, bit 2 z)
    let tris = [
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6],
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3],
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5],
    ];
    let mut stl = String::from("solid box\n");
    for (f, tri) in tris.iter().enumerate() {
        stl.push_str("  facet normal 0 0 0\n    outer loop\n");
        for &c in tri {
            let p = corners(c);
            // every other facet writes its zeros as -0
            let num = |v: f64| {
                if v == 0.0 && f % 2 == 1 {
                    "-0".to_string()
                } else {
                    format!("{v}")
                }
            };
            stl.push_str(&format!(
                "      vertex {} {} {}\n",
                num(p[0]),
                num(p[1]),
                num(p[2])
            ));
        }
        stl.push_str("    endloop\n  endfacet\n");
    }
    stl.push_str("endsolid box\n");
    let path = t.path().join("box.stl");
    std::fs::write(&path, stl).unwrap();
    let s = sphwater::geometry::TriSurface::read(&path).unwrap_or_else(|e| panic!("{e}"));
    let v = s.signed_volume();
    println!("box with -0 on half its facets: volume {v} (expected 1)");
    assert!((v - 1.0).abs() < 1e-12, "volume {v}");
}
