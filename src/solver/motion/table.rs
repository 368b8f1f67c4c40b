//! `motion { type table; file "gate.dat"; origin (0 0 0); }`: displacement, and optionally
//! rotation, interpolated linearly in time from a table (OpenFOAM's tabulated motions). The
//! file lives in `constant/`; one row per line, `t dx dy dz` or `t dx dy dz rx ry rz` (every
//! row the same), with `(r_x r_y r_z)` a rotation vector (axis times angle, radians) about
//! `origin`; parentheses count as spaces, `#` and `//` start comments. Times increase
//! strictly. Before the first row the body stands at the first row's pose, after the last at
//! the last's. Within a row interval the velocity is the slope of the displacement, the
//! angular velocity that of the rotation vector (exact for a fixed axis), the acceleration 0.

use super::{DQuat, DVec3, Kinematics};
use crate::registry::{param, Default::*, Method, Range};

/// Declaration of `table`.
pub const METHOD: Method = Method {
    name: "table",
    summary: "displacement (and rotation vector) interpolated linearly from a table in constant/",
    citation: "-",
    params: &[
        param(
            "file",
            "-",
            Required,
            Range::Any,
            "the table's file name, in constant/ (rows t dx dy dz [rx ry rz])",
        ),
        param(
            "origin",
            "m",
            Derived("the centre of the obstacle's bounding box"),
            Range::Any,
            "centre of the table's rotation (x y z)",
        ),
    ],
};

/// `table`, as chosen.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Times \[s\], strictly increasing.
    pub t: Vec<f64>,
    /// Displacements \[m\].
    pub d: Vec<DVec3>,
    /// Rotation vectors \[rad\] (empty: translation only).
    pub r: Vec<DVec3>,
    /// Centre of rotation \[m\] (`None`: the body's reference point).
    pub origin: Option<DVec3>,
}

/// A table row that cannot be used: its line (1-based) and what is wrong.
#[derive(Debug, Clone, PartialEq)]
pub struct TableError {
    /// Line number in the file.
    pub line: usize,
    /// What is wrong, and what was expected.
    pub message: String,
}

impl Table {
    /// Reads the rows of `text`.
    pub fn parse(text: &str) -> Result<Self, TableError> {
        let mut tab = Self {
            t: Vec::new(),
            d: Vec::new(),
            r: Vec::new(),
            origin: None,
        };
        let mut columns = 0;
        for (k, raw) in text.lines().enumerate() {
            let line = k + 1;
            let err = |message: String| TableError { line, message };
            let body = raw.split('#').next().unwrap_or("");
            let body = body
                .split("//")
                .next()
                .unwrap_or("")
                .replace(['(', ')'], " ");
            let words: Vec<&str> = body.split_whitespace().collect();
            if words.is_empty() {
                continue;
            }
            let mut vals = Vec::with_capacity(words.len());
            for w in &words {
                match w.parse::<f64>() {
                    Ok(v) if v.is_finite() => vals.push(v),
                    _ => return Err(err(format!("'{w}' is not a finite number"))),
                }
            }
            if vals.len() != 4 && vals.len() != 7 {
                return Err(err(format!(
                    "expected 4 columns (t dx dy dz) or 7 (t dx dy dz rx ry rz), found {}",
                    vals.len()
                )));
            }
            if columns == 0 {
                columns = vals.len();
            } else if vals.len() != columns {
                return Err(err(format!(
                    "{} columns, but the rows above have {columns}",
                    vals.len()
                )));
            }
            if let Some(&last) = tab.t.last() {
                if vals[0] <= last {
                    return Err(err(format!(
                        "times must increase strictly: {} after {last}",
                        vals[0]
                    )));
                }
            }
            tab.t.push(vals[0]);
            tab.d.push(DVec3::new(vals[1], vals[2], vals[3]));
            if columns == 7 {
                tab.r.push(DVec3::new(vals[4], vals[5], vals[6]));
            }
        }
        if tab.t.len() < 2 {
            return Err(TableError {
                line: text.lines().count().max(1),
                message: format!(
                    "a motion table needs at least 2 rows, found {}",
                    tab.t.len()
                ),
            });
        }
        Ok(tab)
    }

    /// The kinematics at `t` about `origin` (or `centre` when the table gives none).
    pub fn at(&self, t: f64, centre: DVec3) -> Kinematics {
        let origin = self.origin.unwrap_or(centre);
        let n = self.t.len();
        // the interval [t_k, t_{k+1}] holding t, clamped to the table
        let k = self.t.partition_point(|&tk| tk <= t).clamp(1, n - 1) - 1;
        let (t0, t1) = (self.t[k], self.t[k + 1]);
        let inside = t >= t0 && t < t1 || (k + 1 == n - 1 && t == t1);
        let s = ((t - t0) / (t1 - t0)).clamp(0.0, 1.0);
        let lerp = |a: &[DVec3]| a[k] + (a[k + 1] - a[k]) * s;
        let slope = |a: &[DVec3]| {
            if inside {
                (a[k + 1] - a[k]) / (t1 - t0)
            } else {
                DVec3::zeros()
            }
        };
        let (rot, omega) = if self.r.is_empty() {
            (DQuat::identity(), DVec3::zeros())
        } else {
            (DQuat::from_scaled_axis(lerp(&self.r)), slope(&self.r))
        };
        Kinematics {
            d: lerp(&self.d),
            v: slope(&self.d),
            rot,
            omega,
            ..Kinematics::rest(origin)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_and_refuses_times_out_of_order() {
        let tab = Table::parse("# t dx dy dz\n0 0 0 0\n0.5 (0 0.5 0)\n1 0 0.5 0\n").unwrap();
        let k = tab.at(0.25, DVec3::zeros());
        println!(
            "d(0.25) = {:?}, expected (0 0.25 0); v = {:?}, expected (0 1 0)",
            k.d, k.v
        );
        assert_eq!(k.d, DVec3::new(0.0, 0.25, 0.0));
        assert_eq!(k.v, DVec3::new(0.0, 1.0, 0.0));
        assert_eq!(tab.at(2.0, DVec3::zeros()).v, DVec3::zeros());
        let e = Table::parse("0 0 0 0\n0.5 0 0 0\n0.5 0 1 0\n").unwrap_err();
        println!("{e:?}");
        assert_eq!(e.line, 3);
        assert!(e.message.contains("increase"));
    }
}
