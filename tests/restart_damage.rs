//! Lab notes: a damaged restart field is an error, never a restart from garbage. Each note
//! builds real fields with the crate's own writer (or a real time folder by running a tiny
//! case), damages them the way a fault-injection campaign did (cut mid-number, dropped `)`,
//! binary header on an ascii body and back, `nan`, a huge declared size, bad labels), and
//! checks that the reader's error names the file, the line where there is one, and what was
//! expected. Every note prints what it expected and what it got.

mod common;
use common::*;
use sphwater::io::foam_fields::{
    read_label_field, read_positions, read_scalar_field, read_vector_field, write_field,
    write_positions, WriteFormat,
};
use sphwater::io::IoError;
use sphwater::math::Vec3;
use std::path::{Path, PathBuf};
use std::process::Command;

const LOC: &str = "0.5/lagrangian/water";

fn xs(n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|i| {
            let f = i as f32;
            Vec3::new(0.125 + 0.01 * f, -0.337 * f, 1.0e-3 + f)
        })
        .collect()
}

/// Densities whose ascii forms are distinct tokens (`1000.25`, `1001.25`, …).
fn rhos(n: usize) -> Vec<f32> {
    (0..n).map(|i| 1000.25 + i as f32).collect()
}

fn ids(n: usize) -> Vec<u32> {
    (0..n as u32).rev().collect()
}

#[derive(Clone, Copy, Debug)]
enum Kind {
    Positions,
    Vector,
    Scalar,
    Label,
}

/// Writes one field of `kind` with the crate's writer into `dir`, returns its path.
fn write(dir: &Path, kind: Kind, format: WriteFormat, n: usize) -> PathBuf {
    let (name, p) = match kind {
        Kind::Positions => ("positions", dir.join("positions")),
        Kind::Vector => ("U", dir.join("U")),
        Kind::Scalar => ("rho", dir.join("rho")),
        Kind::Label => ("origId", dir.join("origId")),
    };
    match kind {
        Kind::Positions => write_positions(&p, LOC, false, &xs(n)).unwrap(),
        Kind::Vector => write_field(&p, LOC, name, format, false, &xs(n)).unwrap(),
        Kind::Scalar => write_field(&p, LOC, name, format, false, &rhos(n)).unwrap(),
        Kind::Label => write_field(&p, LOC, name, format, false, &ids(n)).unwrap(),
    }
    p
}

/// Reads `path` as `kind`; the entry count on success.
fn read(kind: Kind, path: &Path) -> Result<usize, IoError> {
    match kind {
        Kind::Positions => read_positions(path).map(|v| v.len()),
        Kind::Vector => read_vector_field(path).map(|v| v.len()),
        Kind::Scalar => read_scalar_field(path).map(|v| v.len()),
        Kind::Label => read_label_field(path).map(|v| v.len()),
    }
}

/// The error must be `IoError::Format` for `path` whose message holds every one of `needles`;
/// returns its line.
fn expect_format(what: &str, got: Result<usize, IoError>, path: &Path, needles: &[&str]) -> usize {
    println!(
        "{what}: expected an error on {} with {needles:?}",
        path.display()
    );
    match got {
        Err(IoError::Format { path: p, line, msg }) => {
            println!("    got {}:{line}: {msg}", p.display());
            assert_eq!(p, path, "{what}: the error names the file");
            for n in needles {
                assert!(msg.contains(n), "{what}: message lacks {n:?}: {msg}");
            }
            line
        }
        Err(e) => panic!("{what}: expected a format error, got {e}"),
        Ok(n) => panic!("{what}: damaged file accepted ({n} entries)"),
    }
}

/// 1-based line of the first occurrence of `needle` in `path`.
fn line_of(path: &Path, needle: &str) -> usize {
    let text = String::from_utf8_lossy(&std::fs::read(path).unwrap()).into_owned();
    1 + text[..text.find(needle).expect("needle in file")]
        .matches('\n')
        .count()
}

fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{from:?} in {}", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

