//! Lab notes: `docs/case-format.md` is the reference for every key a case may contain, so it
//! must not fall behind the code. The code's own lists are the source of truth:
//!
//! * the top-level keys of `system/controlDict`, `system/sphDict` and `system/surfaceDict`
//!   (`case::control::KEYS`, `case::sph_dict::KEYS`, `case::surface_dict::KEYS`) must each
//!   appear as `` `key` `` in that file's section (the heading that names the file, up to the
//!   next heading of the same or a higher level);
//! * every method family of `case::methods::SOLVER_FAMILIES` and `case::methods::SURFACE_FAMILIES` must
//!   have a heading that names it as `` `key` `` and its default as ``(default `name`)``;
//! * in that family's section, every method must have a table row
//!   `` | `method` | – | ... | citation | `` whose last cell is the registry's citation, and
//!   every parameter a row `` | `method` | `param` | unit | default | ... `` whose unit is the
//!   registry's and whose default is the registry's fixed value (`yes`/`no` for a bool,
//!   `required` for a required one; derived defaults are prose and are not compared).
//!
//! The test prints how many entries it checked per section and lists every missing or
//! differing entry in the failure message, so one run shows everything to fix.

use sphwater::case::methods::{SOLVER_FAMILIES, SURFACE_FAMILIES};
use sphwater::case::{control, sph_dict, surface_dict};
use sphwater::registry::{Default, FamilyInfo};
use std::path::PathBuf;

fn read_doc() -> String {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("docs/case-format.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// Markdown headings outside fenced code blocks: (line index, level, text).
fn headings(lines: &[&str]) -> Vec<(usize, usize, String)> {
    let mut out = Vec::new();
    let mut fenced = false;
    for (k, line) in lines.iter().enumerate() {
        let t = line.trim_start();
        if t.starts_with("```") {
            fenced = !fenced;
            continue;
        }
        if fenced || !t.starts_with('#') {
            continue;
        }
        let level = t.chars().take_while(|&c| c == '#').count();
        if t[level..].starts_with(' ') {
            out.push((k, level, t[level..].trim().to_string()));
        }
    }
    out
}

/// The heading line that satisfies `pick` and the text of its section, up to the next heading
/// of the same or a higher level.
fn section<'a>(lines: &[&'a str], pick: impl Fn(&str) -> bool) -> Option<(String, Vec<&'a str>)> {
    let hs = headings(lines);
    let i = hs.iter().position(|(_, _, text)| pick(text))?;
    let (start, level, text) = &hs[i];
    let end = hs[i + 1..]
        .iter()
        .find(|(_, l, _)| l <= level)
        .map(|(k, _, _)| *k)
        .unwrap_or(lines.len());
    Some((text.clone(), lines[*start + 1..end].to_vec()))
}

/// The cells of a Markdown table row, split on `|` that is not escaped as `\|`; `None` for a
/// line that is not a table row.
fn cells(line: &str) -> Option<Vec<String>> {
    let t = line.trim();
    if !t.starts_with('|') {
        return None;
    }
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut prev = '\0';
    for c in t[1..].chars() {
        if c == '|' && prev != '\\' {
            out.push(cur.trim().replace("\\|", "|"));
            cur.clear();
        } else {
            cur.push(c);
        }
        prev = c;
    }
    Some(out)
}

fn code(name: &str) -> String {
    format!("`{name}`")
}

/// Checks one file's top-level keys; returns how many were checked.
fn check_keys(lines: &[&str], file: &str, keys: &[&str], missing: &mut Vec<String>) -> usize {
    let Some((_, body)) = section(lines, |h| h.contains(&code(file))) else {
        missing.push(format!("no heading naming `{file}`"));
        return 0;
    };
    let text = body.join("\n");
    for k in keys {
        if !text.contains(&code(k)) {
            missing.push(format!(
                "{file}: key `{k}` is not documented in its section"
            ));
        }
    }
    keys.len()
}

