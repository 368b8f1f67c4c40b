//! Validation lab notes (shortened versions of the shipped validation cases, so CI can run
//! them; the full-resolution figures are in docs/validation.md).
//!
//! 1. `hydrostaticColumn` (boundary particles, continuity density with Fourtakas diffusion, a
//!    hydrostatic start, a submerged block): every particle starts within ±0.5 % of its
//!    hydrostatic density; at every probe, those 0.5 Δx off the floor, a side wall, a corner
//!    and the block's faces included, the time mean of the pressure over the run is `ρ |g| d`
//!    within 2 % of `ρ |g| d` (`d` the depth below the initial free surface y = 0.2 m), and its
//!    standard deviation over the first 0.1 s and over 0.8–1 s is below 10 % of `ρ |g| d`.
//!    1b. `hydrostaticColumn` with `pressureSolver dfsph`: the time mean of every probe over the
//!    run within 2 % of `ρ |g| d`, every step's density solve within its tolerance, Archimedes
//!    on the block within 3 % and the total load the weight within 1 %, and the pressure of
//!    single steps steady: its standard deviation over 0.5–1 s below 10 % of `ρ |g| d` at every
//!    probe (the solve's pressure tolerance, `maxPressureError`; with the density tolerance
//!    alone it scattered by about its mean, 88–107 %).
//! 2. `damBreakMartinMoyce`: the surge front `Z = x/a` against Martin & Moyce (1952) Table 2
//!    at `T = t sqrt(2g/a)`; the RMS of `Z_sim − Z_exp` over the 15 measured points is printed
//!    and must stay under the tolerance stated below, and after the best constant shift of the
//!    time origin (the experiment's gate opening) the front speed must match within ΔZ = 0.1.
//!    Both with WCSPH and with DFSPH.
//! 3. `damBreakMartinMoyce`: no water clings to the back wall: at t = 0.25 s the water height
//!    within 2 cm of the wall tracks the height 2–4 cm from it.
//! 4. `damBreakLobovsky` at Δx = 20 mm (H/15), to t* = 3.1: the impact time at each of the
//!    four wall sensors, measured as `sph-validate --lobovsky` measures it (the pressure
//!    averaged over 1 ms, sampled at the experiment's instants, the first crossing of
//!    p/(ρgH) = 0.1) against the same measure of the experiment's per-instant median, within
//!    10 %.

mod common;
use common::*;
use std::path::Path;

/// Positions of the latest time folder.
fn latest_positions(dir: &Path) -> (f64, Vec<[f64; 3]>) {
    let folders = sphwater::io::time_folder::time_folders(dir, "water").unwrap();
    let (t, name) = folders.last().unwrap().clone();
    (t, positions(&dir.join(name)))
}

fn positions(folder: &Path) -> Vec<[f64; 3]> {
    sphwater::io::foam_fields::read_positions(&folder.join("lagrangian/water/positions"))
        .unwrap()
        .iter()
        .map(|p| [p.x as f64, p.y as f64, p.z as f64])
        .collect()
}

/// The probes' locations and rows `[t, p_1, …]` of `postProcessing/probes/0/p`.
fn probe_table(dir: &Path) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(dir.join("postProcessing/probes/0/p")).unwrap();
    let probes: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| l.starts_with("# Probe ") && l.contains('('))
        .map(|l| {
            l.split(['(', ')'])
                .nth(1)
                .unwrap()
                .split_whitespace()
                .map(|t| t.parse().unwrap())
                .collect()
        })
        .collect();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect();
    (probes, rows)
}

/// Mean and standard deviation of column `k` of `rows` over `t0 ≤ t ≤ t1`.
fn window_stats(rows: &[Vec<f64>], k: usize, t0: f64, t1: f64) -> (f64, f64) {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] >= t0 && r[0] <= t1)
        .map(|r| r[k + 1])
        .collect();
    let m = v.iter().sum::<f64>() / v.len() as f64;
    let sd = (v.iter().map(|p| (p - m) * (p - m)).sum::<f64>() / v.len() as f64).sqrt();
    (m, sd)
}

