//! Lab notes on `viscosity morris1997` (Morris, Fox & Zhu 1997, eq. 8).
//!
//! The decay of a shear wave `u_x = U cos(k z)`, `k = 2π/L`, in a closed box filled with fluid,
//! without gravity: the Navier–Stokes solution is `U(t) = U0 exp(−ν k² t)` (the flow is
//! divergence-free and its advection vanishes, so the pressure stays uniform). The box is
//! L = 40 Δx tall (one wavelength), 28 Δx wide each way, and its walls reflect particles
//! (`boundary elastic`), so the fluid–fluid viscosity acts alone. A wall truncates the
//! neighbourhoods next to it, which makes it a slip wall (∂u/∂z = 0), so the wave has its
//! antinodes there: with `sin(k z)` (u = 0 at the walls) the truncated sums push the wall
//! layers towards ∂u/∂z = 0 and the fitted amplitude was 6 % high at 0.7 U0. Next to the side
//! walls ∂²u/∂z² comes out low and that error spreads by √(ν t) (≈ 4.6 Δx at 0.7 U0), so the
//! amplitude is fitted over the particles at least 8 Δx from the side walls and 2 h from the
//! floor and the lid. ν is large (Re = U L/ν ≈ 10⁻³), so the viscous limit sets the step and
//! the run is 116 steps. The kernel is `cubicSpline`: eq. 8 estimates ν M ∇²v, with M the
//! kernel gradient's second moment on the lattice (docs/methods.md, "kernel moments": 1.020
//! for the cubic spline at h = 2Δx, 0.947 for the spiky gradient of `muller2003`, with which
//! the measured acceleration is 6.1 % low).
//!
//! - Before the first step the fitted viscous acceleration of the interior particles is
//!   −ν k² U0 cos(k z) within 2 % (measured +1.1 %).
//! - The amplitude follows exp(−ν k² t) within 2 % until it has decayed to 0.7 U0: WCSPH within
//!   0.4 %, DFSPH (`pressureSolver dfsph`, its divergence solve included) within 1.8 %.
//! - With Morris et al.'s limit on h instead of ℓ = h/2 (0.125 h²/ν, 4× longer steps) the wave
//!   grows without bound within 30 steps; `morris1997` imposes 0.125 ℓ²/ν.

mod common;
use common::*;
use sphwater::case::Case;
use sphwater::math::{Real, Vec3};
use sphwater::particles::ParticleSet;
use sphwater::solver::{new_stepper, Setup, Stepper};
use std::f64::consts::PI;

const DX: f64 = 0.01;
/// Box: 28 × 28 × 40 Δx (x × y × z), one wavelength in z.
const NX: usize = 28;
const NY: usize = 28;
const NZ: usize = 40;
/// The amplitude the run decays to, U/U0.
const END_RATIO: f64 = 0.7;
/// The fit's distance from the side walls (x, y) \[m\]: their truncated neighbourhoods
/// underestimate ∂²u/∂z², and the slower decay they cause spreads by √(ν t) ≈ 0.046 m.
const SIDE_MARGIN: f64 = 0.08;
const NU: f64 = 1.0;
const U0: f64 = 1e-3;

fn shear_case(solver: &str) -> (tempfile::TempDir, Case) {
    let (tmp, dir) = copy_case("damBreak");
    set_entry(&dir.join("constant/g"), "value", "(0 0 0)");
    let (lx, ly, lz) = (NX as f64 * DX, NY as f64 * DX, NZ as f64 * DX);
    std::fs::write(
        dir.join("system/geometryDict"),
        format!(
            "FoamFile {{ version 2.0; format ascii; class dictionary; object geometryDict; }}\n\
             domain {{ min (0 0 0); max ({lx} {ly} {lz}); }}\n\
             fluid {{ all {{ type box; min (0 0 0); max ({lx} {ly} {lz}); }} }}\n"
        ),
    )
    .unwrap();
    let sd = dir.join("system/sphDict");
    set_entry(&sd, "particleSpacing", &format!("{DX}"));
    set_solver(&dir, solver);
    // the solver alone: no wall rule of DFSPH's and no shifting beside the viscous decay
    set_entry(&sd, "pressureSolver", &format!("{{ type {solver}; }}"));
    set_entry(&sd, "particleShifting", "{ type none; }");
    set_entry(
        &sd,
        "viscosity",
        &format!("{{ type morris1997; nu {NU}; }}"),
    );
    set_entry(&sd, "surfaceTension", "{ type none; }");
    set_entry(&sd, "boundary", "{ type elastic; }");
    set_entry(&sd, "kernel", "{ type cubicSpline; }");
    set_entry(
        &sd,
        "equationOfState",
        "{ type tait; gamma 7; soundSpeed 10; }",
    );
    if solver == "dfsph" {
        set_entry(&sd, "densityDiffusion", "{ type none; }");
    }
    let case = Case::open(&dir).expect("case");
    (tmp, case)
}

/// The lattice filling the box, at rest density, with the shear wave of amplitude `u0`.
fn lattice(setup: &Setup, u0: f64) -> ParticleSet {
    let mut ps = ParticleSet::default();
    let k = 2.0 * PI / (NZ as f64 * DX);
    for a in 0..NX {
        for b in 0..NY {
            for c in 0..NZ {
                let x = Vec3::new(a as Real + 0.5, b as Real + 0.5, c as Real + 0.5) * DX as Real;
                let u = u0 * (k * x.z as f64).cos();
                ps.push(x, Vec3::new(u as Real, 0.0, 0.0), setup.rho0);
            }
        }
    }
    ps
}

