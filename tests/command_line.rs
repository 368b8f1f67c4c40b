//! Lab notes on the command line as OpenFOAM users type it: single-dash long options beside
//! the GNU ones, `-listTimes` as `foamListTimes` prints, `-noFunctionObjects`, and a `--help`
//! that says what each binary does.

mod common;
use common::*;
use std::process::Command;

fn out(bin_name: &str, args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let o = Command::new(bin(bin_name)).args(args).output().unwrap();
    let (so, se) = (
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    );
    println!(
        "{bin_name} {args:?} → exit {:?}\n{}{}",
        o.status.code(),
        so,
        se
    );
    (o.status.code().unwrap_or(-1), so, se)
}

#[test]
fn openfoam_spellings_list_times_and_skip_function_objects() {
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.004");
    set_entry(&cd, "writeInterval", "0.002");
    let d = dir.as_os_str();
    // -case and -noFunctionObjects: the run writes its folders and no postProcessing
    let (code, _, _) = out(
        "sph-solve",
        &[
            "-q".as_ref(),
            "-noFunctionObjects".as_ref(),
            "-case".as_ref(),
            d,
        ],
    );
    assert_eq!(code, 0);
    assert!(dir.join("0.004/uniform/time").is_file());
    assert!(
        !dir.join("postProcessing").exists(),
        "no function object ran"
    );
    // -listTimes from both binaries, and the GNU spelling
    for (b, flag) in [
        ("sph-solve", "-listTimes"),
        ("sph-surface", "-listTimes"),
        ("sph-solve", "--listTimes"),
    ] {
        let (code, so, _) = out(b, &[flag.as_ref(), "-case".as_ref(), d]);
        assert_eq!(code, 0);
        assert_eq!(so, "0\n0.002\n0.004\n", "{b} {flag}");
    }
    // -time and -latestTime as OpenFOAM utilities take them
    let (code, _, _) = out(
        "sph-surface",
        &[
            "-q".as_ref(),
            "-case".as_ref(),
            d,
            "-time".as_ref(),
            "0.002".as_ref(),
        ],
    );
    assert_eq!(code, 0);
    let series = std::fs::read_to_string(dir.join("VTK/surface.vtp.series")).unwrap();
    assert_eq!(series.matches("\"name\"").count(), 1, "{series}");
    // two different case folders are an error, not a silent choice
    let (code, _, se) = out("sph-solve", &[d, "-case".as_ref(), "elsewhere".as_ref()]);
    assert_eq!(code, 1);
    assert!(se.contains("two case folders"), "{se}");
}

#[test]
fn each_binary_says_what_it_does() {
    let (c1, solve, _) = out("sph-solve", &["-help".as_ref()]);
    let (c2, surface, _) = out("sph-surface", &["--help".as_ref()]);
    assert_eq!((c1, c2), (0, 0));
    assert!(
        solve.contains("integrate to endTime") && solve.contains("-listTimes"),
        "{solve}"
    );
    assert!(
        surface.contains("marching cubes") && surface.contains("-latestTime"),
        "{surface}"
    );
    assert_ne!(solve.lines().next(), surface.lines().next());
}

#[test]
fn dict_reads_another_sph_dict_and_a_missing_one_is_an_error() {
    let (_t, dir) = copy_case("damBreak");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.002");
    set_entry(&cd, "writeInterval", "0.002");
    // a coarser sphDict beside the shipped one, as OpenFOAM users keep variants
    let coarse = dir.join("system/sphDict.coarse");
    std::fs::copy(dir.join("system/sphDict"), &coarse).unwrap();
    set_entry(&coarse, "particleSpacing", "0.02");
    let d = dir.as_os_str();
    let (code, so, _) = out(
        "sph-solve",
        &[d, "-dict".as_ref(), "system/sphDict.coarse".as_ref()],
    );
    assert_eq!(code, 0);
    // the shipped sphDict (6 mm) seeds ~28 k particles; the coarse one 735
    assert!(so.contains("Seeded 735 particles"), "{so}");
    let (code, _, se) = out(
        "sph-solve",
        &[d, "-dict".as_ref(), "system/nothing".as_ref()],
    );
    assert_eq!(code, 1);
    assert!(se.contains("system/nothing"), "{se}");
    let (code, _, se) = out(
        "sph-surface",
        &[
            d,
            "-q".as_ref(),
            "-dict".as_ref(),
            "system/nothing".as_ref(),
        ],
    );
    assert_eq!(code, 1);
    assert!(
        se.contains("-dict") && se.contains("system/nothing"),
        "{se}"
    );
}

/// `sph-solve CASE | head -1`: once `head` has gone, the next line printed ends the process
/// as it ends a Unix tool, by SIGPIPE, quietly (before: a panic on EPIPE, "failed printing to
/// stdout", and exit 101). What it leaves is what a kill leaves: the restart finishes the
/// case. `sph-surface` the same.
#[test]
fn a_closed_stdout_pipe_ends_the_run_quietly() {
    use std::io::BufRead;
    use std::os::unix::process::ExitStatusExt;
    use std::process::Stdio;
    let (_t, dir) = copy_case("damBreak");
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.02");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.05");
    set_entry(&cd, "writeInterval", "0.002");
    set_entry(&cd, "startFrom", "latestTime");
    let first_line_then_close = |bin_name: &str, args: &[&std::ffi::OsStr]| {
        let mut child = Command::new(bin(bin_name))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let mut line = String::new();
        std::io::BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        // the reader is dropped here: the pipe has no reader any more
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        println!(
            "{bin_name}: first line {line:?}, then status {:?}: {stderr}",
            out.status
        );
        assert!(!stderr.contains("panicked"), "no panic: {stderr}");
        assert!(stderr.is_empty(), "nothing on stderr: {stderr}");
        out.status
    };
    let d = dir.as_os_str();
    let status = first_line_then_close("sph-solve", &["--threads".as_ref(), "1".as_ref(), d]);
    assert_eq!(status.signal(), Some(13), "ended by SIGPIPE");
    let (code, _, _) = out("sph-solve", &["-q".as_ref(), d]);
    assert_eq!(code, 0, "the restart finishes the case");
    let status = first_line_then_close("sph-surface", &["--threads".as_ref(), "1".as_ref(), d]);
    assert!(
        status.signal() == Some(13) || status.success(),
        "SIGPIPE or done: {status:?}"
    );
}
