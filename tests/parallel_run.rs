//! `sph-solve -parallel` as a library call (issue 26, stage 2): damBreak run on 1, 2 and 3
//! in-process ranks (`parallel::thread_comm`) writes the serial run's time folders, VTU frames,
//! series indices, boundary frame and function-object files (probes, forces, interface
//! heights) byte for byte, with WCSPH and with DFSPH;
//! a run stopped at a write time on 3 ranks and restarted on 2 ends byte-identical too.

mod common;
use common::{copy_case, outputs, set_entry, submerged_sphere_case};
use sphwater::app::{run_solve, run_solve_decomposed, with_threads, SolveOptions};
use sphwater::parallel::thread_comm;
use std::collections::BTreeMap;
use std::fs;
use std::path::Path;

fn quiet() -> SolveOptions {
    SolveOptions {
        threads: Some(1),
        quiet: true,
        ..Default::default()
    }
}

/// Runs the case in `dir` on `ranks` in-process ranks (each its own thread, rank r with
/// `opts(r)`) and returns each rank's outcome: `Ok` or the error's message.
fn outcomes(
    dir: &Path,
    ranks: usize,
    opts: impl Fn(usize) -> SolveOptions,
) -> Vec<Result<(), String>> {
    let comms = thread_comm::ranks(ranks);
    std::thread::scope(|s| {
        let runs: Vec<_> = comms
            .iter()
            .enumerate()
            .map(|(r, c)| {
                let o = opts(r);
                s.spawn(move || with_threads(Some(1), || run_solve_decomposed(dir, &o, c)))
            })
            .collect();
        runs.into_iter()
            .enumerate()
            .map(|(r, h)| match h.join() {
                Ok(res) => res.map(|_| ()).map_err(|e| e.to_string()),
                Err(_) => Err(format!("rank {r} panicked")),
            })
            .collect()
    })
}

/// Runs the case in `dir` on `ranks` in-process ranks; every rank must finish.
fn run_on(dir: &Path, ranks: usize) {
    let failed: Vec<String> = outcomes(dir, ranks, |_| quiet())
        .into_iter()
        .enumerate()
        .filter_map(|(r, o)| o.err().map(|e| format!("rank {r}: {e}")))
        .collect();
    assert!(failed.is_empty(), "{ranks} ranks: {failed:?}");
}

/// Every output of a run: time folders, VTK/ and postProcessing/.
fn all_outputs(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = outputs(dir);
    let pp = dir.join("postProcessing");
    for set in fs::read_dir(&pp).into_iter().flatten().flatten() {
        for start in fs::read_dir(set.path()).unwrap().flatten() {
            for f in fs::read_dir(start.path()).unwrap().flatten() {
                let rel = f.path().strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, fs::read(f.path()).unwrap());
            }
        }
    }
    out
}

/// The files of `a` and `b` that differ or exist in one only.
fn differences(a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>) -> Vec<String> {
    let mut d: Vec<String> = a
        .iter()
        .filter(|(k, v)| b.get(*k) != Some(v))
        .map(|(k, _)| k.clone())
        .collect();
    d.extend(b.keys().filter(|k| !a.contains_key(*k)).cloned());
    d
}

/// damBreak with `edits` to its sphDict (10 mm unless they say) and controlDict, to `end`.
fn case_with(edits: &[(&str, &str)], end: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let (tmp, dir) = copy_case("damBreak");
    let cd = dir.join("system/controlDict");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.01");
    set_entry(&cd, "writeInterval", "0.01");
    for (k, v) in edits {
        match *k {
            "writeInterval" | "writeFormat" => set_entry(&cd, k, v),
            _ => set_entry(&dir.join("system/sphDict"), k, v),
        }
    }
    set_entry(&cd, "endTime", end);
    (tmp, dir)
}

/// Runs a copy of the case serially and on 1–3 ranks and compares every file.
fn same_files_on_one_to_three_ranks(edits: &[(&str, &str)], end: &str) {
    same_files_on(&[1, 2, 3], edits, end);
}

