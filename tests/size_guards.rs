//! Lab notes on size guards: set-ups whose size once ran the machine out of memory (or never
//! finished) must either run with memory proportional to the particles or stop at once with a
//! message that gives the estimate and the limit.
//!
//! * a far too fine `particleSpacing` is refused before seeding, with the estimate;
//! * a small block in a huge domain seeds (only its own bounding box is swept) and runs;
//! * 1000 particles in a 6 m box run with a bounded neighbour grid, also when the fluid is
//!   split over the box's far corners (the sparse cell table);
//! * the grid's dense window and sparse table give the very same order and neighbours;
//! * two far-apart particles reconstruct a surface without a grid over the space between.

mod common;
use common::*;
use sphwater::math::{Real, Vec3};
use sphwater::neighbors::{brute_force_neighbors, CellGrid};
use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// Process peak resident memory [bytes] (Linux), for the notes.
fn peak_rss() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    Some(line.split_whitespace().nth(1)?.parse::<f64>().ok()? * 1024.0)
}

/// A geometryDict with the given domain and fluid entries (no obstacles).
fn write_geometry(dir: &Path, domain_max: Real, blocks: &[([Real; 3], [Real; 3])]) {
    let mut fluid = String::new();
    for (k, (lo, hi)) in blocks.iter().enumerate() {
        fluid.push_str(&format!(
            "    block{k}\n    {{\n        type box;\n        min ({} {} {});\n        max ({} {} {});\n    }}\n",
            lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]
        ));
    }
    let text = format!(
        "FoamFile\n{{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    object geometryDict;\n}}\n\n\
         domain\n{{\n    min (0 0 0);\n    max ({d} {d} {d});\n}}\n\nfluid\n{{\n{fluid}}}\n",
        d = domain_max
    );
    std::fs::write(dir.join("system/geometryDict"), text).unwrap();
}

/// damBreak with WCSPH and penalty walls (boundary particles would sample the walls of the
/// whole domain; DFSPH refuses penalty walls), a short run and no probes.
fn short_case(end_time: &str, spacing: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let (t, dir) = copy_case("damBreak");
    set_solver(&dir, "wcsph");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", end_time);
    set_entry(&cd, "writeControl", "adjustableRunTime");
    set_entry(&cd, "writeInterval", end_time);
    set_entry(&cd, "functions", "{ }");
    let sd = dir.join("system/sphDict");
    set_entry(&sd, "particleSpacing", spacing);
    set_entry(&sd, "boundary", "{ type penalty; }");
    set_entry(&sd, "densityDiffusion", "{ type none; }");
    (t, dir)
}

