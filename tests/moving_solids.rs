//! Lab notes on solids in prescribed motion (issue 25, part 1): `motion { type ...; }` of an
//! obstacle in system/geometryDict.
//!
//! - The boundary samples stand where the pose law has the body at `t`, after any number of
//!   steps: the f64 pose agrees with the law written out independently to 1e-12 relative, and
//!   every stored (f32) sample is the law's position rounded once (the pose is computed from
//!   `t`, never summed from increments).
//! - A box pushed at constant velocity through water at rest: a finite drag against the motion,
//!   a higher pressure ahead of it than behind, and no particle through the moving wall (the
//!   backstop's count for the box is 0), with WCSPH and DFSPH.
//! - A piston pushing the water of a closed tank: the water next to it moves at the piston's
//!   speed (impermeability), with WCSPH and DFSPH.
//! - A restart with a moving gate is bit-identical to the straight run, and 1 and 2 threads
//!   give the same bits.
//! - The gate's surface series (`VTK/solids/gate.pvd`, read with vtkio): at each write time its
//!   eight corners stand where the law puts them (to f32 rounding), its twelve triangles enclose
//!   the gate's volume with outward normals (the divergence theorem, to 1e-5), and `U` is the law's
//!   velocity.
//! - Bad motion input is an error naming file and line.

mod common;
use common::*;
use sphwater::case::Case;
use sphwater::math::{Real, Vec3};
use sphwater::solver::time_step::land_on;
use sphwater::solver::{new_stepper, Setup, Stepper};
use std::path::{Path, PathBuf};

/// The hydrostatic column (0.1 × 0.2 × 0.1 m of water at rest, Δx = 1 cm, in a 0.1 × 0.3 × 0.1
/// tank) with `obstacles` in place of its block, pressure solver `solver`.
fn column_case(solver: &str, obstacles: &str) -> (tempfile::TempDir, PathBuf) {
    let (tmp, dir) = copy_case("hydrostaticColumn");
    std::fs::write(
        dir.join("system/geometryDict"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object geometryDict; }}\n\
             domain {{ min (0 0 0); max (0.1 0.3 0.1); }}\n\
             fluid {{ column {{ type box; min (0 0 0); max (0.1 0.2 0.1); }} }}\n\
             obstacles {{ {obstacles} }}\n"
        ),
    )
    .unwrap();
    set_entry(
        &dir.join("system/sphDict"),
        "pressureSolver",
        &format!("{{ type {solver}; }}"),
    );
    set_entry(&dir.join("system/controlDict"), "functions", "{}");
    (tmp, dir)
}

/// Steps the case in `dir` to `end` with the CFL step (the solids placed at the start, as
/// `sph-solve` does); returns the stepper and its time.
fn run_to(dir: &Path, end: f64) -> (Box<dyn Stepper>, f64) {
    let case = Case::open(dir).expect("case");
    step_to(&case, case.solver_setup(), end, |_, _| {})
}

/// Steps `case` with `setup` from t = 0 to `end` at the stable step, calling `each` with the
/// stepper and the time after every step; returns the stepper and the time reached.
fn step_to(
    case: &Case,
    setup: Setup,
    end: f64,
    mut each: impl FnMut(&dyn Stepper, f64),
) -> (Box<dyn Stepper>, f64) {
    let limits = setup.limits;
    let ps = case.initial_particles(&setup);
    let mut s = new_stepper(setup, ps);
    s.place_solids(0.0);
    s.compute();
    let (mut t, mut step) = (0.0f64, 0u64);
    while t < end * (1.0 - 1e-9) {
        let (v, a) = s.extremes();
        let (dt, lands) = land_on(t, end, limits.stable_dt(v, a));
        let t_new = if lands { end } else { t + dt };
        step += 1;
        s.advance(dt, step, t_new).expect("stable");
        t = t_new;
        s.compute();
        each(s.as_ref(), t);
    }
    (s, t)
}

fn sorted(mut v: Vec<[Real; 3]>) -> Vec<[Real; 3]> {
    v.sort_by(|a, b| {
        a[0].total_cmp(&b[0])
            .then(a[1].total_cmp(&b[1]))
            .then(a[2].total_cmp(&b[2]))
    });
    v
}