/// Runs a copy of the case serially and on each of `rank_counts` and compares every file.
fn same_files_on(rank_counts: &[usize], edits: &[(&str, &str)], end: &str) {
    let (_t0, serial) = case_with(edits, end);
    let s = run_solve(&serial, &quiet()).expect("serial run");
    let want = all_outputs(&serial);
    let folders = want.keys().filter(|k| k.ends_with("/positions")).count();
    println!(
        "serial: {} particles, {} steps, {} files, {folders} time folders",
        s.particles,
        s.steps,
        want.len()
    );
    assert!(folders >= 3, "the run wrote {folders} time folders");
    for &ranks in rank_counts {
        let (_t, dir) = case_with(edits, end);
        run_on(&dir, ranks);
        let got = all_outputs(&dir);
        let diff = differences(&want, &got);
        println!("{ranks} ranks: {} files, {} differ", got.len(), diff.len());
        assert!(
            diff.is_empty(),
            "{ranks} ranks: files differ from the serial run's: {diff:?}"
        );
    }
}

#[test]
fn wcsph_on_one_to_three_ranks_writes_the_serial_run_byte_for_byte() {
    same_files_on_one_to_three_ranks(&[], "0.03");
}

#[test]
fn dfsph_on_one_to_three_ranks_writes_the_serial_run_byte_for_byte() {
    same_files_on_one_to_three_ranks(&[("pressureSolver", "{ type dfsph; }")], "0.06");
}

/// At the shipped 6 mm (28 k particles) the writer blocks of 16 384 ids split over two ranks,
/// at 5.5 mm (37 k) over three, so several ranks write parts of every file (ascii fields here,
/// binary above).
#[test]
fn writer_blocks_split_over_ranks_in_ascii_and_binary() {
    let fine = [("particleSpacing", "0.006"), ("writeInterval", "0.002")];
    same_files_on(
        &[2, 3],
        &[fine[0], fine[1], ("writeFormat", "ascii")],
        "0.004",
    );
    same_files_on(&[2], &fine, "0.004");
    // 5.5 mm: more than two blocks, so three ranks write, and the VTU's base64 stream is cut
    // at two rank boundaries
    let finer = [("particleSpacing", "0.0055"), ("writeInterval", "0.002")];
    same_files_on(&[3], &finer, "0.004");
}

/// `serial` run to 0.03 s serially, `dir` (the same case, ending at 0.02 s) on 3 ranks and
/// then restarted from its last folder on 2 to 0.03 s: every time folder and frame, the series
/// indices and the boundary frame are the serial run's; `must` names a file the run writes.
fn restarted_on_two_is_the_serial_run(serial: &Path, dir: &Path, must: &str) {
    run_solve(serial, &quiet()).expect("serial run");
    run_on(dir, 3);
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.03");
    set_entry(&cd, "startFrom", "latestTime");
    run_on(dir, 2);
    let (want, got) = (outputs(serial), outputs(dir));
    let diff = differences(&want, &got);
    println!(
        "restarted on 2 ranks: {} files, {} differ from the serial run's",
        got.len(),
        diff.len()
    );
    assert!(want.keys().any(|k| k.starts_with(must)), "no {must}");
    assert!(diff.is_empty(), "files differ after the restart: {diff:?}");
}

/// Stopped at a write time on 3 ranks, restarted from it on 2: the serial run's last folder.
#[test]
fn a_run_stopped_on_three_ranks_and_restarted_on_two_ends_as_the_serial_run() {
    let (_t0, serial) = case_with(&[], "0.03");
    let (_t1, dir) = case_with(&[], "0.02");
    restarted_on_two_is_the_serial_run(&serial, &dir, "0.03/");
}

/// Runs on `ranks` and returns every rank's error message ("ok" where it finished).
fn errors_on(dir: &Path, ranks: usize) -> Vec<String> {
    outcomes(dir, ranks, |_| quiet())
        .into_iter()
        .map(|o| o.err().unwrap_or_else(|| "ok".into()))
        .collect()
}

#[test]
fn a_decomposition_that_does_not_fit_the_run_is_a_clear_error() {
    let (_t, dir) = case_with(&[], "0.01");
    let dict = dir.join("system/decomposeParDict");
    let head = "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    object decomposeParDict;\n}\n";
    fs::write(&dict, format!("{head}numberOfSubdomains 4;\nmethod rcb;\n")).unwrap();
    let e = errors_on(&dir, 2);
    println!("{e:?}");
    assert!(e.iter().all(|m| m.contains("decomposeParDict:8")
        && m.contains("numberOfSubdomains is 4")
        && m.contains("2 ranks")));
    fs::write(
        &dict,
        format!("{head}numberOfSubdomains 2;\nmethod scotch;\n"),
    )
    .unwrap();
    let e = errors_on(&dir, 2);
    println!("{e:?}");
    assert!(e
        .iter()
        .all(|m| m.contains("decomposeParDict:9") && m.contains("method scotch is not available")));
    // nothing was written
    assert!(!dir.join("0").exists(), "a refused run wrote a time folder");
}