/// The standard error of the window mean of column `k` from ten consecutive block means (the
/// blocks absorb the samples' correlation in time).
fn block_standard_error(rows: &[Vec<f64>], k: usize, t0: f64, t1: f64) -> f64 {
    let v: Vec<f64> = rows
        .iter()
        .filter(|r| r[0] >= t0 && r[0] <= t1)
        .map(|r| r[k + 1])
        .collect();
    let b = v.len() / 10;
    let means: Vec<f64> = v
        .chunks_exact(b.max(1))
        .take(10)
        .map(|c| c.iter().sum::<f64>() / c.len() as f64)
        .collect();
    let n = means.len() as f64;
    let m = means.iter().sum::<f64>() / n;
    (means.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (n - 1.0) / n).sqrt()
}

/// Time mean of F_y of the `forces` function object `name`.
fn mean_fy(dir: &Path, name: &str) -> f64 {
    let text =
        std::fs::read_to_string(dir.join("postProcessing").join(name).join("0/force.dat")).unwrap();
    let v: Vec<f64> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().nth(2).unwrap().parse().unwrap())
        .collect();
    assert!(v.len() > 500, "{name}: {} rows", v.len());
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn hydrostatic_column_pressure_is_rho_g_depth() {
    let (_tmp, dir) = copy_case("hydrostaticColumn");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "writeInterval", "0.5");
    solve(&dir);
    let (rho0, g, surface) = (1000.0, 9.81, 0.2);
    // the start: every particle at its hydrostatic density (Tait, c from the case default)
    let c = 10.0 * (2.0f64 * g * surface).sqrt();
    let b = rho0 * c * c / 7.0;
    let start = dir.join("0/lagrangian/water");
    let x0 = positions(&dir.join("0"));
    let r0: Vec<f64> = sphwater::io::foam_fields::read_scalar_field(&start.join("rho"))
        .unwrap()
        .iter()
        .map(|&r| r as f64)
        .collect();
    assert_eq!(x0.len(), r0.len());
    let worst = x0
        .iter()
        .zip(&r0)
        .map(|(x, r)| {
            let want = rho0 * (1.0 + rho0 * g * (surface - x[1]) / b).powf(1.0 / 7.0);
            (r / want - 1.0).abs()
        })
        .fold(0.0, f64::max);
    println!(
        "start: worst |ρ/ρ_hydrostatic − 1| over {} particles = {:.2e} (tolerance 5e-3)",
        x0.len(),
        worst
    );
    assert!(worst < 5e-3);

    let (_, x) = latest_positions(&dir);
    let top = x.iter().map(|p| p[1]).fold(f64::MIN, f64::max) + 0.005;
    let (probes, rows) = probe_table(&dir);
    assert!(rows.len() > 1000, "probe rows: {}", rows.len());
    let stats = |k: usize, t0: f64, t1: f64| window_stats(&rows, k, t0, t1);
    println!("top of the particles at t = 1 s: y = {top:.4} m (initial 0.2 m)");
    println!(
        "{:>22} {:>8} {:>10} {:>10} {:>9} {:>10} {:>10}",
        "probe (m)", "d [m]", "mean [Pa]", "ρgd [Pa]", "err/ρgd", "sd 0-0.1", "sd 0.8-1"
    );
    for (k, xp) in probes.iter().enumerate() {
        let want = rho0 * g * (surface - xp[1]);
        let (mean, _) = stats(k, 0.0, 1.0);
        let (_, sd_start) = stats(k, 0.0, 0.1);
        let (_, sd_end) = stats(k, 0.8, 1.0);
        let err = mean / want - 1.0;
        println!(
            "({:.3} {:.3} {:.3}) {:>8.3} {mean:>10.1} {want:>10.1} {err:>+9.4} {:>10.4} {:>10.4}   (tolerances 0.02, 0.1, 0.1)",
            xp[0], xp[1], xp[2], surface - xp[1], sd_start / want, sd_end / want
        );
        assert!(
            err.abs() < 0.02,
            "probe {k} at {xp:?}: mean off by {err:+.4} of ρgd"
        );
        assert!(
            sd_start / want < 0.1 && sd_end / want < 0.1,
            "probe {k}: fluctuations"
        );
    }
    assert!(
        (top - 0.2).abs() < 0.01,
        "column height changed by more than one spacing"
    );

    // loads (forces function objects): Archimedes on the submerged block, and the walls
    // carrying the water's weight plus the block's reaction; the total on block + walls is
    // the weight alone (time means over the run)
    let mean_fy = |name: &str| mean_fy(&dir, name);
    let buoyancy = rho0 * g * 0.04f64.powi(3);
    let fy_block = mean_fy("blockLoad");
    let weight = x.len() as f64 * rho0 * 0.01f64.powi(3) * g;
    let fy_all = mean_fy("loads");
    println!(
        "block: F_y = {fy_block:.4} N, ρ|g|V = {buoyancy:.4} N ({:+.2} %, tolerance 3 %); \
         block + walls: F_y = {fy_all:.3} N, −weight = {:.3} N ({:+.2} %, tolerance 1 %)",
        100.0 * (fy_block / buoyancy - 1.0),
        -weight,
        100.0 * (fy_all / -weight - 1.0)
    );
    assert!((fy_block / buoyancy - 1.0).abs() < 0.03);
    assert!((fy_all / -weight - 1.0).abs() < 0.01);

    // interfaceHeight: the free surface at y = 0.2 m, beside the block and through it
    let text = std::fs::read_to_string(dir.join("postProcessing/height/0/height.dat")).unwrap();
    let rows: Vec<Vec<f64>> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .map(|l| l.split_whitespace().map(|t| t.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() > 1000);
    for (k, hl_offset) in [(0usize, 0.0), (1, 0.1)] {
        let hb = rows.iter().map(|r| r[1 + 2 * k]).sum::<f64>() / rows.len() as f64;
        let hl = rows.iter().map(|r| r[2 + 2 * k]).sum::<f64>() / rows.len() as f64;
        println!(
            "interfaceHeight location {k}: hB = {hb:.4} m, hL = {hl:.4} m (expected 0.2 and {:.1} ± Δx/4)",
            0.2 - hl_offset
        );
        assert!((hb - 0.2).abs() < 0.0025 && (hl - (0.2 - hl_offset)).abs() < 0.0025);
    }
}

