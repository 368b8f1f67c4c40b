//! Helpers shared by the integration tests: copy a shipped case into a temporary folder and
//! change dictionary entries the way `foamDictionary -set` would.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};

/// The repository root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Copies `cases/<name>` (its `system/` and `constant/` only) into a new temporary folder.
pub fn copy_case(name: &str) -> (tempfile::TempDir, PathBuf) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let dst = tmp.path().join(name);
    let src = repo().join("cases").join(name);
    for sub in ["system", "constant"] {
        copy_dir(&src.join(sub), &dst.join(sub));
    }
    (tmp, dst)
}

fn copy_dir(src: &Path, dst: &Path) {
    fs::create_dir_all(dst).unwrap();
    for e in fs::read_dir(src).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            if p.file_name().unwrap() != "polyMesh" {
                copy_dir(&p, &dst.join(e.file_name()));
            }
        } else {
            fs::copy(&p, dst.join(e.file_name())).unwrap();
        }
    }
}

/// Sets the top-level entry `key` of a dictionary file to `value` (appending it when absent);
/// a sub-dictionary entry (`key { ... }` over several lines) is replaced whole.
pub fn set_entry(file: &Path, key: &str, value: &str) {
    let text = fs::read_to_string(file).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let mut out = String::new();
    let (mut depth, mut found, mut i) = (0i32, false, 0);
    while i < lines.len() {
        let line = lines[i];
        let is_key = depth == 0 && !found && line.split_whitespace().next() == Some(key);
        if is_key {
            found = true;
            out.push_str(&format!("{key} {value};\n"));
            if !line.contains(';') {
                // skip the block that follows: `{ ... }` up to its matching brace
                let mut d = line.matches('{').count() as i32 - line.matches('}').count() as i32;
                let mut opened = d > 0;
                i += 1;
                while i < lines.len() && (!opened || d > 0) {
                    d +=
                        lines[i].matches('{').count() as i32 - lines[i].matches('}').count() as i32;
                    opened |= lines[i].contains('{');
                    i += 1;
                }
                continue;
            }
        } else {
            out.push_str(line);
            out.push('\n');
            depth += line.matches('{').count() as i32 - line.matches('}').count() as i32;
        }
        i += 1;
    }
    if !found {
        out.push_str(&format!("{key} {value};\n"));
    }
    fs::write(file, out).unwrap();
}

/// Sets the case's pressure solver with the settings that go with it, as `tests/set_solver.py`
/// does: `dfsph` is `cases/damBreak` as shipped (`holdOffWalls`, summation density, `lind2012`
/// shifting), `wcsph` the recipe in its sphDict's header (`fourtakas2019`, no shifting).
pub fn set_solver(dir: &Path, solver: &str) {
    let sd = dir.join("system/sphDict");
    let [ps, dd, sh] = match solver {
        "wcsph" => [
            "{ type wcsph; }",
            "{ type fourtakas2019; delta 0.1; }",
            "{ type none; }",
        ],
        "dfsph" => [
            "{ type dfsph; holdOffWalls yes; }",
            "{ type none; }",
            "{ type lind2012; A 1; }",
        ],
        // the warm start in the fluid's interior (docs/methods.md), as a user opts into it
        "dfsph-interior" => [
            "{ type dfsph; holdOffWalls yes; warmStartInterior yes; warmStartFraction 0.8; }",
            "{ type none; }",
            "{ type lind2012; A 1; }",
        ],
        _ => panic!("set_solver: wcsph, dfsph or dfsph-interior, not {solver}"),
    };
    set_entry(&sd, "pressureSolver", ps);
    set_entry(&sd, "densityDiffusion", dd);
    set_entry(&sd, "particleShifting", sh);
}

/// Runs the case in `dir` quietly on all cores, as `sph-solve` does.
pub fn solve(dir: &Path) -> sphwater::app::SolveSummary {
    sphwater::app::run_solve(
        dir,
        &sphwater::app::SolveOptions {
            threads: None,
            quiet: true,
            ..Default::default()
        },
    )
    .expect("solve")
}

/// Runs the case in `dir` quietly on `threads` to `end`, first to `half` and then restarted
/// from its latest time when `half` is given (the restart tests' straight and split runs).
pub fn solve_to(
    dir: &Path,
    end: &str,
    half: Option<&str>,
    threads: usize,
) -> sphwater::app::SolveSummary {
    let cd = dir.join("system/controlDict");
    let opts = sphwater::app::SolveOptions {
        threads: Some(threads),
        quiet: true,
        ..Default::default()
    };
    if let Some(h) = half {
        set_entry(&cd, "endTime", h);
        sphwater::app::run_solve(dir, &opts).expect("solve");
        set_entry(&cd, "startFrom", "latestTime");
    }
    set_entry(&cd, "endTime", end);
    sphwater::app::run_solve(dir, &opts).expect("solve")
}

/// Path of a built binary of this package (Cargo names them to integration tests only, so
/// the measurement drivers in `tests/bench` that share this module have none).
pub fn bin(name: &str) -> PathBuf {
    let path = match name {
        "sph-solve" => option_env!("CARGO_BIN_EXE_sph-solve"),
        "sph-surface" => option_env!("CARGO_BIN_EXE_sph-surface"),
        _ => panic!("unknown binary {name}"),
    };
    PathBuf::from(path.expect("the package's binaries are known to integration tests only"))
}

