//! Lab notes on bad input: each case below must make the binary exit with status 1, print one
//! message that names the file (and line:column where there is one) and what was expected, and
//! leave no half-written output (no time folder, no temporary folder).

mod common;
use common::*;
use std::path::Path;
use std::process::Command;

fn run(bin_name: &str, dir: &Path) -> (i32, String) {
    let out = Command::new(bin(bin_name))
        .arg(dir)
        .arg("-q")
        .output()
        .expect("binary runs");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    println!(
        "{bin_name} → exit {:?}: {}",
        out.status.code(),
        stderr.trim()
    );
    (out.status.code().unwrap_or(-1), stderr)
}

fn time_folders(dir: &Path) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.parse::<f64>().is_ok() || n.ends_with(".tmp"))
        .collect()
}

#[test]
fn syntax_error_names_file_line_and_column() {
    let (_t, dir) = copy_case("damBreak");
    let cd = dir.join("system/controlDict");
    let original = std::fs::read_to_string(&cd).unwrap();
    // a stray closing brace on line 19
    std::fs::write(
        &cd,
        original.replace("endTime         1;", "endTime         1; }"),
    )
    .unwrap();
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("system/controlDict:19:"),
        "names file and line: {err}"
    );
    assert!(err.contains("expected"), "says what was expected");
    assert!(time_folders(&dir).is_empty(), "nothing written");
    assert!(!dir.join("VTK").exists());
    // a missing ';' joins two entries: the value of endTime is then not a number
    std::fs::write(
        &cd,
        original.replace("endTime         1;", "endTime         1"),
    )
    .unwrap();
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("controlDict:19:")
            && err.contains("endTime")
            && err.contains("expected a number"),
        "{err}"
    );
}

#[test]
fn unknown_method_lists_the_valid_names() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "viscosity", "{ type xsph; }");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(err.contains("sphDict:") && err.contains("unknown viscosity method 'xsph'"));
    assert!(
        err.contains("none, muller2003, artificial"),
        "lists the valid names"
    );
}

#[test]
fn misspelt_key_is_rejected_with_a_suggestion() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/controlDict"), "writeIntervall", "0.1");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("controlDict:")
            && err.contains("writeIntervall")
            && err.contains("writeInterval")
    );
}

#[test]
fn bad_values_name_the_entry() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "-0.01");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(err.contains("sphDict:") && err.contains("particleSpacing must be positive"));
    let (_t2, dir2) = copy_case("damBreak");
    set_entry(
        &dir2.join("constant/physicalProperties"),
        "rho",
        "[0 2 -1 0 0 0 0] 1000",
    );
    let (code, err) = run("sph-solve", &dir2);
    assert_eq!(code, 1);
    assert!(
        err.contains("physicalProperties:") && err.to_lowercase().contains("dimension"),
        "dimension mismatch is reported"
    );
}

#[test]
fn not_a_case_directory() {
    let tmp = tempfile::tempdir().unwrap();
    let (code, err) = run("sph-solve", tmp.path());
    assert_eq!(code, 1);
    assert!(err.contains("not a case directory") && err.contains("system/controlDict"));
    let (code, err) = run("sph-surface", tmp.path());
    assert_eq!(code, 1);
    assert!(err.contains("not a case directory"));
}

#[test]
fn instability_stops_with_exit_1_and_leaves_whole_time_folders() {
    let (_t, dir) = copy_case("damBreak");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "adjustTimeStep", "no");
    set_entry(&cd, "deltaT", "0.004");
    set_entry(&cd, "endTime", "0.5");
    set_entry(&cd, "writeControl", "timeStep");
    set_entry(&cd, "writeInterval", "1");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.012");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("unstable at step") && err.contains("particle"),
        "names step and particle: {err}"
    );
    let folders = time_folders(&dir);
    assert!(!folders.is_empty());
    for f in &folders {
        assert!(!f.ends_with(".tmp"), "temporary folder {f} left behind");
        for field in ["positions", "U", "rho", "p", "origId"] {
            assert!(
                dir.join(f).join("lagrangian/water").join(field).is_file(),
                "{f} is missing {field}"
            );
        }
    }
    println!(
        "{} whole time folders before the instability",
        folders.len()
    );
}