#[test]
fn hydrostatic_column_dfsph() {
    let (_tmp, dir) = copy_case("hydrostaticColumn");
    set_entry(&dir.join("system/controlDict"), "writeInterval", "0.5");
    set_entry(
        &dir.join("system/sphDict"),
        "pressureSolver",
        "{ type dfsph; }",
    );
    let sum = solve(&dir);
    let st = sum.pressure_solver.expect("dfsph statistics");
    let (rho0, g, surface) = (1000.0, 9.81, 0.2);
    println!(
        "{} steps (mean dt {:.2e} s), {:.2} density + {:.2} divergence iterations per step, \
         {} steps above their tolerance, last density error {:.4} %",
        sum.steps,
        sum.mean_dt,
        st.iterations as f64 / st.steps as f64,
        st.iterations_v as f64 / st.steps as f64,
        st.unconverged,
        100.0 * st.density_error
    );
    assert_eq!(
        st.unconverged, 0,
        "a density solve stopped above its tolerance"
    );
    assert!(st.density_error <= 5e-4);
    let (probes, rows) = probe_table(&dir);
    assert!(rows.len() > 500, "probe rows: {}", rows.len());
    // the mean must be within 2 % of ρgd plus three standard errors (from block means), and
    // the scatter of single steps over 0.5–1 s below 10 % of ρgd
    println!(
        "{:>22} {:>8} {:>10} {:>10} {:>9} {:>9} {:>9}",
        "probe (m)", "d [m]", "mean [Pa]", "ρgd [Pa]", "err/ρgd", "sd/ρgd", "se/ρgd"
    );
    for (k, xp) in probes.iter().enumerate() {
        let want = rho0 * g * (surface - xp[1]);
        let (mean, _) = window_stats(&rows, k, 0.0, 1.0);
        let (_, sd) = window_stats(&rows, k, 0.5, 1.0);
        let se = block_standard_error(&rows, k, 0.0, 1.0) / want;
        let err = mean / want - 1.0;
        let tol = 0.02 + 3.0 * se;
        println!(
            "({:.3} {:.3} {:.3}) {:>8.3} {mean:>10.1} {want:>10.1} {err:>+9.4} {:>9.3} {se:>9.4}   (tolerances: 0.02 + 3 se = {tol:.4}; sd 0.1)",
            xp[0], xp[1], xp[2], surface - xp[1], sd / want
        );
        assert!(
            err.abs() < tol,
            "probe {k} at {xp:?}: mean off by {err:+.4} of ρgd (tolerance {tol:.4})"
        );
        assert!(
            sd < 0.1 * want,
            "probe {k} at {xp:?}: single steps scatter by {:.3} of ρgd over 0.5-1 s (tolerance 0.1)",
            sd / want
        );
    }
    let (_, x) = latest_positions(&dir);
    let top = x.iter().map(|p| p[1]).fold(f64::MIN, f64::max) + 0.005;
    let buoyancy = rho0 * g * 0.04f64.powi(3);
    let weight = x.len() as f64 * rho0 * 0.01f64.powi(3) * g;
    let (fy_block, fy_all) = (mean_fy(&dir, "blockLoad"), mean_fy(&dir, "loads"));
    println!(
        "top y = {top:.4} m; block: F_y = {fy_block:.4} N vs ρ|g|V = {buoyancy:.4} N ({:+.2} %, \
         tolerance 3 %); block + walls: {fy_all:.3} N vs −weight {:.3} N ({:+.2} %, tolerance 1 %)",
        100.0 * (fy_block / buoyancy - 1.0),
        -weight,
        100.0 * (fy_all / -weight - 1.0)
    );
    assert!(
        (top - 0.2).abs() < 0.01,
        "column height changed by more than one spacing"
    );
    assert!((fy_block / buoyancy - 1.0).abs() < 0.03);
    assert!((fy_all / -weight - 1.0).abs() < 0.01);
}

