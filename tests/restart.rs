//! Lab note: `startFrom latestTime` resumes bit for bit. A run 0 → T is compared with a run
//! 0 → T/2 followed by a restart to T: the final time folders must be byte-identical (ascii and
//! binary formats, WCSPH and DFSPH, whose warm start `kappa`/`kappaV` is part of the state), and
//! the VTU series must list every frame once. With `writeCompression on` the split run's fields
//! are `NAME.gz` gzip files (and no plain `NAME`), the restart reads them, and their content is
//! byte-identical to the uncompressed straight run's files.

mod common;
use common::*;
use std::io::Read;
use std::path::Path;

/// A field file's content: `NAME`, or `NAME.gz` decompressed after checking that it is gzip
/// and that no plain `NAME` stands beside it.
fn field_bytes(lag: &Path, name: &str, compressed: bool) -> Vec<u8> {
    if !compressed {
        return std::fs::read(lag.join(name)).unwrap();
    }
    assert!(
        !lag.join(name).exists(),
        "{name} written uncompressed beside {name}.gz"
    );
    let gz = std::fs::read(lag.join(format!("{name}.gz")))
        .unwrap_or_else(|e| panic!("{}/{name}.gz: {e}", lag.display()));
    assert_eq!(&gz[..2], b"\x1f\x8b", "{name}.gz is not gzip");
    let mut out = Vec::new();
    flate2::read::GzDecoder::new(gz.as_slice())
        .read_to_end(&mut out)
        .unwrap();
    out
}

/// `end` and `half` as time names, the write interval (six intervals to `end`). The straight
/// run writes plain files; the split run (both halves) compresses them when `compress`.
fn check(format: &str, solver: &str, (half, end, interval): (&str, &str, &str), compress: bool) {
    let setup = |stop: &str, compression: &str| {
        let (tmp, dir) = copy_case("damBreak");
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", stop);
        set_entry(&cd, "writeInterval", interval);
        set_entry(&cd, "writeFormat", format);
        set_entry(&cd, "writeCompression", compression);
        let sd = dir.join("system/sphDict");
        set_entry(&sd, "particleSpacing", "0.012");
        // each solver with its own settings: WCSPH's continuity density is state to restart
        set_solver(&dir, solver);
        (tmp, dir)
    };
    let (_a, straight) = setup(end, "off");
    let s1 = solve(&straight);
    let (_b, split) = setup(half, if compress { "on" } else { "off" });
    solve(&split);
    if compress {
        // the folder the restart reads from holds only compressed fields
        let lag = split.join(half).join("lagrangian/water");
        for f in ["positions", "U", "rho", "p", "origId"] {
            field_bytes(&lag, f, true);
        }
    }
    let cd = split.join("system/controlDict");
    set_entry(&cd, "endTime", end);
    set_entry(&cd, "startFrom", "latestTime");
    let s2 = solve(&split);
    println!(
        "{format}, {solver}: straight run {} steps; restarted run resumed = {}, {} more steps",
        s1.steps, s2.restarted, s2.steps
    );
    assert!(s2.restarted);
    let mut fields = vec!["positions", "U", "rho", "p", "origId"];
    if solver.starts_with("dfsph") {
        fields.extend(["kappa", "kappaV", "kappaPrev"]);
    }
    let lag = Path::new(end).join("lagrangian/water");
    for f in fields {
        let a = field_bytes(&straight.join(&lag), f, false);
        let b = field_bytes(&split.join(&lag), f, compress);
        assert!(
            a == b,
            "{format}, {solver}, compressed {compress}: {f} differs after restart"
        );
    }
    let ta = std::fs::read_to_string(straight.join(end).join("uniform/time")).unwrap();
    let tb = std::fs::read_to_string(split.join(end).join("uniform/time")).unwrap();
    assert_eq!(ta, tb, "uniform/time differs (step index or time)");
    let series = std::fs::read_to_string(split.join("VTK/particles.vtu.series")).unwrap();
    let frames = series.matches("\"name\"").count();
    println!("series after restart lists {frames} frames (expected 7: 0, {interval} … {end})");
    assert_eq!(frames, 7);
    assert_eq!(
        series,
        std::fs::read_to_string(straight.join("VTK/particles.vtu.series")).unwrap()
    );
}

const WCSPH_TIMES: (&str, &str, &str) = ("0.003", "0.006", "0.001");
// DFSPH's steps are ~1 ms here: 30 steps, the warm start carried across the restart
const DFSPH_TIMES: (&str, &str, &str) = ("0.015", "0.03", "0.005");

#[test]
fn restart_is_bit_identical_ascii() {
    check("ascii", "wcsph", WCSPH_TIMES, false);
}

#[test]
fn restart_is_bit_identical_binary() {
    check("binary", "wcsph", WCSPH_TIMES, false);
}

#[test]
fn restart_is_bit_identical_dfsph_ascii() {
    check("ascii", "dfsph", DFSPH_TIMES, false);
}

#[test]
fn restart_is_bit_identical_dfsph_binary() {
    check("binary", "dfsph", DFSPH_TIMES, false);
}

#[test]
fn restart_is_bit_identical_dfsph_warm_start_interior() {
    // the interior warm start reads the stiffness of the step before the last (`kappaPrev`)
    check("binary", "dfsph-interior", DFSPH_TIMES, false);
}

#[test]
fn restart_from_compressed_fields_is_bit_identical_ascii() {
    check("ascii", "wcsph", WCSPH_TIMES, true);
}