#[test]
fn surface_without_time_folders_is_a_clear_error() {
    let (_t, dir) = copy_case("damBreak");
    let (code, err) = run("sph-surface", &dir);
    assert_eq!(code, 1);
    assert!(err.contains("no time folder") && err.contains("sph-solve first"));
    std::fs::write(dir.join("system/surfaceDict"), "FoamFile { version 2.0; format ascii; class dictionary; object surfaceDict; }\nisoValu 0.5;\n").unwrap();
    set_entry(&dir.join("system/controlDict"), "endTime", "0.001");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.012");
    assert_eq!(run("sph-solve", &dir).0, 0);
    let (code, err) = run("sph-surface", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("surfaceDict:2:1") && err.contains("isoValu"),
        "{err}"
    );
    // post-processing keys: file:line and what was expected
    for (body, want) in [
        (
            "smoothing { type laplace; }",
            &["surfaceDict:2", "laplace", "taubin", "none"][..],
        ),
        (
            "smoothing { type taubin; mu -0.3; }",
            &["surfaceDict:2", "mu", "-lambda"][..],
        ),
        (
            "minPieceParticles -1;",
            &["surfaceDict:2", "minPieceParticles", "≥ 0"][..],
        ),
        (
            "normalSmoothing 2.5;",
            &["surfaceDict:2", "normalSmoothing", "whole number"][..],
        ),
        (
            "spray { type foam; }",
            &["surfaceDict:2", "foam", "drop", "spheres"][..],
        ),
        (
            "spray { type spheres; subdivisions 1.5; }",
            &["surfaceDict:2", "subdivisions", "whole number"][..],
        ),
        (
            "decimation { type edgeCollapse; minEdgeLength 0.9; }",
            &["surfaceDict:2", "minEdgeLength", "[0, 0.5]"][..],
        ),
    ] {
        std::fs::write(
            dir.join("system/surfaceDict"),
            format!("FoamFile {{ version 2.0; format ascii; class dictionary; object surfaceDict; }}\n{body}\n"),
        )
        .unwrap();
        let (code, err) = run("sph-surface", &dir);
        println!("surfaceDict `{body}` -> exit {code}: {}", err.trim());
        assert_eq!(code, 1);
        for w in want {
            assert!(err.contains(w), "`{body}`: '{w}' not in: {err}");
        }
    }
}

#[test]
fn out_of_range_method_parameters_and_unknown_load_patches_are_errors() {
    // a negative density-diffusion coefficient: file:line:col and the accepted range
    let (_t, dir) = copy_case("damBreak");
    set_entry(
        &dir.join("system/sphDict"),
        "densityDiffusion",
        "{ type fourtakas2019; delta -0.1; }",
    );
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("system/sphDict:") && err.contains("delta") && err.contains("[0, 1]"),
        "{err}"
    );
    assert!(time_folders(&dir).is_empty(), "nothing written");
    // a forces function object naming a solid that geometryDict does not have
    let (_t, dir) = copy_case("damBreak");
    set_entry(
        &dir.join("system/controlDict"),
        "functions",
        "{ loads { type forces; patches (hull); } }",
    );
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("system/controlDict:") && err.contains("hull") && err.contains("walls, step"),
        "{err}"
    );
    // forces need boundary particles
    set_entry(
        &dir.join("system/controlDict"),
        "functions",
        "{ loads { type forces; patches (step); } }",
    );
    set_entry(&dir.join("system/sphDict"), "boundary", "{ type penalty; }");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(err.contains("akinci2012"), "{err}");
    assert!(time_folders(&dir).is_empty(), "nothing written");
}

#[test]
fn non_finite_times_are_errors_not_panics() {
    // 1e400 overflows to infinity: an error naming the key, never a panic in time naming
    for (key, value) in [("startTime", "-1e400"), ("endTime", "1e400")] {
        let (_t, dir) = copy_case("damBreak");
        set_entry(&dir.join("system/controlDict"), key, value);
        let (code, err) = run("sph-solve", &dir);
        assert_eq!(code, 1, "{key} {value}");
        assert!(
            err.contains("system/controlDict:") && err.contains(key) && err.contains("finite"),
            "{err}"
        );
        assert!(time_folders(&dir).is_empty(), "nothing written");
    }
}

