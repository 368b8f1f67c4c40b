//! `system/geometryDict`: the domain box, fluid blocks (boxes and spheres, each with an
//! initial velocity) and solid box obstacles — the blockMesh/setFields idea for particles.
//! Particles are seeded on one lattice aligned with the domain's lower corner,
//! `min + (i + ½) Δx`, so blocks never overlap particles and none lies within Δx/2 of a wall.

use super::foam::{Dict, FoamError, Value};
pub use crate::math::Aabb;
use crate::math::{vec3, Real, Vec3};
use crate::particles::ParticleSet;
use crate::solver::boundary::walls::Solid;
use crate::solver::hydrostatic_start::Column;
use crate::trisurface::TriSurface;
use std::path::Path;
use std::sync::Arc;

/// Shape of a fluid block.
#[derive(Debug, Clone)]
pub enum Shape {
    /// `type triSurface; file "water.stl";` (in `constant/triSurface/`)
    Mesh(Arc<TriSurface>),
    /// `type box; min (..); max (..);`
    Box(Aabb),
    /// `type sphere; centre (..); radius r;`
    Sphere {
        /// Centre [m].
        centre: Vec3,
        /// Radius [m].
        radius: Real,
    },
}

impl Shape {
    fn contains(&self, x: &Vec3) -> bool {
        match self {
            Shape::Mesh(m) => m.contains(x),
            Shape::Box(b) => b.contains(x),
            Shape::Sphere { centre, radius } => (x - centre).norm_squared() <= radius * radius,
        }
    }
    /// Height of the shape's top above `floor` along `up`.
    fn top(&self, up: &Vec3) -> Real {
        match self {
            Shape::Mesh(m) => m
                .vertices
                .iter()
                .map(|v| Vec3::new(v[0] as Real, v[1] as Real, v[2] as Real).dot(up))
                .fold(Real::MIN, Real::max),
            Shape::Box(b) => {
                let corners = [b.min, b.max];
                let mut t = Real::MIN;
                for i in 0..8 {
                    let c = Vec3::new(
                        corners[i & 1].x,
                        corners[(i >> 1) & 1].y,
                        corners[(i >> 2) & 1].z,
                    );
                    t = t.max(c.dot(up));
                }
                t
            }
            Shape::Sphere { centre, radius } => centre.dot(up) + radius,
        }
    }
}

/// A named fluid block.
#[derive(Debug, Clone)]
pub struct FluidBlock {
    /// Name in the dictionary.
    pub name: String,
    /// Its shape.
    pub shape: Shape,
    /// Initial velocity [m/s].
    pub velocity: Vec3,
    /// Start with the hydrostatic pressure of its own weight (`hydrostatic`, default `yes`
    /// for a block at rest, `no` for one in motion).
    pub hydrostatic: bool,
}

/// The parsed geometryDict.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// The domain box; its faces are walls.
    pub domain: Aabb,
    /// Fluid blocks, in dictionary order.
    pub fluid: Vec<FluidBlock>,
    /// Obstacles (boxes and closed surfaces), in dictionary order.
    pub obstacles: Vec<(String, Solid)>,
}

fn read_box(d: &Dict) -> Result<Aabb, FoamError> {
    let min = vec3(d.vector("min")?);
    let max = vec3(d.vector("max")?);
    if (0..3).any(|k| max[k] <= min[k]) {
        return Err(d.error_at(
            "max",
            format!("box max {max:?} must exceed min {min:?} on every axis"),
        ));
    }
    Ok(Aabb { min, max })
}

/// `file "name";` of a `triSurface` entry: read from `<case>/constant/triSurface/`.
fn read_surface(b: &Dict, case_dir: &Path) -> Result<Arc<TriSurface>, FoamError> {
    let name = b.word("file")?;
    let path = case_dir.join("constant/triSurface").join(name);
    if !path.is_file() {
        return Err(b.error_at(
            "file",
            format!(
                "no surface file {} (triSurface files live in constant/triSurface/)",
                path.display()
            ),
        ));
    }
    TriSurface::read(&path)
        .map(Arc::new)
        .map_err(|e| b.error_at("file", e.to_string()))
}

