//! Lab notes on the solver's conservation laws and determinism.
//!
//! - The pair forces are antisymmetric: with gravity off and no wall nearby, the total
//!   momentum change Σ m a vanishes to rounding (|Σ m a| / Σ |m a| < 1e-7 in f32).
//! - One and two threads give bit-identical states after a few steps, with WCSPH and DFSPH
//!   (DFSPH also with particle shifting).
//! - A perturbed seeding moves each particle by at most its amplitude, the same for one seed
//!   and different for another.
//! - A sheet of water two particles thick thrown at a wall at 3 m/s is stopped by the boundary
//!   particles under DFSPH: over the impact no particle crosses the wall (the backstop behind
//!   it counts none).
//!   Spread over the wall by 0.1 s, expanded, its particles still reach the tank's edges through
//!   it, unless `holdOffWalls` has the divergence-free solver stop their approach: then none.
//! - Lone droplets thrown obliquely at a wall under DFSPH, without gravity, never gain speed:
//!   the boundary removes their normal velocity and adds none (a droplet whose first boundary
//!   sample sat at the edge of its support once left with 17 m/s after a 1.9 m/s approach).
//! - Galilean invariance of particle shifting: a layer 5 particles deep sliding along a slip
//!   floor at 2 m/s without gravity keeps its depth with `lind2012` as without it (within 5 %).
//!   Once its volumes were m/ρ_j, and the summation density's deficit at the free surface
//!   (ρ ≈ 0.72 ρ0) inflated them, lifting the surface layer's ∇·r above `freeSurface`: the
//!   layer was shifted outwards each step and had dilated by 34 % at t = 0.1 s.

mod common;
use common::*;
use sphwater::case::Case;
use sphwater::math::Vec3;
use sphwater::solver::new_stepper;

/// A blob of particles far from the walls, jostled so that every force is active.
fn blob_case(pressure: &str, visc: &str, st: &str, density: &str) -> (tempfile::TempDir, Case) {
    let (tmp, dir) = copy_case("damBreak");
    // WCSPH: its pressure force is one of the pair forces under test
    set_solver(&dir, "wcsph");
    set_entry(&dir.join("constant/g"), "value", "(0 0 0)");
    let gd = dir.join("system/geometryDict");
    std::fs::write(
        &gd,
        "FoamFile { version 2.0; format ascii; class dictionary; object geometryDict; }\n\
         domain { min (0 0 0); max (1 1 1); }\n\
         fluid { blob { type sphere; centre (0.5 0.5 0.5); radius 0.06; velocity (0.3 -0.2 0.1); } }\n",
    )
    .unwrap();
    let sd = dir.join("system/sphDict");
    set_entry(&sd, "particleSpacing", "0.01");
    set_entry(&sd, "pressureForce", &format!("{{ type {pressure}; }}"));
    set_entry(&sd, "viscosity", &format!("{{ type {visc}; }}"));
    set_entry(&sd, "surfaceTension", &format!("{{ type {st}; }}"));
    set_entry(&sd, "densityDiffusion", &format!("{{ type {density}; }}"));
    let case = Case::open(&dir).expect("case");
    (tmp, case)
}

/// A closed 0.3 m box without gravity holding the fluid `fluid` (a geometryDict `fluid` entry),
/// Δx = 0.01 m, DFSPH, the rest as `cases/damBreak`.
fn dfsph_wall_case(fluid: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    dfsph_box_case("(0.3 0.3 0.3)", fluid)
}

/// As [`dfsph_wall_case`] in the closed box from the origin to `max`.
fn dfsph_box_case(max: &str, fluid: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let (tmp, dir) = copy_case("damBreak");
    set_entry(&dir.join("constant/g"), "value", "(0 0 0)");
    std::fs::write(
        dir.join("system/geometryDict"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object geometryDict; }}\n\
             domain {{ min (0 0 0); max {max}; }}\n\
             fluid {{ {fluid} }}\n"
        ),
    )
    .unwrap();
    let sd = dir.join("system/sphDict");
    set_entry(&sd, "particleSpacing", "0.01");
    set_entry(&sd, "pressureSolver", "{ type dfsph; }");
    (tmp, dir)
}