#[test]
fn dfsph_rejects_the_methods_it_cannot_use() {
    // penalty walls (a stiff spring would set the step) and the explicit Euler update (DFSPH
    // sets the velocity first), each named with file:line:col; and minIterations above
    // maxIterations
    for (key, value, expect) in [
        ("boundary", "{ type penalty; }", "boundary penalty"),
        (
            "timeIntegration",
            "{ type explicitEuler; }",
            "symplecticEuler",
        ),
    ] {
        let (_t, dir) = copy_case("damBreak");
        let sd = dir.join("system/sphDict");
        set_entry(&sd, "pressureSolver", "{ type dfsph; }");
        set_entry(&sd, key, value);
        let (code, err) = run("sph-solve", &dir);
        println!("{key} {value}: exit {code}: {err}");
        assert_eq!(code, 1);
        assert!(
            err.contains("system/sphDict:") && err.contains(expect),
            "{err}"
        );
        assert!(time_folders(&dir).is_empty(), "nothing written");
    }
    let (_t, dir) = copy_case("damBreak");
    set_entry(
        &dir.join("system/sphDict"),
        "pressureSolver",
        "{ type dfsph; minIterations 5; maxIterations 3; }",
    );
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("minIterations") && err.contains("maxIterations"),
        "{err}"
    );
}

#[test]
fn names_that_would_become_paths_outside_the_case_are_errors() {
    // cloudName, a function object's name and the surface name become file or folder names
    let cases: [(&str, &str, &str); 3] = [
        ("system/sphDict", "cloudName", "\"../../x\""),
        ("system/sphDict", "cloudName", "\"/tmp/abs\""),
        (
            "system/controlDict",
            "functions",
            "{ \"../../escape/probes\" { type probes; fields (p); probeLocations ((0.1 0.01 0.07)); } }",
        ),
    ];
    for (file, key, value) in cases {
        let (_t, dir) = copy_case("damBreak");
        set_entry(&dir.join(file), key, value);
        let (code, err) = run("sph-solve", &dir);
        assert_eq!(code, 1, "{key} {value}");
        assert!(
            err.contains(&format!("{file}:")) && err.contains("single name without folders"),
            "{err}"
        );
        assert!(time_folders(&dir).is_empty(), "nothing written");
        assert!(
            !dir.join("postProcessing").exists() && !dir.parent().unwrap().join("escape").exists()
        );
    }
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    set_entry(&dir.join("system/controlDict"), "endTime", "0.002");
    assert_eq!(run("sph-solve", &dir).0, 0);
    std::fs::write(
        dir.join("system/surfaceDict"),
        "FoamFile { version 2.0; format ascii; class dictionary; object surfaceDict; }\nname \"../../surf\";\n",
    )
    .unwrap();
    let (code, err) = run("sph-surface", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("system/surfaceDict:") && err.contains("single name"),
        "{err}"
    );
}

#[test]
fn physical_constants_and_stiffness_out_of_range_are_errors_at_read_time() {
    let cases: [(&str, &str, &str, &str); 7] = [
        (
            "constant/physicalProperties",
            "rho",
            "[1 -3 0 0 0 0 0] 1e39",
            "[0.001, 100000]",
        ),
        (
            "constant/physicalProperties",
            "nu",
            "[0 2 -1 0 0 0 0] -1e-6",
            "nu",
        ),
        ("constant/g", "value", "(0 -1e400 0)", "gravity"),
        (
            "system/sphDict",
            "equationOfState",
            "{ type tait; soundSpeed 1e20; }",
            "soundSpeed",
        ),
        (
            "system/sphDict",
            "equationOfState",
            "{ type idealGas; k -25; }",
            "'k'",
        ),
        ("system/controlDict", "timePrecision", "0", "1 to 17"),
        ("system/controlDict", "writePrecision", "40", "1 to 17"),
    ];
    for (file, key, value, says) in cases {
        let (_t, dir) = copy_case("damBreak");
        set_entry(&dir.join(file), key, value);
        let (code, err) = run("sph-solve", &dir);
        assert_eq!(code, 1, "{key} {value}");
        assert!(
            err.contains(&format!("{file}:")) && err.contains(says),
            "{err}"
        );
        assert!(time_folders(&dir).is_empty(), "nothing written at step 1");
    }
}