fn edit_bytes(path: &Path, from: &[u8], to: &[u8]) {
    let b = std::fs::read(path).unwrap();
    let at = b
        .windows(from.len())
        .position(|w| w == from)
        .expect("pattern in file");
    let mut out = b[..at].to_vec();
    out.extend_from_slice(to);
    out.extend_from_slice(&b[at + from.len()..]);
    std::fs::write(path, out).unwrap();
}

#[test]
fn valid_fields_round_trip_bit_for_bit_with_comments_and_end_marker() {
    let tmp = tempfile::tempdir().unwrap();
    for format in [WriteFormat::Ascii, WriteFormat::Binary] {
        let d = tmp.path().join(format!("{format:?}"));
        let n = 7;
        for kind in [Kind::Positions, Kind::Vector, Kind::Scalar, Kind::Label] {
            let p = write(&d, kind, format, n);
            // OpenFOAM closes its files with an end-marker comment
            let mut b = std::fs::read(&p).unwrap();
            b.extend_from_slice(
                b"// ************************************************************************* //\n",
            );
            std::fs::write(&p, b).unwrap();
        }
        let x = read_positions(&d.join("positions")).unwrap();
        let u = read_vector_field(&d.join("U")).unwrap();
        let r = read_scalar_field(&d.join("rho")).unwrap();
        let id = read_label_field(&d.join("origId")).unwrap();
        println!("{format:?}: read {} positions, {} U, {} rho, {} origId (expected {n} each, equal bits)", x.len(), u.len(), r.len(), id.len());
        let bits = |v: &[Vec3]| -> Vec<u32> {
            v.iter()
                .flat_map(|p| p.iter().map(|c| c.to_bits()))
                .collect()
        };
        assert_eq!(bits(&x), bits(&xs(n)));
        assert_eq!(bits(&u), bits(&xs(n)));
        assert_eq!(
            r.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            rhos(n).iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(id, ids(n));
    }
}

/// Every prefix of a field that stops before its closing `)` is an error: no truncation
/// point (inside a number, between a vector and its cell label, before the list's `)`, inside
/// binary data or the header) gives a shorter or garbled list.
#[test]
fn every_truncation_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let mut checked = 0;
    for format in [WriteFormat::Ascii, WriteFormat::Binary] {
        for kind in [Kind::Positions, Kind::Vector, Kind::Scalar, Kind::Label] {
            if matches!(kind, Kind::Positions) && format == WriteFormat::Binary {
                continue;
            }
            let d = tmp.path().join(format!("{format:?}{kind:?}"));
            let p = write(&d, kind, format, 4);
            let full = std::fs::read(&p).unwrap();
            let close = full.iter().rposition(|&c| c == b')').unwrap();
            let cut = d.join("cut");
            for len in 0..=close {
                std::fs::write(&cut, &full[..len]).unwrap();
                match read(kind, &cut) {
                    Err(IoError::Format { path, .. }) => assert_eq!(path, cut),
                    Err(e) => panic!("{format:?} {kind:?} cut at {len}: unexpected {e}"),
                    Ok(n) => panic!(
                        "{format:?} {kind:?} cut at {len} of {} bytes: accepted with {n} entries",
                        full.len()
                    ),
                }
                checked += 1;
            }
        }
    }
    println!("{checked} truncated files: every one an error naming the file (expected: all)");
}

#[test]
fn positions_cut_inside_the_last_number_names_file_line_and_the_missing_bracket() {
    let tmp = tempfile::tempdir().unwrap();
    let p = write(tmp.path(), Kind::Positions, WriteFormat::Ascii, 5);
    let text = std::fs::read_to_string(&p).unwrap();
    let last = text.rfind(") 0").unwrap();
    // `(… 4.001) 0` cut to `(… 4.0`: the old reader took `4.0` and restarted from it
    std::fs::write(&p, &text[..last - 2]).unwrap();
    let line = expect_format(
        "cut mid-number",
        read(Kind::Positions, &p),
        &p,
        &["entry 4", "expected ')' closing the vector", "end of file"],
    );
    assert_eq!(
        line,
        1 + text[..last].matches('\n').count(),
        "the line of the last entry"
    );
    // whole entries but no closing ')' of the list
    std::fs::write(&p, &text[..last + 3]).unwrap();
    expect_format(
        "list ')' dropped",
        read(Kind::Positions, &p),
        &p,
        &["')' closing the list of 5 entries"],
    );
    // the last entry lost its cell label
    std::fs::write(&p, &text[..last + 1]).unwrap();
    expect_format(
        "cell label cut",
        read(Kind::Positions, &p),
        &p,
        &["entry 4", "cell label"],
    );
}

