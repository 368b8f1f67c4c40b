//! Lab note: `startFrom latestTime` resumes bit for bit. A run 0 → 0.006 s is compared with
//! a run 0 → 0.003 s followed by a restart to 0.006 s: the final time folders must be
//! byte-identical (ascii and binary formats), and the VTU series must list every frame once.

mod common;
use common::*;

fn check(format: &str) {
    let setup = |end: &str| {
        let (tmp, dir) = copy_case("damBreak");
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", end);
        set_entry(&cd, "writeInterval", "0.001");
        set_entry(&cd, "writeFormat", format);
        set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.012");
        (tmp, dir)
    };
    let (_a, straight) = setup("0.006");
    let s1 = solve(&straight);
    let (_b, split) = setup("0.003");
    solve(&split);
    let cd = split.join("system/controlDict");
    set_entry(&cd, "endTime", "0.006");
    set_entry(&cd, "startFrom", "latestTime");
    let s2 = solve(&split);
    println!(
        "{format}: straight run {} steps; restarted run resumed = {}, {} more steps",
        s1.steps, s2.restarted, s2.steps
    );
    assert!(s2.restarted);
    for f in ["positions", "U", "rho", "p", "origId"] {
        let a = std::fs::read(straight.join("0.006/lagrangian/water").join(f)).unwrap();
        let b = std::fs::read(split.join("0.006/lagrangian/water").join(f)).unwrap();
        assert!(a == b, "{format}: {f} differs after restart");
    }
    let ta = std::fs::read_to_string(straight.join("0.006/uniform/time")).unwrap();
    let tb = std::fs::read_to_string(split.join("0.006/uniform/time")).unwrap();
    assert_eq!(ta, tb, "uniform/time differs (step index or time)");
    let series = std::fs::read_to_string(split.join("VTK/particles.vtu.series")).unwrap();
    let frames = series.matches("\"name\"").count();
    println!("series after restart lists {frames} frames (expected 7: 0, 0.001 … 0.006)");
    assert_eq!(frames, 7);
    assert_eq!(
        series,
        std::fs::read_to_string(straight.join("VTK/particles.vtu.series")).unwrap()
    );
}

#[test]
fn restart_is_bit_identical_ascii() {
    check("ascii");
}

#[test]
fn restart_is_bit_identical_binary() {
    check("binary");
}