#[test]
fn surface_options_and_time_selections_are_checked() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    set_entry(&dir.join("system/controlDict"), "endTime", "0.004");
    set_entry(&dir.join("system/controlDict"), "writeInterval", "0.002");
    assert_eq!(run("sph-solve", &dir).0, 0);
    let surface = |args: &[&str]| {
        let out = Command::new(bin("sph-surface"))
            .arg(&dir)
            .arg("-q")
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr).into_owned();
        println!(
            "sph-surface {args:?} → exit {:?}: {}",
            out.status.code(),
            err.trim()
        );
        (out.status.code().unwrap_or(-1), err)
    };
    let (code, err) = surface(&["--rho0=-1000"]);
    assert_eq!(code, 1);
    assert!(err.contains("--rho0") && err.contains("-1000"), "{err}");
    let (code, err) = surface(&["--cell-size=0"]);
    assert_eq!(code, 1);
    assert!(err.contains("--cell-size"), "{err}");
    // a post-processing override names the valid methods or the accepted range
    let (code, err) = surface(&["--spray", "foam"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--spray 'foam'") && err.contains("none, drop, spheres"),
        "{err}"
    );
    let (code, err) = surface(&["--decimation", "quadric"]);
    assert_eq!(code, 1);
    assert!(err.contains("edgeCollapse"), "{err}");
    let (code, err) = surface(&["--min-piece-particles=-1"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("--min-piece-particles") && err.contains("≥ 0"),
        "{err}"
    );
    // a malformed selection says so; one that matches nothing lists the times there are
    let (code, err) = surface(&["--time", "0.1:x"]);
    assert_eq!(code, 1);
    assert!(
        err.contains("'x'") && err.contains("expected a time"),
        "{err}"
    );
    let (code, err) = surface(&["--time", "5"]);
    assert_eq!(code, 1);
    assert!(err.contains("0 0.002 0.004"), "{err}");
    assert!(
        !dir.join("VTK/surface.vtp.series").exists(),
        "nothing written"
    );
}

#[test]
fn values_no_chosen_method_reads_are_warned_with_their_line() {
    // the shipped damBreak uses artificial viscosity, slip walls and cohesion: physical nu
    // and sigma do not act, so setting them earns one warning line each naming the file, the
    // line, the key and why, printed although -q silences the progress; with muller2003
    // viscosity nu acts and its warning goes
    let (_t, dir) = copy_case("damBreak");
    let props = dir.join("constant/physicalProperties");
    set_entry(&props, "nu", "[0 2 -1 0 0 0 0] 1e-6");
    set_entry(&props, "sigma", "[1 0 -2 0 0 0 0] 0.07");
    set_entry(&dir.join("system/controlDict"), "endTime", "0");
    let line_of = |file: &Path, key: &str| {
        1 + std::fs::read_to_string(file)
            .unwrap()
            .lines()
            .position(|l| l.starts_with(key))
            .unwrap()
    };
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 0);
    let warning = |err: &str, file: &str, line: usize, text: &str| {
        err.lines()
            .filter(|l| {
                l.starts_with("sph-solve: warning: ")
                    && l.contains(&format!("{file}:{line}:"))
                    && l.contains(text)
            })
            .count()
    };
    assert_eq!(
        warning(
            &err,
            "constant/physicalProperties",
            line_of(&props, "nu"),
            "nu is ignored: viscosity artificial uses alpha and wallFriction slip has no wall viscosity"
        ),
        1,
        "{err}"
    );
    assert_eq!(
        warning(
            &err,
            "constant/physicalProperties",
            line_of(&props, "sigma"),
            "sigma is ignored: surfaceTension becker2007 (cohesion) uses its own kappa"
        ),
        1,
        "{err}"
    );
    let sd = dir.join("system/sphDict");
    set_entry(&sd, "viscosity", "{ type muller2003; }");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 0);
    assert!(
        !err.contains("nu is ignored") && err.contains("sigma is ignored"),
        "{err}"
    );
    // a parameter of another method of the family (left from switching type) is a warning,
    // not an error; a key of no method stays an error
    set_entry(&sd, "viscosity", "{ type none; alpha 0.05; }");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        warning(
            &err,
            "system/sphDict",
            line_of(&sd, "viscosity"),
            "alpha is ignored: viscosity type none uses no parameters (alpha is a parameter of artificial)"
        ),
        1,
        "{err}"
    );
    set_entry(&sd, "viscosity", "{ type none; beta 0.05; }");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1, "{err}");
    // with the implicit solver the density and pressure-force families do not act
    let (_t2, dir2) = copy_case("damBreak");
    let sd2 = dir2.join("system/sphDict");
    set_entry(&dir2.join("system/controlDict"), "endTime", "0");
    set_entry(&sd2, "pressureSolver", "{ type dfsph; }");
    set_entry(
        &sd2,
        "densityDiffusion",
        "{ type fourtakas2019; delta 0.1; }",
    );
    set_entry(&sd2, "pressureForce", "becker2007");
    let (code, err) = run("sph-solve", &dir2);
    assert_eq!(code, 0, "{err}");
    for (key, why) in [
        (
            "densityDiffusion",
            "pressureSolver dfsph uses summation density",
        ),
        (
            "pressureForce",
            "pressureSolver dfsph applies its own pressure impulse",
        ),
    ] {
        assert_eq!(
            warning(
                &err,
                "system/sphDict",
                line_of(&sd2, key),
                &format!("{key} is ignored: {why}")
            ),
            1,
            "{key}: {err}"
        );
    }
}