#[test]
fn positions_entries_are_checked_whole() {
    let tmp = tempfile::tempdir().unwrap();
    let fresh = || write(tmp.path(), Kind::Positions, WriteFormat::Ascii, 5);
    let entry1 = "(0.135 -0.337 1.001) 0";
    let p = fresh();
    assert!(std::fs::read_to_string(&p).unwrap().contains(entry1));
    let cases: [(&str, &str, &[&str]); 8] = [
        (
            "no cell label",
            "(0.135 -0.337 1.001)",
            &["entry 1", "cell label"],
        ),
        (
            "negative cell",
            "(0.135 -0.337 1.001) -1",
            &["entry 1", "is negative"],
        ),
        (
            "fractional cell",
            "(0.135 -0.337 1.001) 0.5",
            &["entry 1", "non-negative integer"],
        ),
        (
            "two components",
            "(0.135 -0.337) 0",
            &["entry 1", "expected a number"],
        ),
        (
            "four components",
            "(0.135 -0.337 1.001 2) 0",
            &["entry 1", "')' closing the vector"],
        ),
        (
            "no '('",
            "0.135 -0.337 1.001) 0",
            &["entry 1", "'(' opening a vector"],
        ),
        (
            "extra entry",
            "(0.135 -0.337 1.001) 0\n(1 2 3) 0",
            &["')' closing the list of 5", "more entries"],
        ),
        (
            "word for a number",
            "(0.135 abc 1.001) 0",
            &["entry 1", "expected a number, found 'abc'"],
        ),
    ];
    for (what, to, needles) in cases {
        let p = fresh();
        edit(&p, entry1, to);
        let line = expect_format(what, read(Kind::Positions, &p), &p, needles);
        assert!(line > 1, "{what}: a line is named");
    }
    let p = fresh();
    let text = std::fs::read_to_string(&p).unwrap();
    let last = text.rfind(") 0").unwrap();
    std::fs::write(
        &p,
        format!("{}\n)\n", &text[..last + 3].replacen(entry1, "", 1)),
    )
    .unwrap();
    expect_format(
        "missing entry",
        read(Kind::Positions, &p),
        &p,
        &["list closed after 4 entries", "5"],
    );
    let p = fresh();
    std::fs::write(&p, format!("{text}\n(9 9 9) 0\n")).unwrap();
    expect_format(
        "data after the list",
        read(Kind::Positions, &p),
        &p,
        &["expected nothing after"],
    );
}

#[test]
fn binary_header_on_an_ascii_body_and_back_are_detected() {
    let tmp = tempfile::tempdir().unwrap();
    for (kind, size) in [(Kind::Vector, 24), (Kind::Scalar, 8), (Kind::Label, 4)] {
        let p = write(&tmp.path().join("a"), kind, WriteFormat::Ascii, 40);
        edit(&p, "format      ascii;", "format      binary;");
        let n40 = format!("40 × {size} = {} bytes", 40 * size);
        expect_format(
            &format!("{kind:?}: binary header, ascii body"),
            read(kind, &p),
            &p,
            &[
                "header says binary but the body is not",
                &n40,
                "looks like ascii",
            ],
        );
        let p = write(&tmp.path().join("b"), kind, WriteFormat::Binary, 40);
        edit_bytes(&p, b"format      binary;", b"format      ascii;");
        expect_format(
            &format!("{kind:?}: ascii header, binary body"),
            read(kind, &p),
            &p,
            &["entry 0: expected"],
        );
    }
    // the writer's positions are always ascii; a binary header on them is refused outright
    let p = write(tmp.path(), Kind::Positions, WriteFormat::Ascii, 3);
    edit(&p, "format      ascii;", "format      binary;");
    expect_format(
        "positions, binary header",
        read(Kind::Positions, &p),
        &p,
        &["binary positions are not supported"],
    );
}

