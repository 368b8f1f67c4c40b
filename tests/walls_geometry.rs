//! Lab notes on where the solids act (issue 24 item 1): the boundary samples are the cut-cell
//! quadrature of the solids on the fluid lattice (`solver/boundary/sampling_cut_cell.rs`), so a
//! solid acts where geometryDict puts it, off the lattice and at any spacing:
//!
//! * Archimedes: a mesh sphere of radius 3.37 Δx, centred off every lattice point and plane,
//!   submerged in water at rest, carries ρ|g|V of its mesh (WCSPH and DFSPH);
//! * a box wall cut by the lattice: water pressed against a domain face that lies 0.37 (or 0.2)
//!   of a spacing beyond the last lattice plane rests with its centre of mass where the wall
//!   and the water's volume put it;
//! * the lattice count of a length that is a whole number of spacings in decimal but not in
//!   f32 (Lobovsky's 1.61 m at 2 mm is 805 spacings);
//! * the backstop puts a particle pushed into a mesh obstacle back outside and counts it
//!   against that obstacle;
//! * a DFSPH dam break beside a wall that cuts the last lattice cells: only open cells are
//!   seeded, and no particle crosses the wall.

mod common;
use common::*;
use sphwater::geometry::trisurface::icosphere;
use sphwater::geometry::{Solid, TriSurface, Walls};
use sphwater::math::{Aabb, Vec3};
use std::path::Path;
use std::sync::Arc;

const HEADER: &str = "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    object geometryDict;\n}\n";

/// Time mean of F_y of the `forces` function object `name` over `t0 ≤ t ≤ t1`.
fn mean_fy(dir: &Path, name: &str, t0: f64, t1: f64) -> (f64, f64, usize) {
    let text =
        std::fs::read_to_string(dir.join("postProcessing").join(name).join("0/force.dat")).unwrap();
    let v: Vec<f64> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| {
            l.split_whitespace()
                .map(|t| t.parse::<f64>().unwrap())
                .collect::<Vec<_>>()
        })
        .filter(|r| r[0] >= t0 && r[0] <= t1)
        .map(|r| r[2])
        .collect();
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.iter().map(|f| (f - m) * (f - m)).sum::<f64>() / v.len() as f64).sqrt();
    (m, sd, v.len())
}

/// The buoyancy of a submerged mesh sphere, relative to ρ|g|V of the mesh, with `solver`
/// (`None`: the case's WCSPH), settled before the start or not, and the standard deviation of
/// the load's rows, relative to ρ|g|V. Asserts that the backstop caught nothing.
fn sphere_buoyancy(solver: Option<&str>, settle: bool) -> (f64, f64) {
    let dx = 0.01;
    let (centre, radius) = ([0.0613, 0.0737, 0.0588], 3.37 * dx);
    let (_tmp, dir, volume) = submerged_sphere_case(centre, radius);
    let sd_file = dir.join("system/sphDict");
    if let Some(s) = solver {
        set_entry(&sd_file, "pressureSolver", s);
    }
    if settle {
        set_entry(&sd_file, "settling", "{ type dynamicRelaxation; }");
    }
    let sum = solve(&dir);
    // window fixed before the runs: after 0.2 s of settling, to the end
    let (fy, sd, rows) = mean_fy(&dir, "blockLoad", 0.2, 0.6);
    let want = 1000.0 * 9.81 * volume;
    let rel = fy / want - 1.0;
    let settled = sum.settling.unwrap_or_default();
    let stage = match sum.settling {
        Some(st) => format!(
            "settled over {} steps ({} catches)",
            st.steps, st.wall_crossings
        ),
        None => "not settled".into(),
    };
    println!(
        "{}: sphere R = 3.37 Δx at {centre:?} (V = {volume:.4e} m³), {} particles, {stage}, {} \
         steps, backstop {:?}: F_y = {fy:.5} N over {rows} rows (0.2–0.6 s), ρ|g|V = {want:.5} \
         N, {:+.2} % (tolerance 3 %, goal 1 %); rows' standard deviation {:.1} % of ρ|g|V",
        solver.unwrap_or("wcsph"),
        sum.particles,
        sum.steps,
        sum.wall_crossings_by_solid,
        100.0 * rel,
        100.0 * sd / want
    );
    assert!(rows > 100);
    assert_eq!(sum.settling.is_some(), settle);
    assert_eq!(settled.wall_crossings, 0, "catches while settling");
    assert_eq!(sum.wall_crossings, 0, "catches after the start");
    (rel, sd / want)
}

#[test]
fn submerged_mesh_sphere_carries_rho_g_v_wcsph() {
    // settled before the start (the column's acoustic ringing from the seeding gone): the
    // rows scattered by 7.5 % of ρ|g|V from the seeding, 0.3 % settled
    let (rel, sd) = sphere_buoyancy(None, true);
    assert!(rel.abs() < 0.03, "buoyancy off by {:+.2} %", 100.0 * rel);
    assert!(
        sd < 0.02,
        "the load of single steps scatters by {:.1} % of ρ|g|V (tolerance 2 %)",
        100.0 * sd
    );
}

