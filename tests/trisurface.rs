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

/// A box's twelve outward triangles, by corner index (bit 0 x, bit 1 y, bit 2 z).
const BOX_TRIANGLES: [[usize; 3]; 12] = [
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

/// Reliability v3, item 7: an STL whose exporter spells some zero coordinates `-0` is one
/// closed box, welded by value (the bit-pattern weld split `-0` from `0` and refused the box
/// as "open (a hole)").
#[test]
fn stl_vertices_spelled_minus_zero_weld_with_zero() {
    let t = tempfile::tempdir().unwrap();
    let corners = |i: usize| [(i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64];
    let tris = BOX_TRIANGLES;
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

/// The surface of the box `[lo, hi]` (outward triangles).
fn box_surface(lo: [f64; 3], hi: [f64; 3]) -> sphwater::geometry::TriSurface {
    let corner = |i: usize| [0, 1, 2].map(|k| if (i >> k) & 1 == 1 { hi[k] } else { lo[k] });
    let tris = BOX_TRIANGLES.to_vec();
    let path = std::path::Path::new("constant/triSurface/box.stl");
    sphwater::geometry::TriSurface::new(path, (0..8).map(corner).collect(), tris)
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Reliability v3, item 7: a closed mesh whose faces lie exactly on lattice planes seeds the
/// particles of the same `type box`, as a fluid block and as an obstacle. On a face the
/// winding number's solid angle is undefined and rounding decided (the issue measured 1 682
/// particles for the mesh, 1 710 for the box); the tie rule counts a point on the surface as
/// inside, as the box's closed intervals do.
#[test]
fn mesh_faces_on_lattice_planes_seed_the_particles_of_the_same_box() {
    use sphwater::geometry::{FluidBlock, Geometry, Shape, Solid};
    use sphwater::math::{Aabb, Vec3};
    use std::sync::Arc;
    let dx = 0.01f32;
    // the seeding's lattice coordinate (domain corner at 0): faces exactly through its points
    let at = |i: i32| (i as f32 + 0.5) * dx;
    let domain = Aabb {
        min: Vec3::zeros(),
        max: Vec3::repeat(0.3),
    };
    let block = |shape: Shape| FluidBlock {
        name: "water".into(),
        shape,
        velocity: Vec3::zeros(),
        hydrostatic: false,
    };
    let geometry = |fluid: Shape, obstacles: Vec<(String, Solid)>| Geometry {
        domain,
        fluid: vec![block(fluid)],
        obstacles,
        perturbation: None,
    };
    for (lo, hi) in [
        ([2, 3, 4], [13, 11, 17]),
        ([0, 0, 0], [9, 20, 6]),
        ([5, 1, 7], [6, 28, 8]),
    ] {
        let bmin = Vec3::new(at(lo[0]), at(lo[1]), at(lo[2]));
        let bmax = Vec3::new(at(hi[0]), at(hi[1]), at(hi[2]));
        let aabb = Aabb {
            min: bmin,
            max: bmax,
        };
        let mesh = Arc::new(box_surface(
            [0, 1, 2].map(|k| bmin[k] as f64),
            [0, 1, 2].map(|k| bmax[k] as f64),
        ));
        let (m, _) = geometry(Shape::Mesh(mesh.clone()), vec![]).seed(dx, 1000.0);
        let (b, _) = geometry(Shape::Box(aabb), vec![]).seed(dx, 1000.0);
        let expected: usize = (0..3).map(|k| (hi[k] - lo[k] + 1) as usize).product();
        println!(
            "faces on lattice points {lo:?}..{hi:?}: mesh block {} particles, box {}, lattice count {expected}",
            m.len(),
            b.len()
        );
        assert_eq!(b.len(), expected);
        assert_eq!(m.len(), b.len(), "the mesh block seeds the box's count");
        assert!(m.x == b.x, "the mesh block seeds the box's particles");
        // as an obstacle in a block filling the domain
        let all = Shape::Box(domain);
        let (m, _) = geometry(all.clone(), vec![("o".into(), Solid::Mesh(mesh))]).seed(dx, 1000.0);
        let (b, _) = geometry(all, vec![("o".into(), Solid::Box(aabb))]).seed(dx, 1000.0);
        println!(
            "  as an obstacle: {} fluid particles beside the mesh, {} beside the box",
            m.len(),
            b.len()
        );
        assert_eq!(
            m.len(),
            b.len(),
            "the mesh obstacle keeps out the box's count"
        );
        assert!(
            m.x == b.x,
            "the mesh obstacle keeps out the box's lattice points"
        );
    }
}

/// Reliability v3, item 7: a closed mesh whose vertices all lie in one plane (a sheet with a
/// front and a back) encloses no volume; it is an error naming the file, not a block of one
/// particle.
#[test]
fn a_zero_volume_closed_mesh_is_an_error_naming_the_file() {
    let v = vec![
        [0.1, 0.1, 0.05],
        [0.2, 0.1, 0.05],
        [0.2, 0.2, 0.05],
        [0.1, 0.2, 0.05],
    ];
    // the square's two triangles, and two facing the other way across the other diagonal
    let t = vec![[0, 1, 2], [0, 2, 3], [1, 0, 3], [1, 3, 2]];
    let path = std::path::Path::new("constant/triSurface/sheet.stl");
    let e = sphwater::geometry::TriSurface::new(path, v, t)
        .map(|s| format!("accepted, volume {}", s.signed_volume()))
        .unwrap_or_else(|e| e.to_string());
    println!("{e}");
    assert!(
        e.contains("constant/triSurface/sheet.stl"),
        "names the file: {e}"
    );
    assert!(e.contains("encloses no volume"), "{e}");
}
