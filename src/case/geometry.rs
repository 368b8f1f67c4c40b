//! `system/geometryDict` read into the geometry types of [`crate::geometry`]: the domain box,
//! fluid blocks (boxes, spheres and closed surfaces, each with an initial velocity), solid
//! obstacles (boxes and closed surfaces) and the perturbation — the blockMesh/setFields idea
//! for particles. This is where the case meets the geometry: [`Geometry::from_dict`] reads the
//! dictionary, [`Geometry::columns`] gives the solver's hydrostatic start its resting columns,
//! and the size guards below bound what the case may ask for.
//!
//! Seeding is bounded in two ways. Before anything is allocated, [`Geometry::check_seeding`]
//! estimates the particle count from the blocks' volumes (inside the domain) over `Δx³` and
//! refuses more than [`MAX_SEED_PARTICLES`]; and [`Geometry::seed`] visits only the lattice
//! points inside the blocks' bounding boxes, not the whole domain
//! ([`crate::geometry::seeding`]). [`Geometry::check_wall_sampling`] bounds the
//! boundary-particle sampling of the domain's lattice likewise.

use super::foam::{Dict, FoamError, Pos, Value};
use crate::geometry::{FluidBlock, Geometry, Perturbation, Shape, Solid, TriSurface};
pub use crate::math::Aabb;
use crate::math::{vec3, Real, Vec3};
use crate::solver::hydrostatic_start::Column;
use crate::solver::motion::{self, BodyMotion, DVec3, Law};
use std::path::Path;
use std::sync::Arc;

/// The most particles a seeding may create. A particle costs the solver 250–500 bytes
/// (measured `bytes_per_particle` of the shipped cases) and the seeding lattice about as much
/// again while it is built, so 5·10⁷ particles need some 25–50 GB: beyond any machine this is
/// run on, and far beyond the shipped cases (≤ 3·10⁴).
pub const MAX_SEED_PARTICLES: f64 = crate::particles::MAX_PARTICLES as f64;