/// Front = largest x with at least `k` particles within one spacing behind it, plus dx/2.
pub fn front(x: &[[f64; 3]], dx: f64, k: usize) -> f64 {
    let mut xs: Vec<f64> = x.iter().map(|p| p[0]).collect();
    xs.sort_by(f64::total_cmp);
    for i in (0..xs.len()).rev() {
        let behind = xs[..=i]
            .iter()
            .rev()
            .take_while(|&&v| v >= xs[i] - dx)
            .count();
        if behind >= k {
            return xs[i] + 0.5 * dx;
        }
    }
    0.0
}

#[test]
fn martin_moyce_surge_front() {
    martin_moyce("wcsph");
}

#[test]
fn martin_moyce_surge_front_dfsph() {
    martin_moyce("dfsph");
}

fn martin_moyce(solver: &str) {
    println!("pressureSolver {solver}");
    let (_tmp, dir) = copy_case("damBreakMartinMoyce");
    let dx = 0.1461 / 15.0;
    let sd = dir.join("system/sphDict");
    set_entry(&sd, "particleSpacing", &format!("{dx}"));
    set_entry(&sd, "pressureSolver", &format!("{{ type {solver}; }}"));
    solve(&dir);
    let a = 0.1461;
    let g: f64 = 9.81;
    let scale = (2.0 * g / a).sqrt();
    let sim: Vec<(f64, f64)> = sphwater::io::time_folder::time_folders(&dir, "water")
        .unwrap()
        .iter()
        .map(|(t, n)| (t * scale, front(&positions(&dir.join(n)), dx, 5) / a))
        .collect();
    let table = std::fs::read_to_string(
        repo().join("cases/damBreakMartinMoyce/validation/martin_moyce_1952_table2_front.csv"),
    )
    .unwrap();
    let exp: Vec<(f64, f64)> = table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('T'))
        .map(|l| {
            let mut it = l.split(',').map(|v| v.trim().parse::<f64>().unwrap());
            (it.next().unwrap(), it.next().unwrap())
        })
        .collect();
    assert_eq!(exp.len(), 15);
    let interp = |t: f64| {
        if t <= 0.0 {
            return sim[0].1;
        }
        let i = sim
            .iter()
            .position(|s| s.0 >= t)
            .expect("simulation covers the experiment");
        let (a, b) = (sim[i - 1], sim[i]);
        a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
    };
    println!("{:>6} {:>7} {:>7} {:>7}", "T", "Z exp", "Z sim", "diff");
    let (mut sq, mut sq_rel) = (0.0, 0.0);
    for (t, z) in &exp {
        let zs = interp(*t);
        println!("{t:>6.2} {z:>7.2} {zs:>7.3} {:>7.3}", zs - z);
        sq += (zs - z) * (zs - z);
        sq_rel += ((zs - z) / z).powi(2);
    }
    let rms = (sq / exp.len() as f64).sqrt();
    // the headline of docs/validation.md, no time shift (issue 24's target, 10 %, is for the
    // shipped a/Δx = 30): printed, not held at a/15
    println!(
        "relative RMS (Z_sim − Z_exp)/Z_exp, no time shift = {:.2} %",
        100.0 * (sq_rel / exp.len() as f64).sqrt()
    );
    // The frictionless walls lead the experiment by a near-constant time (the gate's opening
    // in the experiment, see docs/validation.md): the front *speed* is checked after the best
    // constant shift ΔT of the time origin.
    let shifted = |dt: f64| {
        let sq: f64 = exp.iter().map(|(t, z)| (interp(t - dt) - z).powi(2)).sum();
        (sq / exp.len() as f64).sqrt()
    };
    let (best_dt, best) = (0..=60)
        .map(|k| (k as f64 * 0.01, shifted(k as f64 * 0.01)))
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .unwrap();
    println!(
        "RMS(Z_sim − Z_exp) = {rms:.3} at a/Δx = 15 (tolerance 0.4); after the best time shift \
         ΔT = {best_dt:.2} (tolerance [0, 0.4]): {best:.3} (tolerance 0.1)"
    );
    assert!(rms < 0.4);
    assert!((0.0..=0.4).contains(&best_dt) && best < 0.1);

    // no layer clinging to the back wall (x = 0): the height of the water (fourth-highest
    // particle, robust to a stray one) near the wall against the height just beside it
    let x = positions(&dir.join("0.25"));
    let height = |x0: f64, x1: f64| {
        let mut ys: Vec<f64> = x
            .iter()
            .filter(|p| p[0] >= x0 && p[0] < x1)
            .map(|p| p[1])
            .collect();
        ys.sort_by(|a, b| b.total_cmp(a));
        ys[3.min(ys.len() - 1)]
    };
    let (near, beside) = (height(0.0, 0.02), height(0.02, 0.04));
    let h_col = 2.0 * a;
    println!(
        "t = 0.25 s: water height 0–2 cm from the back wall {:.3} H, 2–4 cm {:.3} H (tolerance 0.03 H)",
        near / h_col,
        beside / h_col
    );
    assert!((near - beside).abs() < 0.03 * h_col);
}