#[test]
fn pair_forces_conserve_momentum() {
    for (pressure, visc, st, density) in [
        ("becker2007", "artificial", "becker2007", "fourtakas2019"),
        ("muller2003", "muller2003", "none", "none"),
        ("becker2007", "none", "none", "none"),
        ("becker2007", "none", "none", "molteni2009"),
    ] {
        let (_tmp, case) = blob_case(pressure, visc, st, density);
        let setup = case.solver_setup();
        let mut ps = case.initial_particles(&setup);
        // jostle positions and velocities deterministically so that pressure, viscosity and
        // cohesion are all non-zero
        for (k, (x, v)) in ps.x.iter_mut().zip(ps.v.iter_mut()).enumerate() {
            let f = (k as f32 * 0.618).fract() - 0.5;
            *x += Vec3::new(f, -f * 0.7, f * 0.3) * 0.002;
            *v += Vec3::new(-f, f, 0.5 * f);
            // continuity density carries ρ as state: vary it too, so that p ≠ 0
            ps.rho[k] *= 1.0 + 0.01 * (f + 0.5);
        }
        let m = setup.mass as f64;
        let mut s = new_stepper(setup, ps);
        s.compute();
        let (mut total, mut scale) = (nalgebra::Vector3::<f64>::zeros(), 0.0f64);
        for a in s.accelerations() {
            let a = a.map(|c| c as f64) * m;
            total += a;
            scale += a.norm();
        }
        let ratio = total.norm() / scale;
        println!("{pressure}/{visc}/{st}/{density}: |Σ m a| = {:.3e} N, Σ |m a| = {scale:.3e} N, ratio {ratio:.2e} (tolerance 1e-7)", total.norm());
        assert!(scale > 1e-6, "forces must be active");
        assert!(ratio < 1e-7);
    }
}

#[test]
fn one_and_two_threads_give_identical_states() {
    // WCSPH over 0.004 s (~40 steps); DFSPH over 0.03 s (~30 steps of its iterations, whose
    // error averages are summed per chunk in chunk order)
    for (solver, end, shifting) in [
        ("wcsph", "0.004", "none"),
        ("dfsph", "0.03", "none"),
        ("dfsph", "0.03", "lind2012"),
    ] {
        let run = |threads: usize| {
            let (_tmp, dir) = copy_case("damBreak");
            let cd = dir.join("system/controlDict");
            set_entry(&cd, "endTime", end);
            set_entry(&cd, "writeInterval", end);
            set_entry(&cd, "functions", "{}");
            let sd = dir.join("system/sphDict");
            set_entry(&sd, "particleSpacing", "0.012");
            set_solver(&dir, solver);
            set_entry(&sd, "particleShifting", &format!("{{ type {shifting}; }}"));
            let opts = sphwater::app::SolveOptions {
                threads: Some(threads),
                quiet: true,
                ..Default::default()
            };
            let sum = sphwater::app::run_solve(&dir, &opts).expect("solve");
            let lag = dir.join(end).join("lagrangian/water");
            let bytes = |f: &str| std::fs::read(lag.join(f)).unwrap_or_default();
            let iterations = sum.pressure_solver.map(|s| (s.iterations, s.iterations_v));
            (
                sum.steps,
                [bytes("positions"), bytes("U"), bytes("p"), bytes("kappa")],
                iterations,
            )
        };
        let one = run(1);
        let two = run(2);
        println!(
            "{solver} (shifting {shifting}): steps 1 thread {}, 2 threads {}; solver iterations {:?} / {:?}; positions {} bytes",
            one.0,
            two.0,
            one.2,
            two.2,
            one.1[0].len()
        );
        assert!(one.0 > 10);
        assert_eq!(one.0, two.0);
        assert_eq!(one.2, two.2, "{solver}: iteration counts differ");
        for (k, f) in ["positions", "U", "p", "kappa"].iter().enumerate() {
            assert!(
                one.1[k] == two.1[k],
                "{solver} (shifting {shifting}): {f} differs between 1 and 2 threads"
            );
        }
    }
}