#[test]
fn binary_byte_count_and_closing_bracket_are_exact() {
    let tmp = tempfile::tempdir().unwrap();
    let p = write(tmp.path(), Kind::Scalar, WriteFormat::Binary, 10);
    let good = std::fs::read(&p).unwrap();
    let close = good.iter().rposition(|&c| c == b')').unwrap();
    // one byte missing inside the data: the ')' is one byte early
    let mut short = good[..close - 1].to_vec();
    short.extend_from_slice(&good[close..]);
    std::fs::write(&p, &short).unwrap();
    expect_format(
        "binary one byte short",
        read(Kind::Scalar, &p),
        &p,
        &["10 × 8 = 80 bytes", "79 bytes"],
    );
    // one byte too many
    let mut long = good[..close].to_vec();
    long.push(0);
    long.extend_from_slice(&good[close..]);
    std::fs::write(&p, &long).unwrap();
    expect_format(
        "binary one byte long",
        read(Kind::Scalar, &p),
        &p,
        &["10 × 8 = 80 bytes"],
    );
    // the ')' dropped
    let mut open = good[..close].to_vec();
    open.extend_from_slice(&good[close + 1..]);
    std::fs::write(&p, &open).unwrap();
    expect_format(
        "binary ')' dropped",
        read(Kind::Scalar, &p),
        &p,
        &["10 × 8 = 80 bytes"],
    );
    // a declared size one too large
    std::fs::write(&p, &good).unwrap();
    edit_bytes(&p, b"10\n(", b"11\n(");
    expect_format(
        "binary size +1",
        read(Kind::Scalar, &p),
        &p,
        &["11 × 8 = 88 bytes"],
    );
}

#[test]
fn non_finite_values_are_rejected_with_file_entry_and_line() {
    let tmp = tempfile::tempdir().unwrap();
    // ascii tokens typed into a scalar field, any of rho, p, kappa, kappaV, kappaPrev
    for name in ["rho", "p", "kappa", "kappaV", "kappaPrev"] {
        for bad in ["nan", "NaN", "inf", "-inf", "Infinity", "1e39"] {
            let p = tmp.path().join(name);
            write_field(&p, LOC, name, WriteFormat::Ascii, false, &rhos(6)).unwrap();
            edit(&p, "1003.25", bad);
            let line = expect_format(
                &format!("{name} holds {bad}"),
                read_scalar_field(&p).map(|v| v.len()),
                &p,
                &["entry 3", bad, "expected a finite number"],
            );
            assert_eq!(line, line_of(&p, &format!("\n{bad}\n")) + 1);
        }
    }
    // ascii positions and U
    for kind in [Kind::Positions, Kind::Vector] {
        let p = write(tmp.path(), kind, WriteFormat::Ascii, 5);
        edit(&p, "-0.674", "nan");
        expect_format(
            &format!("{kind:?} holds nan"),
            read(kind, &p),
            &p,
            &["entry 2", "'nan' is not finite"],
        );
    }
    // NaN and inf bit patterns in binary, and the writer's own ascii NaN/inf
    for format in [WriteFormat::Binary, WriteFormat::Ascii] {
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let p = tmp.path().join("kappa");
            let mut v = rhos(6);
            v[4] = bad;
            write_field(&p, LOC, "kappa", format, false, &v).unwrap();
            expect_format(
                &format!("{format:?} kappa holds {bad}"),
                read_scalar_field(&p).map(|v| v.len()),
                &p,
                &["entry 4", "finite"],
            );
            let p = tmp.path().join("U");
            let mut u = xs(6);
            u[5].z = bad;
            write_field(&p, LOC, "U", format, false, &u).unwrap();
            let msg_part = if format == WriteFormat::Binary {
                "component 2"
            } else {
                "entry 5"
            };
            expect_format(
                &format!("{format:?} U holds {bad}"),
                read_vector_field(&p).map(|v| v.len()),
                &p,
                &["entry 5", msg_part, "finite"],
            );
        }
    }
}