#[test]
fn surface_dict_values_the_method_does_not_read_are_warned() {
    let (_t, dir) = copy_case("damBreak");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 0, "{err}");
    let sf = dir.join("system/surfaceDict");
    std::fs::write(
        &sf,
        "FoamFile { version 2.0; format ascii; class dictionary; object surfaceDict; }\n\
         reconstruction\n{\n    type isotropic;\n    kr 4;\n}\nsmoothing { type none; iterations 3; }\n",
    )
    .unwrap();
    let (code, err) = run("sph-surface", &dir);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = err
        .lines()
        .filter(|l| l.starts_with("sph-surface: warning: "))
        .collect();
    println!("{lines:#?}");
    assert!(
        lines.iter().any(|l| l.contains("system/surfaceDict:5:")
            && l.contains("kr is ignored: reconstruction type isotropic uses no parameters (kr is a parameter of anisotropic)")),
        "{err}"
    );
    assert!(
        lines.iter().any(|l| l.contains("system/surfaceDict:7:")
            && l.contains("iterations is ignored: smoothing type none")),
        "{err}"
    );
    assert_eq!(lines.len(), 2, "one line per value: {err}");
    // --method isotropic over an anisotropic set-up with parameters
    std::fs::write(
        &sf,
        "reconstruction\n{\n    type anisotropic;\n    kr 4;\n}\n",
    )
    .unwrap();
    let out = Command::new(bin("sph-surface"))
        .arg(&dir)
        .args(["-q", "--method", "isotropic"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{err}");
    assert!(
        err.contains("surfaceDict:1:")
            && err.contains("reconstruction is ignored: --method isotropic replaces the anisotropic kernels it sets"),
        "{err}"
    );
}

#[test]
fn shipped_cases_set_no_value_that_does_not_act() {
    let mut checked = 0;
    for e in std::fs::read_dir(repo().join("cases")).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        if !e.path().join("system/sphDict").is_file() {
            continue;
        }
        let (_t, dir) = copy_case(&name);
        let case = sphwater::case::Case::open(&dir).unwrap_or_else(|e| panic!("{name}: {e}"));
        let shown: Vec<String> = case.warnings.iter().map(|w| w.to_string()).collect();
        println!("{name}: {} warning(s)", shown.len());
        assert!(shown.is_empty(), "{name}: {shown:#?}");
        let surface = dir.join("system/surfaceDict");
        if surface.is_file() {
            let d = sphwater::case::foam::read_file(&surface).unwrap();
            let s = sphwater::case::surface_dict::SurfaceSettings::from_dict(
                Some(&d),
                case.sph.spacing,
            )
            .unwrap();
            assert!(s.warnings.is_empty(), "{name}: {:?}", s.warnings);
        }
        checked += 1;
    }
    assert!(checked >= 8, "checked {checked} cases");
}

