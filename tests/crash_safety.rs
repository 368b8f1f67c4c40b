//! Lab notes on what survives an interrupted run. The tiny case (damBreak at Δx = 2 cm, 735
//! particles, eleven write times to 0.02 s) is killed right after a chosen rename (the commit
//! point of every write, `SPHWATER_FAULT_KILL_AFTER_RENAME`, an abort that runs no destructor
//! and flushes no buffer, as SIGKILL), then restarted with `startFrom latestTime`. Expected:
//! every time folder, every VTU frame and the series index byte-identical to an uninterrupted
//! run, no temporary left behind, and probe files made of whole rows only. CI runs a few kill
//! points around one write; `SPHWATER_KILL_SWEEP=all` runs every rename of the run
//! (`tests/faults/kill_sweep.sh`).

mod common;

use common::{bin, copy_case, outputs, probe_rows_whole, set_entry, set_solver};
use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

fn tiny_case() -> (tempfile::TempDir, PathBuf) {
    let (tmp, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.02");
    set_entry(&cd, "writeInterval", "0.002");
    set_entry(&cd, "startFrom", "latestTime");
    (tmp, dir)
}

fn run(dir: &Path, kill_after: Option<u64>) -> Output {
    let mut c = Command::new(bin("sph-solve"));
    c.arg("-q").arg(dir).arg("--threads").arg("1");
    if let Some(n) = kill_after {
        c.env("SPHWATER_FAULT_KILL_AFTER_RENAME", n.to_string());
    }
    c.output().expect("run sph-solve")
}

/// Starts `sph-solve` on `dir` (log and errors captured) and returns once time folder `time`
/// is complete.
fn spawn_until(dir: &Path, time: &str) -> std::process::Child {
    let child = Command::new(bin("sph-solve"))
        .arg(dir)
        .arg("--threads")
        .arg("1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = std::time::Instant::now();
    while !dir.join(time).join("uniform/time").is_file() {
        assert!(
            started.elapsed().as_secs() < 120,
            "the run never reached {time}"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child
}

/// Kill after rename `n`, restart, compare. Returns `false` when the run had fewer renames.
fn kill_and_restart(n: u64, reference: &BTreeMap<String, Vec<u8>>) -> bool {
    let (_tmp, dir) = tiny_case();
    let killed = run(&dir, Some(n));
    if killed.status.success() {
        return false;
    }
    assert!(
        killed.status.code().is_none(),
        "kill point {n}: expected an abort, got {:?}: {}",
        killed.status,
        String::from_utf8_lossy(&killed.stderr)
    );
    let resumed = run(&dir, None);
    assert!(
        resumed.status.success(),
        "kill point {n}: the restart failed: {}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let got = outputs(&dir);
    let missing: Vec<_> = reference.keys().filter(|k| !got.contains_key(*k)).collect();
    let extra: Vec<_> = got.keys().filter(|k| !reference.contains_key(*k)).collect();
    let differ: Vec<_> = reference
        .iter()
        .filter(|(k, v)| got.get(*k).is_some_and(|g| g != *v))
        .map(|(k, _)| k)
        .collect();
    println!(
        "kill after rename {n:>3}: {} files, missing {missing:?}, extra {extra:?}, differing {differ:?}",
        got.len()
    );
    assert!(
        missing.is_empty() && extra.is_empty() && differ.is_empty(),
        "kill point {n}: the outputs after the restart differ from an uninterrupted run"
    );
    let rows = probe_rows_whole(&dir).unwrap_or_else(|e| panic!("kill point {n}: {e}"));
    assert!(rows > 0, "kill point {n}: no probe row");
    true
}

#[test]
fn a_kill_at_any_rename_leaves_whole_outputs_and_an_exact_restart() {
    let (_tmp, dir) = tiny_case();
    let out = run(&dir, None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let reference = outputs(&dir);
    let folders = reference
        .keys()
        .filter(|k| k.ends_with("uniform/time"))
        .count();
    println!(
        "uninterrupted run: {} files, {folders} time folders",
        reference.len()
    );
    assert_eq!(folders, 11);
    // the first write of the loop (t = 0.002): its field files, the folder rename, the frame
    // and both indices, with the set-up writes before it and the next write's first renames;
    // and the folder rename of t = 0.018, whose exact time (9 × 0.002 = 0.018000000000000002)
    // differs from its name's: the rebuilt index must hold the exact one
    let points: Vec<u64> = if std::env::var("SPHWATER_KILL_SWEEP").as_deref() == Ok("all") {
        (1..10_000).collect()
    } else {
        vec![
            1, 7, 14, 15, 16, 17, 18, 23, 24, 25, 26, 27, 28, 29, 31, 106,
        ]
    };
    let mut tried = 0;
    for n in points {
        if !kill_and_restart(n, &reference) {
            println!(
                "rename {n}: the run finished before it (it has {} renames)",
                n - 1
            );
            break;
        }
        tried += 1;
    }
    assert!(tried >= 10, "only {tried} kill points were reached");
}

#[test]
fn a_kill_while_replacing_a_folder_restores_the_old_one() {
    let (_tmp, dir) = tiny_case();
    assert!(run(&dir, None).status.success());
    let before = fs::read(dir.join("0.002/lagrangian/water/positions")).unwrap();
    // a re-run from the start resumes from 0 and replaces 0.002: moved aside to .0.002.old,
    // then the new one renamed in
    set_entry(&dir.join("system/controlDict"), "startFrom", "startTime");
    let mut found = None;
    for n in 1..40 {
        let out = run(&dir, Some(n));
        assert!(!out.status.success());
        if dir.join(".0.002.old").is_dir() && !dir.join("0.002").exists() {
            found = Some(n);
            break;
        }
    }
    let n = found.expect("no kill point between moving 0.002 aside and renaming the new one in");
    let restored = sphwater::io::time_folder::recover_interrupted_writes(&dir).unwrap();
    println!("killed after rename {n}: 0.002 moved aside; restored {restored:?}");
    assert_eq!(restored, vec!["0.002".to_string()]);
    assert_eq!(
        fs::read(dir.join("0.002/lagrangian/water/positions")).unwrap(),
        before
    );
    assert!(!dir.join(".0.002.old").exists());
}

#[test]
fn a_failed_rerun_keeps_the_previous_probe_history() {
    let (_tmp, dir) = tiny_case();
    assert!(run(&dir, None).status.success());
    let file = dir.join("postProcessing/probes/0/p");
    let before = fs::read(&file).unwrap();
    let rows = before.iter().filter(|&&b| b == b'\n').count();
    // the re-run from the start dies before its first write time in the loop
    set_entry(&dir.join("system/controlDict"), "startFrom", "startTime");
    let out = run(&dir, Some(16));
    assert!(!out.status.success());
    let after = fs::read(&file).unwrap();
    println!(
        "probe file p: {rows} lines before the failed re-run, {} after",
        after.iter().filter(|&&b| b == b'\n').count()
    );
    assert_eq!(after, before, "the failed re-run changed the probe history");
}

#[test]
fn sigterm_writes_a_last_folder_and_the_restart_matches_an_uninterrupted_run() {
    let longer = |dir: &Path| {
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", "0.3");
        set_entry(&cd, "writeInterval", "0.01");
    };
    let (_t0, reference) = tiny_case();
    longer(&reference);
    assert!(run(&reference, None).status.success());

    let (_t1, dir) = tiny_case();
    longer(&dir);
    let child = spawn_until(&dir, "0.05");
    let kill = Command::new("kill")
        .arg("-TERM")
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let msg = String::from_utf8_lossy(&out.stderr);
    println!("exit {:?}: {msg}", out.status.code());
    assert_eq!(
        out.status.code(),
        Some(143),
        "SIGTERM: expected exit 128 + 15"
    );
    assert!(msg.contains("stopped by signal 15"), "{msg}");
    // the last folder is whole and has its frame
    let folders = sphwater::io::time_folder::time_folders(&dir, "water").unwrap();
    let (t_last, last) = folders.last().unwrap().clone();
    assert!(
        msg.contains(&last),
        "the message names the last folder {last}: {msg}"
    );
    let series = fs::read_to_string(dir.join("VTK/particles.vtu.series")).unwrap();
    let frames = series.matches("\"name\"").count();
    let last_frame = format!("particles_{:04}.vtu", folders.len() - 1);
    assert_eq!(frames, folders.len(), "one frame per time folder");
    assert!(series.contains(&last_frame) && dir.join("VTK").join(&last_frame).is_file());
    println!(
        "stopped at {last} (t = {t_last} s), {} folders",
        folders.len()
    );
    // the run goes on from there to the same end state as the uninterrupted one
    assert!(run(&dir, None).status.success());
    for f in ["positions", "U", "rho", "p"] {
        let rel = format!("0.3/lagrangian/water/{f}");
        assert_eq!(
            fs::read(dir.join(&rel)).unwrap(),
            fs::read(reference.join(&rel)).unwrap(),
            "{rel} after stop + restart differs from the uninterrupted run"
        );
    }
}

#[test]
fn stop_at_controls_where_the_run_ends() {
    for (stop_at, folders_expected) in [("writeNow", 2), ("noWriteNow", 1), ("nextWrite", 2)] {
        let (_tmp, dir) = tiny_case();
        set_entry(&dir.join("system/controlDict"), "stopAt", stop_at);
        let out = run(&dir, None);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let folders = sphwater::io::time_folder::time_folders(&dir, "water").unwrap();
        let names: Vec<_> = folders.iter().map(|f| f.1.as_str()).collect();
        println!("stopAt {stop_at}: folders {names:?} (expected {folders_expected})");
        assert_eq!(folders.len(), folders_expected);
        if stop_at == "nextWrite" {
            assert_eq!(
                names[1], "0.002",
                "nextWrite stops at the first regular write"
            );
        }
        if stop_at == "writeNow" {
            // one step, then a write at that step's time
            assert!(folders[1].0 > 0.0 && folders[1].0 < 0.002, "{names:?}");
        }
    }
}

/// Runs the tiny case towards endTime 100 (a folder every 0.01 s), calls `edit` on its
/// controlDict once the run has started, and returns the run's log, its folder count and its
/// last folder's name.
fn edit_the_running_case(edit: impl FnOnce(&Path)) -> (String, usize, String) {
    let (_tmp, dir) = tiny_case();
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "100");
    set_entry(&cd, "writeInterval", "0.01");
    let child = spawn_until(&dir, "0.02");
    // a new modification time even on coarse-grained file systems
    std::thread::sleep(std::time::Duration::from_millis(20));
    edit(&cd);
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let folders = sphwater::io::time_folder::time_folders(&dir, "water").unwrap();
    let last = folders.last().unwrap().1.clone();
    let log = String::from_utf8_lossy(&out.stdout).into_owned();
    (log, folders.len(), last)
}

#[test]
fn a_changed_end_time_applies_to_the_running_case() {
    let (log, n, last) = edit_the_running_case(|cd| set_entry(cd, "endTime", "0.1"));
    println!("endTime 100 changed to 0.1 while running: last folder {last} ({n} folders)");
    assert!(log.contains("Re-read system/controlDict"), "{log}");
    assert_eq!(last, "0.1");
}

/// A save that truncates controlDict and writes it a moment later (an editor writing in place,
/// `cat > controlDict`) is read once whole: no warning about the empty file in between, and the
/// new endTime applies.
#[test]
fn a_controldict_saved_in_two_writes_is_read_whole() {
    let (log, _, last) = edit_the_running_case(|cd| {
        let whole = fs::read_to_string(cd)
            .unwrap()
            .replace("endTime 100;", "endTime 0.1;");
        assert!(whole.contains("endTime 0.1;"));
        fs::write(cd, "").unwrap();
        std::thread::sleep(std::time::Duration::from_millis(30));
        fs::write(cd, &whole).unwrap();
    });
    let warned: Vec<&str> = log
        .lines()
        .filter(|l| l.contains("cannot be used"))
        .collect();
    println!(
        "controlDict emptied, then written 30 ms later: warnings {warned:?}; last folder {last}"
    );
    assert!(warned.is_empty(), "{log}");
    assert_eq!(last, "0.1");
}

#[test]
fn time_names_never_replace_a_folder_of_another_time() {
    // startTime 1 with steps of 1e-6: at 6 digits 1.000001 … 1.00001 are distinct, but the
    // start folder "1" must keep t = 1
    let (_tmp, dir) = tiny_case();
    let cd = dir.join("system/controlDict");
    for (k, v) in [
        ("startFrom", "startTime"),
        ("startTime", "1"),
        ("endTime", "1.00001"),
        ("writeInterval", "1e-6"),
        ("deltaT", "1e-6"),
        ("maxDeltaT", "1e-6"),
    ] {
        set_entry(&cd, k, v);
    }
    assert!(run(&dir, None).status.success());
    let folders = sphwater::io::time_folder::time_folders(&dir, "water").unwrap();
    let names: Vec<_> = folders.iter().map(|f| f.1.clone()).collect();
    println!("startTime 1, 10 steps of 1e-6: {names:?}");
    assert_eq!(folders.len(), 11);
    for (t, name) in &folders {
        let ut = fs::read_to_string(dir.join(name).join("uniform/time")).unwrap();
        let value: f64 = ut
            .lines()
            .find_map(|l| l.trim().strip_prefix("value"))
            .unwrap()
            .trim()
            .trim_end_matches(';')
            .parse()
            .unwrap();
        assert!((value - t).abs() < 1e-12, "{name} holds t = {value}");
    }

    // timePrecision 1: 0.012 and 0.014 are both "0.01"; the precision is raised and kept
    let (_tmp, dir) = tiny_case();
    set_entry(&dir.join("system/controlDict"), "timePrecision", "1");
    let out = run(&dir, None);
    assert!(out.status.success());
    let folders = sphwater::io::time_folder::time_folders(&dir, "water").unwrap();
    let names: Vec<_> = folders.iter().map(|f| f.1.clone()).collect();
    println!("timePrecision 1: {names:?}");
    assert_eq!(folders.len(), 11, "every write time keeps its folder");
    let times: Vec<f64> = folders.iter().map(|f| f.0).collect();
    for (k, t) in times.iter().enumerate() {
        assert!(
            (t - 0.002 * k as f64).abs() < 1e-12,
            "folder {k} is t = {t}"
        );
    }
}

#[test]
fn a_folder_that_is_not_a_time_folder_is_never_replaced() {
    let (_tmp, dir) = tiny_case();
    // the user's own folder where the run would write 0.01
    fs::create_dir_all(dir.join("0.01")).unwrap();
    fs::write(dir.join("0.01/notes.txt"), "mine").unwrap();
    // and names Rust would read as times but OpenFOAM never writes
    for name in ["nan", "inf", "-inf"] {
        let lag = dir.join(name).join("lagrangian/water");
        fs::create_dir_all(&lag).unwrap();
        fs::write(lag.join("positions"), "garbage").unwrap();
        fs::create_dir_all(dir.join(name).join("uniform")).unwrap();
        fs::write(dir.join(name).join("uniform/time"), "garbage").unwrap();
    }
    let out = run(&dir, None);
    let msg = String::from_utf8_lossy(&out.stderr);
    println!("exit {:?}: {msg}", out.status.code());
    assert_eq!(out.status.code(), Some(1));
    assert!(
        msg.contains("0.01") && msg.contains("not a time folder"),
        "{msg}"
    );
    assert_eq!(
        fs::read_to_string(dir.join("0.01/notes.txt")).unwrap(),
        "mine"
    );
    let folders = sphwater::io::time_folder::time_folders(&dir, "water").unwrap();
    assert!(folders.iter().all(|f| f.0.is_finite()), "{folders:?}");
}

#[test]
fn a_file_size_limit_stops_the_run_with_whole_files() {
    // `ulimit -f` caps every file at 64 KiB: the probe file U (150 bytes a step) reaches it
    // near t = 0.2 s, long after the first time folders. The shell leaves SIGXFSZ at its
    // default (end the process): sph-solve handles it itself (issue 28 item 4), so the write
    // fails with EFBIG as on a full disk. WCSPH: its steps are short enough for the probe
    // file to reach the limit (DFSPH takes fewer, longer steps and writes fewer rows)
    let (_tmp, dir) = tiny_case();
    set_solver(&dir, "wcsph");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.5");
    set_entry(&cd, "writeInterval", "0.01");
    let out = Command::new("bash")
        .arg("-c")
        .arg("trap - XFSZ; ulimit -f 64; exec \"$0\" -q --threads 1 \"$1\"")
        .arg(bin("sph-solve"))
        .arg(&dir)
        .output()
        .unwrap();
    let msg = String::from_utf8_lossy(&out.stderr);
    println!("exit {:?}: {msg}", out.status.code());
    assert_eq!(out.status.code(), Some(1));
    assert!(
        msg.contains("postProcessing"),
        "the error names the file: {msg}"
    );
    let rows = probe_rows_whole(&dir).unwrap();
    let folders = sphwater::io::time_folder::time_folders(&dir, "water").unwrap();
    println!(
        "at the limit: {rows} whole probe rows, {} time folders, last {}",
        folders.len(),
        folders.last().unwrap().1
    );
    assert!(folders.len() > 10);
    // without the limit the run resumes and finishes, and nothing temporary is left
    let out = run(&dir, None);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let leftovers: Vec<_> = fs::read_dir(&dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "left behind: {leftovers:?}");
    probe_rows_whole(&dir).unwrap();
}

/// Issue 28 item 3: `purgeWrite` moves a folder aside (`.NAME.purge`, one rename) before
/// deleting it, so a kill while it deletes leaves no half folder under a time name. Killed
/// right after that rename (the folder's files all still there, under the aside name), the
/// restart removes the aside folder and its outputs equal an uninterrupted run's.
#[test]
fn a_kill_during_purge_write_leaves_no_half_folder_and_an_exact_restart() {
    let purge_case = || {
        let (tmp, dir) = tiny_case();
        set_entry(&dir.join("system/controlDict"), "purgeWrite", "3");
        (tmp, dir)
    };
    let (_ref_tmp, ref_dir) = purge_case();
    assert!(run(&ref_dir, None).status.success());
    let reference = outputs(&ref_dir);
    let mut found = None;
    for n in 1..200 {
        let (_tmp, dir) = purge_case();
        let out = run(&dir, Some(n));
        if out.status.success() {
            break;
        }
        let aside: Vec<String> = fs::read_dir(&dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".purge"))
            .collect();
        if aside.is_empty() {
            continue;
        }
        assert!(run(&dir, None).status.success(), "restart after kill {n}");
        let after = outputs(&dir);
        let same = after == reference;
        println!(
            "killed after rename {n}: {aside:?} left; restart: {} files, identical to the uninterrupted run: {same}",
            after.len()
        );
        assert!(same, "kill point {n}: outputs differ after the restart");
        found = Some(n);
        break;
    }
    assert!(found.is_some(), "no kill point found inside a purge");
}

/// Issue 28 item 6: the write-time and step guards, at the start and after every runtime edit.
/// At the start, `writeInterval 1e-12` (adjustableRunTime: a folder and a shortened step at
/// every 1e-12 s) is an error naming the key; edited into a running case, it and a `maxDeltaT`
/// or `deltaT` that could not reach endTime are refused with a warning, and the run finishes
/// with the settings it had, as an uninterrupted run does.
#[test]
fn write_time_and_step_guards_hold_at_the_start_and_after_runtime_edits() {
    let (_tmp, dir) = tiny_case();
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "writeInterval", "1e-12");
    let out = run(&dir, None);
    let msg = String::from_utf8_lossy(&out.stderr);
    println!(
        "writeInterval 1e-12 at the start: exit {:?}: {msg}",
        out.status.code()
    );
    assert_eq!(out.status.code(), Some(1));
    assert!(
        msg.contains("writeInterval") && msg.contains("controlDict"),
        "{msg}"
    );
    let folders = sphwater::io::time_folder::time_folders(&dir, "water").unwrap();
    assert!(
        folders.is_empty(),
        "folders written before the refusal: {folders:?}"
    );

    let (_ref_tmp, reference) = tiny_case();
    set_entry(&reference.join("system/controlDict"), "endTime", "0.1");
    assert!(run(&reference, None).status.success());
    let expected = outputs(&reference);
    for (key, value) in [
        ("writeInterval", "1e-12"),
        ("maxDeltaT", "1e-16"),
        ("maxDeltaT", "1e-300"),
    ] {
        let (_tmp, dir) = tiny_case();
        let cd = dir.join("system/controlDict");
        set_entry(&cd, "endTime", "0.1");
        let child = spawn_until(&dir, "0.02");
        std::thread::sleep(std::time::Duration::from_millis(20));
        set_entry(&cd, key, value);
        let out = child.wait_with_output().unwrap();
        let log = String::from_utf8_lossy(&out.stdout);
        let refused = log.lines().find(|l| l.contains("cannot be used"));
        println!(
            "{key} {value} edited mid-run: exit {:?}; {refused:?}",
            out.status.code()
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(refused.is_some_and(|l| l.contains(key)), "{log}");
        assert!(
            outputs(&dir) == expected,
            "{key} {value}: the outputs differ from the run that was never edited"
        );
    }
}
