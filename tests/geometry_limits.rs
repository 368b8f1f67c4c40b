//! Lab notes on geometry that reaches past the domain (Reliability v3, item 10).
//!
//! A hydrostatic fluid block taller than the domain is seeded inside the domain only, so its
//! free surface is the domain's top: the deepest particle's pressure is ρ|g| times the seeded
//! depth, within the lattice's half spacing. Before, the column kept its unclipped top as the
//! free surface: a block 1 m tall in damBreak's 0.584 m tank started at ρ|g| · 1 m at the floor
//! (and a block 10⁶ m tall at ≈10¹⁰ Pa, with a time step of 1.8·10⁻⁷ s).

mod common;
use common::*;
use sphwater::case::Case;

#[test]
fn a_fluid_block_taller_than_the_domain_starts_hydrostatic_below_the_domain_top() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    let gd = dir.join("system/geometryDict");
    set_entry(
        &gd,
        "fluid",
        "{ column { type box; min (0 0 0); max (0.1461 1.0 $depth); velocity (0 0 0); } }",
    );
    let case = Case::open(&dir).unwrap_or_else(|e| panic!("{e}"));
    let setup = case.solver_setup();
    let ps = case.initial_particles(&setup);
    let (rho0, g) = (setup.rho0 as f64, setup.g.norm() as f64);
    let top = ps.x.iter().map(|x| x.y as f64).fold(f64::MIN, f64::max);
    let bottom = ps.x.iter().map(|x| x.y as f64).fold(f64::MAX, f64::min);
    let p_max = ps.p.iter().map(|&p| p as f64).fold(f64::MIN, f64::max);
    // the free surface is the domain's top, 0.584 m; the deepest particle is Δx/2 above the
    // floor
    let expected = rho0 * g * (0.584 - bottom);
    println!(
        "seeded from y = {bottom:.3} to {top:.3} m; deepest pressure {p_max:.1} Pa, \
         expected ρ|g|(0.584 − y_min) = {expected:.1} Pa (unclipped top: {:.1} Pa)",
        rho0 * g * (1.0 - bottom)
    );
    assert!(top < 0.584, "seeded inside the domain");
    assert!(
        (p_max - expected).abs() < 0.02 * expected,
        "deepest pressure {p_max} Pa, expected {expected} Pa within 2 %"
    );
}

/// Reliability v3, item 10: the lattice points of a fluid block that an obstacle holds are not
/// seeded; the start-up summary says how many, per block (and `-q` keeps it quiet like the
/// rest of the summary). The count must be the particles the block loses to the obstacle: the
/// seeding without the obstacle minus the seeding with it.
#[test]
fn a_fluid_block_through_an_obstacle_reports_its_dropped_lattice_points() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.002");
    set_entry(&cd, "writeInterval", "0.002");
    // the column reaches through the step (0.292..0.316 × 0..0.048)
    set_entry(
        &dir.join("system/geometryDict"),
        "fluid",
        "{ column { type box; min (0 0 0); max (0.4 0.1 $depth); velocity (0 0 0); } }",
    );
    let case = Case::open(&dir).unwrap_or_else(|e| panic!("{e}"));
    let setup = case.solver_setup();
    let with = case.geometry.seed(setup.spacing, setup.rho0).0.len();
    let mut dry = case.geometry.clone();
    dry.obstacles.clear();
    let without = dry.seed(setup.spacing, setup.rho0).0.len();
    let expected = without - with;
    let out = std::process::Command::new(bin("sph-solve"))
        .arg(&dir)
        .args(["--threads", "1"])
        .output()
        .unwrap();
    let log = String::from_utf8_lossy(&out.stdout);
    let line = log
        .lines()
        .find(|l| l.contains("lie in an obstacle"))
        .unwrap_or("")
        .to_string();
    println!("seeded {with} (without the step {without}); the summary says: {line:?}");
    assert!(out.status.success());
    assert!(expected > 0, "the step takes lattice points of the column");
    assert!(
        line.contains("'column'") && line.contains(&format!(": {expected} lattice points")),
        "the summary names the block and the {expected} points: {log}"
    );
    // quiet
    for f in std::fs::read_dir(&dir).unwrap().flatten() {
        if sphwater::io::time_folder::parse_time_name(&f.file_name().to_string_lossy()).is_some() {
            std::fs::remove_dir_all(f.path()).unwrap();
        }
    }
    let out = std::process::Command::new(bin("sph-solve"))
        .arg(&dir)
        .args(["-q", "--threads", "1"])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(
        !String::from_utf8_lossy(&out.stdout).contains("lie in an obstacle"),
        "-q prints nothing"
    );
}