/// The most lattice points a boundary-particle sampling may classify (2 bytes each, ≈ 4 GB):
/// the shipped cases need ≤ 2.3·10⁶ (damBreak at its benchmark spacing 2.8 mm).
pub const MAX_WALL_LATTICE_POINTS: f64 = 2.0e9;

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
                && !["FoamFile", "domain", "fluid", "obstacles", "perturbation"]
                    .contains(&e.key.as_str())
            {
                d.check_keys(&["FoamFile", "domain", "fluid", "obstacles", "perturbation"])?;
            }
        }
        let dom = d.subdict("domain")?;
        dom.check_keys(&["min", "max"])?;
        let domain = read_box(dom)?;
        let mut fluid = Vec::new();
        let fd = d.subdict("fluid")?;
        fd.refuse_patterns("fluid blocks")?;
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
            if let Some(msg) = outside(&domain, &shape.bounds(), "fluid block", &e.key) {
                return Err(fd.error_at(&e.key, msg));
            }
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
            od.refuse_patterns("obstacles")?;
            for e in od.entries() {
                let Value::Dict(b) = &e.value else {
                    return Err(od.error_at(
                        &e.key,
                        "expected an obstacle dictionary { type box; min; max; } or { type triSurface; file; }",
                    ));
                };
                let (solid, bounds) = match b.word("type")? {
                    "box" => {
                        b.check_keys(&["type", "min", "max", "motion"])?;
                        let bx = read_box(b)?;
                        (Solid::Box(bx), bx)
                    }
                    "triSurface" => {
                        b.check_keys(&["type", "file", "motion"])?;
                        let m = read_surface(b, case_dir)?;
                        let bounds = m.bounds;
                        (Solid::Mesh(m), bounds)
                    }
                    other => {
                        return Err(b.error_at(
                            "type",
                            format!("unknown obstacle type '{other}'; valid: box, triSurface"),
                        ))
                    }
                };
                if let Some(msg) = outside(&domain, &bounds, "obstacle", &e.key) {
                    return Err(od.error_at(&e.key, msg));
                }
                obstacles.push((e.key.clone(), solid));
            }
        }
        let perturbation = match d.subdict_opt("perturbation") {
            Some(pd) => {
                pd.check_keys(&["amplitude", "seed"])?;
                let a = pd.scalar("amplitude")?;
                if !(a > 0.0 && a <= 0.1) {
                    return Err(pd.error_at(
                        "amplitude",
                        format!("perturbation amplitude is a fraction of particleSpacing in (0, 0.1], found {a}"),
                    ));
                }
                let seed = pd.integer("seed")?;
                if seed < 0 {
                    return Err(pd.error_at(
                        "seed",
                        format!("perturbation seed must be a whole number ≥ 0, found {seed}"),
                    ));
                }
                Some(Perturbation {
                    amplitude: a as Real,
                    seed: seed as u64,
                })
            }
            None => None,
        };
        Ok(Self {
            domain,
            fluid,
            obstacles,
            perturbation,
        })
    }

    /// Refuses a seeding above [`MAX_SEED_PARTICLES`] before anything is allocated; the
    /// message gives the estimate, the limit and the spacing that would fit. Returns the
    /// estimate.
    pub fn check_seeding(&self, dx: Real) -> Result<f64, String> {
        if !(dx > 0.0 && dx.is_finite()) {
            return Err(format!("{dx} m must be positive"));
        }
        let (particles, visited) = self.estimate_particles(dx);
        // a mesh block may fill little of its bounding box: the sweep over the box is bounded
        // too, at a few tests per allowed particle (a sphere needs 6/π ≈ 1.9)
        let over = (particles / MAX_SEED_PARTICLES).max(visited / (8.0 * MAX_SEED_PARTICLES));
        if over > 1.0 {
            let fit = dx as f64 * over.cbrt();
            return Err(format!(
                "{dx} m would seed about {particles:.3e} particles from the fluid \
                 blocks of system/geometryDict (their volume over Δx³; {visited:.3e} lattice points \
                 to test), above the limit of {MAX_SEED_PARTICLES:.0e} particles (about 25–50 GB); \
                 expected a particleSpacing of at least {fit:.2e} m for these blocks, or smaller \
                 fluid blocks"
            ));
        }
        Ok(particles)
    }

    /// Refuses a boundary-particle sampling (`boundary akinci2012`) whose cost is out of reach:
    /// the sampling classifies every point of the domain's lattice extended by `layers`
    /// (2 bytes each), so it is bounded by [`MAX_WALL_LATTICE_POINTS`], and the walls'
    /// particles (faces' area over Δx², times the layers; obstacles by their boxes) by
    /// [`MAX_SEED_PARTICLES`].
    pub fn check_wall_sampling(&self, dx: Real, layers: usize) -> Result<(), String> {
        let l = layers as f64;
        let dims = self.lattice_dims(dx).map(|n| n as f64 + 2.0 * l);
        let points: f64 = dims.iter().product();
        let area = |b: &Aabb| {
            let e = [0, 1, 2].map(|k| (b.max[k] - b.min[k]) as f64);
            2.0 * (e[0] * e[1] + e[1] * e[2] + e[2] * e[0])
        };
        let solid_area: f64 = area(&self.domain)
            + self
                .obstacles
                .iter()
                .map(|(_, o)| match o {
                    Solid::Box(b) => area(b),
                    Solid::Mesh(m) => area(&m.bounds),
                })
                .sum::<f64>();
        let particles = solid_area * l / (dx as f64 * dx as f64);
        if points > MAX_WALL_LATTICE_POINTS || particles > MAX_SEED_PARTICLES {
            // an obstacle many times the domain's size: most likely a length in mm
            let size = |b: &Aabb| (0..3).map(|k| b.max[k] - b.min[k]).fold(0.0, Real::max);
            let huge = self.obstacles.iter().find_map(|(name, o)| {
                let b = match o {
                    Solid::Box(b) => *b,
                    Solid::Mesh(m) => m.bounds,
                };
                let v = |x: &Vec3| format!("({} {} {})", x.x, x.y, x.z);
                (size(&b) > 10.0 * size(&self.domain)).then(|| {
                    format!(
                        "; obstacle '{name}' reaches from {} to {}, more than ten times the domain's size (from {} to {}): is the geometry in mm instead of m?",
                        v(&b.min),
                        v(&b.max),
                        v(&self.domain.min),
                        v(&self.domain.max)
                    )
                })
            });
            return Err(format!(
                "boundary akinci2012 at particleSpacing {dx} m would sample about {particles:.3e} \
                 wall particles from {points:.3e} lattice points of the domain of \
                 system/geometryDict; the limits are {MAX_SEED_PARTICLES:.0e} particles and \
                 {MAX_WALL_LATTICE_POINTS:.0e} lattice points (about 4 GB); expected a smaller \
                 domain, a coarser particleSpacing or boundary penalty (which needs no wall \
                 particles){}",
                huge.unwrap_or_default()
            ));
        }
        Ok(())
    }

    /// The resting columns of the hydrostatic initial state: for each block, its top and
    /// bottom along `−g` (`None` for blocks that start without it).
    pub fn columns(&self, g: [f64; 3]) -> Vec<Option<Column>> {
        let gv = vec3(g);
        if gv.norm() == 0.0 {
            return vec![None; self.fluid.len()];
        }
        let up = -gv.normalize();
        // a block reaching past the domain is seeded inside it only: its free surface is the
        // domain's top where the block's is above it
        let domain = Shape::Box(self.domain);
        let (domain_top, domain_bottom) = (domain.top(&up), -domain.top(&(-up)));
        self.fluid
            .iter()
            .map(|b| {
                b.hydrostatic.then(|| Column {
                    top: b.shape.top(&up).min(domain_top),
                    bottom: (-b.shape.top(&(-up))).max(domain_bottom),
                })
            })
            .collect()
    }
}