#[test]
fn a_thin_sheet_thrown_at_a_wall_does_not_cross_it_dfsph() {
    // a particle of a sheet 2 Δx thick has 17 fluid neighbours, below the divergence-free solver's
    // 20: before particles touching a wall were always counted, it ran through the boundary
    // particles and the backstop caught 8 of them by t = 0.055 s (the impact, at ~0.042 s).
    // Limitation, not asserted: by 0.1 s the sheet, spread over the wall, reaches the tank's
    // edges, and there 8 particles still cross (the backstop puts them back)
    let (_tmp, dir) = dfsph_wall_case(
        "sheet { type box; min (0.15 0.05 0.05); max (0.17 0.25 0.25); velocity (3 0 0); }",
    );
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.055");
    set_entry(&cd, "writeInterval", "0.055");
    set_entry(&cd, "functions", "{}");
    let sum = solve(&dir);
    let x =
        sphwater::io::foam_fields::read_positions(&dir.join("0.055/lagrangian/water/positions"))
            .expect("positions");
    let max_x = x.iter().map(|p| p.x as f64).fold(f64::MIN, f64::max);
    println!(
        "{} particles, {} steps: wall crossings caught {} (expected 0); largest x {max_x:.4} m (wall at 0.3)",
        sum.particles, sum.steps, sum.wall_crossings
    );
    assert!(sum.particles > 500);
    assert!(max_x > 0.27, "the sheet must have reached the wall");
    assert_eq!(sum.wall_crossings, 0);
}

#[test]
fn an_expanded_sheet_spreading_over_a_wall_is_held_off_it_with_hold_off_walls_dfsph() {
    // the sheet above to 0.1 s: spread over the wall, it is expanded (ρ < ρ0) and its fluid
    // neighbourhood's expansion cancels its approach to the wall in Dρ/Dt, so particles reach
    // the tank's edges through the wall and the backstop puts them back. With `holdOffWalls`
    // the divergence-free solver also drives the wall part to zero: none crosses.
    let run = |hold: bool| {
        let (_tmp, dir) = dfsph_wall_case(
            "sheet { type box; min (0.15 0.05 0.05); max (0.17 0.25 0.25); velocity (3 0 0); }",
        );
        if hold {
            let sd = dir.join("system/sphDict");
            set_entry(&sd, "pressureSolver", "{ type dfsph; holdOffWalls yes; }");
        }
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", "0.1");
        set_entry(&cd, "writeInterval", "0.1");
        set_entry(&cd, "functions", "{}");
        solve(&dir)
    };
    let (off, on) = (run(false), run(true));
    println!(
        "to 0.1 s: wall crossings caught {} without holdOffWalls, {} with it (expected 0), \
         {} and {} steps",
        off.wall_crossings, on.wall_crossings, off.steps, on.steps
    );
    assert!(
        off.wall_crossings > 0,
        "the case must show the crossings the option removes"
    );
    assert_eq!(on.wall_crossings, 0);
}

#[test]
fn a_perturbed_seeding_moves_each_particle_within_its_amplitude() {
    let seeded = |perturbation: Option<&str>| {
        let (_tmp, dir) = copy_case("damBreak");
        if let Some(p) = perturbation {
            set_entry(&dir.join("system/geometryDict"), "perturbation", p);
        }
        let case = Case::open(&dir).expect("case");
        let setup = case.solver_setup();
        (case.initial_particles(&setup), setup.spacing)
    };
    let (plain, dx) = seeded(None);
    let (a, _) = seeded(Some("{ amplitude 1e-3; seed 1; }"));
    let (b, _) = seeded(Some("{ amplitude 1e-3; seed 1; }"));
    let (c, _) = seeded(Some("{ amplitude 1e-3; seed 2; }"));
    assert_eq!(plain.len(), a.len());
    let (mut worst, mut mean) = (0.0f32, 0.0f64);
    for (p, q) in plain.x.iter().zip(&a.x) {
        let d = q - p;
        worst = worst.max(d.amax());
        mean += d.x.abs() as f64;
    }
    mean /= plain.len() as f64;
    let bound = 1e-3 * dx;
    println!(
        "largest offset {:.3e} Δx (bound 1e-3), mean |offset x| {:.3e} Δx (uniform: 5e-4)",
        worst / dx,
        mean / dx as f64
    );
    // (the positions are f32: an offset of 1e-3 Δx is resolved to about 1 %)
    assert!(worst <= bound * 1.01 && worst > 0.9 * bound);
    assert!((mean / (0.5 * bound as f64) - 1.0).abs() < 0.05);
    assert!(a.x == b.x, "one seed, one seeding");
    let moved = a.x.iter().zip(&c.x).filter(|(p, q)| p != q).count();
    println!("seed 1 vs seed 2: {moved} of {} particles differ", a.len());
    assert!(moved > a.len() * 99 / 100);
}