#[test]
fn write_compression_takes_openfoam_words_and_names_a_bad_one() {
    let (_t, dir) = copy_case("damBreak");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0");
    set_entry(&cd, "writeCompression", "maybe");
    let line = 1 + std::fs::read_to_string(&cd)
        .unwrap()
        .lines()
        .position(|l| l.starts_with("writeCompression"))
        .unwrap();
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains(&format!("system/controlDict:{line}:"))
            && err.contains("unknown writeCompression 'maybe'")
            && err.contains("valid: on, off, yes, no, true, false, compressed, uncompressed"),
        "names file, line and the valid words: {err}"
    );
    assert!(time_folders(&dir).is_empty(), "nothing written");
    set_entry(&cd, "writeCompression", "(on)");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("controlDict:") && err.contains("writeCompression must be a word"),
        "{err}"
    );
    // every OpenFOAM spelling is accepted; on/compressed write NAME.gz, off/uncompressed NAME
    let lag = dir.join("0/lagrangian/water");
    for (word, gz) in [
        ("compressed", true),
        ("uncompressed", false),
        ("yes", true),
        ("off", false),
    ] {
        set_entry(&cd, "writeCompression", word);
        let _ = std::fs::remove_dir_all(dir.join("0"));
        let (code, err) = run("sph-solve", &dir);
        assert_eq!(code, 0, "{word}: {err}");
        assert_eq!(lag.join("positions.gz").is_file(), gz, "{word}");
        assert_eq!(lag.join("positions").is_file(), !gz, "{word}");
    }
}

#[test]
fn bad_shifting_and_perturbation_values_are_errors() {
    // a negative shifting coefficient: file:line:col and the accepted range
    let (_t, dir) = copy_case("damBreak");
    set_entry(
        &dir.join("system/sphDict"),
        "particleShifting",
        "{ type lind2012; A -1; }",
    );
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("system/sphDict:") && err.contains("'A'") && err.contains("positive"),
        "{err}"
    );
    assert!(time_folders(&dir).is_empty(), "nothing written");
    // shifting needs the walls' boundary particles
    set_entry(
        &dir.join("system/sphDict"),
        "particleShifting",
        "{ type lind2012; }",
    );
    set_entry(&dir.join("system/sphDict"), "boundary", "{ type penalty; }");
    let (code, err) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(
        err.contains("system/sphDict:") && err.contains("akinci2012"),
        "{err}"
    );
    // a perturbation larger than a tenth of the spacing, and one without a seed
    for (body, want) in [
        (
            "{ amplitude 0.5; seed 1; }",
            &["geometryDict:", "amplitude", "(0, 0.1]"][..],
        ),
        ("{ amplitude 1e-3; }", &["geometryDict:", "seed"][..]),
        (
            "{ amplitude 1e-3; seed -2; }",
            &["geometryDict:", "seed", "≥ 0"][..],
        ),
    ] {
        let (_t, dir) = copy_case("damBreak");
        set_entry(&dir.join("system/geometryDict"), "perturbation", body);
        let (code, err) = run("sph-solve", &dir);
        println!("perturbation {body} -> exit {code}");
        assert_eq!(code, 1);
        for w in want {
            assert!(err.contains(w), "`{body}`: '{w}' not in: {err}");
        }
        assert!(time_folders(&dir).is_empty(), "nothing written");
    }
}

/// Reliability v3, item 5: a series name is written verbatim into the `.series` (JSON) and
/// `.pvd` (XML) indices, so `"`, `<`, `>` and `&` are refused with a message saying why; before,
/// `--name 'a"b'` wrote a `.series` whose every entry read `"name": "a"` and `--name 'x<y&z'` an
/// invalid `.pvd`, with exit 0.
#[test]
fn series_names_that_json_or_xml_cannot_hold_are_errors() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    set_entry(&dir.join("system/controlDict"), "endTime", "0.002");
    assert_eq!(run("sph-solve", &dir).0, 0);
    let vtk_files = |d: &Path| {
        let mut v: Vec<String> = std::fs::read_dir(d.join("VTK"))
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    };
    let before = vtk_files(&dir);
    for name in ["a\"b", "x<y&z", "p>q"] {
        let out = Command::new(bin("sph-surface"))
            .arg(&dir)
            .args(["-q", "--name", name])
            .output()
            .expect("binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        println!(
            "--name {name:?} → exit {:?}: {}",
            out.status.code(),
            err.trim()
        );
        assert_eq!(out.status.code(), Some(1), "{name}");
        assert!(err.contains("--name") && err.contains("JSON"), "{err}");
        assert_eq!(vtk_files(&dir), before, "no surface written");
    }
}

