//! Lab notes on the wall pressure in moving water and on wall friction (issue 24, items 2–3).
//!
//! - A block released in free fall (no initial pressure, no surface tension) touching a slip
//!   wall beside it, or the lid above it: the walls must not hold it. After 0.04 s every layer
//!   (the particles binned by their initial distance to the wall, one spacing per bin) has
//!   fallen at g within 1 %, with WCSPH and with DFSPH. Before the DFSPH wall pressure was
//!   extrapolated from the fluid, the wall layer fell at 0.91 g beside the wall and 0.81 g
//!   under the lid (the particle's own pressure carried hydrostatically to the wall samples).

mod common;
use common::*;
use sphwater::case::Case;
use sphwater::solver::new_stepper;
use sphwater::solver::time_step::land_on;

/// Steps a fresh stepper over `ps` to `end` with the CFL step, landing on `end`.
fn run_to(
    setup: sphwater::solver::Setup,
    ps: sphwater::particles::ParticleSet,
    end: f64,
) -> Box<dyn sphwater::solver::Stepper> {
    let limits = setup.limits;
    let mut s = new_stepper(setup, ps);
    s.compute();
    let (mut t, mut step) = (0.0f64, 0u64);
    while t < end * (1.0 - 1e-9) {
        let (v, a) = s.extremes();
        let (dt, _) = land_on(t, end, limits.stable_dt(v, a));
        step += 1;
        s.advance(dt, step, t + dt).expect("stable");
        t += dt;
        s.compute();
    }
    s
}

/// A case of `cases/damBreak` with Δx = 0.01 m, no surface tension, pressure solver `solver`,
/// in the domain from the origin to `max`, with the fluid entries `fluid`.
fn box_case(solver: &str, max: &str, fluid: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let (tmp, dir) = copy_case("damBreak");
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
    set_entry(&sd, "surfaceTension", "{ type none; }");
    set_solver(&dir, solver);
    // the wall model alone: no wall rule of DFSPH's and no shifting beside the fall
    set_entry(&sd, "pressureSolver", &format!("{{ type {solver}; }}"));
    set_entry(&sd, "particleShifting", "{ type none; }");
    (tmp, dir)
}

/// Steps the case in `dir` to time `end`; returns, per bin of `bin(x0)` (the initial
/// position's bin), the particle count and the mean velocity's component `axis`.
fn run_binned(
    dir: &std::path::Path,
    end: f64,
    axis: usize,
    bin: impl Fn(&sphwater::math::Vec3) -> usize,
) -> Vec<(usize, f64)> {
    let case = Case::open(dir).expect("case");
    let setup = case.solver_setup();
    let ps = case.initial_particles(&setup);
    let first: std::collections::HashMap<u64, usize> = ps
        .id
        .iter()
        .zip(&ps.x)
        .map(|(&id, x)| (id as u64, bin(x)))
        .collect();
    let s = run_to(setup, ps, end);
    let ps = s.particles();
    let nbins = first.values().max().map_or(0, |m| m + 1);
    let mut out = vec![(0usize, 0.0f64); nbins];
    for (id, v) in ps.id.iter().zip(&ps.v) {
        let b = first[&(*id as u64)];
        out[b].0 += 1;
        out[b].1 += v[axis] as f64;
    }
    out.iter().map(|&(n, s)| (n, s / n.max(1) as f64)).collect()
}

/// A particle's bin from its initial position.
type Binning = Box<dyn Fn(&sphwater::math::Vec3) -> usize>;

/// The layers of a block falling beside a wall or under the lid: each falls at g within 1 %.
fn check_free_fall(solver: &str, wall: &str) {
    let (end, g, dx) = (0.04, 9.81, 0.01);
    let (fluid, bin): (&str, Binning) = match wall {
        "side" => (
            "b { type box; min (0 0.25 0.1); max (0.1 0.35 0.2); hydrostatic no; }",
            Box::new(move |x| (x.x as f64 / dx) as usize),
        ),
        _ => (
            "b { type box; min (0.1 0.4 0.1); max (0.2 0.5 0.2); hydrostatic no; }",
            Box::new(move |x| ((0.5 - x.y as f64) / dx) as usize),
        ),
    };
    let (_tmp, dir) = box_case(solver, "(0.3 0.5 0.3)", fluid);
    let layers = run_binned(&dir, end, 1, bin);
    let mut worst: f64 = 0.0;
    for (k, &(n, vy)) in layers.iter().enumerate() {
        let ratio = -vy / (g * end);
        println!(
            "{solver} {wall}: layer {k} ({:.1} Δx from the wall, {n} particles): fell at {ratio:.4} g (tolerance 1 %)",
            k as f64 + 0.5
        );
        worst = worst.max((ratio - 1.0).abs());
    }
    assert!(layers.iter().all(|l| l.0 > 50));
    assert!(
        worst < 0.01,
        "{solver} {wall}: a layer fell {worst:.4} off g"
    );
}