/// Reads a whitespace/paren separated list of floats from an ascii field body (skips header).
pub fn read_floats(path: &Path) -> Vec<f64> {
    let text = fs::read_to_string(path).unwrap();
    let body = &text[text.find('}').unwrap() + 1..];
    body.split(|c: char| c.is_whitespace() || c == '(' || c == ')')
        .filter(|t| !t.is_empty() && !t.starts_with("//"))
        .filter_map(|t| t.parse::<f64>().ok())
        .collect()
}

/// Every file under the case's time folders and VTK/, by relative path (postProcessing and
/// the mesh are left out: probes restart in a folder of their own).
pub fn outputs(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(root: &Path, p: &Path, out: &mut BTreeMap<String, Vec<u8>>) {
        for e in fs::read_dir(p).unwrap().flatten() {
            let path = e.path();
            if path.is_dir() {
                walk(root, &path, out);
            } else {
                let rel = path
                    .strip_prefix(root)
                    .unwrap()
                    .to_string_lossy()
                    .into_owned();
                out.insert(rel, fs::read(&path).unwrap());
            }
        }
    }
    let mut out = BTreeMap::new();
    for e in fs::read_dir(dir).unwrap().flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let keep = name == "VTK" || sphwater::io::time_folder::parse_time_name(&name).is_some();
        if keep || name.starts_with('.') {
            if e.path().is_dir() {
                walk(dir, &e.path(), &mut out);
            } else {
                out.insert(name, fs::read(e.path()).unwrap());
            }
        }
    }
    out
}

/// Every probe file holds its header and whole rows: a time and one value per probe.
pub fn probe_rows_whole(dir: &Path) -> Result<usize, String> {
    let mut rows = 0;
    let root = dir.join("postProcessing/probes");
    let Ok(starts) = fs::read_dir(&root) else {
        return Ok(0);
    };
    for start in starts.flatten() {
        for f in fs::read_dir(start.path()).unwrap().flatten() {
            let name = f.file_name().to_string_lossy().into_owned();
            if name.starts_with('.') {
                return Err(format!("temporary probe file left: {}", f.path().display()));
            }
            let text = fs::read_to_string(f.path()).unwrap();
            if !text.is_empty() && !text.ends_with('\n') {
                return Err(format!("{} ends inside a row", f.path().display()));
            }
            for line in text.lines().filter(|l| !l.starts_with('#')) {
                let values = if name == "U" {
                    line.matches('(').count()
                } else {
                    line.split_whitespace().count() - 1
                };
                if values != 3 {
                    return Err(format!(
                        "{}: a row of {values} values: '{line}'",
                        f.path().display()
                    ));
                }
                rows += 1;
            }
        }
    }
    Ok(rows)
}

/// Writes an ASCII STL of the triangles.
pub fn write_stl(path: &Path, v: &[[f64; 3]], t: &[[usize; 3]]) {
    let mut s = String::from("solid sphere\n");
    for f in t {
        s.push_str("  facet normal 0 0 0\n    outer loop\n");
        for &i in f {
            s.push_str(&format!(
                "      vertex {:.9e} {:.9e} {:.9e}\n",
                v[i][0], v[i][1], v[i][2]
            ));
        }
        s.push_str("    endloop\n  endfacet\n");
    }
    s.push_str("endsolid sphere\n");
    fs::create_dir_all(path.parent().unwrap()).unwrap();
    fs::write(path, s).unwrap();
}

/// `cases/hydrostaticColumn` with its obstacle replaced by a mesh sphere `block` (an icosphere
/// of 1 280 triangles) of `radius` at `centre` \[m\], submerged in the 16 cm of water at rest of
/// a 12 × 18 × 12 cm tank (Δx = 1 cm), to t = 0.6 s with one write at the end; returns the
/// mesh's volume \[m³\] too.
pub fn submerged_sphere_case(centre: [f64; 3], radius: f64) -> (tempfile::TempDir, PathBuf, f64) {
    let (tmp, dir) = copy_case("hydrostaticColumn");
    let (v, t) = sphwater::geometry::trisurface::icosphere(centre, radius, 3);
    let stl = dir.join("constant/triSurface/sphere.stl");
    write_stl(&stl, &v, &t);
    let volume = sphwater::geometry::TriSurface::read(&stl)
        .unwrap()
        .signed_volume();
    fs::write(
        dir.join("system/geometryDict"),
        "FoamFile\n{\n    version 2.0;\n    format ascii;\n    class dictionary;\n    object geometryDict;\n}\n\
         domain { min (0 0 0); max (0.12 0.18 0.12); }\n\
         fluid { column { type box; min (0 0 0); max (0.12 0.16 0.12); velocity (0 0 0); } }\n\
         obstacles { block { type triSurface; file \"sphere.stl\"; } }\n",
    )
    .unwrap();
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.6");
    set_entry(&cd, "writeInterval", "0.6");
    (tmp, dir, volume)
}
