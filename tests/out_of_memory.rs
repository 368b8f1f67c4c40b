//! Lab notes on issue 28 item 9: a case too big for the memory is an error naming the bytes,
//! the buffer or the stage, and the particle count (exit 1), not Rust's abort ("memory
//! allocation of N bytes failed", a backtrace, SIGABRT), and it leaves no torn output. The
//! memory is capped with `ulimit -v` (address space, KiB) in the shell that starts the binary,
//! on one thread.
//!
//! Each cap is chosen where one stage's buffers lie far beyond it and what comes before fits
//! (the tiny case, 735 particles, runs in about 13 MiB of address space):
//! - start-up, the seeding: damBreak with penalty walls at Δx = 1 mm under 100 MiB, the
//!   particle arrays of an estimated 6.3 M particles (~230 MiB);
//! - the solver's buffers: the same at Δx = 2 mm (0.78 M particles, 28 MiB of particle arrays),
//!   the fluid neighbour lists (~53 MiB) on top of the others;
//! - the boundary sampling: boundary particles at Δx = 1 mm with a 2 cm fluid cube, the cut-cell
//!   lattice over the domain (2 bytes a cell, ~106 MB);
//! - a restart read: a time folder of 0.78 M particles under 32 MiB, its `positions` (23 MB);
//! - `sph-surface` on that folder under 128 MiB, the anisotropic kernels (83 MiB).
//!
//! A write streams its arrays and allocates little, so no cap aims at it: there the fault hook
//! `SPHWATER_FAULT_ALLOC_FAIL=writing#N@K` fails the K-th allocation of 64 KiB or more of the
//! N-th write, as the system does under a cap (the allocator returns null), at every K of one
//! write of the tiny case; the restart must then give outputs byte-identical to an uninterrupted
//! run. The same for `sph-surface`'s frame writes.

mod common;

use common::{bin, copy_case, outputs, probe_rows_whole, set_entry, set_solver};
use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Command, Output};

/// damBreak at spacing `dx`, WCSPH (penalty walls would limit DFSPH's step: refused), penalty
/// walls, one step's worth of end time.
fn case(dx: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let (tmp, dir) = copy_case("damBreak");
    set_solver(&dir, "wcsph");
    let sph = dir.join("system/sphDict");
    set_entry(&sph, "particleSpacing", dx);
    set_entry(&sph, "boundary", "{ type penalty; }");
    set_entry(&dir.join("system/controlDict"), "endTime", "0.0002");
    (tmp, dir)
}

/// `BIN -q --threads 1 ARGS...` under `ulimit -v KIB` (no cap when `None`), with `env` set.
fn run_capped(program: &str, args: &[&Path], kib: Option<u64>, env: &[(&str, &str)]) -> Output {
    let cap = kib.map_or(String::new(), |k| format!("ulimit -v {k} && "));
    let mut c = Command::new("sh");
    c.arg("-c")
        .arg(format!("{cap}exec \"$0\" -q --threads 1 \"$@\""))
        .arg(bin(program))
        .args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run sh")
}

/// Names in the case folder besides `system` and `constant` (outputs of the run).
fn outputs_left(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != "system" && n != "constant")
        .collect();
    v.sort();
    v
}

const CAP_KIB: u64 = 100 * 1024;

/// The first number before " bytes" in `msg`.
fn bytes_named(msg: &str) -> Option<u64> {
    let k = msg.find(" bytes")?;
    msg[..k].rsplit(' ').next()?.parse().ok()
}

/// Exit 1 with one error naming the bytes, `what` (a buffer or a stage) and the particles;
/// no abort. Returns the message.
fn assert_clean_memory_error(out: &Output, program: &str, what: &str) -> String {
    let msg = String::from_utf8_lossy(&out.stderr).into_owned();
    println!("{program}: exit {:?}\n  {msg}", out.status.code());
    assert_eq!(out.status.code(), Some(1), "exit 1, not SIGABRT: {msg}");
    for abort in ["memory allocation of", "stack backtrace", "panicked"] {
        assert!(!msg.contains(abort), "no abort ({abort}): {msg}");
    }
    assert!(msg.starts_with(&format!("{program}: error: ")), "{msg}");
    assert!(
        msg.contains("cannot allocate") || msg.contains("out of memory: an allocation of"),
        "{msg}"
    );
    assert!(msg.contains(what), "names {what}: {msg}");
    let bytes = bytes_named(&msg).expect("the size in bytes");
    println!("  named {bytes} bytes");
    assert!(msg.contains(" particles"), "the particle count: {msg}");
    msg
}

fn assert_no_outputs(dir: &Path) {
    let left = outputs_left(dir);
    println!("  outputs left: {left:?}");
    assert!(
        left.iter().all(|n| n == "postProcessing"),
        "no time folder, no VTK frame: {left:?}"
    );
}