#[test]
fn a_block_falling_beside_a_slip_wall_falls_at_g_wcsph() {
    check_free_fall("wcsph", "side");
}

#[test]
fn a_block_falling_beside_a_slip_wall_falls_at_g_dfsph() {
    check_free_fall("dfsph", "side");
}

#[test]
fn a_block_falling_from_the_lid_falls_at_g_wcsph() {
    check_free_fall("wcsph", "lid");
}

#[test]
fn a_block_falling_from_the_lid_falls_at_g_dfsph() {
    check_free_fall("dfsph", "lid");
}

#[test]
fn dfsph_bounds_the_worst_particles_compression() {
    // cases/damBreak at Δx = 12 mm, DFSPH, to 0.25 s (the surge's impact on the obstacle):
    // with the default maxErrorWorst 1 % no particle ends a converged solve compressed by more
    // than 1 %; with the bound off (100 %) the worst particle is printed for comparison
    let run = |worst: &str| {
        let (_tmp, dir) = copy_case("damBreak");
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", "0.25");
        set_entry(&cd, "writeInterval", "0.25");
        set_entry(&cd, "functions", "{}");
        let sd = dir.join("system/sphDict");
        set_entry(&sd, "particleSpacing", "0.012");
        set_entry(
            &sd,
            "pressureSolver",
            &format!("{{ type dfsph; maxErrorWorst {worst}; }}"),
        );
        let sum = solve(&dir);
        let st = sum.pressure_solver.expect("dfsph statistics");
        let [w, p999, p99] = st.density_error_percentiles_max.map(|e| 100.0 * e);
        println!(
            "maxErrorWorst {worst} %: {} steps, {:.2} density iterations per step, {} not converged; \
             largest over the steps: worst {w:.3} %, 99.9th {p999:.3} %, 99th {p99:.3} %",
            sum.steps,
            st.iterations as f64 / st.steps as f64,
            st.unconverged
        );
        (st, w)
    };
    let (_, off) = run("100");
    let (st, on) = run("1");
    println!("worst particle: {off:.3} % without the bound, {on:.3} % with 1 % (tolerance 1 %)");
    assert_eq!(st.unconverged, 0, "a solve stopped above a tolerance");
    assert!(on <= 1.0);
}

/// Stokes' first problem, in reverse: a layer 10 Δx deep sliding at U over a floor at rest
/// (gravity on, hydrostatic start), ν = 4·10⁻³ m²/s in the fluid (`morris1997`) and at the
/// wall (`noSlip`). Away from the end walls the velocity is `U erf(y / (2 sqrt(ν t)))`, y from
/// the floor's face. Returns the RMS deviation from it over the particles of the central slab
/// below `4 sqrt(ν t)`, as a fraction of U, and the slope of the profile over the first two
/// layers against the exact wall shear rate `U / sqrt(π ν t)` (printed).
fn stokes_profile(solver: &str) -> f64 {
    let (u, nu, end, dx) = (0.1f64, 4e-3f64, 0.02f64, 0.005f64);
    let (_tmp, dir) = box_case(
        solver,
        "(0.4 0.1 0.1)",
        "layer { type box; min (0 0 0); max (0.4 0.05 0.1); velocity (0.1 0 0); hydrostatic yes; }",
    );
    let sd = dir.join("system/sphDict");
    set_entry(&sd, "particleSpacing", &dx.to_string());
    set_entry(
        &sd,
        "viscosity",
        &format!("{{ type morris1997; nu {nu}; }}"),
    );
    set_entry(&sd, "wallFriction", &format!("{{ type noSlip; nu {nu}; }}"));
    let case = Case::open(&dir).expect("case");
    let setup = case.solver_setup();
    let ps = case.initial_particles(&setup);
    let s = run_to(setup, ps, end);
    let ps = s.particles();
    let delta = (nu * end).sqrt();
    let (mut se, mut n) = (0.0f64, 0usize);
    let mut layers = [(0.0f64, 0usize); 2];
    for (x, v) in ps.x.iter().zip(&ps.v) {
        let (px, y, pz) = (x.x as f64, x.y as f64, x.z as f64);
        if !(0.15..0.25).contains(&px) || !(0.03..0.07).contains(&pz) || y > 4.0 * delta {
            continue;
        }
        let want = u * libm_erf(y / (2.0 * delta));
        se += (v.x as f64 - want).powi(2);
        n += 1;
        let l = (y / dx) as usize;
        if l < 2 {
            layers[l].0 += v.x as f64;
            layers[l].1 += 1;
        }
    }
    let rms = (se / n.max(1) as f64).sqrt() / u;
    let (u0, u1) = (
        layers[0].0 / layers[0].1.max(1) as f64,
        layers[1].0 / layers[1].1.max(1) as f64,
    );
    // the shear rate between the first two layers, against erf's slope at their mid-height
    let slope = (u1 - u0) / dx;
    let exact = u / (std::f64::consts::PI.sqrt() * delta) * (-(dx / (2.0 * delta)).powi(2)).exp();
    println!(
        "{solver}: {n} particles below {:.1} mm; RMS deviation from U erf {rms:.4} U (tolerance 0.05); \
         first layers u = {u0:.4}, {u1:.4} m/s (exact {:.4}, {:.4}); shear rate between them {slope:.2} 1/s, exact {exact:.2} 1/s",
        4000.0 * delta,
        u * libm_erf(0.5 * dx / (2.0 * delta)),
        u * libm_erf(1.5 * dx / (2.0 * delta))
    );
    rms
}

