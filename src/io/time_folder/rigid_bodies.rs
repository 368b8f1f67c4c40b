//! The floating bodies' state in a time folder, `<time>/uniform/rigidBodyMotionState` (the
//! name of OpenFOAM's rigidBodyMotion state file): one sub-dictionary per body, named as its
//! obstacle, with the centre of mass, the orientation quaternion (from the body as given), the
//! velocity, the angular momentum and the last step's acceleration and torque. Every number is
//! written in the shortest form that reads back to the same `f64`, so a restart continues bit
//! for bit.

use crate::case::foam;
use crate::error::{Error, Result};
use crate::solver::motion::rigid_body::RigidState;
use crate::solver::motion::{DQuat, DVec3};
use std::path::Path;

/// The file's name in `uniform/`.
pub const OBJECT: &str = "rigidBodyMotionState";

/// How far from 1 the length of a read orientation quaternion may be: the written ones are
/// unit to rounding (the rotations keep them so), a damaged or hand-edited one is refused.
const UNIT_TOLERANCE: f64 = 1e-9;

/// The entries of the state file for the bodies `states` (name, state).
pub fn state_text(states: &[(&str, RigidState)]) -> String {
    let v = |x: &DVec3| format!("({:?} {:?} {:?})", x.x, x.y, x.z);
    let mut out = String::new();
    for (name, s) in states {
        let q = s.rot.quaternion();
        out.push_str(&format!(
            "{name}\n{{\n    centreOfMass    {};\n    orientation     ({:?} {:?} {:?} {:?});\n    velocity        {};\n    angularMomentum {};\n    acceleration    {};\n    torque          {};\n}}\n\n",
            v(&s.centre),
            q.w,
            q.i,
            q.j,
            q.k,
            v(&s.v),
            v(&s.l),
            v(&s.a),
            v(&s.torque)
        ));
    }
    out
}

/// The state of body `name` in the time folder `folder`. A folder without the file, or whose
/// file lacks the body, cannot continue the run: the error says so.
pub fn read_state(folder: &Path, name: &str) -> Result<RigidState> {
    let path = folder.join("uniform").join(OBJECT);
    if !path.is_file() {
        return Err(Error::Restart {
            path,
            msg: format!(
                "missing: the floating body '{name}' of system/geometryDict has no state in this time folder (written before it floated?); remove the time folders (./Allclean) to start afresh"
            ),
        });
    }
    let d = foam::read_file(&path)?;
    let Some(b) = d.subdict_opt(name) else {
        return Err(Error::Restart {
            path,
            msg: format!(
                "has no entry for the floating body '{name}' of system/geometryDict; remove the time folders (./Allclean) to start afresh"
            ),
        });
    };
    // a damaged file is refused, not repaired: a renormalised quaternion would not continue
    // the run bit for bit
    let finite = |key: &str, v: &[f64]| -> Result<()> {
        match v.iter().all(|x| x.is_finite()) {
            true => Ok(()),
            false => Err(b
                .error_at(
                    key,
                    format!(
                        "{key} of the floating body '{name}' must be finite numbers, found {v:?}"
                    ),
                )
                .into()),
        }
    };
    let q = b.scalar_list("orientation")?;
    if q.len() != 4 {
        return Err(b
            .error_at("orientation", "expected a unit quaternion (w x y z)")
            .into());
    }
    finite("orientation", &q)?;
    let q = nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]);
    if (q.norm() - 1.0).abs() > UNIT_TOLERANCE {
        return Err(b
            .error_at(
                "orientation",
                format!(
                    "the orientation of the floating body '{name}' must be a unit quaternion (w x y z), found one of length {:?} (|q| − 1 beyond {UNIT_TOLERANCE:e})",
                    q.norm()
                ),
            )
            .into());
    }
    let rot = DQuat::new_unchecked(q);
    let vec = |key: &str| -> Result<DVec3> {
        let v = b.vector(key)?;
        finite(key, &v)?;
        Ok(DVec3::from(v))
    };
    Ok(RigidState {
        centre: vec("centreOfMass")?,
        rot,
        v: vec("velocity")?,
        l: vec("angularMomentum")?,
        a: vec("acceleration")?,
        torque: vec("torque")?,
    })
}