#[test]
fn restart_from_compressed_fields_is_bit_identical_binary_dfsph() {
    // binary lists and the kappa/kappaV warm start through gzip
    check("binary", "dfsph", DFSPH_TIMES, true);
}

/// `sph-surface` reads a compressed time folder as the plain one: the surface of the same run
/// written with and without `writeCompression` is byte-identical.
#[test]
fn surface_of_compressed_fields_is_the_same() {
    let surface_of = |compression: &str| {
        let (tmp, dir) = copy_case("damBreak");
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", "0.004");
        set_entry(&cd, "writeInterval", "0.004");
        set_entry(&cd, "writeCompression", compression);
        set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.012");
        solve(&dir);
        let s = sphwater::app::run_surface(
            &dir,
            &sphwater::app::SurfaceOptions {
                quiet: true,
                times: sphwater::app::TimeSelect::Latest,
                ..Default::default()
            },
        )
        .expect("sph-surface reads the time folder");
        assert_eq!(s.frames, 1);
        let vtp = std::fs::read(dir.join("VTK/surface_0001.vtp")).unwrap();
        (tmp, vtp)
    };
    let (_a, plain) = surface_of("off");
    let (_b, packed) = surface_of("compressed");
    assert!(!plain.is_empty());
    assert!(plain == packed, "surface differs when read from .gz fields");
}

/// Issue 28 items 1 and 2: folder names (six significant digits) that round below or above the
/// exact time that wrote them. A `writeControl timeStep` run (every 7th step) is split into
/// three runs with restarts from non-round times; the series must list one frame per time
/// folder, equal the uninterrupted run's, and the final fields be byte-identical. Then
/// `sph-surface -time` with two folder names writes the surfaces numbered as those folders'
/// particle frames.
#[test]
fn restart_at_non_round_write_times_keeps_one_frame_per_folder() {
    for solver in ["wcsph", "dfsph"] {
        let setup = |stop: &str| {
            let (tmp, dir) = copy_case("damBreak");
            let cd = dir.join("system/controlDict");
            set_entry(&cd, "endTime", stop);
            set_entry(&cd, "writeControl", "timeStep");
            set_entry(&cd, "writeInterval", "7");
            set_entry(&cd, "startFrom", "latestTime");
            let sd = dir.join("system/sphDict");
            set_entry(&sd, "particleSpacing", "0.012");
            set_solver(&dir, solver);
            (tmp, dir)
        };
        let end = if solver == "dfsph" { "0.06" } else { "0.006" };
        let (_a, straight) = setup(end);
        solve(&straight);
        let folders = sphwater::io::time_folder::time_folders(&straight, "water").unwrap();
        let names: Vec<&str> = folders.iter().map(|(_, n)| n.as_str()).collect();
        assert!(names.len() >= 6, "{solver}: only {} folders", names.len());
        let rounded: Vec<&(f64, String)> = folders
            .iter()
            .filter(|(_, n)| {
                let exact = sphwater::io::time_folder::folder_time(&straight.join(n)).unwrap();
                n.parse::<f64>().unwrap() != exact
            })
            .collect();
        println!(
            "{solver}: {} folders, {} of them named by a rounded time, e.g. {:?}",
            folders.len(),
            rounded.len(),
            rounded.first()
        );
        assert!(!rounded.is_empty(), "the test needs non-round write times");
        // the split run: `stopAt nextWrite` stops each of three runs at the next (non-round)
        // write time, as a kill after that write would; the fourth runs to the end
        let (_b, split) = setup(end);
        let cd = split.join("system/controlDict");
        set_entry(&cd, "stopAt", "nextWrite");
        assert!(!solve(&split).restarted);
        assert!(solve(&split).restarted);
        assert!(solve(&split).restarted);
        set_entry(&cd, "stopAt", "endTime");
        assert!(solve(&split).restarted);
        let series = std::fs::read_to_string(split.join("VTK/particles.vtu.series")).unwrap();
        let got = sphwater::io::time_folder::time_folders(&split, "water").unwrap();
        let entries = series.matches("\"name\"").count();
        println!(
            "{solver}: split run: {entries} series entries for {} time folders (straight run: {})",
            got.len(),
            folders.len()
        );
        assert_eq!(entries, got.len());
        assert_eq!(
            series,
            std::fs::read_to_string(straight.join("VTK/particles.vtu.series")).unwrap()
        );
        let last = Path::new(names.last().unwrap()).join("lagrangian/water");
        for f in ["positions", "U", "rho", "p"] {
            let a = std::fs::read(straight.join(&last).join(f)).unwrap();
            let b = std::fs::read(split.join(&last).join(f)).unwrap();
            assert!(a == b, "{solver}: {f} differs after two restarts");
        }
        if solver == "wcsph" {
            // item 2: -time NAME,NAME selects by the names and numbers by the particle frames
            let pick = format!("{},{}", names[1], names[2]);
            let s = sphwater::app::run_surface(
                &straight,
                &sphwater::app::SurfaceOptions {
                    quiet: true,
                    times: sphwater::app::TimeSelect::Spec(pick.clone()),
                    ..Default::default()
                },
            )
            .expect("sph-surface -time with folder names");
            assert_eq!(s.frames, 2, "-time {pick}");
            for k in [1, 2] {
                let f = straight.join(format!("VTK/surface_{k:04}.vtp"));
                assert!(f.is_file(), "{} missing for -time {pick}", f.display());
            }
        }
    }
}