/// Reliability v3, item 10: an obstacle or a fluid block entirely outside the domain (the
/// typical cause, lengths in mm) is an error naming the geometryDict line and both extents;
/// before, the obstacle was ignored without a word and the run went on.
#[test]
fn geometry_entirely_outside_the_domain_is_an_error_naming_it() {
    for (block, value, what) in [
        (
            "obstacles",
            "{ step { type box; min (292 0 0); max (316 48 146); } }",
            "obstacle 'step'",
        ),
        (
            "fluid",
            "{ column { type box; min (1 1 1); max (1.1 1.2 1.1); } }",
            "fluid block 'column'",
        ),
    ] {
        let (_t, dir) = copy_case("damBreak");
        set_entry(&dir.join("system/geometryDict"), block, value);
        let (code, err) = run("sph-solve", &dir);
        assert_eq!(code, 1, "{block}");
        assert!(
            err.contains("system/geometryDict:")
                && err.contains(what)
                && err.contains("entirely outside the domain")
                && err.contains("in mm"),
            "{err}"
        );
        assert!(time_folders(&dir).is_empty(), "nothing written");
    }
}

/// Issue 28 item 11: out-of-range numbers are echoed short (`1e308`, not 309 digits), and a
/// spacing beyond single precision says so instead of "inf m must be positive".
#[test]
fn huge_numbers_are_echoed_short_and_spacing_range_is_named() {
    for (file, key, value, needles) in [
        (
            "system/sphDict",
            "particleSpacing",
            "1e308",
            vec!["particleSpacing 1e308 m", "single precision"],
        ),
        (
            "constant/physicalProperties",
            "rho",
            "-1e308",
            vec!["-1e308"],
        ),
        ("system/controlDict", "deltaT", "-1e300", vec!["-1e300"]),
    ] {
        let (_t, dir) = copy_case("damBreak");
        set_entry(&dir.join(file), key, value);
        let (code, err) = run("sph-solve", &dir);
        assert_eq!(code, 1, "{key} {value}");
        for n in needles {
            assert!(err.contains(n), "{key} {value}: message lacks {n:?}: {err}");
        }
        assert!(
            err.len() < 400,
            "{key} {value}: the message is {} characters long",
            err.len()
        );
        assert!(time_folders(&dir).is_empty(), "nothing written");
    }
}

/// Reliability v3, item 11: a fluid block's initial velocity of 1e20 m/s (its square overflows
/// single precision, so the Courant step is 0 s) was reported as "time step is 0e0 s: check
/// soundSpeed"; the message names the speed and the block it came from. 1e10 m/s (a finite
/// step needing ~10¹² steps) names the same cause.
#[test]
fn an_absurd_initial_velocity_is_named_as_the_cause_of_the_step() {
    for (u, shown) in [("1e20", "1e20"), ("1e10", "10000000000")] {
        let (_t, dir) = copy_case("damBreak");
        set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
        set_entry(
            &dir.join("system/geometryDict"),
            "fluid",
            &format!(
                "{{ column {{ type box; min (0 0 0); max (0.1461 0.292 $depth); velocity ({u} 0 0); }} }}"
            ),
        );
        let (code, msg) = run("sph-solve", &dir);
        assert_eq!(code, 1);
        assert!(msg.contains("time step"), "{msg}");
        assert!(
            msg.contains("the largest particle speed is"),
            "names the speed: {msg}"
        );
        assert!(
            msg.contains(&format!(
                "fluid block 'column' starts at velocity ({shown} 0 0) m/s"
            )),
            "names where it came from: {msg}"
        );
        assert!(
            !msg.contains("check soundSpeed"),
            "not the sound speed: {msg}"
        );
    }
}

/// Reliability v3, item 11: an obstacle given in mm in a case in m (damBreak's step as
/// `(0 0 0)`–`(316 48 146)`) overlaps the domain, so it is not refused as outside it; its wall
/// sampling is refused for its size (some 10⁸–10⁹ wall particles), and the message asks whether
/// the geometry is in mm, naming the obstacle.
#[test]
fn an_obstacle_in_mm_asks_whether_the_geometry_is_in_mm() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    set_entry(
        &dir.join("system/geometryDict"),
        "obstacles",
        "{ step { type box; min (0 0 0); max (316 48 146); } }",
    );
    let (code, msg) = run("sph-solve", &dir);
    assert_eq!(code, 1);
    assert!(msg.contains("wall particles"), "{msg}");
    assert!(msg.contains("obstacle 'step'"), "names the obstacle: {msg}");
    assert!(msg.contains("is the geometry in mm"), "{msg}");
    assert!(time_folders(&dir).is_empty());
}