#[test]
fn huge_declared_sizes_are_refused_before_allocating() {
    let tmp = tempfile::tempdir().unwrap();
    for format in [WriteFormat::Ascii, WriteFormat::Binary] {
        for kind in [Kind::Positions, Kind::Vector, Kind::Scalar, Kind::Label] {
            if matches!(kind, Kind::Positions) && format == WriteFormat::Binary {
                continue;
            }
            let p = write(tmp.path(), kind, format, 3);
            let original = std::fs::read(&p).unwrap();
            // beyond 32-bit labels: refused as a size
            edit_bytes(&p, b"3\n(", b"1000000000000\n(");
            expect_format(
                &format!("{format:?} {kind:?} size 1e12"),
                read(kind, &p),
                &p,
                &["list size 1000000000000 is out of range"],
            );
            // a valid label, but far more than the file can hold
            std::fs::write(&p, &original).unwrap();
            edit_bytes(&p, b"3\n(", b"2000000000\n(");
            let size = format!("{} bytes", std::fs::metadata(&p).unwrap().len());
            let needles: &[&str] = match format {
                WriteFormat::Ascii => &["declared list size 2000000000 cannot fit", &size],
                WriteFormat::Binary => &["2000000000 ×", &size],
            };
            expect_format(
                &format!("{format:?} {kind:?} size 2e9"),
                read(kind, &p),
                &p,
                needles,
            );
        }
    }
}

#[test]
fn empty_and_uniform_lists_are_read_and_checked() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // the writer's own empty lists
    for format in [WriteFormat::Ascii, WriteFormat::Binary] {
        for kind in [Kind::Positions, Kind::Vector, Kind::Scalar, Kind::Label] {
            let p = write(d, kind, format, 0);
            assert_eq!(read(kind, &p).unwrap(), 0, "{format:?} {kind:?} empty");
        }
    }
    let header = |format: &str| {
        format!("FoamFile\n{{\n    version 2.0;\n    format {format};\n    arch \"LSB;label=32;scalar=64\";\n    class scalarField;\n    object rho;\n}}\n")
    };
    let p = d.join("rho");
    let ok: [(&str, &str, usize); 6] = [
        ("ascii", "0()", 0),
        ("ascii", "0\n(\n)\n", 0),
        ("binary", "0()", 0),
        ("binary", "0\n", 0), // OpenFOAM's own empty binary list
        ("ascii", "3{1.5}", 3),
        ("ascii", "3 { 1.5 } // end\n", 3),
    ];
    for (format, body, n) in ok {
        std::fs::write(&p, header(format) + body).unwrap();
        let v = read_scalar_field(&p).unwrap_or_else(|e| panic!("{format} {body:?}: {e}"));
        println!("{format} {body:?}: read {} entries (expected {n})", v.len());
        assert_eq!(v.len(), n);
        assert!(v.iter().all(|&x| x == 1.5));
    }
    std::fs::write(&p, "FoamFile { format ascii; }\n2{(1 2 3)}").unwrap();
    assert_eq!(
        read_vector_field(&p).unwrap(),
        vec![Vec3::new(1.0, 2.0, 3.0); 2]
    );
    std::fs::write(&p, "FoamFile { format ascii; }\n4{7}").unwrap();
    assert_eq!(read_label_field(&p).unwrap(), vec![7; 4]);
    let bad: [(&str, &str, &[&str]); 7] = [
        ("ascii", "0(1.5)", &["')' closing the list of 0 entries"]),
        (
            "ascii",
            "0(",
            &["')' closing the list of 0 entries", "truncated"],
        ),
        ("binary", "0(1)", &["0 × 8 = 0 bytes"]),
        ("ascii", "3{nan}", &["entry 0", "not finite"]),
        ("ascii", "3{1.5", &["'}' closing the uniform list value"]),
        ("ascii", "3{1.5}}", &["expected nothing after"]),
        (
            "ascii",
            "3",
            &["expected '(' after the list size 3", "end of file"],
        ),
    ];
    for (format, body, needles) in bad {
        std::fs::write(&p, header(format) + body).unwrap();
        expect_format(
            &format!("{format} {body:?}"),
            read_scalar_field(&p).map(|v| v.len()),
            &p,
            needles,
        );
    }
}