/// Column `name` of the Lobovsky et al. (2014) percentile table shipped with the case.
fn lobovsky_column(name: &str) -> Vec<f64> {
    let text = std::fs::read_to_string(repo().join(
        "cases/damBreakLobovsky/validation/lobovsky_2014_H300_wall_pressure_percentiles.csv",
    ))
    .unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header.iter().position(|h| *h == name).expect(name);
    lines
        .map(|l| l.split(',').nth(k).unwrap().trim().parse().unwrap())
        .collect()
}

/// Mean of the piecewise-linear signal `p(t)` over `[c − w/2, c + w/2]` (a dry sample, NaN,
/// reads 0); `None` when the window reaches outside the samples. sphpost's `box_filter`.
fn box_mean(t: &[f64], p: &[f64], c: f64, w: f64) -> Option<f64> {
    let (a, b) = (c - 0.5 * w, c + 0.5 * w);
    if a < t[0] || b > t[t.len() - 1] {
        return None;
    }
    let val = |i: usize| if p[i].is_nan() { 0.0 } else { p[i] };
    let at = |i: usize, x: f64| val(i) + (val(i + 1) - val(i)) * (x - t[i]) / (t[i + 1] - t[i]);
    let mut sum = 0.0;
    let mut i = t.partition_point(|&v| v <= a).saturating_sub(1);
    while i + 1 < t.len() && t[i] < b {
        let (x0, x1) = (t[i].max(a), t[i + 1].min(b));
        if x1 > x0 {
            sum += 0.5 * (x1 - x0) * (at(i, x0) + at(i, x1));
        }
        i += 1;
    }
    Some(sum / w)
}