#[test]
fn submerged_mesh_sphere_carries_rho_g_v_dfsph() {
    // The default tolerances: the solve's pressure tolerance (maxPressureError) keeps the load
    // of single steps steady (with the density tolerance alone it swung by 126 % of its mean,
    // and this test set maxError 0.005 %), so the 0.4 s mean measures the boundary. Settled
    // before the start: from the seeding the water ran into the gaps at the sphere's flanks and
    // the backstop caught 3 crossings at this placement (docs/methods.md)
    let (rel, sd) = sphere_buoyancy(Some("{ type dfsph; }"), true);
    assert!(rel.abs() < 0.03, "buoyancy off by {:+.2} %", 100.0 * rel);
    assert!(
        sd < 0.1,
        "the load of single steps scatters by {:.1} % of ρ|g|V (tolerance 10 %)",
        100.0 * sd
    );
}

/// Water pressed by gravity (+x) against the far x wall of a domain `cells` spacings long,
/// seeded in `[3Δx, wall]` (the same particles for any wall in (9.5, 10.5) Δx): the mean x of
/// the water over the frames after settling \[Δx\].
fn centre_against_far_wall(dx: f64, cells: f64) -> f64 {
    let (_tmp, dir) = copy_case("hydrostaticColumn");
    let (lx, ly, lz) = (cells * dx, 6.0 * dx, 4.0 * dx);
    std::fs::write(
        dir.join("system/geometryDict"),
        format!(
            "{HEADER}domain {{ min (0 0 0); max ({lx} {ly} {lz}); }}\n\
             fluid {{ column {{ type box; min ({} 0 0); max ({lx} {ly} {lz}); velocity (0 0 0); hydrostatic no; }} }}\n",
            3.0 * dx
        ),
    )
    .unwrap();
    let sph = dir.join("system/sphDict");
    set_entry(&sph, "particleSpacing", &format!("{dx}"));
    // summation density: it keeps no memory of the seeded lattice (the continuity density
    // relaxes towards a moved wall over seconds)
    set_entry(&sph, "densityDiffusion", "{ type none; }");
    let g = dir.join("constant/g");
    let text = std::fs::read_to_string(&g)
        .unwrap()
        .replace("(0 -9.81 0)", "(9.81 0 0)");
    std::fs::write(&g, text).unwrap();
    let cd = dir.join("system/controlDict");
    // the resting column's function objects refer to its block: none here
    let text = std::fs::read_to_string(&cd).unwrap();
    let cut = text.find("functions").unwrap();
    std::fs::write(&cd, &text[..cut]).unwrap();
    set_entry(&cd, "endTime", "1");
    set_entry(&cd, "writeInterval", "0.1");
    solve(&dir);
    let mut centres = Vec::new();
    // frames fixed before the runs: t = 0.5 … 1 s
    for t in ["0.5", "0.6", "0.7", "0.8", "0.9", "1"] {
        let w = dir.join(t).join("lagrangian/water/positions");
        let x = sphwater::io::foam_fields::read_positions(&w).unwrap();
        centres.push(x.iter().map(|p| p.x as f64).sum::<f64>() / x.len() as f64 / dx);
    }
    centres.iter().sum::<f64>() / centres.len() as f64
}

#[test]
fn a_box_wall_off_the_lattice_acts_where_geometry_dict_puts_it() {
    // the same water against a wall on a lattice plane and against one `frac` of a spacing
    // beyond it: the resting water moves with the wall, by `frac` Δx (a wall snapped to the
    // lattice would not move it at all)
    // (0.8: the cut cells hold 0.2 of a cell of wall, merged with the cells behind them)
    for (dx, cells, frac) in [(0.01, 10.0, 0.37), (0.0085, 10.0, 0.2), (0.01, 10.0, 0.8)] {
        let aligned = centre_against_far_wall(dx, cells);
        let moved = centre_against_far_wall(dx, cells + frac);
        let shift = moved - aligned;
        println!(
            "Δx = {dx} m: water's centre {aligned:.4} Δx with the wall at {cells} Δx, {moved:.4} Δx \
             with it at {} Δx: moved {shift:.4} Δx (expected {frac}, tolerance 0.05 Δx)",
            cells + frac
        );
        assert!((shift - frac).abs() < 0.05, "Δx {dx}: moved {shift:.4} Δx");
    }
}