/// damBreakCylinder (a mesh obstacle, `forces` on it and `interfaceHeight` gauges) with a
/// second `forces` object on the domain walls, which carry the whole column's weight from the
/// first step, so that every rank's particles add to the loads.
fn cylinder_case(solver: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let (tmp, dir) = copy_case("damBreakCylinder");
    let cd = dir.join("system/controlDict");
    let text = fs::read_to_string(&cd).unwrap();
    let walls = "    wallLoad\n    {\n        type forces;\n        patches (walls);\n        CofR (0.3 0 0.073);\n    }\n\n    cylinderLoad";
    fs::write(&cd, text.replacen("    cylinderLoad", walls, 1)).unwrap();
    set_entry(&cd, "writeInterval", "0.01");
    set_entry(&cd, "endTime", "0.03");
    set_entry(&dir.join("system/sphDict"), "pressureSolver", solver);
    (tmp, dir)
}

/// The loads of `forces` and the heights of `interfaceHeight`, with the probes, as the serial
/// run writes them: each rank sums its own particles' loads exactly (integers, solver
/// `load_sums.rs`) and the ranks' sums are added; each gauge point is answered by the rank
/// that owns it.
#[test]
fn forces_and_interface_heights_on_two_and_three_ranks_are_the_serial_runs() {
    for solver in ["{ type wcsph; }", "{ type dfsph; }"] {
        let (_t0, serial) = cylinder_case(solver);
        run_solve(&serial, &quiet()).expect("serial run");
        let want = all_outputs(&serial);
        let wall = String::from_utf8(want["postProcessing/wallLoad/0/force.dat"].clone()).unwrap();
        let last: Vec<f64> = wall
            .lines()
            .last()
            .unwrap()
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        // the water, falling and spreading, presses the walls down and the back wall back
        // (its weight m g is 61 N)
        println!(
            "{solver}: wall load at t = {} s: {:?} N",
            last[0],
            &last[1..4]
        );
        assert!(last[2] < -10.0, "the walls' vertical load is {} N", last[2]);
        assert!(
            last[1] < -10.0,
            "the walls' load along the flow is {} N",
            last[1]
        );
        for name in ["cylinderLoad/0/moment.dat", "height/0/height.dat"] {
            assert!(
                want.contains_key(&format!("postProcessing/{name}")),
                "no {name}"
            );
        }
        for ranks in [2, 3] {
            let (_t, dir) = cylinder_case(solver);
            run_on(&dir, ranks);
            let diff = differences(&want, &all_outputs(&dir));
            println!("{solver} on {ranks} ranks: {} files differ", diff.len());
            assert!(diff.is_empty(), "{ranks} ranks: files differ: {diff:?}");
        }
    }
}

/// `case` at `spacing` with `solver`, written every 0.01 s to `end`.
fn shortened(
    case: &str,
    spacing: &str,
    solver: &str,
    end: &str,
) -> (tempfile::TempDir, std::path::PathBuf) {
    let (tmp, dir) = copy_case(case);
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "writeInterval", "0.01");
    set_entry(&cd, "endTime", end);
    set_entry(&dir.join("system/sphDict"), "particleSpacing", spacing);
    set_entry(&dir.join("system/sphDict"), "pressureSolver", solver);
    (tmp, dir)
}

