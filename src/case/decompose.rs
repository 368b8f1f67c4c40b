//! `system/decomposeParDict`: how `sph-solve -parallel` splits the case over its ranks, in
//! OpenFOAM's words. `numberOfSubdomains` must be the rank count `mpirun -np` started;
//! `method` is the decomposition, of which this solver has one: `rcb`, recursive coordinate
//! bisection of the support-wide cell lattice by particle count (Berger & Bokhari 1987,
//! [`crate::parallel::rcb`]), cut again as the water moves. Without the file a run takes the
//! rank count and `rcb`.

use super::foam::{self, FoamError};
use std::path::Path;

/// Keys read here, and OpenFOAM's coefficient dictionaries, which a copied dictionary may
/// carry (accepted and not used: the cuts follow the particles).
const KEYS: &[&str] = &[
    "numberOfSubdomains",
    "method",
    "coeffs",
    "simpleCoeffs",
    "hierarchicalCoeffs",
    "scotchCoeffs",
    "metisCoeffs",
    "kahipCoeffs",
    "manualCoeffs",
    "distributed",
    "roots",
    "constraints",
    "preserveFaceZones",
    "preservePatches",
];

/// Checks `system/decomposeParDict` of the case in `dir` (when there is one) against a run on
/// `ranks` ranks.
pub fn check(dir: &Path, ranks: usize) -> Result<(), FoamError> {
    let path = dir.join("system/decomposeParDict");
    if !path.is_file() {
        return Ok(());
    }
    let d = foam::read_file(&path)?;
    d.check_keys(KEYS)?;
    let n = d.integer("numberOfSubdomains")?;
    if n != ranks as i64 {
        return Err(d.error_at(
            "numberOfSubdomains",
            format!("numberOfSubdomains is {n}, but the run has {ranks} ranks: start it with mpirun -np {n}, or set numberOfSubdomains {ranks}"),
        ));
    }
    match d.word_or("method", "rcb")? {
        "rcb" => Ok(()),
        other => Err(d.error_at(
            "method",
            format!("method {other} is not available: the decomposed solver cuts by recursive coordinate bisection of the particles, method rcb (it rebalances as the water moves)"),
        )),
    }
}
