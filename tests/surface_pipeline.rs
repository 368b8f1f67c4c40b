//! Lab note: the whole `sph-solve` → `sph-surface` chain on a small case. The surface series
//! carries exactly the particle series' time values, the PLY meshes are closed where the water
//! is a closed body, `-time` selects one frame, and 1 vs 2 threads write identical meshes.

mod common;
use common::*;
use sphwater::app::{run_solve, run_surface, SolveOptions, SurfaceOptions, TimeSelect};

fn series_times(path: &std::path::Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter(|l| l.contains("\"time\""))
        .map(|l| {
            l.rsplit(':')
                .next()
                .unwrap()
                .trim_end_matches([' ', '}', ','])
                .trim()
                .to_string()
        })
        .collect()
}

#[test]
fn solve_then_surface_on_a_small_case() {
    let (_t, dir) = copy_case("damBreak");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.04");
    set_entry(&cd, "writeInterval", "0.02");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.012");
    run_solve(
        &dir,
        &SolveOptions {
            threads: None,
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    let s = run_surface(
        &dir,
        &SurfaceOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    let iso = run_surface(
        &dir,
        &SurfaceOptions {
            quiet: true,
            method: Some("isotropic".into()),
            name: Some("surfaceIsotropic".into()),
            ..Default::default()
        },
    )
    .unwrap();
    println!(
        "anisotropic: {} frames, {} triangles; isotropic: {} triangles",
        s.frames, s.triangles, iso.triangles
    );
    assert_eq!(s.frames, 3);
    let particles = series_times(&dir.join("VTK/particles.vtu.series"));
    assert_eq!(particles, vec!["0", "0.02", "0.04"]);
    assert_eq!(series_times(&dir.join("VTK/surface.vtp.series")), particles);
    assert_eq!(
        series_times(&dir.join("VTK/surfaceIsotropic.vtp.series")),
        particles
    );
    // the PLY of t = 0 (a resting box of water against three walls) reads back as a mesh
    let mesh = sphwater::io::ply::read_mesh(dir.join("PLY/surface_0000.ply")).unwrap();
    let topo = sphwater::surface::topology(&mesh);
    println!(
        "t = 0 surface: {} vertices, {} triangles, closed {}, manifold {}, components {}",
        mesh.vertices.len(),
        mesh.triangles.len(),
        topo.closed,
        topo.manifold,
        topo.components
    );
    assert!(
        topo.closed && topo.manifold && topo.components == 1,
        "the padded grid closes the block of water"
    );

    // -time selects one frame and rewrites only it; the series keeps all three
    let before = std::fs::read(dir.join("PLY/surface_0002.ply")).unwrap();
    let one = run_surface(
        &dir,
        &SurfaceOptions {
            quiet: true,
            threads: Some(1),
            times: TimeSelect::Spec("0.04".into()),
            ..Default::default()
        },
    )
    .unwrap();
    assert_eq!(one.frames, 1);
    assert_eq!(series_times(&dir.join("VTK/surface.vtp.series")), particles);
    let after = std::fs::read(dir.join("PLY/surface_0002.ply")).unwrap();
    assert!(
        before == after,
        "1 thread and all threads give byte-identical PLY files"
    );
}

#[test]
fn foreign_particle_files_with_a_frame_pattern() {
    // two XYZ frames of a 10×10×10 block of particles at spacing 0.01 m, the second shifted
    let tmp = tempfile::tempdir().unwrap();
    for (k, shift) in [(0, 0.0), (1, 0.05)] {
        let mut text = String::new();
        for i in 0..10 {
            for j in 0..10 {
                for l in 0..10 {
                    text.push_str(&format!(
                        "{} {} {}\n",
                        0.005 + 0.01 * i as f64 + shift,
                        0.005 + 0.01 * j as f64,
                        0.005 + 0.01 * l as f64
                    ));
                }
            }
        }
        std::fs::write(tmp.path().join(format!("drop_{k}.xyz")), text).unwrap();
    }
    let out = tmp.path().join("out");
    let opts = SurfaceOptions {
        quiet: true,
        particles: Some(
            tmp.path()
                .join("drop_{}.xyz")
                .to_string_lossy()
                .into_owned(),
        ),
        spacing: Some(0.01),
        output: Some(out.clone()),
        method: Some("isotropic".into()),
        ..Default::default()
    };
    let s = run_surface(tmp.path(), &opts).unwrap();
    println!("foreign frames: {}, triangles {}", s.frames, s.triangles);
    assert_eq!(s.frames, 2);
    assert_eq!(
        series_times(&out.join("VTK/surface.vtp.series")),
        vec!["0", "1"],
        "frame index is the time"
    );
    let mesh = sphwater::io::ply::read_mesh(out.join("PLY/surface_0001.ply")).unwrap();
    let topo = sphwater::surface::topology(&mesh);
    // the block's volume is 0.1³ m³ (particles fill cells of 0.01 m); the smoothed edges and
    // corners of a cube lose a few per cent
    println!(
        "volume {:.4e} m³ (expected 1e-3 − 4 % … + 1 %), closed {}",
        topo.volume, topo.closed
    );
    assert!(topo.closed && topo.components == 1);
    assert!(topo.volume > 0.96e-3 && topo.volume < 1.01e-3);
    let missing = SurfaceOptions {
        quiet: true,
        particles: Some("/nonexistent/frame_{}.vtu".into()),
        spacing: Some(0.01),
        ..Default::default()
    };
    let e = run_surface(tmp.path(), &missing).unwrap_err().to_string();
    println!("{e}");
    assert!(e.contains("frame_{}"));
}