/// A gate in prescribed motion (damBreakGate) and a box floating in a pool that the dam break
/// hits (damBreakFloatingBox), with both solvers: every rank holds the moving samples and
/// steps the floating body alike from the loads summed over the ranks, so the time folders
/// (the body's state in `uniform/` included), the boundary and solid series, `motion.dat` and
/// the loads are the serial run's byte for byte.
#[test]
fn moving_and_floating_solids_on_two_and_three_ranks_are_the_serial_runs() {
    for (case, solver) in [
        ("damBreakGate", "{ type wcsph; }"),
        ("damBreakFloatingBox", "{ type wcsph; }"),
        ("damBreakFloatingBox", "{ type dfsph; }"),
    ] {
        let (_t0, serial) = shortened(case, "0.008", solver, "0.03");
        run_solve(&serial, &quiet()).expect("serial run");
        let want = all_outputs(&serial);
        let motion = want
            .keys()
            .find(|k| k.ends_with("/motion.dat"))
            .expect("a motion.dat");
        let rows = String::from_utf8(want[motion].clone()).unwrap();
        let last = rows.lines().last().unwrap().to_string();
        println!("{case} {solver}: {} files; {motion}: {last}", want.len());
        assert!(
            want.keys().any(|k| k.starts_with("VTK/solids/")),
            "no solid series"
        );
        for ranks in [2, 3] {
            let (_t, dir) = shortened(case, "0.008", solver, "0.03");
            run_on(&dir, ranks);
            let diff = differences(&want, &all_outputs(&dir));
            println!("  on {ranks} ranks: {} files differ", diff.len());
            assert!(
                diff.is_empty(),
                "{case}, {ranks} ranks: files differ: {diff:?}"
            );
        }
    }
}

/// The floating box stopped at a write time on 3 ranks and restarted on 2 from its folder's
/// body state: the serial run's files.
#[test]
fn a_floating_body_stopped_on_three_ranks_and_restarted_on_two_ends_as_the_serial_run() {
    let solver = "{ type dfsph; }";
    let (_t0, serial) = shortened("damBreakFloatingBox", "0.008", solver, "0.03");
    let (_t1, dir) = shortened("damBreakFloatingBox", "0.008", solver, "0.02");
    restarted_on_two_is_the_serial_run(&serial, &dir, "0.03/uniform/");
}

/// SIGTERM on one rank (the batch system's time limit): every rank finishes the same step and
/// the ranks write the folder a serial run stopped the same way writes.
#[test]
fn sigterm_on_one_rank_stops_every_rank_with_the_serial_runs_last_folder() {
    use std::sync::atomic::AtomicUsize;
    use std::sync::Arc;
    let stopped = |stop: Arc<AtomicUsize>| SolveOptions {
        stop: Some(stop),
        ..quiet()
    };
    let (_t0, serial) = case_with(&[], "0.03");
    let e = run_solve(&serial, &stopped(Arc::new(AtomicUsize::new(15)))).unwrap_err();
    println!("serial: {e}");
    let (_t1, dir) = case_with(&[], "0.03");
    // the signal reaches rank 1 only
    let msgs: Vec<String> = outcomes(&dir, 3, |r| {
        stopped(Arc::new(AtomicUsize::new(if r == 1 { 15 } else { 0 })))
    })
    .into_iter()
    .map(|o| o.err().unwrap_or_else(|| "finished".into()))
    .collect();
    println!("ranks: {msgs:?}");
    assert!(msgs
        .iter()
        .all(|m| m.contains("stopped by signal 15") && m.contains("step 1")));
    let diff = differences(&outputs(&serial), &outputs(&dir));
    assert!(
        diff.is_empty(),
        "files differ from the serial run stopped alike: {diff:?}"
    );
}

#[test]
fn a_settled_start_on_two_and_three_ranks_is_the_serial_run() {
    // the settling stage (damped pseudo-steps before the start, then every rank rebuilt from
    // its settled particles) on the submerged sphere, both solvers
    for solver in ["{ type dfsph; }", "wcsph"] {
        let case = || {
            let (tmp, dir, _) = submerged_sphere_case([0.0613, 0.0737, 0.0588], 0.0337);
            let sd = dir.join("system/sphDict");
            set_entry(&sd, "pressureSolver", solver);
            set_entry(
                &sd,
                "settling",
                "{ type dynamicRelaxation; duration 0.05; }",
            );
            set_entry(&dir.join("system/controlDict"), "endTime", "0.02");
            set_entry(&dir.join("system/controlDict"), "writeInterval", "0.01");
            (tmp, dir)
        };
        let (_t0, serial) = case();
        let s = run_solve(&serial, &quiet()).expect("serial run");
        let want = all_outputs(&serial);
        let settled = s.settling.expect("the stage ran");
        println!(
            "{solver}: settled over {} steps, {} steps, {} files",
            settled.steps,
            s.steps,
            want.len()
        );
        for ranks in [2, 3] {
            let (_t, dir) = case();
            run_on(&dir, ranks);
            let diff = differences(&want, &all_outputs(&dir));
            println!("  {ranks} ranks: {} files differ", diff.len());
            assert!(diff.is_empty(), "{solver}, {ranks} ranks: {diff:?}");
        }
    }
}