#[test]
fn lobovsky_tank_is_805_spacings_at_2_mm() {
    let g = sphwater::geometry::Geometry {
        domain: Aabb {
            min: Vec3::zeros(),
            max: Vec3::new(1.61, 0.6, 0.15),
        },
        fluid: vec![],
        obstacles: vec![],
        perturbation: None,
    };
    let f32_quotient = 1.61f32 / 0.002f32;
    let dims = g.lattice_dims(0.002);
    println!(
        "1.61 m / 2 mm in f32 = {f32_quotient} (floored: {}); lattice cells {dims:?} (expected [805, 300, 75])",
        f32_quotient.floor()
    );
    assert_eq!(dims, [805, 300, 75]);
    for dx in [0.01f32, 0.0075, 0.005, 0.0025] {
        let n = g.lattice_dims(dx)[0];
        let face = n as f32 * dx;
        println!(
            "Δx = {dx}: {n} cells wholly inside along x, the last one ends at {face} m \
             (expected within one spacing before the wall at 1.61 m)"
        );
        assert!(
            face <= 1.61 + 1e-4 * dx && 1.61 - face < dx,
            "the last open cell ends at the far wall or less than Δx before it"
        );
    }
}

#[test]
fn the_backstop_puts_a_particle_back_out_of_a_mesh_obstacle() {
    let (c, r) = ([0.1037, 0.0911, 0.0873], 0.0337);
    let (v, t) = icosphere(c, r, 3);
    let mesh = Arc::new(TriSurface::new(Path::new("sphere.stl"), v, t).unwrap());
    let walls = Walls {
        domain: Aabb {
            min: Vec3::zeros(),
            max: Vec3::new(0.2, 0.2, 0.2),
        },
        obstacles: vec![
            Solid::Box(Aabb {
                min: Vec3::new(0.0, 0.0, 0.0),
                max: Vec3::new(0.02, 0.02, 0.02),
            }),
            Solid::Mesh(mesh.clone()),
        ],
        poses: Vec::new(),
    };
    let centre = Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32);
    let dir = Vec3::new(0.3, -0.5, 0.8).normalize();
    // pushed 0.2 Δx (2 mm) into the sphere, moving inwards at 3 m/s
    let mut x = centre + dir * (r as f32 - 0.002);
    let mut u = -dir * 3.0;
    let depth = -mesh.signed_distance(&x);
    // the surface normal there: from the particle to its closest point on the mesh
    let cp = mesh.closest(&[x.x as f64, x.y as f64, x.z as f64]).point;
    let n = (Vec3::new(cp[0] as f32, cp[1] as f32, cp[2] as f32) - x).normalize();
    let caught = sphwater::solver::boundary::particles_akinci2012::backstop(&walls, &mut x, &mut u);
    let after = mesh.signed_distance(&x);
    println!(
        "particle {depth:.5} m inside the sphere; caught by solid {caught:?} (expected Some(2), \
         obstacle 1); after: {after:.5} m outside (expected ≈ {depth:.5}), normal velocity {:.4} m/s \
         (expected ≥ 0; {:.4} m/s along the radius)",
        u.dot(&n),
        u.dot(&dir)
    );
    assert_eq!(caught, Some(2));
    assert!(depth > 0.0015 && (after - depth).abs() < 2e-4);
    assert!(u.dot(&n) >= -1e-5);
    // a particle outside every solid is left alone
    let mut y = centre + dir * (r as f32 + 0.003);
    let mut w = -dir;
    assert_eq!(
        sphwater::solver::boundary::particles_akinci2012::backstop(&walls, &mut y, &mut w),
        None
    );
}

#[test]
fn dfsph_dam_break_beside_a_wall_cut_off_the_lattice_stays_off_it() {
    // Lobovsky's column at Δx = 20 mm in a tank whose width w puts the far z wall inside the
    // last lattice cell (w = 7.55, 7.75 and 7.85 spacings). Only the cells wholly open are
    // seeded, 7 across, so no fluid particle shares a cut cell with that cell's boundary
    // sample; when one did, DFSPH blew the particles beside the wall off it at ~10 m/s in
    // the first millisecond and the backstop caught 171–620 crossings by t = 0.08 s.
    // Expected: 30 × 15 × 7 particles and no crossing.
    let dx = 0.02;
    for w in [0.151, 0.155, 0.157] {
        let (_tmp, dir) = copy_case("damBreakLobovsky");
        set_entry(
            &dir.join("system/sphDict"),
            "particleSpacing",
            &format!("{dx}"),
        );
        let gd = dir.join("system/geometryDict");
        let text = std::fs::read_to_string(&gd).unwrap();
        let text = text
            .replace("(1.61 0.6 0.15)", &format!("(1.61 0.6 {w})"))
            .replace("(0.6 0.3 0.15)", &format!("(0.6 0.3 {w})"));
        std::fs::write(&gd, text).unwrap();
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", "0.08");
        set_entry(&cd, "writeInterval", "0.08");
        let s = solve(&dir);
        println!(
            "w = {w} m ({:.2} Δx): {} particles (expected {}), {} steps, {} wall crossings (expected 0)",
            w / dx,
            s.particles,
            30 * 15 * 7,
            s.steps,
            s.wall_crossings
        );
        assert_eq!(s.particles, 30 * 15 * 7, "w = {w}");
        assert_eq!(s.wall_crossings, 0, "w = {w}");
    }
}