#[test]
fn a_far_too_fine_spacing_is_refused_before_seeding() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "1e-5");
    let start = Instant::now();
    let out = Command::new(bin("sph-solve"))
        .arg(&dir)
        .arg("-q")
        .output()
        .expect("binary runs");
    let wall = start.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&out.stderr);
    // the column is 0.1461 × 0.292 × 0.146 m: 6.23e-3 m³ / (1e-5 m)³ ≈ 6.2e12 particles
    println!(
        "particleSpacing 1e-5 → exit {:?} after {wall:.3} s (expected 1, well under a second):\n{}",
        out.status.code(),
        err.trim()
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(err.contains("system/sphDict:"), "names the file: {err}");
    assert!(err.contains("particleSpacing"), "names the entry: {err}");
    assert!(
        err.contains("6.2") && err.contains("e12"),
        "gives the estimate: {err}"
    );
    assert!(err.contains("5e7"), "gives the limit: {err}");
    assert!(
        err.contains("expected a particleSpacing of at least"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    assert!(wall < 10.0, "fails fast: {wall} s");
    let folders = std::fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().parse::<f64>().is_ok())
        .count();
    assert_eq!(folders, 0, "nothing written");
}

#[test]
fn a_small_block_in_a_huge_domain_seeds_and_runs_quickly() {
    // 5 cm block, 20 m domain, Δx = 6 mm: 8³ = 512 particles; the domain holds 3.7·10¹⁰
    // lattice points (the seeding sweep) and as many grid cells (the old dense grid)
    let (_t, dir) = short_case("0.002", "0.006");
    write_geometry(&dir, 20.0, &[([0.0; 3], [0.05; 3])]);
    let start = Instant::now();
    let s = solve(&dir);
    let wall = start.elapsed().as_secs_f64();
    println!(
        "20 m domain, 5 cm block: {} particles (expected 512), {} steps in {wall:.2} s, {:.0} B/particle",
        s.particles, s.steps, s.bytes_per_particle
    );
    assert_eq!(s.particles, 512);
    assert!(s.steps >= 2);
    assert!(wall < 60.0, "{wall} s");
    assert!(s.bytes_per_particle < 4096.0, "{}", s.bytes_per_particle);
}

#[test]
fn wall_particles_of_a_huge_domain_are_refused_with_the_estimate() {
    // damBreak's own boundary akinci2012 in the 20 m domain: the sampling would classify
    // (20 m / 6 mm)³ ≈ 3.7·10¹⁰ lattice points (74 GB) and keep ≈ 2·10⁸ wall particles
    let (_t, dir) = short_case("0.002", "0.006");
    set_entry(
        &dir.join("system/sphDict"),
        "boundary",
        "{ type akinci2012; }",
    );
    write_geometry(&dir, 20.0, &[([0.0; 3], [0.05; 3])]);
    let start = Instant::now();
    let out = Command::new(bin("sph-solve"))
        .arg(&dir)
        .arg("-q")
        .output()
        .expect("binary runs");
    let wall = start.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&out.stderr);
    println!(
        "20 m domain, akinci2012 → exit {:?} after {wall:.3} s (expected 1):\n{}",
        out.status.code(),
        err.trim()
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(
        err.contains("system/sphDict:") && err.contains("'boundary'"),
        "{err}"
    );
    assert!(
        err.contains("3.7") && err.contains("e10 lattice points"),
        "{err}"
    );
    assert!(err.contains("2e9"), "gives the limit: {err}");
    assert!(wall < 10.0, "fails fast: {wall} s");
}

#[test]
fn a_thousand_particles_in_a_6m_box_run_with_bounded_memory() {
    // Δx = 5 mm, h = 1 cm, cells of 5 mm: a dense grid over the box had 1.7·10⁹ cells (7 GB)
    for (what, blocks) in [
        ("one 5 cm block", vec![([0.0; 3], [0.05; 3])]),
        (
            "two 4 cm blocks in opposite corners",
            vec![([0.0; 3], [0.04; 3]), ([5.96, 5.96, 0.0], [6.0, 6.0, 0.04])],
        ),
    ] {
        let (_t, dir) = short_case("0.001", "0.005");
        write_geometry(&dir, 6.0, &blocks);
        let start = Instant::now();
        let s = solve(&dir);
        let wall = start.elapsed().as_secs_f64();
        println!(
            "6 m box, {what}: {} particles, {} steps in {wall:.2} s, {:.0} B/particle \
             (bound 4096; a dense domain grid: {:.1e})",
            s.particles,
            s.steps,
            s.bytes_per_particle,
            1.7e9 * 4.0 / s.particles as f64
        );
        assert!(s.particles >= 1000 && s.particles <= 1100);
        assert!(s.steps >= 2);
        assert!(s.bytes_per_particle < 4096.0, "{}", s.bytes_per_particle);
    }
}

/// A deterministic pseudo-random cloud (xorshift) of clumps spread over a large box.
fn clumps(n: usize, span: Real) -> Vec<Vec3> {
    let mut s: u64 = 0x2545F4914F6CDD1D;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 40) as Real / (1u64 << 24) as Real
    };
    let centres: Vec<Vec3> = (0..5).map(|_| Vec3::new(r(), r(), r()) * span).collect();
    (0..n)
        .map(|k| centres[k % 5] + Vec3::new(r(), r(), r()) * 0.2)
        .collect()
}