/// The least-squares amplitude of `f(x)` along `cos(k z)` over the interior particles
/// (at least [`SIDE_MARGIN`] from the side walls and `margin` from the floor and the lid).
fn fit(xs: &[Vec3], f: impl Fn(usize) -> f64, margin: f64) -> f64 {
    let k = 2.0 * PI / (NZ as f64 * DX);
    let hi = [NX as f64 * DX, NY as f64 * DX, NZ as f64 * DX];
    let (mut num, mut den) = (0.0, 0.0);
    for (i, x) in xs.iter().enumerate() {
        let x = [x.x as f64, x.y as f64, x.z as f64];
        let m = [SIDE_MARGIN, SIDE_MARGIN, margin];
        if (0..3).any(|q| x[q] < m[q] || x[q] > hi[q] - m[q]) {
            continue;
        }
        let s = (k * x[2]).cos();
        num += f(i) * s;
        den += s * s;
    }
    num / den
}

/// Runs the shear wave under `solver` until it has decayed to [`END_RATIO`]; returns the largest relative
/// deviation of the fitted amplitude from the analytic one (and prints the table).
fn decay(solver: &str) -> f64 {
    let (_tmp, case) = shear_case(solver);
    let setup = case.solver_setup();
    let h = setup.h as f64;
    let margin = 2.0 * h;
    let k = 2.0 * PI / (NZ as f64 * DX);
    let rate = NU * k * k;
    let mut s: Box<dyn Stepper> = new_stepper(setup.clone(), lattice(&setup, U0));
    s.compute();
    let ps = s.particles();
    let acc = fit(&ps.x, |i| s.accelerations()[i].x as f64, margin);
    let acc_expected = -rate * U0;
    println!(
        "{solver}: viscous acceleration amplitude {acc:.5e} m/s², analytic −ν k² U0 = {acc_expected:.5e} ({:+.2} %)",
        100.0 * (acc / acc_expected - 1.0)
    );
    assert!(
        (acc / acc_expected - 1.0).abs() < 0.02,
        "{solver}: viscous acceleration off by more than 2 %"
    );
    let (mut t, mut step, mut worst) = (0.0f64, 0u64, 0.0f64);
    let t_end = -END_RATIO.ln() / rate;
    let mut next_print = 0.0;
    println!("{solver}:   t [s]    U/U0 measured   exp(−νk²t)   deviation");
    while t < t_end {
        let (vmax, amax) = s.extremes();
        let dt = setup.limits.stable_dt(vmax, amax).min(t_end - t);
        s.advance(dt, step, t).expect("stable");
        t += dt;
        step += 1;
        s.compute();
        let ps = s.particles();
        let u = fit(&ps.x, |i| ps.v[i].x as f64, margin) / U0;
        let exact = (-rate * t).exp();
        let dev = u / exact - 1.0;
        worst = worst.max(dev.abs());
        if t >= next_print || t >= t_end {
            println!(
                "{solver}: {t:8.5}   {u:13.5}   {exact:10.5}   {:+8.2} %",
                100.0 * dev
            );
            next_print += t_end / 8.0;
        }
    }
    println!(
        "{solver}: {step} steps to t = {t:.4} s; largest deviation {:.2} %",
        100.0 * worst
    );
    worst
}

#[test]
fn shear_wave_decays_at_the_viscous_rate_wcsph() {
    let worst = decay("wcsph");
    assert!(
        worst < 0.02,
        "WCSPH: deviation {:.2} % ≥ 2 %",
        100.0 * worst
    );
}

#[test]
fn shear_wave_decays_at_the_viscous_rate_dfsph() {
    let worst = decay("dfsph");
    assert!(
        worst < 0.02,
        "DFSPH: deviation {:.2} % ≥ 2 %",
        100.0 * worst
    );
}

/// Like every method that takes `nu` by default: `constant/physicalProperties` `nu` acts when
/// sphDict leaves it out (and sets the step limit 0.125 ℓ²/ν), and earns a warning when
/// sphDict sets its own.
#[test]
fn nu_of_physical_properties_acts_or_is_reported() {
    for (own, warned) in [(false, false), (true, true)] {
        let (_tmp, dir) = copy_case("damBreak");
        set_entry(&dir.join("constant/physicalProperties"), "nu", "2e-06");
        let visc = if own {
            "{ type morris1997; nu 1e-05; }"
        } else {
            "{ type morris1997; }"
        };
        set_entry(&dir.join("system/sphDict"), "viscosity", visc);
        let case = Case::open(&dir).expect("case");
        let text: Vec<String> = case.warnings.iter().map(|w| w.to_string()).collect();
        let hit = text
            .iter()
            .any(|w| w.contains("nu is ignored: viscosity morris1997 sets its own nu"));
        let nu = if own { 1e-5 } else { 2e-6 };
        let step_nu = case.solver_setup().limits.nu;
        println!(
            "sphDict {visc}: step ν = {step_nu:e} m²/s (expected 4 × {nu:e}), warnings {text:?}"
        );
        assert_eq!(hit, warned);
        assert!((step_nu - 4.0 * nu).abs() < 1e-12);
    }
}