#[test]
fn out_of_memory_in_the_seeding_is_an_error_naming_the_bytes_and_particles() {
    // the control: the same case at a coarse spacing runs under the cap
    let (_tmp, dir) = case("0.02");
    let out = run_capped("sph-solve", &[&dir], Some(CAP_KIB), &[]);
    println!(
        "dx 0.02 m under the cap: exit {:?} {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success());
    let (_tmp, dir) = case("0.001");
    let out = run_capped("sph-solve", &[&dir], Some(CAP_KIB), &[]);
    assert_clean_memory_error(&out, "sph-solve", "the particle arrays");
    assert_no_outputs(&dir);
}

#[test]
fn out_of_memory_in_the_solver_buffers_is_an_error_naming_the_bytes_and_particles() {
    let (_tmp, dir) = case("0.002");
    let out = run_capped("sph-solve", &[&dir], Some(CAP_KIB), &[]);
    assert_clean_memory_error(&out, "sph-solve", "neighbour lists");
    assert_no_outputs(&dir);
}

#[test]
fn out_of_memory_in_the_boundary_sampling_is_an_error_naming_the_bytes_and_particles() {
    let (_tmp, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.001");
    set_entry(
        &dir.join("system/geometryDict"),
        "fluid",
        "{ cube { type box; min (0 0 0); max (0.02 0.02 0.02); velocity (0 0 0); } }",
    );
    let out = run_capped("sph-solve", &[&dir], Some(CAP_KIB), &[]);
    let msg = assert_clean_memory_error(&out, "sph-solve", "the wall sampling's lattice");
    assert!(msg.contains("of 8000 particles"), "{msg}");
    assert_no_outputs(&dir);
}

#[test]
fn out_of_memory_in_a_restart_read_and_in_sph_surface_is_an_error_naming_the_file_or_stage() {
    // one time folder of 0.78 M particles (the seeding's), written without a cap
    let (_tmp, dir) = case("0.002");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0");
    let out = run_capped("sph-solve", &[&dir], None, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let before = outputs(&dir);
    // the restart's first read, positions (23 MB), is beyond 32 MiB
    set_entry(&cd, "endTime", "0.0002");
    set_entry(&cd, "startFrom", "latestTime");
    let out = run_capped("sph-solve", &[&dir], Some(32 * 1024), &[]);
    let msg = assert_clean_memory_error(&out, "sph-solve", "the field file of 778034 particles");
    assert!(
        msg.contains("0/lagrangian/water/positions"),
        "names the file: {msg}"
    );
    assert_eq!(outputs(&dir), before, "the outputs stay as they were");
    // sph-surface: the anisotropic kernels of the frame (~200 bytes a particle)
    let out = run_capped(
        "sph-surface",
        &[Path::new("-time"), Path::new("0"), &dir],
        Some(128 * 1024),
        &[],
    );
    let msg = assert_clean_memory_error(&out, "sph-surface", "the surface's anisotropic kernels");
    assert!(msg.contains("of 778034 particles"), "{msg}");
    assert!(
        !dir.join("VTK/surface_0000.vtp").exists() && !dir.join("PLY").exists(),
        "no surface frame"
    );
    assert_eq!(
        outputs(&dir),
        before,
        "the particle outputs stay as they were"
    );
}

fn tiny_case() -> (tempfile::TempDir, std::path::PathBuf) {
    let (tmp, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.01");
    set_entry(&cd, "writeInterval", "0.002");
    set_entry(&cd, "startFrom", "latestTime");
    (tmp, dir)
}

/// Every time folder reads back and every VTK file and series index parses: what a failed
/// run leaves under real names (the probe files are checked after the restart, which removes
/// an unpublished one).
fn assert_whole(dir: &Path) {
    for (_, name) in sphwater::io::time_folder::time_folders(dir, "water").unwrap() {
        sphwater::io::time_folder::read_state(&dir.join(&name), "water")
            .unwrap_or_else(|e| panic!("time folder {name} is not whole: {e}"));
    }
    for e in std::fs::read_dir(dir.join("VTK"))
        .into_iter()
        .flatten()
        .flatten()
    {
        let name = e.file_name().to_string_lossy().into_owned();
        if name.ends_with(".vtu") || name.ends_with(".vtp") {
            vtkio::Vtk::import(e.path()).unwrap_or_else(|err| panic!("{name} is torn: {err}"));
        } else if name.ends_with(".series") {
            let text = std::fs::read_to_string(e.path()).unwrap();
            serde_json::from_str::<serde_json::Value>(&text)
                .unwrap_or_else(|err| panic!("{name} is torn: {err}"));
        }
    }
}

fn differing(a: &BTreeMap<String, Vec<u8>>, b: &BTreeMap<String, Vec<u8>>) -> Vec<String> {
    a.keys()
        .chain(b.keys())
        .filter(|k| a.get(*k) != b.get(*k))
        .cloned()
        .collect()
}

#[test]
fn out_of_memory_in_a_write_leaves_whole_files_and_an_exact_restart() {
    let (_t, straight) = tiny_case();
    let out = run_capped("sph-solve", &[&straight], None, &[]);
    assert!(out.status.success());
    let reference = outputs(&straight);
    // every large allocation of the write at t = 0.004 s (the stage's fourth start, after the
    // boundary samples' file and the folders 0 and 0.002): the folder's fields, the VTU frame,
    // the series indices
    let mut failed = 0;
    for k in 1..=40 {
        let (_t, dir) = tiny_case();
        let fault = format!("writing#4@{k}");
        let out = run_capped(
            "sph-solve",
            &[&dir],
            None,
            &[("SPHWATER_FAULT_ALLOC_FAIL", &fault)],
        );
        if out.status.success() {
            println!("{fault}: the write has {} large allocations", k - 1);
            break;
        }
        failed += 1;
        let msg = assert_clean_memory_error(&out, "sph-solve", "while writing a time folder");
        assert!(msg.contains("(735 particles)"), "{msg}");
        assert!(msg.contains("no output was half-written"), "{msg}");
        assert_whole(&dir);
        let resumed = run_capped("sph-solve", &[&dir], None, &[]);
        assert!(
            resumed.status.success(),
            "{}",
            String::from_utf8_lossy(&resumed.stderr)
        );
        let diff = differing(&reference, &outputs(&dir));
        println!(
            "{fault}: after the restart, files differing from the uninterrupted run: {diff:?}"
        );
        assert!(diff.is_empty(), "{fault}: the restart differs: {diff:?}");
        probe_rows_whole(&dir).unwrap();
    }
    assert!(
        failed >= 3,
        "the write has large allocations to fail: {failed}"
    );
}

#[test]
fn out_of_memory_in_a_surface_write_leaves_whole_files_and_an_exact_rerun() {
    let (_t, dir) = tiny_case();
    let out = run_capped("sph-solve", &[&dir], None, &[]);
    assert!(out.status.success());
    let surface = |fault: &str| {
        let env = [("SPHWATER_FAULT_ALLOC_FAIL", fault)];
        run_capped("sph-surface", &[Path::new("-latestTime"), &dir], None, &env)
    };
    let out = surface("");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let reference = outputs(&dir);
    let ply = dir.join("PLY/surface_0005.ply");
    let ply_reference = std::fs::read(&ply).unwrap();
    let mut failed = 0;
    for k in 1..=40 {
        std::fs::remove_dir_all(dir.join("PLY")).unwrap();
        for f in ["surface_0005.vtp", "surface.pvd", "surface.vtp.series"] {
            std::fs::remove_file(dir.join("VTK").join(f)).unwrap();
        }
        let fault = format!("writingSurface#1@{k}");
        let out = surface(&fault);
        if out.status.success() {
            println!(
                "{fault}: the frame's writes have {} large allocations",
                k - 1
            );
            break;
        }
        failed += 1;
        let msg = assert_clean_memory_error(&out, "sph-surface", "while writing a surface frame");
        assert!(msg.contains("(735 particles)"), "{msg}");
        assert_whole(&dir);
        if ply.exists() {
            assert_eq!(
                std::fs::read(&ply).unwrap(),
                ply_reference,
                "{fault}: the PLY is whole"
            );
        }
        // a temporary is stale once its process is gone, its lock free and it is a minute
        // old (a live writer on another machine may not have locked it yet): aged here
        for sub in ["VTK", "PLY"] {
            for e in std::fs::read_dir(dir.join(sub))
                .into_iter()
                .flatten()
                .flatten()
            {
                if e.file_name().to_string_lossy().ends_with(".tmp") {
                    let then = std::time::SystemTime::now() - std::time::Duration::from_secs(120);
                    let f = std::fs::File::options().write(true).open(e.path()).unwrap();
                    f.set_modified(then).unwrap();
                }
            }
        }
        let out = surface("");
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let diff = differing(&reference, &outputs(&dir));
        println!("{fault}: after the rerun, files differing from a clean run: {diff:?}");
        assert!(diff.is_empty(), "{fault}: the rerun differs: {diff:?}");
        assert_eq!(std::fs::read(&ply).unwrap(), ply_reference);
        let left: Vec<String> = std::fs::read_dir(dir.join("PLY"))
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with('.'))
            .collect();
        assert!(
            left.is_empty(),
            "{fault}: the rerun removed the temporaries: {left:?}"
        );
    }
    assert!(
        failed >= 2,
        "the frame's writes have large allocations to fail: {failed}"
    );
}
