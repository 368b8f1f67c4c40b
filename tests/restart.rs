//! Lab note: `startFrom latestTime` resumes bit for bit. A run 0 → T is compared with a run
//! 0 → T/2 followed by a restart to T: the final time folders must be byte-identical (ascii and
//! binary formats, WCSPH and DFSPH, whose warm start `kappa`/`kappaV` is part of the state), and
//! the VTU series must list every frame once.

mod common;
use common::*;
use std::path::Path;

/// `end` and `half` as time names, the write interval (six intervals to `end`).
fn check(format: &str, solver: &str, (half, end, interval): (&str, &str, &str)) {
    let setup = |stop: &str| {
        let (tmp, dir) = copy_case("damBreak");
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", stop);
        set_entry(&cd, "writeInterval", interval);
        set_entry(&cd, "writeFormat", format);
        let sd = dir.join("system/sphDict");
        set_entry(&sd, "particleSpacing", "0.012");
        set_entry(&sd, "pressureSolver", &format!("{{ type {solver}; }}"));
        (tmp, dir)
    };
    let (_a, straight) = setup(end);
    let s1 = solve(&straight);
    let (_b, split) = setup(half);
    solve(&split);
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
    if solver == "dfsph" {
        fields.extend(["kappa", "kappaV"]);
    }
    let lag = Path::new(end).join("lagrangian/water");
    for f in fields {
        let a = std::fs::read(straight.join(&lag).join(f)).unwrap();
        let b = std::fs::read(split.join(&lag).join(f)).unwrap();
        assert!(a == b, "{format}, {solver}: {f} differs after restart");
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
    check("ascii", "wcsph", WCSPH_TIMES);
}

#[test]
fn restart_is_bit_identical_binary() {
    check("binary", "wcsph", WCSPH_TIMES);
}

#[test]
fn restart_is_bit_identical_dfsph_ascii() {
    check("ascii", "dfsph", DFSPH_TIMES);
}

#[test]
fn restart_is_bit_identical_dfsph_binary() {
    check("binary", "dfsph", DFSPH_TIMES);
}