#[test]
fn label_fields_reject_negative_out_of_range_and_non_integer_values() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str]); 6] = [
        ("-1", &["entry 2", "'-1' is negative"]),
        ("1.5", &["entry 2", "non-negative integer", "'1.5'"]),
        ("2147483648", &["entry 2", "exceeds the 32-bit label range"]),
        (
            "99999999999999999999999",
            &["entry 2", "exceeds the 32-bit label range"],
        ),
        ("1e3", &["entry 2", "non-negative integer"]),
        ("nan", &["entry 2", "non-negative integer"]),
    ];
    for (bad, needles) in cases {
        let p = write(tmp.path(), Kind::Label, WriteFormat::Ascii, 6);
        // ids are 5 4 3 2 1 0: entry 2 is the line "3"
        edit(&p, "\n3\n", &format!("\n{bad}\n"));
        let line = expect_format(
            &format!("origId holds {bad}"),
            read(Kind::Label, &p),
            &p,
            needles,
        );
        assert_eq!(line, line_of(&p, &format!("\n{bad}\n")) + 1);
    }
    // u32::MAX goes out as the 32-bit label -1
    let p = tmp.path().join("origId");
    write_field(
        &p,
        LOC,
        "origId",
        WriteFormat::Binary,
        false,
        &[0u32, 1, u32::MAX, 3],
    )
    .unwrap();
    expect_format(
        "binary origId -1",
        read(Kind::Label, &p),
        &p,
        &["entry 2", "label -1 is negative"],
    );
}

#[test]
fn header_damage_is_reported() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: [(&str, &str, &[&str]); 4] = [
        (
            "format      ascii;",
            "format      text;",
            &["format is 'text'", "ascii or binary"],
        ),
        (
            "FoamFile",
            "FoamFil",
            &["expected a 'FoamFile { ... }' header"],
        ),
        (
            "format      ascii;",
            "format      ascii",
            &["'format'", "expected ';'"],
        ),
        ("}", "", &["unterminated FoamFile header: expected '}'"]),
    ];
    for (from, to, needles) in cases {
        let p = write(tmp.path(), Kind::Scalar, WriteFormat::Ascii, 3);
        edit(&p, from, to);
        expect_format(
            &format!("header {to:?}"),
            read(Kind::Scalar, &p),
            &p,
            needles,
        );
    }
    let p = write(tmp.path(), Kind::Scalar, WriteFormat::Binary, 3);
    edit_bytes(&p, b"scalar=64", b"scalar=32");
    expect_format(
        "arch scalar=32",
        read(Kind::Scalar, &p),
        &p,
        &["not supported", "LSB;label=32;scalar=64"],
    );
    std::fs::write(&p, b"").unwrap();
    expect_format(
        "empty file",
        read(Kind::Scalar, &p),
        &p,
        &["FoamFile", "end of file"],
    );
}

/// Random-looking damage anywhere in the body must give an error or a valid list, never a panic.
#[test]
fn single_byte_damage_never_panics() {
    let tmp = tempfile::tempdir().unwrap();
    let mut errors = 0;
    let mut total = 0;
    for format in [WriteFormat::Ascii, WriteFormat::Binary] {
        for kind in [Kind::Positions, Kind::Vector, Kind::Scalar, Kind::Label] {
            let p = write(&tmp.path().join(format!("{format:?}")), kind, format, 3);
            let good = std::fs::read(&p).unwrap();
            let d = tmp.path().join("damaged");
            // the banner comment before the header entries is left alone: damage there is inert
            let from = good.windows(6).position(|w| w == b"format").unwrap();
            for at in from..good.len() {
                for b in [b'(', b')', b'}', b' ', b'x', b'-', b';', 0xff] {
                    let mut v = good.clone();
                    v[at] = b;
                    std::fs::write(&d, &v).unwrap();
                    total += 1;
                    if read(kind, &d).is_err() {
                        errors += 1;
                    }
                }
            }
        }
    }
    println!("{total} single-byte damages: {errors} errors, {} still valid lists, 0 panics (expected 0 panics)", total - errors);
}