#[test]
fn dense_window_and_sparse_table_give_the_same_order_and_neighbours() {
    let pts = clumps(4000, 50.0);
    let (lo, hi) = (Vec3::repeat(-1.0), Vec3::repeat(51.0));
    let (cell, radius) = (0.02, 0.04);
    let mut dense = CellGrid::new(lo, hi, cell).with_dense_budget(usize::MAX / 8, usize::MAX);
    let mut sparse = CellGrid::new(lo, hi, cell).with_dense_budget(0, 0);
    let mut auto = CellGrid::new(lo, hi, cell);
    let mut sorted = Vec::new();
    let mut perms = Vec::new();
    for g in [&mut auto, &mut sparse] {
        let mut perm = Vec::new();
        g.sort(&pts, &mut perm);
        perms.push(perm);
    }
    // the clumps' bounding box spans 2500³ cells: dense over it only when told to, on a
    // tighter cloud (one clump) so that the test does not allocate 60 GB
    let one: Vec<Vec3> = pts.iter().copied().step_by(5).collect();
    let mut perm_d = Vec::new();
    let mut perm_s = Vec::new();
    dense.sort(&one, &mut perm_d);
    let mut sparse_one = CellGrid::new(lo, hi, cell).with_dense_budget(0, 0);
    sparse_one.sort(&one, &mut perm_s);
    println!(
        "4000 points in 5 clumps over 50 m: automatic layout sparse = {}, memory {} B \
         (a dense table over the lattice: {:.1e} B)",
        auto.is_sparse(),
        auto.memory_bytes(),
        4.0 * (52.0f64 / 0.02 + 2.0).powi(3)
    );
    assert!(auto.is_sparse() && sparse.is_sparse() && !dense.is_sparse());
    assert!(auto.memory_bytes() < 100 * pts.len());
    assert_eq!(perms[0], perms[1]);
    assert_eq!(perm_d, perm_s, "same order in both layouts");
    for (grid_a, grid_b, cloud, perm) in [
        (&dense, &sparse_one, &one, &perm_d),
        (&auto, &sparse, &pts, &perms[0]),
    ] {
        sorted.clear();
        sorted.extend(perm.iter().map(|&p| cloud[p as usize]));
        let mut pairs = 0;
        for q in cloud
            .iter()
            .step_by(7)
            .chain([Vec3::repeat(-5.0), Vec3::repeat(60.0)].iter())
        {
            let mut a = Vec::new();
            let mut b = Vec::new();
            grid_a.for_each_neighbor(&sorted, q, radius, |j, _, _| a.push(j));
            grid_b.for_each_neighbor(&sorted, q, radius, |j, _, _| b.push(j));
            assert_eq!(a, b, "same neighbours in the same order at {q:?}");
            let mut got: Vec<usize> = a.iter().map(|&j| perm[j] as usize).collect();
            got.sort();
            assert_eq!(got, brute_force_neighbors(cloud, q, radius));
            pairs += a.len();
        }
        println!("  {pairs} neighbour pairs: identical in both layouts and to brute force");
        assert!(pairs > 1000);
    }
}

#[test]
fn two_far_apart_particles_reconstruct_without_a_huge_grid() {
    use sphwater::surface::{reconstruct, ParticleInput, SurfaceParams};
    // 1 km apart on every axis at d = 1 cm: the anisotropic pass's cell grid (cells of 4 cm)
    // spanned 1.6·10¹³ cells (62 TB) when dense over the bounding box
    let x = [Vec3::new(0.0, 0.0, 0.0), Vec3::new(1000.0, 1000.0, 1000.0)];
    let input = ParticleInput {
        x: &x,
        rho: None,
        v: None,
        mass: 0.0,
        rho0: 1000.0,
    };
    let mut params = SurfaceParams::for_spacing(0.01);
    // two lone particles are pieces far under `minPieceParticles`: keep them, they are the test
    params.post.min_piece_particles = 0.0;
    for (what, p) in [("anisotropic", params), ("isotropic", params.isotropic())] {
        let start = Instant::now();
        let (mesh, stats) = reconstruct(&input, &p).expect("reconstructs");
        let wall = start.elapsed().as_secs_f64();
        println!(
            "{what}: {} triangles, {} blocks, {wall:.3} s, process peak {:.0} MB",
            mesh.triangles.len(),
            stats.blocks,
            peak_rss().unwrap_or(0.0) / 1e6
        );
        assert!(stats.blocks <= 64, "blocks only near the particles");
        // a lone isotropic kernel peaks below the iso-value (no surface); the anisotropic
        // method shrinks a lone particle's kernel to k_n h, a small droplet each
        if what == "anisotropic" {
            assert!(!mesh.triangles.is_empty(), "two droplets");
            let (lo, hi) = mesh.bounding_box();
            assert!(lo.norm() < 0.1 && (hi - Vec3::repeat(1000.0)).norm() < 0.1);
        }
    }
    if let Some(p) = peak_rss() {
        assert!(p < 4e9, "process peak {p} B");
    }
    // beyond the surface grid's index range (2³⁰ cells of 5 mm ≈ 5400 km): refused, typed
    let far = [Vec3::zeros(), Vec3::new(1.0e7, 0.0, 0.0)];
    let err = reconstruct(&ParticleInput { x: &far, ..input }, &params).unwrap_err();
    println!("10 000 km apart: {err}");
    assert!(err.to_string().contains("grid too large"));
}