/// Checks one method family; returns how many entries (family, methods, parameters) were
/// checked.
fn check_family(
    lines: &[&str],
    file: &str,
    f: &dyn FamilyInfo,
    missing: &mut Vec<String>,
) -> usize {
    let Some((heading, body)) = section(lines, |h| h.starts_with(&code(f.key()))) else {
        missing.push(format!(
            "{file}: no heading starting with `{}` for the method family",
            f.key()
        ));
        return 1;
    };
    let mut n = 1;
    let want_default = format!("(default `{}`)", f.default_method());
    if !heading.contains(&want_default) {
        missing.push(format!(
            "{file}: heading '{heading}' should say {want_default}"
        ));
    }
    let rows: Vec<Vec<String>> = body.iter().filter_map(|l| cells(l)).collect();
    let row = |method: &str, param: &str| {
        rows.iter()
            .find(|r| r.len() >= 6 && r[0] == code(method) && r[1] == param)
            .cloned()
    };
    for m in f.methods() {
        n += 1;
        match row(m.name, "–") {
            None => missing.push(format!(
                "{file} `{}`: no row | `{}` | – | for the method",
                f.key(),
                m.name
            )),
            Some(r) => {
                if r[5] != m.citation {
                    missing.push(format!(
                        "{file} `{}` `{}`: citation '{}' differs from the registry's '{}'",
                        f.key(),
                        m.name,
                        r[5],
                        m.citation
                    ));
                }
            }
        }
        for p in m.params {
            n += 1;
            let Some(r) = row(m.name, &code(p.name)) else {
                missing.push(format!(
                    "{file} `{}` `{}`: no row for parameter `{}`",
                    f.key(),
                    m.name,
                    p.name
                ));
                continue;
            };
            if r[2] != p.unit {
                missing.push(format!(
                    "{file} `{}` `{}` `{}`: unit '{}' differs from the registry's '{}'",
                    f.key(),
                    m.name,
                    p.name,
                    r[2],
                    p.unit
                ));
            }
            let want = match p.default {
                Default::Value(v) if p.unit == "bool" => Some(if v != 0.0 {
                    "yes".to_string()
                } else {
                    "no".to_string()
                }),
                Default::Value(v) => Some(format!("{v}")),
                Default::Required => Some("required".to_string()),
                Default::Derived(_) => None,
            };
            match want {
                Some(w) if r[3] != w => missing.push(format!(
                    "{file} `{}` `{}` `{}`: default '{}' differs from the registry's '{w}'",
                    f.key(),
                    m.name,
                    p.name,
                    r[3]
                )),
                None if r[3].is_empty() => missing.push(format!(
                    "{file} `{}` `{}` `{}`: the derived default is not described",
                    f.key(),
                    m.name,
                    p.name
                )),
                _ => {}
            }
        }
    }
    n
}

#[test]
fn case_format_documents_every_key_method_and_parameter() {
    let doc = read_doc();
    let lines: Vec<&str> = doc.lines().collect();
    let mut missing = Vec::new();

    for (file, keys) in [
        ("system/controlDict", control::KEYS),
        ("system/sphDict", sph_dict::KEYS),
        ("system/surfaceDict", surface_dict::KEYS),
    ] {
        let n = check_keys(&lines, file, keys, &mut missing);
        println!("{file:<20} {n:>3} top-level keys checked");
    }
    for (file, families) in [
        ("system/sphDict", SOLVER_FAMILIES),
        ("system/surfaceDict", SURFACE_FAMILIES),
    ] {
        for f in families {
            let n = check_family(&lines, file, *f, &mut missing);
            let params: usize = f.methods().iter().map(|m| m.params.len()).sum();
            println!(
                "{file:<20} family `{}`: {} methods, {params} parameters ({n} entries) checked",
                f.key(),
                f.methods().len()
            );
        }
        // the family keys are sphDict/surfaceDict keys too: they must be in the file's table
        let n = check_keys(
            &lines,
            file,
            &families.iter().map(|f| f.key()).collect::<Vec<_>>(),
            &mut missing,
        );
        println!("{file:<20} {n:>3} family keys checked in the file's section");
    }
    // the motion laws of geometryDict's obstacles
    let motion = &sphwater::solver::motion::FAMILY;
    let n = check_family(&lines, "system/geometryDict", motion, &mut missing);
    println!("system/geometryDict  family `motion`: {n} entries checked");

    assert!(
        missing.is_empty(),
        "docs/case-format.md is out of date with the code ({} problems):\n  {}",
        missing.len(),
        missing.join("\n  ")
    );
}