/// A tiny dam break written to 0.002 in `format`; returns the case and its last time folder.
fn tiny_run(format: &str) -> (tempfile::TempDir, PathBuf, PathBuf) {
    let (tmp, dir) = copy_case("damBreak");
    let cd = dir.join("system/controlDict");
    set_entry(&cd, "endTime", "0.002");
    set_entry(&cd, "writeInterval", "0.001");
    set_entry(&cd, "writeFormat", format);
    set_entry(&dir.join("system/sphDict"), "particleSpacing", "0.012");
    solve(&dir);
    set_entry(&cd, "endTime", "0.003");
    set_entry(&cd, "startFrom", "latestTime");
    let lag = dir.join("0.002/lagrangian/water");
    assert!(lag.join("positions").is_file());
    (tmp, dir, lag)
}

fn sph_solve(dir: &Path) -> (i32, String) {
    let out = Command::new(bin("sph-solve"))
        .arg(dir)
        .arg("-q")
        .output()
        .expect("sph-solve runs");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    println!("sph-solve → exit {:?}: {}", out.status.code(), err.trim());
    (out.status.code().unwrap_or(-1), err)
}

#[test]
fn restart_from_a_truncated_positions_file_exits_1_naming_it() {
    let (_t, dir, lag) = tiny_run("ascii");
    let p = lag.join("positions");
    let text = std::fs::read_to_string(&p).unwrap();
    let cut = text.rfind(") 0").unwrap() - 2;
    std::fs::write(&p, &text[..cut]).unwrap();
    let (code, err) = sph_solve(&dir);
    println!(
        "expected: exit 1, message naming 0.002/lagrangian/water/positions and the missing ')'"
    );
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("0.002/lagrangian/water/positions:") && err.contains("expected ')'"),
        "{err}"
    );
    assert!(
        !dir.join("0.003").exists(),
        "no time folder from a damaged restart"
    );
    // the library says the same
    let e = sphwater::app::run_solve(
        &dir,
        &sphwater::app::SolveOptions {
            threads: Some(1),
            quiet: true,
            ..Default::default()
        },
    )
    .expect_err("damaged restart refused");
    assert!(e.to_string().contains("positions:"), "{e}");
}

#[test]
fn restart_from_binary_fields_with_nan_or_an_ascii_body_exits_1_naming_them() {
    let (_t, dir, lag) = tiny_run("binary");
    let u = lag.join("U");
    let good = std::fs::read(&u).unwrap();
    let mut v = read_vector_field(&u).unwrap();
    v[3].y = f32::NAN;
    write_field(
        &u,
        "0.002/lagrangian/water",
        "U",
        WriteFormat::Binary,
        false,
        &v,
    )
    .unwrap();
    let (code, err) = sph_solve(&dir);
    println!("expected: exit 1, U named with entry 3 and 'finite'");
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("0.002/lagrangian/water/U:")
            && err.contains("entry 3")
            && err.contains("finite"),
        "{err}"
    );
    std::fs::write(&u, good).unwrap();
    // rho rewritten as ascii under a binary header
    let rho = lag.join("rho");
    let r = read_scalar_field(&rho).unwrap();
    write_field(
        &rho,
        "0.002/lagrangian/water",
        "rho",
        WriteFormat::Ascii,
        false,
        &r,
    )
    .unwrap();
    edit(&rho, "format      ascii;", "format      binary;");
    let (code, err) = sph_solve(&dir);
    println!("expected: exit 1, rho named with 'header says binary'");
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("0.002/lagrangian/water/rho:")
            && err.contains("header says binary but the body is not"),
        "{err}"
    );
    assert!(!dir.join("0.003").exists());
}