impl Geometry {
    /// Reads and validates the dictionary; surface files are read from `case_dir`.
    pub fn from_dict(d: &Dict, case_dir: &Path) -> Result<Self, FoamError> {
        // top-level plain entries are user variables for `$macro`s (e.g. `depth 0.146;`)
        for e in d.entries() {
            if matches!(e.value, Value::Dict(_))
                && !["FoamFile", "domain", "fluid", "obstacles"].contains(&e.key.as_str())
            {
                d.check_keys(&["FoamFile", "domain", "fluid", "obstacles"])?;
            }
        }
        let dom = d.subdict("domain")?;
        dom.check_keys(&["min", "max"])?;
        let domain = read_box(dom)?;
        let mut fluid = Vec::new();
        let fd = d.subdict("fluid")?;
        for e in fd.entries() {
            let Value::Dict(b) = &e.value else {
                return Err(fd.error_at(
                    &e.key,
                    "expected a fluid block dictionary { type box|sphere; ... }",
                ));
            };
            let shape = match b.word("type")? {
                "box" => {
                    b.check_keys(&["type", "min", "max", "velocity", "hydrostatic"])?;
                    Shape::Box(read_box(b)?)
                }
                "triSurface" => {
                    b.check_keys(&["type", "file", "velocity", "hydrostatic"])?;
                    Shape::Mesh(read_surface(b, case_dir)?)
                }
                "sphere" => {
                    b.check_keys(&["type", "centre", "radius", "velocity", "hydrostatic"])?;
                    let radius = b.scalar("radius")? as Real;
                    if radius <= 0.0 {
                        return Err(b.error_at("radius", "sphere radius must be positive"));
                    }
                    Shape::Sphere {
                        centre: vec3(b.vector("centre")?),
                        radius,
                    }
                }
                other => {
                    return Err(b.error_at(
                        "type",
                        format!(
                            "unknown fluid block type '{other}'; valid: box, sphere, triSurface"
                        ),
                    ))
                }
            };
            let velocity = vec3(b.vector_or("velocity", [0.0; 3])?);
            fluid.push(FluidBlock {
                name: e.key.clone(),
                shape,
                velocity,
                hydrostatic: b.boolean_or("hydrostatic", velocity == Vec3::zeros())?,
            });
        }
        if fluid.is_empty() {
            return Err(fd.error_at("fluid", "the fluid dictionary defines no block"));
        }
        let mut obstacles = Vec::new();
        if let Some(od) = d.subdict_opt("obstacles") {
            for e in od.entries() {
                let Value::Dict(b) = &e.value else {
                    return Err(od.error_at(
                        &e.key,
                        "expected an obstacle dictionary { type box; min; max; } or { type triSurface; file; }",
                    ));
                };
                match b.word("type")? {
                    "box" => {
                        b.check_keys(&["type", "min", "max"])?;
                        obstacles.push((e.key.clone(), Solid::Box(read_box(b)?)));
                    }
                    "triSurface" => {
                        b.check_keys(&["type", "file"])?;
                        obstacles.push((e.key.clone(), Solid::Mesh(read_surface(b, case_dir)?)));
                    }
                    other => {
                        return Err(b.error_at(
                            "type",
                            format!("unknown obstacle type '{other}'; valid: box, triSurface"),
                        ))
                    }
                }
            }
        }
        Ok(Self {
            domain,
            fluid,
            obstacles,
        })
    }

    /// Seeds particles on the lattice of spacing `dx`: a lattice point becomes a particle of the
    /// first block containing it, unless it belongs to an obstacle
    /// ([`Solid::holds_lattice_point`], shared with the boundary sampling) or lies outside the domain. Particles are created in lattice order (x fastest),
    /// ids 0..N−1; the second vector holds each particle's block index.
    pub fn seed(&self, dx: Real, rho0: Real) -> (ParticleSet, Vec<u32>) {
        let mut set = ParticleSet::default();
        let mut block_of = Vec::new();
        let d = &self.domain;
        let n = |k: usize| ((d.max[k] - d.min[k]) / dx).floor() as usize;
        let (nx, ny, nz) = (n(0), n(1), n(2));
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let x =
                        d.min + Vec3::new(i as Real + 0.5, j as Real + 0.5, k as Real + 0.5) * dx;
                    let Some(bi) = self.fluid.iter().position(|b| b.shape.contains(&x)) else {
                        continue;
                    };
                    let in_solid = self
                        .obstacles
                        .iter()
                        .any(|(_, o)| o.holds_lattice_point(&x, dx));
                    if !in_solid {
                        set.push(x, self.fluid[bi].velocity, rho0);
                        block_of.push(bi as u32);
                    }
                }
            }
        }
        (set, block_of)
    }

    /// The resting columns of the hydrostatic initial state: for each block, its top and
    /// bottom along `−g` (`None` for blocks that start without it).
    pub fn columns(&self, g: [f64; 3]) -> Vec<Option<Column>> {
        let gv = vec3(g);
        if gv.norm() == 0.0 {
            return vec![None; self.fluid.len()];
        }
        let up = -gv.normalize();
        self.fluid
            .iter()
            .map(|b| {
                b.hydrostatic.then(|| Column {
                    top: b.shape.top(&up),
                    bottom: -b.shape.top(&(-up)),
                })
            })
            .collect()
    }

    /// Height H of the tallest fluid block above the domain floor, along −g.
    pub fn fluid_height(&self, g: [f64; 3]) -> Real {
        let gv = vec3(g);
        let up = if gv.norm() > 0.0 {
            -gv.normalize()
        } else {
            Vec3::y()
        };
        let floor = Shape::Box(self.domain).top(&(-up));
        self.fluid
            .iter()
            .map(|b| b.shape.top(&up) + floor)
            .fold(0.0, Real::max)
    }
}