/// `Some(message)` when `bounds` of the `what` named `name` shares no volume with `domain`: a
/// block or obstacle there would be dropped without a word (a typical cause: a length in mm).
fn outside(domain: &Aabb, bounds: &Aabb, what: &str, name: &str) -> Option<String> {
    let overlaps = (0..3).all(|k| bounds.min[k] < domain.max[k] && bounds.max[k] > domain.min[k]);
    let v = |x: &Vec3| format!("({} {} {})", x.x, x.y, x.z);
    (!overlaps).then(|| {
        format!(
            "{what} '{name}' (from {} to {}) lies entirely outside the domain (from {} to {}), \
             so it would be ignored; is the geometry in mm instead of m?",
            v(&bounds.min),
            v(&bounds.max),
            v(&domain.min),
            v(&domain.max)
        )
    })
}

/// The `motion` sub-dictionaries of the obstacles of geometryDict `d` (already read into
/// `geometry`), in obstacle order; a table file is read from `<case>/constant/`, a floating
/// body's mass properties come from its shape (`super::rigid_body`). Bad input (unknown type,
/// missing key, a table out of time order or missing, a mass that is not positive) names file
/// and line.
pub fn read_motions(
    d: &Dict,
    geometry: &Geometry,
    case_dir: &Path,
) -> Result<Vec<BodyMotion>, FoamError> {
    let mut out = Vec::new();
    let Some(od) = d.subdict_opt("obstacles") else {
        return Ok(out);
    };
    for (k, (name, solid)) in geometry.obstacles.iter().enumerate() {
        let Some(md) = od.subdict(name)?.subdict_opt("motion") else {
            continue;
        };
        let b = match solid {
            Solid::Box(b) => *b,
            Solid::Mesh(m) => m.bounds,
        };
        let c = (b.min + b.max) * 0.5;
        let law = read_law(md, solid, case_dir)?;
        // a floating body reports its centre of mass
        let centre = match law.rigid_body() {
            Some(rb) => rb.centre,
            None => DVec3::new(c.x as f64, c.y as f64, c.z as f64),
        };
        out.push(BodyMotion {
            name: name.clone(),
            obstacle: k,
            centre,
            law,
        });
    }
    Ok(out)
}

/// One `motion { type ...; }` of the obstacle `solid`, its keys checked against the law's
/// declaration.
fn read_law(md: &Dict, solid: &Solid, case_dir: &Path) -> Result<Law, FoamError> {
    let kind = md.word("type")?;
    let Some(method) = motion::FAMILY.methods.iter().find(|m| m.name == kind) else {
        return Err(md.error_at(
            "type",
            format!("unknown motion type '{kind}'; valid: linear, oscillating, rampedOscillating, rotating, table, rigidBody"),
        ));
    };
    let mut keys = vec!["type"];
    keys.extend(method.params.iter().map(|p| p.name));
    md.check_keys(&keys)?;
    let bad = |(key, msg): (&str, String)| md.error_at(key, format!("motion {kind}: {msg}"));
    Ok(match kind {
        "linear" => Law::Linear(
            motion::linear::Linear::new(
                md.vector("velocity")?,
                md.scalar_or("start", 0.0)?,
                md.scalar_or("end", f64::INFINITY)?,
            )
            .map_err(bad)?,
        ),
        "oscillating" => Law::Oscillating(
            motion::oscillating::Oscillating::new(md.vector("amplitude")?, md.scalar("period")?)
                .map_err(bad)?,
        ),
        "rigidBody" => Law::RigidBody(Box::new(super::rigid_body::read_rigid_body(md, solid)?)),
        "rampedOscillating" => Law::RampedOscillating(
            motion::ramped_oscillating::RampedOscillating::new(
                md.vector("amplitude")?,
                md.scalar("period")?,
                if md.contains("ramp") {
                    Some(md.scalar("ramp")?)
                } else {
                    None
                },
            )
            .map_err(bad)?,
        ),
        "rotating" => Law::Rotating(
            motion::rotating::Rotating::new(
                md.vector("origin")?,
                md.vector("axis")?,
                md.scalar("omega")?,
            )
            .map_err(bad)?,
        ),
        _ => {
            let file = md.word("file")?;
            let path = case_dir.join("constant").join(file);
            let text = std::fs::read_to_string(&path).map_err(|e| {
                md.error_at(
                    "file",
                    format!(
                        "cannot read the motion table {} ({e}); tables live in constant/",
                        path.display()
                    ),
                )
            })?;
            let mut tab = motion::table::Table::parse(&text).map_err(|e| FoamError::Invalid {
                pos: Pos::new(&path, e.line, 1),
                key: "motion table".into(),
                msg: e.message,
            })?;
            if md.contains("origin") {
                tab.origin = Some(DVec3::from(md.vector("origin")?));
            }
            Law::Table(tab)
        }
    })
}