#[test]
fn lone_droplets_thrown_at_a_wall_never_gain_speed_dfsph() {
    // A droplet with few neighbours is corrected by the divergence-free solver once it touches a
    // wall. Its first boundary sample enters at the edge of the support, where the kernel
    // gradient is tiny and the stiffness that stops the approach is huge; warm-started in the
    // next step, with more samples inside, that stiffness threw it off the wall (measured in
    // `cases/damBreakLobovsky`: 1.9 → 17.6 m/s in one step, the time step cut 4×, a pressure
    // spike at every sensor). Deficient neighbourhoods are no longer warm-started; with the
    // warm start this test measured |v|/|v0| = 46.7.
    // (the case's own fluid is not used: the droplets are placed below)
    let (_tmp, dir) = dfsph_wall_case(
        "drop { type box; min (0.1 0.1 0.1); max (0.11 0.11 0.11); velocity (0 0 0); }",
    );
    let sd = dir.join("system/sphDict");
    // the other settings of cases/damBreakLobovsky
    set_entry(&sd, "kernel", "{ type cubicSpline; }");
    set_entry(&sd, "densityDiffusion", "{ type none; }");
    set_entry(&sd, "surfaceTension", "{ type none; }");
    let case = Case::open(&dir).expect("case");
    let setup = case.solver_setup();
    let rho0 = setup.rho0;
    // 64 droplets 3.5 cm apart in the plane 3 cm from the wall x = 0.3 (more than a support,
    // 2 cm, between any two), at lateral offsets that sample the positions relative to the
    // wall's particles, all moving at it at 1 m/s and along it at 2 m/s (they stay apart)
    let mut ps = sphwater::particles::ParticleSet::default();
    let v = Vec3::new(1.0, 1.6, 1.2);
    for a in 0..8 {
        for b in 0..8 {
            let x = Vec3::new(
                0.27,
                0.02 + 0.035 * a as f32 + 0.0019 * b as f32,
                0.02 + 0.035 * b as f32 + 0.0013 * a as f32,
            );
            ps.push(x, v, rho0);
        }
    }
    let n = ps.len();
    let mut stepper = new_stepper(setup, ps);
    stepper.compute();
    let (dt, steps) = (1e-3, 50u64);
    let v0 = v.norm();
    let mut worst = 0.0f32;
    let mut touched = vec![false; n];
    for step in 0..steps {
        stepper
            .advance(dt, step + 1, (step + 1) as f64 * dt)
            .expect("step");
        stepper.compute();
        let p = stepper.particles();
        for (k, v) in p.v.iter().enumerate() {
            let i = p.id[k] as usize;
            worst = worst.max(v.norm() / v0);
            touched[i] |= v.x < 0.5;
        }
    }
    let stopped = touched.iter().filter(|&&t| t).count();
    println!(
        "{n} droplets, {steps} steps of {dt} s: {stopped} slowed by the wall; largest |v|/|v0| {worst:.4} (expected <= 1)"
    );
    assert!(stopped >= n / 2, "the droplets must have reached the wall");
    assert!(
        worst <= 1.001,
        "a droplet gained speed at the wall: |v|/|v0| = {worst}"
    );
    assert_eq!(stepper.wall_crossings(), 0);
}

#[test]
fn a_sliding_layer_keeps_its_depth_with_particle_shifting_dfsph() {
    let depth = |shifting: &str| {
        let (_tmp, dir) = dfsph_box_case(
            "(1 0.3 0.1)",
            "layer { type box; min (0.1 0 0); max (0.5 0.05 0.1); velocity (2 0 0); }",
        );
        let sd = dir.join("system/sphDict");
        set_entry(&sd, "particleShifting", &format!("{{ type {shifting}; }}"));
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", "0.1");
        set_entry(&cd, "writeInterval", "0.1");
        set_entry(&cd, "functions", "{}");
        let sum = solve(&dir);
        let x =
            sphwater::io::foam_fields::read_positions(&dir.join("0.1/lagrangian/water/positions"))
                .expect("positions");
        // the mean height of the particles away from the layer's ends
        let mid: Vec<f64> = x
            .iter()
            .filter(|p| p.x > 0.4 && p.x < 0.6)
            .map(|p| p.y as f64)
            .collect();
        let mean = mid.iter().sum::<f64>() / mid.len() as f64;
        println!(
            "shifting {shifting}: {} particles, {} steps, mean height mid-layer {:.2} mm (seeded at 25.00)",
            sum.particles,
            sum.steps,
            mean * 1e3
        );
        mean
    };
    let (plain, shifted) = (depth("none"), depth("lind2012"));
    let change = shifted / plain - 1.0;
    println!(
        "shifting changes the layer's mean height by {:+.2} % (expected within ±5 %)",
        change * 100.0
    );
    assert!(change.abs() < 0.05);
}
