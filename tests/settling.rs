//! Lab notes on the settling stage before the start (`settling { type dynamicRelaxation; }`,
//! `solver/settling/dynamic_relaxation_day1965.rs`), on the submerged sphere of Δx = 1 cm,
//! whose curved surface the seeding lattice leaves gaps at:
//!
//! * the settled start is quiet: over the first 0.1 s the particles' largest and rms speeds stay
//!   a fraction of those from the seeding, both solvers;
//! * the settled state is the start folder: a run from it (a restart) writes the straight run's
//!   files byte for byte, both solvers; 1 and 2 threads give the same files;
//! * a case the stage cannot settle (a solid in motion, water in motion, no gravity and no
//!   damping time) is an error naming the file and line; a signal during the stage stops it
//!   with nothing written.

mod common;
use common::*;
use std::path::Path;

const SETTLE: &str = "{ type dynamicRelaxation; }";

/// The sphere case with `solver`, settled or not, to `end` with writes every `interval`.
fn sphere(
    solver: &str,
    settle: bool,
    end: &str,
    interval: &str,
) -> (tempfile::TempDir, std::path::PathBuf) {
    let (tmp, dir, _) = submerged_sphere_case([0.0613, 0.0737, 0.0588], 0.0337);
    let sd = dir.join("system/sphDict");
    set_entry(&sd, "pressureSolver", solver);
    if settle {
        set_entry(&sd, "settling", SETTLE);
    }
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", end);
    set_entry(&cd, "writeInterval", interval);
    (tmp, dir)
}

/// The largest and the rms particle speed [m/s] of the time folder `folder`.
fn speeds(folder: &Path) -> (f64, f64) {
    // the list's length, then its vectors
    let u = read_floats(&folder.join("lagrangian/water/U"));
    assert_eq!(u.len() % 3, 1);
    let s2: Vec<f64> = u[1..]
        .chunks_exact(3)
        .map(|c| c.iter().map(|x| x * x).sum())
        .collect();
    let max = s2.iter().cloned().fold(0.0, f64::max).sqrt();
    (max, (s2.iter().sum::<f64>() / s2.len() as f64).sqrt())
}

#[test]
fn a_settled_start_is_quiet() {
    // from the seeding the water runs into the gaps at the sphere's flanks (and WCSPH's column
    // rings): the largest speed over the first 0.1 s 0.70 m/s (DFSPH) and 0.63 m/s (WCSPH), the
    // rms 0.18 and 0.14 m/s; settled 0.061 / 0.020 and 0.066 / 0.018 m/s (docs/methods.md).
    // Tolerances: a third and a fifth of the seeding's
    for solver in ["{ type dfsph; }", "wcsph"] {
        let mut peak = [(0.0f64, 0.0f64); 2];
        for (k, settle) in [false, true].into_iter().enumerate() {
            let (_t, dir) = sphere(solver, settle, "0.1", "0.01");
            solve(&dir);
            for i in 1..=10 {
                let name = sphwater::case::time_name::time_name(i as f64 * 0.01, 6);
                let (max, rms) = speeds(&dir.join(name));
                peak[k] = (peak[k].0.max(max), peak[k].1.max(rms));
            }
            println!(
                "{solver}, {}: over 0.01–0.1 s the largest speed {:.3} m/s, the largest rms {:.3} m/s",
                if settle { "settled" } else { "from the seeding" },
                peak[k].0,
                peak[k].1
            );
        }
        assert!(
            peak[0].0 > 0.3,
            "{solver}: the seeding's start is not what the note says"
        );
        assert!(
            peak[1].0 < peak[0].0 / 3.0 && peak[1].1 < peak[0].1 / 5.0,
            "{solver}: settled {:?} against {:?}",
            peak[1],
            peak[0]
        );
    }
}

#[test]
fn a_restart_from_the_settled_start_folder_is_the_straight_run() {
    for solver in ["{ type dfsph; }", "wcsph"] {
        let (_a, straight) = sphere(solver, true, "0.03", "0.01");
        let s = solve(&straight);
        let settled = s.settling.expect("the stage ran");
        // the split run: the stage and the start folder only, then a restart from it
        let (_b, split) = sphere(solver, true, "0", "0.01");
        let first = solve(&split);
        assert!(first.settling.is_some() && first.steps == 0);
        let s2 = solve_to(&split, "0.03", None, 2);
        assert!(
            s2.restarted && s2.settling.is_none(),
            "the restart settled again"
        );
        let (want, got) = (outputs(&straight), outputs(&split));
        let differ: Vec<&String> = want
            .keys()
            .filter(|k| got.get(*k) != want.get(*k))
            .collect();
        println!(
            "{solver}: settled over {} steps, then {} steps; {} files, {} differ after the restart",
            settled.steps,
            s.steps,
            want.len(),
            differ.len()
        );
        assert!(want.len() > 10 && differ.is_empty(), "{solver}: {differ:?}");
    }
}

#[test]
fn one_and_two_threads_settle_alike() {
    let (_a, one) = sphere("{ type dfsph; }", true, "0.02", "0.01");
    let (_b, two) = sphere("{ type dfsph; }", true, "0.02", "0.01");
    solve_to(&one, "0.02", None, 1);
    solve_to(&two, "0.02", None, 2);
    let (a, b) = (outputs(&one), outputs(&two));
    println!("{} files", a.len());
    assert!(a.len() > 5 && a == b, "1 and 2 threads differ");
}

#[test]
fn what_the_stage_cannot_settle_is_an_error_naming_file_and_line() {
    let refused = |dir: &Path, want: &str| {
        let err = sphwater::app::run_solve(
            dir,
            &sphwater::app::SolveOptions {
                quiet: true,
                ..Default::default()
            },
        )
        .expect_err("refused")
        .to_string();
        println!("{err}");
        assert!(
            err.contains("system/sphDict:") && err.contains(want),
            "{err}"
        );
        assert!(
            !dir.join("0").exists(),
            "a refused case wrote a time folder"
        );
    };
    // a solid in motion: the gate of damBreakGate
    let (_a, gate) = copy_case("damBreakGate");
    set_entry(&gate.join("system/sphDict"), "settling", SETTLE);
    refused(&gate, "obstacle 'gate' has a motion");
    // water in motion
    let (_b, moving) = sphere("wcsph", true, "0.01", "0.01");
    let gd = moving.join("system/geometryDict");
    let text = std::fs::read_to_string(&gd).unwrap();
    std::fs::write(&gd, text.replace("velocity (0 0 0)", "velocity (0.1 0 0)")).unwrap();
    refused(&moving, "fluid block 'column' starts moving");
    // no gravity, so no default damping time
    let (_c, weightless) = sphere("wcsph", true, "0.01", "0.01");
    set_entry(&weightless.join("constant/g"), "value", "(0 0 0)");
    refused(&weightless, "give dampingTime");
}

#[test]
fn a_signal_during_the_stage_stops_it_with_nothing_written() {
    // the signal flag raised before the first pseudo-step (as by SIGTERM during the stage)
    let (_t, dir) = sphere("wcsph", true, "0.01", "0.01");
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(15));
    let opts = sphwater::app::SolveOptions {
        quiet: true,
        stop: Some(stop),
        ..Default::default()
    };
    let err = sphwater::app::run_solve(&dir, &opts).expect_err("stopped");
    println!("{err}");
    assert!(
        matches!(
            err,
            sphwater::Error::InterruptedSettling {
                signal: 15,
                steps: 1
            }
        ),
        "{err}"
    );
    assert!(!dir.join("0").exists() && !dir.join("VTK").exists());
}
