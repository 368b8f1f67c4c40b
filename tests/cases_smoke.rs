//! Every shipped case, shortened the way OpenFOAM's `Alltest` does (a few steps, coarse
//! spacing): it must read, run, write its time folders and VTU frames, and sph-surface must
//! mesh its last time. A case added under cases/ is picked up automatically.

mod common;
use common::*;

#[test]
fn every_shipped_case_runs_shortened() {
    let mut names: Vec<String> = std::fs::read_dir(repo().join("cases"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().join("system/controlDict").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    println!("cases: {names:?}");
    assert!(names.len() >= 6);
    for name in &names {
        let (_t, dir) = copy_case(name);
        assert!(
            repo().join("cases").join(name).join("Allrun").is_file(),
            "{name} has an Allrun"
        );
        assert!(
            repo().join("cases").join(name).join("Allclean").is_file(),
            "{name} has an Allclean"
        );
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", "0.002");
        set_entry(&cd, "writeControl", "adjustableRunTime");
        set_entry(&cd, "writeInterval", "0.001");
        let sd = dir.join("system/sphDict");
        let dx = sphwater::case::foam::read_file(&sd)
            .unwrap()
            .scalar("particleSpacing")
            .unwrap();
        set_entry(&sd, "particleSpacing", &format!("{}", dx * 2.0));
        let s = sphwater::app::run_solve(
            &dir,
            &sphwater::app::SolveOptions {
                threads: None,
                quiet: true,
                ..Default::default()
            },
        )
        .unwrap_or_else(|e| panic!("{name}: {e}"));
        println!(
            "{name}: {} particles, {} steps, {} time folders",
            s.particles,
            s.steps,
            s.written.len()
        );
        assert!(
            dir.join("0.002/lagrangian/water/positions").is_file(),
            "{name}: last time folder"
        );
        assert!(
            dir.join("VTK/particles_0002.vtu").is_file(),
            "{name}: VTU frames"
        );
        // the frames' point data carry the time folders' field names (the XML header is text
        // even when the arrays are compressed)
        let vtu =
            String::from_utf8_lossy(&std::fs::read(dir.join("VTK/particles_0002.vtu")).unwrap())
                .into_owned();
        for field in ["U", "rho", "p", "origId"] {
            assert!(
                vtu.contains(&format!("Name=\"{field}\"")),
                "{name}: VTU point data {field}"
            );
        }
        assert!(
            !vtu.contains("Name=\"velocity\""),
            "{name}: old VTU name velocity"
        );
        let opts = sphwater::app::SurfaceOptions {
            quiet: true,
            times: sphwater::app::TimeSelect::Latest,
            ..Default::default()
        };
        let sum = sphwater::app::run_surface(&dir, &opts)
            .unwrap_or_else(|e| panic!("{name}: sph-surface: {e}"));
        assert_eq!(sum.frames, 1);
        assert!(
            sum.triangles > 100,
            "{name}: surface has {} triangles",
            sum.triangles
        );
        // no piece of the mesh encloses less than the default minPieceParticles (8) particle
        // volumes: spray droplets are removed unless asked for
        let mesh = sphwater::io::ply::read_mesh(dir.join("PLY/surface_0002.ply")).unwrap();
        let d = 2.0 * dx;
        let pieces = piece_volumes(&mesh.triangles, &mesh.vertices);
        let smallest = pieces.iter().cloned().fold(f64::INFINITY, f64::min);
        println!(
            "{name}: {} surface piece(s), smallest {:.1} particle volumes (expected ≥ 8)",
            pieces.len(),
            smallest / (d * d * d)
        );
        assert!(smallest >= 8.0 * d * d * d, "{name}: a piece under 8 d³");
    }
}

/// Enclosed volume of each connected piece of a triangle mesh (union-find over shared
/// vertices, divergence theorem per piece): written here, not taken from the library, so
/// that the test does not check the code with itself.
fn piece_volumes(tris: &[[u32; 3]], v: &[sphwater::math::Vec3]) -> Vec<f64> {
    let mut parent: Vec<usize> = (0..v.len()).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for t in tris {
        for k in 1..3 {
            let (a, b) = (
                root(&mut parent, t[0] as usize),
                root(&mut parent, t[k] as usize),
            );
            parent[a.max(b)] = a.min(b);
        }
    }
    let mut vol = std::collections::BTreeMap::<usize, f64>::new();
    for t in tris {
        let p = |k: usize| v[t[k] as usize].map(|c| c as f64);
        let (a, b, c) = (p(0), p(1), p(2));
        *vol.entry(root(&mut parent, t[0] as usize)).or_default() += a.dot(&b.cross(&c)) / 6.0;
    }
    vol.into_values().map(f64::abs).collect()
}

#[test]
fn the_lobovsky_ensemble_script_runs_distinct_realisations() {
    // `Allrun-ensemble 2` on the shortened case: two realisations, each a whole run whose
    // seeding differs from the other's by the perturbation only
    let (_t, dir) = copy_case("damBreakLobovsky");
    let src = repo().join("cases/damBreakLobovsky");
    for f in ["Allrun-ensemble", "Allclean"] {
        std::fs::copy(src.join(f), dir.join(f)).unwrap();
    }
    std::fs::create_dir_all(dir.join("validation")).unwrap();
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.002");
    set_entry(&cd, "writeInterval", "0.001");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.03");
    let sph_solve = bin("sph-solve");
    let out = std::process::Command::new(dir.join("Allrun-ensemble"))
        .args(["2", "-q"])
        .env("SPHWATER_BIN", sph_solve.parent().unwrap())
        .env("SPHWATER_VENV", dir.join("no-venv"))
        .output()
        .expect("Allrun-ensemble runs");
    println!("{}", String::from_utf8_lossy(&out.stdout));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let field = |k: u32, time: &str| {
        std::fs::read(dir.join(format!(
            "ensemble/seed{k}/{time}/lagrangian/water/positions"
        )))
        .unwrap_or_else(|e| panic!("seed{k}/{time}: {e}"))
    };
    assert!(field(1, "0.002").len() > 1000 && field(2, "0.002").len() > 1000);
    assert_ne!(field(1, "0"), field(2, "0"), "the two seedings differ");
    let geom = std::fs::read_to_string(dir.join("ensemble/seed2/system/geometryDict")).unwrap();
    assert!(
        geom.contains("perturbation { amplitude 1e-3; seed 2; }"),
        "{geom}"
    );
    // the ensemble lives in its own folder, which Allclean removes
    let clean = std::process::Command::new(dir.join("Allclean"))
        .status()
        .unwrap();
    assert!(clean.success() && !dir.join("ensemble").exists());
}

#[test]
fn the_wave_flume_is_its_generators_output_and_records_gauges_and_paddle() {
    // the shipped files are what system/makeFlume.py writes by default (edit the script, not
    // the files)
    let gen = tempfile::tempdir().unwrap();
    let out = std::process::Command::new("python3")
        .arg(repo().join("cases/waveFlume/system/makeFlume.py"))
        .arg("--out")
        .arg(gen.path())
        .output()
        .expect("python3 runs makeFlume.py");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for f in ["geometryDict", "controlDict", "sphDict", "waveParameters"] {
        let shipped =
            std::fs::read_to_string(repo().join("cases/waveFlume/system").join(f)).unwrap();
        let made = std::fs::read_to_string(gen.path().join(f)).unwrap();
        assert!(
            shipped == made,
            "cases/waveFlume/system/{f} differs from makeFlume.py's output"
        );
    }
    // a few steps: five gauges on the still-water level, and the paddle where its law has it
    let (_t, dir) = copy_case("waveFlume");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.05");
    set_entry(&cd, "writeInterval", "0.05");
    sphwater::app::run_solve(
        &dir,
        &sphwater::app::SolveOptions {
            quiet: true,
            ..Default::default()
        },
    )
    .unwrap();
    let rows = |p: &str| -> Vec<Vec<f64>> {
        std::fs::read_to_string(dir.join(p))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .map(|l| l.split_whitespace().map(|w| w.parse().unwrap()).collect())
            .collect()
    };
    let h = rows("postProcessing/gauges/0/height.dat");
    assert!(h.len() >= 5 && h.iter().all(|r| r.len() == 11));
    let eta: Vec<f64> = h[0][1..].iter().skip(1).step_by(2).copied().collect();
    println!("still-water elevations at t = 0: {eta:?} m (Δx = 0.02 m)");
    assert!(
        eta.iter().all(|e| e.abs() < 0.25 * 0.02),
        "still water reads {eta:?}"
    );
    let m = rows("postProcessing/paddle/0/motion.dat");
    let last = m.last().unwrap();
    // d = A r(t) sin(ωt), r = (1 − cos(πt/t_r))/2; the reference point starts at x = 0.09
    let (a, period, ramp) = (0.0152782, 1.25905, 2.51811);
    let pi = std::f64::consts::PI;
    let t = last[0];
    let d = a * 0.5 * (1.0 - (pi * t / ramp).cos()) * (2.0 * pi * t / period).sin();
    println!("paddle at t = {t}: x = {}, expected {}", last[1], 0.09 + d);
    // motion.dat carries writePrecision 6 digits; a plain `oscillating` would be 3.8 mm out
    assert!((t - 0.05).abs() < 1e-12 && (last[1] - (0.09 + d)).abs() < 5e-7);
}