#[test]
fn samples_stand_where_the_pose_law_puts_them() {
    // a box rotating about the vertical axis through its centre, and an oscillating one
    let (_t, dir) = column_case(
        "wcsph",
        "spin { type box; min (0.03 0.03 0.03); max (0.07 0.07 0.07);
                motion { type rotating; origin (0.05 0.05 0.05); axis (0 1 0); omega 3; } }
         shake { type box; min (0.03 0.11 0.03); max (0.07 0.14 0.07);
                 motion { type oscillating; amplitude (0.004 0 0.002); period 0.05; } }",
    );
    // the samples as the geometry gives them: the pose of both laws at t = 0 is the identity
    let (s0, _) = run_to(&dir, 0.0);
    let b0 = s0.boundary().unwrap();
    let (s, t) = run_to(&dir, 0.0137);
    let b = s.boundary().unwrap();
    let m = s.moving_solids().unwrap();
    println!(
        "t = {t} s after the steps; the solids stand at t = {}",
        m.time
    );
    assert_eq!(m.time, t);
    // the f64 poses against the laws written out here
    let (w, th) = (3.0f64, 3.0 * t);
    let spin = &m.states[0];
    let x0 = [0.07f64, 0.05, 0.05];
    let moved = spin.place(&x0.into());
    let want = [0.05 + 0.02 * th.cos(), 0.05, 0.05 - 0.02 * th.sin()];
    let err_r = (0..3)
        .map(|k| (moved[k] - want[k]).abs())
        .fold(0.0, f64::max)
        / 0.07;
    let shake = &m.states[1];
    let ph = 2.0 * std::f64::consts::PI * t / 0.05;
    let want_d = [0.004 * ph.sin(), 0.0, 0.002 * ph.sin()];
    let err_d = (0..3)
        .map(|k| (shake.d[k] - want_d[k]).abs())
        .fold(0.0, f64::max)
        / 0.004;
    println!(
        "rotating: corner at {moved:?}, law {want:?}, relative error {err_r:.2e}; oscillating: d = {:?}, law {want_d:?}, relative error {err_d:.2e} (expected ≤ 1e-12); ω = {}, law {w}",
        shake.d, spin.omega.norm()
    );
    assert!(err_r <= 1e-12 && err_d <= 1e-12);
    assert!((spin.omega.norm() - w).abs() < 1e-12);
    // every stored sample: the law's position of its sample at t = 0, rounded once to f32
    for (solid, st) in [(1u16, spin), (2, shake)] {
        let pick = |bx: &[Vec3], own: &[u16]| -> Vec<[Real; 3]> {
            (0..bx.len())
                .filter(|&i| own[i] == solid)
                .map(|i| [bx[i].x, bx[i].y, bx[i].z])
                .collect()
        };
        let got = sorted(pick(&b.x, &b.owner));
        let law: Vec<[Real; 3]> = pick(&b0.x, &b0.owner)
            .iter()
            .map(|p| {
                let q = st.place(&[p[0] as f64, p[1] as f64, p[2] as f64].into());
                [q.x as Real, q.y as Real, q.z as Real]
            })
            .collect();
        let law = sorted(law);
        println!(
            "solid {solid}: {} samples at t, {} from the law",
            got.len(),
            law.len()
        );
        assert_eq!(got.len(), law.len());
        let diff = got
            .iter()
            .zip(&law)
            .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
            .fold(0.0 as Real, Real::max);
        println!("solid {solid}: largest |x_sample − law(t)| = {diff:e} m (expected 0)");
        assert_eq!(diff, 0.0);
    }
}

/// The box of the column pushed along +x at `u` m/s; returns (drag F_x [N], p ahead − p
/// behind [Pa], backstop catches on the box).
fn push_box(solver: &str, u: f64, end: f64) -> (f64, f64, u64) {
    let (_t, dir) = column_case(
        solver,
        &format!(
            "block {{ type box; min (0.03 0.04 0.03); max (0.07 0.08 0.07);
                      motion {{ type linear; velocity ({u} 0 0); }} }}"
        ),
    );
    let setup_case = Case::open(&dir).expect("case");
    let mut setup = setup_case.solver_setup();
    setup.loads = true;
    let (mut drag, mut dp, mut n) = (0.0, 0.0, 0);
    let (s, _) = step_to(&setup_case, setup, end, |s, t| {
        if t > 0.5 * end {
            // the second half: after the start's pressure pulse has crossed the tank
            let l = &s.loads()[1];
            drag += l.pressure[0] + l.viscous[0];
            let x = s.moving_solids().unwrap().states[0].d.x as Real;
            let ahead = s.sample(&Vec3::new(0.075 + x, 0.06, 0.05));
            let behind = s.sample(&Vec3::new(0.025 + x, 0.06, 0.05));
            dp += (ahead.unwrap().0 - behind.unwrap().0) as f64;
            n += 1;
        }
    });
    (
        drag / n as f64,
        dp / n as f64,
        s.wall_crossings_by_solid()[1],
    )
}