/// The error function (Abramowitz & Stegun 7.1.26, |error| ≤ 1.5·10⁻⁷).
fn libm_erf(x: f64) -> f64 {
    let s = x.signum();
    let x = x.abs();
    let t = 1.0 / (1.0 + 0.3275911 * x);
    let p = t
        * (0.254829592
            + t * (-0.284496736 + t * (1.421413741 + t * (-1.453152027 + t * 1.061405429))));
    s * (1.0 - p * (-x * x).exp())
}

#[test]
fn a_layer_sliding_over_a_no_slip_floor_follows_stokes_first_problem() {
    for solver in ["dfsph", "wcsph"] {
        let rms = stokes_profile(solver);
        assert!(rms < 0.05, "{solver}: RMS deviation {rms:.4} U");
    }
}

/// The sheet of [`a_thin_sheet_sliding_on_a_floor_stays_on_it`] after 0.3 s with `solver`:
/// backstop catches, the lowest centre and the lower half's mean height, in Δx.
fn sliding_sheet(solver: &str) -> (u64, f64, f64) {
    let (end, dx) = (0.3, 0.01);
    let (_tmp, dir) = box_case(
        solver,
        "(2 0.2 0.1)",
        "b { type box; min (0 0 0); max (0.5 0.02 0.1); velocity (2 0 0); hydrostatic no; }",
    );
    let case = Case::open(&dir).expect("case");
    let setup = case.solver_setup();
    let ps = case.initial_particles(&setup);
    let n = ps.len();
    let s = run_to(setup, ps, end);
    let mut ys: Vec<f64> = s.particles().x.iter().map(|x| x.y as f64 / dx).collect();
    ys.sort_by(f64::total_cmp);
    let bottom = ys[..n / 2].iter().sum::<f64>() / (n / 2) as f64;
    println!(
        "{solver}: sheet of {n} particles, 2 Δx thick at 2 m/s on a slip floor, after {end} s: \
         {} backstop catches, lowest centre {:.3} Δx above the floor, the lower half's mean \
         {bottom:.3} Δx (0.5 at the start)",
        s.wall_crossings(),
        ys[0]
    );
    (s.wall_crossings(), ys[0], bottom)
}

/// A sheet two particles thick sliding at 2 m/s along a slip floor (the surge tip of a dam
/// break): its particles are expanded, a free surface, so the pressure solve gives them no
/// stiffness and a fit over them alone gives the floor none. Under DFSPH the floor must carry
/// the sheet as it does under WCSPH: no backstop catch, and after 0.3 s the lowest particle
/// centre no more than 0.05 Δx below WCSPH's. Before the floor samples took the hydrostatic rise
/// from the sheet to the sample as their least stiffness, the sheet sank into the floor under
/// DFSPH: lowest centre 0.135 Δx against WCSPH's 0.232 (with the floor 0.241; the tolerance was
/// set after these three runs).
#[test]
fn a_thin_sheet_sliding_on_a_floor_stays_on_it() {
    let (_, want, _) = sliding_sheet("wcsph");
    let (caught, got, _) = sliding_sheet("dfsph");
    println!(
        "lowest centre: dfsph {got:.3} Δx, wcsph {want:.3} Δx (dfsph at most 0.05 Δx lower); \
         {caught} catches (expected 0)"
    );
    assert_eq!(caught, 0);
    assert!(got > want - 0.05);
}
