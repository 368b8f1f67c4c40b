//! `motion { type rigidBody; ... }` of an obstacle in `system/geometryDict`: a floating body's
//! mass, centre of mass, inertia, initial motion and constraints, read and checked into a
//! [`RigidBody`] (`src/solver/motion/rigid_body.rs`). Every bad value is an error naming the
//! file and the line of its key.

use super::foam::{Dict, FoamError, Value};
use crate::geometry::mass_properties::MassProperties;
use crate::geometry::Solid;
use crate::solver::motion::rigid_body::{Constraint, DMat3, RigidBody};
use crate::solver::motion::DVec3;

/// A unit vector from `key` of `d`; a zero or non-finite one is an error.
fn unit(d: &Dict, key: &str) -> Result<DVec3, FoamError> {
    let v = DVec3::from(d.vector(key)?);
    let n = v.norm();
    if !(n > 1e-12 && n.is_finite()) {
        return Err(d.error_at(key, format!("{key} must be a non-zero vector")));
    }
    Ok(v / n)
}

/// The `constraints` sub-dictionary: named entries in OpenFOAM's sixDoFRigidBodyMotion words.
fn read_constraints(md: &Dict) -> Result<Vec<Constraint>, FoamError> {
    let Some(cd) = md.subdict_opt("constraints") else {
        if md.contains("constraints") {
            return Err(md.error_at(
                "constraints",
                "expected a dictionary of named constraints { name { sixDoFRigidBodyMotionConstraint line; direction (0 1 0); } }",
            ));
        }
        return Ok(Vec::new());
    };
    cd.refuse_patterns("constraints")?;
    let mut out = Vec::new();
    for e in cd.entries() {
        let Value::Dict(c) = &e.value else {
            return Err(cd.error_at(
                &e.key,
                "expected a constraint dictionary { sixDoFRigidBodyMotionConstraint line|plane|point|axis|orientation; ... }",
            ));
        };
        let key = "sixDoFRigidBodyMotionConstraint";
        let kind = c.word(key)?;
        let (keys, made): (&[&str], _) = match kind {
            "line" => (&[key, "direction"], Constraint::Line(unit(c, "direction")?)),
            "plane" => (&[key, "normal"], Constraint::Plane(unit(c, "normal")?)),
            "axis" => (&[key, "axis"], Constraint::Axis(unit(c, "axis")?)),
            "point" => (&[key], Constraint::Point),
            "orientation" => (&[key], Constraint::Orientation),
            other => {
                return Err(c.error_at(
                    key,
                    format!(
                    "unknown constraint '{other}'; valid: line, plane, point, axis, orientation"
                ),
                ))
            }
        };
        if c.contains("centreOfRotation") {
            return Err(c.error_at(
                "centreOfRotation",
                "constraints act on the centre of mass: centreOfRotation is not supported",
            ));
        }
        c.check_keys(keys)?;
        out.push(made);
    }
    Ok(out)
}

/// The body of `motion { type rigidBody; ... }` `md` of the obstacle `solid` (its keys already
/// checked against the law's declaration).
pub(super) fn read_rigid_body(md: &Dict, solid: &Solid) -> Result<RigidBody, FoamError> {
    let props = match solid {
        Solid::Box(b) => MassProperties::of_box(b),
        Solid::Mesh(m) => MassProperties::of_mesh(m),
    };
    let bad = |key: &str, what: &str, v: f64| {
        md.error_at(
            key,
            format!("motion rigidBody: {what} must be positive, found {v}"),
        )
    };
    let mass = match (md.contains("density"), md.contains("mass")) {
        (true, true) => {
            return Err(md.error_at("mass", "motion rigidBody: give density or mass, not both"))
        }
        (false, false) => {
            return Err(md.error_at(
                "type",
                "motion rigidBody needs its density (kg/m³) or mass (kg)",
            ))
        }
        (true, false) => {
            let rho = md.scalar("density")?;
            if !(rho > 0.0 && rho.is_finite()) {
                return Err(bad("density", "density", rho));
            }
            rho * props.volume
        }
        (false, true) => {
            let m = md.scalar("mass")?;
            if !(m > 0.0 && m.is_finite()) {
                return Err(bad("mass", "mass", m));
            }
            m
        }
    };
    let centre = match md.contains("centreOfMass") {
        true => DVec3::from(md.vector("centreOfMass")?),
        false => props.centroid,
    };
    let inertia = if md.contains("momentOfInertia") {
        let v = md.scalar_list("momentOfInertia")?;
        match v.len() {
            3 => DMat3::from_diagonal(&DVec3::new(v[0], v[1], v[2])),
            6 => DMat3::new(v[0], v[1], v[2], v[1], v[3], v[4], v[2], v[4], v[5]),
            n => {
                return Err(md.error_at(
                    "momentOfInertia",
                    format!("motion rigidBody: momentOfInertia takes 3 numbers (Ixx Iyy Izz) or 6 (Ixx Ixy Ixz Iyy Iyz Izz), found {n}"),
                ))
            }
        }
    } else {
        props.inertia(mass / props.volume, &centre)
    };
    let velocity = DVec3::from(md.vector_or("velocity", [0.0; 3])?);
    let omega = DVec3::from(md.vector_or("angularVelocity", [0.0; 3])?);
    let points = solid.corners().into_iter().map(DVec3::from).collect();
    RigidBody::new(
        mass,
        centre,
        inertia,
        (velocity, omega),
        md.scalar_or("accelerationRelaxation", 1.0)?,
        md.scalar_or("friction", 0.3)?,
        &read_constraints(md)?,
        points,
    )
    .map_err(|(key, msg)| {
        let at = if md.contains(key) { key } else { "type" };
        md.error_at(at, format!("motion rigidBody: {msg}"))
    })
}