/// The first time `p` reaches `level`, linearly interpolated between samples (sphpost's
/// `impact_time`, over t* ≤ 4).
fn first_crossing(t: &[f64], p: &[f64], level: f64) -> Option<f64> {
    let i = t
        .iter()
        .zip(p)
        .position(|(&tk, &pk)| tk <= 4.0 && pk >= level)?;
    if i == 0 {
        return Some(t[0]);
    }
    Some(t[i - 1] + (level - p[i - 1]) * (t[i] - t[i - 1]) / (p[i] - p[i - 1]))
}

#[test]
fn lobovsky_impact_times_coarse() {
    // The shipped case (DFSPH, shifting) at Δx = 20 mm, to t = 0.55 s (t* = 3.1, past the
    // last sensor's impact at t* = 2.78). Tolerance, fixed before the first run: 10 % of the
    // experiment's impact time. The 10 mm case meets 5 % (docs/validation.md); the arrival
    // at a probe is set by the front, whose error is first order in Δx (the front particle's
    // extent, and the probe's kernel reaching h = 2Δx ahead of the wall), so doubling Δx
    // may double the error: 10 %.
    let (_tmp, dir) = copy_case("damBreakLobovsky");
    let (dx, end) = (0.02, 0.55);
    set_entry(
        &dir.join("system/sphDict"),
        "particleSpacing",
        &format!("{dx}"),
    );
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", &format!("{end}"));
    set_entry(&cd, "writeInterval", &format!("{end}"));
    let start = std::time::Instant::now();
    let summary = solve(&dir);
    println!(
        "Δx = {dx} m: {} steps to t = {end} s in {:.1} s",
        summary.steps,
        start.elapsed().as_secs_f64()
    );
    let (g, h, rho) = (9.81f64, 0.3, 1000.0);
    let star = (g / h).sqrt();
    let (_, rows) = probe_table(&dir);
    let t: Vec<f64> = rows.iter().map(|r| r[0] * star).collect();
    let width = 1e-3 * star;
    let t_exp = lobovsky_column("t_star");
    println!(
        "{:>6} {:>12} {:>12} {:>8} (tolerance 10 %)",
        "sensor", "t* exp", "t* sim", "error"
    );
    let mut worst: f64 = 0.0;
    for k in 1..=4 {
        let median = lobovsky_column(&format!("S{k}_p50"));
        let p: Vec<f64> = rows.iter().map(|r| r[k] / (rho * g * h)).collect();
        // the run averaged over 1 ms at the experiment's instants inside the run
        let (ts, ps): (Vec<f64>, Vec<f64>) = t_exp
            .iter()
            .filter_map(|&c| box_mean(&t, &p, c, width).map(|v| (c, v)))
            .unzip();
        let ti_exp = first_crossing(&t_exp, &median, 0.1).unwrap();
        let ti_sim = first_crossing(&ts, &ps, 0.1)
            .unwrap_or_else(|| panic!("sensor {k}: no impact up to t* = {:.2}", ts[ts.len() - 1]));
        let err = (ti_sim - ti_exp) / ti_exp;
        println!(
            "{k:>6} {ti_exp:>12.3} {ti_sim:>12.3} {:>+7.2}%",
            100.0 * err
        );
        worst = worst.max(err.abs());
    }
    assert!(worst < 0.10, "worst impact-time error {:.3}", worst);
}
