//! `system/surfaceDict` (optional): how `sph-surface` reconstructs the free surface. Lengths
//! are multiples of the case's `particleSpacing`, so refining the simulation refines the mesh.

use super::foam::{Dict, FoamError};
use super::methods::select;
use super::warning::Warning;
use crate::kernel::KernelChoice;
use crate::math::Real;
use crate::surface::{SurfaceError, SurfaceParams};

/// Output formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Formats {
    /// `VTK/<name>_NNNN.vtp` + series
    pub vtp: bool,
    /// `PLY/<name>_NNNN.ply`
    pub ply: bool,
    /// `OBJ/<name>_NNNN.obj`, for renderers that import OBJ sequences (Blender)
    pub obj: bool,
}

impl Default for Formats {
    /// `formats (vtp ply);`: OBJ only when asked for, as it is larger and carries no velocity.
    fn default() -> Self {
        Self {
            vtp: true,
            ply: true,
            obj: false,
        }
    }
}

/// The words `formats` accepts.
pub const FORMAT_NAMES: &[&str] = &["vtp", "ply", "obj"];

/// The parsed surfaceDict. New keys become new fields here, each with its default in
/// [`SurfaceSettings::from_dict`].
#[derive(Debug, Clone)]
pub struct SurfaceSettings {
    /// Reconstruction parameters (absolute lengths).
    pub params: SurfaceParams,
    /// Series name (`name`, default `surface`).
    pub name: String,
    /// Output formats (`formats (vtp ply obj)`).
    pub formats: Formats,
    /// Values surfaceDict sets that the chosen methods do not read, and remarks about its text.
    pub warnings: Vec<Warning>,
}

/// Keys of surfaceDict.
pub const KEYS: &[&str] = &[
    "FoamFile",
    "reconstruction",
    "kernel",
    "kernelRadius",
    "cellSize",
    "isoValue",
    "velocity",
    "name",
    "formats",
    "decimation",
    "spray",
    "smoothing",
    "minPieceParticles",
    "normalSmoothing",
];

impl SurfaceSettings {
    /// Reads the dictionary (or the defaults when `d` is `None`) for particle spacing `dx`.
    pub fn from_dict(d: Option<&Dict>, dx: f64) -> Result<Self, FoamError> {
        let mut params = SurfaceParams::for_spacing(dx as Real);
        params.attributes = true;
        let Some(d) = d else {
            return Ok(Self {
                params,
                name: "surface".into(),
                formats: Formats::default(),
                warnings: Vec::new(),
            });
        };
        d.check_keys(KEYS)?;
        let mut warnings: Vec<Warning> =
            d.warnings().iter().cloned().map(Warning::remark).collect();
        params.method = select(d, &crate::surface::FAMILY, &(), &mut warnings)?;
        let kname = d.word_or("kernel", "cubicSpline")?;
        params.kernel = KernelChoice::from_name(kname).ok_or_else(|| {
            d.error_at(
                "kernel",
                format!(
                    "unknown kernel '{kname}'; valid: {}",
                    crate::kernel::KERNEL_NAMES.join(", ")
                ),
            )
        })?;
        let rel = |key: &str, default: f64| -> Result<Real, FoamError> {
            let v = d.scalar_or(key, default)?;
            if !(v > 0.0 && v.is_finite()) {
                return Err(d.error_at(
                    key,
                    format!("'{key}' must be a positive multiple of particleSpacing, found {v}"),
                ));
            }
            Ok((v * dx) as Real)
        };
        params.kernel_radius = rel("kernelRadius", 2.0)?;
        params.cell_size = rel("cellSize", 0.5)?;
        params.iso_value = d.scalar_or("isoValue", 0.5)? as Real;
        if !(params.iso_value > 0.0 && params.iso_value < 1.0) {
            return Err(d.error_at(
                "isoValue",
                format!("isoValue must lie in (0, 1), found {}", params.iso_value),
            ));
        }
        params.attributes = d.boolean_or("velocity", true)?;
        params.post.decimation = select(
            d,
            &crate::surface::postprocess::DECIMATION,
            &(),
            &mut warnings,
        )?;
        params.spray = select(d, &crate::surface::spray::FAMILY, &(), &mut warnings)?;
        params.post.smoothing =
            select(d, &crate::surface::postprocess::FAMILY, &(), &mut warnings)?;
        let min_piece = d.scalar_or("minPieceParticles", params.post.min_piece_particles as f64)?;
        if !(min_piece >= 0.0 && min_piece.is_finite()) {
            return Err(d.error_at(
                "minPieceParticles",
                format!(
                    "minPieceParticles must be a number of particle volumes ≥ 0, found {min_piece}"
                ),
            ));
        }
        params.post.min_piece_particles = min_piece as Real;
        let ns = d.scalar_or("normalSmoothing", 0.0)?;
        if !(ns >= 0.0 && ns.fract() == 0.0 && ns <= 1e4) {
            return Err(d.error_at(
                "normalSmoothing",
                format!("normalSmoothing must be a whole number of iterations in [0, 10000], found {ns}"),
            ));
        }
        params.post.normal_smoothing = ns as usize;
        // each key is checked alone above; this catches what only their combination breaks
        // (kernelRadius/cellSize), at the line that set it rather than at the first frame
        check_params(&params).map_err(|e| {
            let key = if d.contains("cellSize") {
                "cellSize"
            } else {
                "kernelRadius"
            };
            d.error_at(key, e.to_string())
        })?;
        let mut formats = Formats::default();
        if d.contains("formats") {
            let f = d.word_list("formats")?;
            if let Some(w) = f.iter().find(|w| !FORMAT_NAMES.contains(&w.as_str())) {
                return Err(d.error_at(
                    "formats",
                    format!("unknown format '{w}'; valid: {}", FORMAT_NAMES.join(", ")),
                ));
            }
            if f.is_empty() {
                return Err(d.error_at(
                    "formats",
                    format!(
                        "formats lists no format; expected some of {}",
                        FORMAT_NAMES.join(", ")
                    ),
                ));
            }
            let has = |name: &str| f.iter().any(|w| w == name);
            formats = Formats {
                vtp: has("vtp"),
                ply: has("ply"),
                obj: has("obj"),
            };
        }
        Ok(Self {
            params,
            name: super::names::name_or(d, "name", "surface")?,
            formats,
            warnings,
        })
    }
}

/// The reconstruction's own check of `params`, run before any frame is read so that a bad
/// combination fails at once instead of at every frame.
pub fn check_params(params: &SurfaceParams) -> Result<(), SurfaceError> {
    params.validate()
}
