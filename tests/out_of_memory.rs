//! Lab notes on issue 28 item 9: a case too big for the memory is an error naming the buffer,
//! its size in bytes and the particle count (exit 1), not Rust's abort ("memory allocation of
//! N bytes failed", a backtrace, SIGABRT). The memory is capped with `ulimit -v` (address
//! space, KiB) in the shell that starts `sph-solve`; the case is damBreak with penalty walls
//! (no boundary samples), on one thread.
//!
//! The caps are chosen from what the runs need: the tiny case (735 particles) runs in about
//! 13 MiB of address space, so 100 MiB leaves the start-up far from the cap, while the
//! buffers of the two big spacings lie beyond it: at Δx = 1 mm the seeding's particle arrays
//! (an estimated 6.3 M particles, ~230 MiB), at Δx = 2 mm (0.77 M particles, 28 MiB of
//! particle arrays) the solver's buffers (~150 MiB, the neighbour lists the largest).

mod common;

use common::{bin, copy_case, set_entry};
use std::path::Path;
use std::process::{Command, Output};

/// damBreak at spacing `dx`, penalty walls, one step's worth of end time.
fn case(dx: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let (tmp, dir) = copy_case("damBreak");
    let sph = dir.join("system/sphDict");
    set_entry(&sph, "particleSpacing", dx);
    set_entry(&sph, "boundary", "{ type penalty; }");
    set_entry(&dir.join("system/controlDict"), "endTime", "0.0002");
    (tmp, dir)
}

/// `sph-solve -q --threads 1 DIR` under `ulimit -v KIB`.
fn run_capped(dir: &Path, kib: u64) -> Output {
    Command::new("sh")
        .arg("-c")
        .arg(format!(
            "ulimit -v {kib} && exec \"$0\" -q --threads 1 \"$1\""
        ))
        .arg(bin("sph-solve"))
        .arg(dir)
        .output()
        .expect("run sh")
}

/// Names in the case folder besides `system` and `constant` (outputs of the run).
fn outputs(dir: &Path) -> Vec<String> {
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

fn assert_clean_memory_error(dx: &str, what: &str) {
    let (_tmp, dir) = case(dx);
    let out = run_capped(&dir, CAP_KIB);
    let msg = String::from_utf8_lossy(&out.stderr).into_owned();
    println!(
        "dx {dx} m under ulimit -v {CAP_KIB} KiB: exit {:?}\n  {msg}",
        out.status.code()
    );
    assert_eq!(out.status.code(), Some(1), "exit 1, not SIGABRT: {msg}");
    for abort in ["memory allocation of", "stack backtrace", "panicked"] {
        assert!(!msg.contains(abort), "no abort ({abort}): {msg}");
    }
    assert!(
        msg.contains("sph-solve: error: memory: cannot allocate"),
        "{msg}"
    );
    assert!(msg.contains(what), "the buffer is {what}: {msg}");
    let bytes = bytes_named(&msg).expect("the size in bytes");
    println!("  named {bytes} bytes; the cap is {} bytes", CAP_KIB * 1024);
    assert!(msg.contains(" particles"), "the particle count: {msg}");
    let left = outputs(&dir);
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
    let out = run_capped(&dir, CAP_KIB);
    println!(
        "dx 0.02 m under the cap: exit {:?} {}",
        out.status.code(),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success());
    assert_clean_memory_error("0.001", "the particle arrays");
}

#[test]
fn out_of_memory_in_the_solver_buffers_is_an_error_naming_the_bytes_and_particles() {
    assert_clean_memory_error("0.002", "neighbour lists");
}
