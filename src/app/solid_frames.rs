//! The solids' frames beside the particle series. `VTK/boundary.vtu` holds the boundary samples
//! at the start (`psi` and the owning `solid`; a restart keeps the first run's). With solids that move, every write time adds
//! a frame to `VTK/boundary.pvd` (the samples where their bodies have moved them) and to one
//! `VTK/solids/<name>.pvd` per moving obstacle (a folder of their own, so that no obstacle's
//! name meets the particle, boundary or water-surface series): its surface (a box's twelve triangles or the
//! mesh's own) placed by the body's pose, with the body's velocity at each vertex (`U`), so
//! ParaView and the renders show each body where it is and how it moves. Each series has its
//! `.vtu.series`/`.vtp.series` twin; a restart keeps the frames up to its start time.

use crate::case::Case;
use crate::error::Result;
use crate::geometry::solids::{Solid, BOX_TRIANGLES};
use crate::io::series::Series;
use crate::io::vtk::{write_mesh_vtp, write_particles_vtu, PointArray};
use crate::math::{Real, Vec3};
use crate::solver::boundary::particles_akinci2012::BoundaryParticles;
use crate::solver::motion::DVec3;
use crate::solver::Stepper;
use std::path::Path;

/// One moving obstacle's surface series.
struct SurfaceSeries {
    /// The body's index among the moving bodies (that of its kinematics).
    body: usize,
    /// The vertices as the geometry gives them \[m\].
    x0: Vec<[f64; 3]>,
    triangles: Vec<[u32; 3]>,
    series: Series,
    /// The placed vertices and their velocities (kept between writes).
    x: Vec<Vec3>,
    u: Vec<Vec3>,
}

/// The solids' series of a run (empty when every solid is at rest).
pub(super) struct SolidFrames {
    boundary: Option<Series>,
    surfaces: Vec<SurfaceSeries>,
}

impl SolidFrames {
    /// No frames: a rank of a decomposed run other than the first, which writes them.
    pub(super) fn none() -> Self {
        Self {
            boundary: None,
            surfaces: Vec::new(),
        }
    }

    /// Writes `VTK/boundary.vtu` and opens the series of the moving solids: new ones, or, at
    /// a restart from `time`, the existing ones with their frames up to `time`.
    pub(super) fn open(
        case: &Case,
        stepper: &dyn Stepper,
        restarted: bool,
        time: f64,
    ) -> Result<Self> {
        Self::open_with(case, stepper, stepper.boundary(), restarted, time)
    }

    /// [`SolidFrames::open`] with the boundary samples `whole` (a decomposed run's rank 0 has
    /// only its window's in its stepper).
    pub(super) fn open_with(
        case: &Case,
        stepper: &dyn Stepper,
        whole: Option<&BoundaryParticles>,
        restarted: bool,
        time: f64,
    ) -> Result<Self> {
        let vtk = case.dir.join("VTK");
        // a restart keeps the first run's start frame (moving samples stand elsewhere now)
        let start_frame = vtk.join("boundary.vtu");
        if let Some(b) = whole.filter(|_| !restarted || !start_frame.exists()) {
            write_boundary(&start_frame, b)?;
        }
        let mut frames = Self {
            boundary: None,
            surfaces: Vec::new(),
        };
        let Some(m) = stepper.moving_solids() else {
            return Ok(frames);
        };
        let series = |dir: &Path, stem: &str, ext: &str| -> Result<Series> {
            Ok(match restarted {
                true => Series::resume(dir, stem, ext, time)?,
                false => Series::new(dir, stem, ext),
            })
        };
        frames.boundary = Some(series(&vtk, "boundary", "vtu")?);
        let solids = vtk.join("solids");
        for (body, motion) in m.bodies().iter().enumerate() {
            let (name, solid) = &case.geometry.obstacles[motion.obstacle];
            let (x0, triangles) = match solid {
                Solid::Box(_) => (solid.corners(), BOX_TRIANGLES.to_vec()),
                Solid::Mesh(mesh) => (mesh.vertices.clone(), mesh.triangles.clone()),
            };
            frames.surfaces.push(SurfaceSeries {
                body,
                x: Vec::with_capacity(x0.len()),
                u: Vec::with_capacity(x0.len()),
                x0,
                triangles,
                series: series(&solids, name, "vtp")?,
            });
        }
        Ok(frames)
    }

    /// The frames of time `t`, each file then its series' indices (all written atomically).
    pub(super) fn write(&mut self, stepper: &dyn Stepper, t: f64) -> Result<()> {
        if let (Some(series), Some(b)) = (self.boundary.as_mut(), stepper.boundary()) {
            let index = series.frames.iter().filter(|f| f.time < t).count();
            write_boundary(&series.frame_path(index), b)?;
            series.push(series.frame_name(index), t)?;
        }
        let Some(m) = stepper.moving_solids() else {
            return Ok(());
        };
        for s in &mut self.surfaces {
            let pose = &m.states[s.body];
            s.x.clear();
            s.u.clear();
            for p in &s.x0 {
                let x = pose.place(&DVec3::from(*p));
                s.x.push(x.cast::<Real>());
                s.u.push(pose.velocity_at(&x).cast::<Real>());
            }
            let index = s.series.frames.iter().filter(|f| f.time < t).count();
            let path = s.series.frame_path(index);
            write_mesh_vtp(&path, &s.x, &s.triangles, &[PointArray::Vector("U", &s.u)])?;
            s.series.push(s.series.frame_name(index), t)?;
        }
        Ok(())
    }
}

/// The boundary samples as a `.vtu` (written atomically): `psi` and the owning `solid`.
fn write_boundary(path: &Path, b: &BoundaryParticles) -> Result<()> {
    write_particles_vtu(
        path,
        &b.x,
        &[
            PointArray::Scalar("psi", &b.psi),
            PointArray::Labels("solid", &b.owner),
        ],
    )?;
    Ok(())
}