#[test]
fn a_box_pushed_through_water_at_rest_meets_drag_and_no_particle_crosses_it() {
    let u = 0.3;
    for solver in ["wcsph", "dfsph"] {
        let (drag, dp, caught) = push_box(solver, u, 0.03);
        let q = 0.5 * 1000.0 * u * u;
        println!(
            "{solver}: box at {u} m/s for 0.03 s: mean drag F_x = {drag:.4} N (expected < 0, finite), p ahead − behind = {dp:.1} Pa = {:.2} ρU²/2 (expected > 0), backstop catches on the box {caught} (expected 0)",
            dp / q
        );
        assert!(drag.is_finite() && drag < 0.0);
        assert!(dp > 0.0);
        assert_eq!(caught, 0);
    }
}

#[test]
fn water_next_to_a_piston_moves_at_the_piston_speed() {
    let u = 0.2;
    // the third: DFSPH with the warm start in the fluid's interior, whose bound keeps the
    // piston's starting impulse from being applied again (0.136 m/s without it)
    let interior = "dfsph; warmStartInterior yes; warmStartFraction 0.8";
    for solver in ["wcsph", "dfsph", interior] {
        let (_t, dir) = copy_case("hydrostaticColumn");
        std::fs::write(
            dir.join("system/geometryDict"),
            format!(
                "FoamFile {{ version 2.0; format ascii; class dictionary; object geometryDict; }}\n\
                 domain {{ min (0 0 0); max (0.3 0.15 0.05); }}\n\
                 fluid {{ water {{ type box; min (0.02 0 0); max (0.3 0.08 0.05); }} }}\n\
                 obstacles {{ piston {{ type box; min (0 0 0); max (0.02 0.15 0.05);
                     motion {{ type linear; velocity ({u} 0 0); }} }} }}\n"
            ),
        )
        .unwrap();
        set_entry(
            &dir.join("system/sphDict"),
            "pressureSolver",
            &format!("{{ type {solver}; }}"),
        );
        set_entry(&dir.join("system/controlDict"), "functions", "{}");
        let end = 0.05;
        let (s, _) = run_to(&dir, end);
        let face = 0.02 + u * end;
        let dx = 0.01;
        let ps = s.particles();
        let (mut sum, mut n) = (0.0f64, 0usize);
        for (x, v) in ps.x.iter().zip(&ps.v) {
            let gap = x.x as f64 - face;
            if gap > 0.0 && gap < 3.0 * dx && (x.y as f64) < 0.06 {
                sum += v.x as f64;
                n += 1;
            }
        }
        let mean = sum / n as f64;
        println!(
            "{solver}: {n} particles within 3 Δx of the piston face at t = {end} s: mean u_x = {mean:.4} m/s, piston {u} m/s (expected within 25 %), backstop catches on the piston {}",
            s.wall_crossings_by_solid()[1]
        );
        assert!(n > 20);
        assert!((mean - u).abs() < 0.25 * u);
        assert_eq!(s.wall_crossings_by_solid()[1], 0);
    }
}

/// The gate case at Δx = 12 mm to `end`, from a restart at `half` when given, on `threads`.
fn gate_run(end: &str, half: Option<&str>, threads: usize) -> (tempfile::TempDir, PathBuf) {
    let (tmp, dir) = copy_case("damBreakGate");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "writeInterval", "0.01");
    set_entry(&cd, "writeFormat", "ascii");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.012");
    let s = solve_to(&dir, end, half, threads);
    println!(
        "gate run to {end} (restart at {half:?}, {threads} threads): {} steps, restarted {}",
        s.steps, s.restarted
    );
    (tmp, dir)
}