#[test]
fn restart_after_particle_spacing_or_density_changed_exits_1_saying_what_to_do() {
    let (_t, dir, _lag) = tiny_run("ascii");
    let sph = dir.join("system/sphDict");
    // the time folder holds particles seeded at 0.012 m; the case now asks for 0.010 m
    set_entry(&sph, "particleSpacing", "0.010");
    let (code, err) = sph_solve(&dir);
    println!("expected: exit 1, 0.002/uniform/sph named with both spacings and ./Allclean");
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("0.002/uniform/sph")
            && err.contains("particleSpacing 0.012 m")
            && err.contains("0.01 m")
            && err.contains("Allclean"),
        "{err}"
    );
    assert!(
        !dir.join("0.003").exists(),
        "no time folder from a mismatched restart"
    );
    // the spacing restored but the density changed: the mass no longer fits either
    set_entry(&sph, "particleSpacing", "0.012");
    let pp = dir.join("constant/physicalProperties");
    let text = std::fs::read_to_string(&pp).unwrap();
    std::fs::write(&pp, text.replace("1000;", "998;")).unwrap();
    let (code, err) = sph_solve(&dir);
    println!("expected: exit 1, the particle masses named");
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("particle mass") && err.contains("rho"),
        "{err}"
    );
    // the density restored but another kernel: its lattice mass differs
    std::fs::write(&pp, &text).unwrap();
    let kernel = std::fs::read_to_string(&sph).unwrap();
    set_entry(&sph, "kernel", "{ type cubicSpline; }");
    let (code, err) = sph_solve(&dir);
    println!("expected: exit 1, the particle masses named, the kernel among the causes");
    assert_eq!(code, 1, "{err}");
    assert!(
        err.contains("particle mass") && err.contains("kernel"),
        "{err}"
    );
    // all restored: the restart goes on
    std::fs::write(&sph, kernel).unwrap();
    let (code, err) = sph_solve(&dir);
    println!("expected: exit 0 and a 0.003 folder with the settings restored");
    assert_eq!(code, 0, "{err}");
    assert!(dir.join("0.003/uniform/sph").is_file());
}

/// Issue 28 item 8: reads are bounded. A FIFO or a link to `/dev/zero` in place of a field is
/// refused at once as not a regular file (no hang, no endless read); a compressed field that
/// inflates past what the values its header declares can take is refused when it passes that
/// bound, not after inflating all of it (here 3 values followed by 64 MiB of blanks, which the
/// reader once accepted after inflating all 64 MiB).
#[test]
fn reads_are_bounded_fifo_device_and_inflation_bomb() {
    let tmp = tempfile::tempdir().unwrap();
    let fifo = tmp.path().join("U");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let started = std::time::Instant::now();
    expect_format(
        "a FIFO",
        read(Kind::Vector, &fifo),
        &fifo,
        &["is a FIFO", "regular file"],
    );
    assert!(started.elapsed().as_secs() < 5, "the FIFO read hung");
    let zero = tmp.path().join("rho");
    std::os::unix::fs::symlink("/dev/zero", &zero).unwrap();
    expect_format(
        "a link to /dev/zero",
        read(Kind::Scalar, &zero),
        &zero,
        &["is a device"],
    );

    let p = write(tmp.path(), Kind::Scalar, WriteFormat::Ascii, 3);
    let mut text = std::fs::read(&p).unwrap();
    text.extend(std::iter::repeat_n(b' ', 64 << 20));
    let gz = tmp.path().join("p.gz");
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    std::io::Write::write_all(&mut enc, &text).unwrap();
    let packed = enc.finish().unwrap();
    println!("bomb: {} bytes gzip, {} inflated", packed.len(), text.len());
    std::fs::write(&gz, packed).unwrap();
    expect_format(
        "an inflation bomb",
        read(Kind::Scalar, &gz),
        &gz,
        &["inflates past", "3 values"],
    );
}