#[test]
fn a_restart_and_the_thread_count_leave_a_moving_gate_run_bit_identical() {
    let (_a, straight) = gate_run("0.04", None, 2);
    let (_b, split) = gate_run("0.04", Some("0.02"), 2);
    let (_c, one) = gate_run("0.04", None, 1);
    let lag = Path::new("0.04/lagrangian/water");
    for f in ["positions", "U", "rho", "p", "origId"] {
        let a = std::fs::read(straight.join(lag).join(f)).unwrap();
        assert!(
            a == std::fs::read(split.join(lag).join(f)).unwrap(),
            "{f} differs after the restart"
        );
        assert!(
            a == std::fs::read(one.join(lag).join(f)).unwrap(),
            "{f} differs between 1 and 2 threads"
        );
    }
    // the moved samples' last frame and the gate's state at the end
    let frame = |d: &Path| std::fs::read(d.join("VTK/boundary_0004.vtu")).unwrap();
    assert!(frame(&straight) == frame(&split) && frame(&straight) == frame(&one));
    let last_row = |d: &Path, start: &str| {
        let text =
            std::fs::read_to_string(d.join(format!("postProcessing/gate/{start}/motion.dat")))
                .unwrap();
        text.lines().last().unwrap().to_string()
    };
    let (a, b) = (last_row(&straight, "0"), last_row(&split, "0.02"));
    println!("motion.dat, last row: straight '{a}', restarted '{b}'");
    assert_eq!(a, b);
    let y: f64 = a.split_whitespace().nth(2).unwrap().parse().unwrap();
    println!("gate centre y at t = 0.04 s: {y} m, law 0.175 + 1.5·0.04 = 0.235 m");
    assert!((y - 0.235).abs() < 1e-9);
    let surface = |d: &Path| std::fs::read(d.join("VTK/solids/gate_0004.vtp")).unwrap();
    assert!(surface(&straight) == surface(&split) && surface(&straight) == surface(&one));
    gate_surface_follows_the_law(&split);
    let pvd = std::fs::read_to_string(split.join("VTK/boundary.pvd")).unwrap();
    let frames = pvd.matches("<DataSet").count();
    println!(
        "VTK/boundary.pvd of the restarted run lists {frames} frames (expected 5: t = 0 … 0.04)"
    );
    assert_eq!(frames, 5);
}

/// The frames of `VTK/solids/gate.pvd` in the gate run `dir` (written every 0.01 s to 0.04 s):
/// the gate box (0.1461 0 0)–(0.1581 0.35 0.146) lifted at 1.5 m/s along y.
fn gate_surface_follows_the_law(dir: &Path) {
    use vtkio::model::{Attribute, DataSet, VertexNumbers};
    let series = std::fs::read_to_string(dir.join("VTK/solids/gate.vtp.series")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&series).expect("valid JSON");
    let files = json["files"].as_array().expect("files");
    println!(
        "VTK/solids/gate.vtp.series lists {} frames (expected 5)",
        files.len()
    );
    assert_eq!(files.len(), 5);
    let (lo, hi) = ([0.1461f64, 0.0, 0.0], [0.1581f64, 0.35, 0.146]);
    let volume = (hi[0] - lo[0]) * (hi[1] - lo[1]) * (hi[2] - lo[2]);
    for f in files {
        let t = f["time"].as_f64().unwrap();
        let name = f["name"].as_str().unwrap();
        let vtk =
            vtkio::Vtk::import(dir.join("VTK/solids").join(name)).expect("vtkio reads the frame");
        let DataSet::PolyData { pieces, .. } = vtk.data else {
            panic!("{name}: not poly data")
        };
        let p = pieces[0].load_piece_data(None).unwrap();
        let x: Vec<f32> = p.points.cast_into().unwrap();
        let Some(VertexNumbers::XML { connectivity, .. }) = p.polys else {
            panic!("{name}: no triangles")
        };
        let u = p
            .data
            .point
            .iter()
            .find_map(|a| match a {
                Attribute::DataArray(d) if d.name == "U" => d.data.clone().cast_into::<f32>(),
                _ => None,
            })
            .expect("U");
        let dy = 1.5 * t;
        // every corner of the box, moved, among the points (to f32 rounding, 1e-6 m)
        let corner_err = (0..8)
            .map(|i| {
                let c = |k: usize| if i >> k & 1 == 0 { lo[k] } else { hi[k] };
                let want = [c(0), c(1) + dy, c(2)];
                (0..x.len() / 3)
                    .map(|j| {
                        (0..3)
                            .map(|k| (x[3 * j + k] as f64 - want[k]).abs())
                            .fold(0.0, f64::max)
                    })
                    .fold(f64::MAX, f64::min)
            })
            .fold(0.0, f64::max);
        // the enclosed volume, Σ (a · (b × c)) / 6 over the triangles: positive when outward
        let pt = |j: u64| {
            let j = j as usize;
            nalgebra::Vector3::new(x[3 * j] as f64, x[3 * j + 1] as f64, x[3 * j + 2] as f64)
        };
        let enclosed: f64 = connectivity
            .chunks(3)
            .map(|c| pt(c[0]).dot(&pt(c[1]).cross(&pt(c[2]))) / 6.0)
            .sum();
        let u_err = u
            .chunks(3)
            .map(|v| {
                (v[0] as f64)
                    .abs()
                    .max((v[1] as f64 - 1.5).abs())
                    .max((v[2] as f64).abs())
            })
            .fold(0.0, f64::max);
        println!(
            "t = {t} s: {} points, {} triangles; corners off the law by {corner_err:.1e} m (≤ 1e-6), \
             volume {enclosed:.6e} m³ against {volume:.6e} (≤ 1e-5 relative: f32 corners, 3e-8 m, over the 0.11 m² surface), U off (0 1.5 0) by {u_err:.1e} m/s",
            x.len() / 3,
            connectivity.len() / 3
        );
        assert_eq!((x.len() / 3, connectivity.len()), (8, 36));
        assert!(corner_err <= 1e-6);
        assert!((enclosed - volume).abs() <= 1e-5 * volume);
        assert!(u_err <= 1e-6);
    }
}

/// The error of opening the column case with the obstacle entry `block`.
fn open_error(block: &str, table: Option<&str>) -> String {
    let (_t, dir) = column_case("wcsph", block);
    if let Some(text) = table {
        std::fs::write(dir.join("constant/gate.dat"), text).unwrap();
    }
    match Case::open(&dir) {
        Ok(_) => panic!("the case opened: {block}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_motion_input_names_file_and_line() {
    let b = |m: &str| {
        format!(
            "block {{ type box; min (0.03 0.04 0.03); max (0.07 0.08 0.07);\nmotion {{ {m} }} }}"
        )
    };
    let cases = [
        (
            b("type wobbling;"),
            None,
            "geometryDict:5",
            "unknown motion type 'wobbling'",
        ),
        (b("type linear;"), None, "geometryDict:5", "velocity"),
        (
            b("type rigidBody; density 0;"),
            None,
            "geometryDict:5",
            "density must be positive",
        ),
        (
            b("type oscillating; amplitude (0.01 0 0); period 0;"),
            None,
            "geometryDict:5",
            "period",
        ),
        (
            b("type rotating; origin (0 0 0); axis (0 0 0); omega 1;"),
            None,
            "geometryDict:5",
            "axis",
        ),
        (
            b("type table; file \"missing.dat\";"),
            None,
            "geometryDict:5",
            "missing.dat",
        ),
        (
            b("type table; file \"gate.dat\";"),
            Some("# t dx dy dz\n0 0 0 0\n0.1 0 0.1 0\n0.1 0 0.2 0\n"),
            "gate.dat:4",
            "increase strictly",
        ),
        (
            b("type linear; velocity (0 1 0); speed 2;"),
            None,
            "geometryDict:5",
            "speed",
        ),
    ];
    for (block, table, at, what) in cases {
        let e = open_error(&block, table);
        println!("{e}");
        assert!(e.contains(at), "expected the place {at} in: {e}");
        assert!(e.contains(what), "expected '{what}' in: {e}");
    }
    // a moving obstacle needs boundary particles
    let (_t, dir) = column_case("wcsph", &b("type linear; velocity (0 1 0);"));
    set_entry(&dir.join("system/sphDict"), "boundary", "{ type penalty; }");
    let e = Case::open(&dir).expect_err("refused").to_string();
    println!("{e}");
    assert!(e.contains("geometryDict:") && e.contains("needs boundary akinci2012"));
}
