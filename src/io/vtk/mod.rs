//! VTK XML writers: particles as an UnstructuredGrid of vertex cells (`.vtu`) and surfaces as
//! PolyData triangles (`.vtp`), zlib-compressed, in the byte order of the machine.
//!
//! Our own writer, streaming: each data array goes from the caller's slices to the temporary
//! file one block at a time, so a frame needs a few blocks of memory, not a copy of itself
//! (`vtkio` built the whole model and its XML text in memory, about 45 bytes a particle, and
//! a frame too big for the memory aborted the run). The format is VTK's "binary" inline
//! encoding with the `vtkZLibDataCompressor` (the VTK file formats document, "Compressed
//! data"): per array, a header of `UInt64`s — the block count, the block size, the size of the
//! last block and each block's compressed size — base64-encoded
//! on its own, then the zlib streams of the blocks, base64-encoded as one. The header comes
//! first but is known only once the blocks are compressed, so a placeholder of its length is
//! written and overwritten in place afterwards (the file is a seekable temporary). Blocks are
//! compressed in parallel, each worker thread keeping one zlib compressor for the life of the
//! process (reset between blocks, not created anew). The arrays, their names, types and
//! component counts are those the `vtkio` writer wrote; the `RangeMin`/`RangeMax` hints it
//! added are optional in the format and left out.
//!
//! An empty dataset is written as a valid empty file (no arrays).

mod collective;

pub use collective::{write_particles_vtu_collective, COLLECTIVE_ALIGN};

use super::{write_atomic_with, IoError};
use crate::math::Vec3;
use flate2::{Compress, Compression, FlushCompress, Status};
use rayon::prelude::*;
use std::cell::RefCell;
use std::fs::File;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::Path;

/// Uncompressed bytes per block: a multiple of every element size written, so a block holds
/// whole elements.
const BLOCK: usize = 1 << 16;

/// The zlib level. Level 1: measured on a damBreak surface frame, writing took 1.8 s instead
/// of 3.1 s at level 5 (with `vtkio`), for a file 2 % larger.
const LEVEL: u32 = 1;

/// A named point-data array, borrowed from the caller.
pub enum PointArray<'a> {
    /// One `f32` per point (`Float32`, the active scalars if it is the first).
    Scalar(&'static str, &'a [f32]),
    /// Three `f32` per point (`Float32`, 3 components).
    Vector(&'static str, &'a [Vec3]),
    /// Unit normals, three `f32` per point (tagged as the active normals).
    Normals(&'static str, &'a [Vec3]),
    /// Identities below 2³¹ as `Int32` (the bits of a `u32` below 2³¹ are those of the `i32`).
    Ids(&'static str, &'a [u32]),
    /// Small labels as `Int32`.
    Labels(&'static str, &'a [u16]),
}

/// Where an array's bytes come from: the caller's memory, or made block by block.
#[derive(Clone, Copy)]
enum Source<'a> {
    /// Bytes as they lie in memory (native byte order).
    Bytes(&'a [u8]),
    /// Elements of `size` bytes taken in `order` (element `k` is `order[k]` of `data`).
    Gather {
        data: &'a [u8],
        size: usize,
        order: &'a [u32],
    },
    /// `UInt64` values `first + step · k`.
    Ramp { first: u64, step: u64 },
    /// `UInt8` values, all `v`.
    Fill(u8),
    /// `u16` values widened to `Int32`.
    Widen(&'a [u16]),
    /// Triangle corners as `UInt64`, flattened.
    Corners(&'a [[u32; 3]]),
}

/// One `DataArray`: its XML attributes and its bytes.
struct Array<'a> {
    name: &'static str,
    ty: &'static str,
    components: usize,
    /// Bytes in all.
    bytes: usize,
    src: Source<'a>,
}

impl<'a> Array<'a> {
    fn f32s(name: &'static str, v: &'a [f32]) -> Self {
        Self {
            name,
            ty: "Float32",
            components: 1,
            bytes: std::mem::size_of_val(v),
            src: Source::Bytes(bytemuck::cast_slice(v)),
        }
    }
    fn vectors(name: &'static str, v: &'a [Vec3]) -> Self {
        let flat: &[f32] = bytemuck::cast_slice(v);
        Self {
            components: 3,
            ..Self::f32s(name, flat)
        }
    }
    fn ramp(name: &'static str, n: usize, first: u64, step: u64) -> Self {
        Self {
            name,
            ty: "UInt64",
            components: 1,
            bytes: n * 8,
            src: Source::Ramp { first, step },
        }
    }
    /// The array `a`, its elements listed in `order` when given.
    fn of_point_in(a: &PointArray<'a>, order: Option<&'a [u32]>) -> Self {
        Self::of_point(a).ordered(order)
    }
    /// The same array with its elements in `order` (a no-op for generated sources).
    fn ordered(self, order: Option<&'a [u32]>) -> Self {
        match (self.src, order) {
            (Source::Bytes(data), Some(order)) if !order.is_empty() => {
                let size = data.len() / order.len();
                Self {
                    src: Source::Gather { data, size, order },
                    ..self
                }
            }
            _ => self,
        }
    }
    fn of_point(a: &PointArray<'a>) -> Self {
        match *a {
            PointArray::Scalar(n, v) => Self::f32s(n, v),
            PointArray::Vector(n, v) | PointArray::Normals(n, v) => Self::vectors(n, v),
            PointArray::Ids(n, v) => Self {
                name: n,
                ty: "Int32",
                components: 1,
                bytes: v.len() * 4,
                src: Source::Bytes(bytemuck::cast_slice(v)),
            },
            PointArray::Labels(n, v) => Self {
                name: n,
                ty: "Int32",
                components: 1,
                bytes: v.len() * 4,
                src: Source::Widen(v),
            },
        }
    }
}

impl Source<'_> {
    /// The bytes `range` of the array (whole elements), borrowed or made into `scratch`.
    fn bytes<'s>(&'s self, range: std::ops::Range<usize>, scratch: &'s mut Vec<u8>) -> &'s [u8] {
        scratch.clear();
        match *self {
            Source::Bytes(b) => return &b[range],
            Source::Gather { data, size, order } => {
                // a block may begin or end inside an element (a vector of 12 bytes)
                let mut at = range.start;
                while at < range.end {
                    let (k, off) = (at / size, at % size);
                    let take = (size - off).min(range.end - at);
                    let e = order[k] as usize * size;
                    scratch.extend_from_slice(&data[e + off..e + off + take]);
                    at += take;
                }
            }
            Source::Ramp { first, step } => {
                for k in range.start / 8..range.end / 8 {
                    scratch.extend_from_slice(&(first + step * k as u64).to_ne_bytes());
                }
            }
            Source::Fill(v) => scratch.resize(range.len(), v),
            Source::Widen(v) => {
                for &x in &v[range.start / 4..range.end / 4] {
                    scratch.extend_from_slice(&(x as i32).to_ne_bytes());
                }
            }
            Source::Corners(t) => {
                for k in range.start / 8..range.end / 8 {
                    scratch.extend_from_slice(&(t[k / 3][k % 3] as u64).to_ne_bytes());
                }
            }
        }
        scratch
    }
}

/// A worker thread's compressor and scratch, kept for the life of the process.
struct Deflate {
    z: Compress,
    scratch: Vec<u8>,
}

thread_local! {
    static DEFLATE: RefCell<Option<Deflate>> = const { RefCell::new(None) };
}

/// Block `k` of `a`, zlib-compressed.
fn compress_block(a: &Array, k: usize) -> io::Result<Vec<u8>> {
    DEFLATE.with(|cell| {
        let mut slot = cell.borrow_mut();
        let d = slot.get_or_insert_with(|| Deflate {
            z: Compress::new(Compression::new(LEVEL), true),
            scratch: Vec::with_capacity(BLOCK),
        });
        let range = k * BLOCK..((k + 1) * BLOCK).min(a.bytes);
        let input = a.src.bytes(range, &mut d.scratch);
        d.z.reset();
        // the deflate bound of a block is a little over its size; grown if ever short
        let mut out = Vec::with_capacity(input.len() + input.len() / 64 + 64);
        loop {
            let done = d.z.total_in() as usize;
            match d
                .z
                .compress_vec(&input[done..], &mut out, FlushCompress::Finish)
                .map_err(io::Error::other)?
            {
                Status::StreamEnd => return Ok(out),
                _ => out.reserve(out.capacity().max(4096)),
            }
        }
    })
}

/// A `DataArray`'s opening tag.
fn array_open(a: &Array) -> String {
    let comps = if a.components > 1 {
        format!(" NumberOfComponents=\"{}\"", a.components)
    } else {
        String::new()
    };
    format!(
        "        <DataArray type=\"{}\" Name=\"{}\"{comps} format=\"binary\">",
        a.ty, a.name
    )
}

/// Writes one `DataArray` element with its compressed, base64-encoded data.
fn write_array(w: &mut BufWriter<File>, a: &Array) -> io::Result<()> {
    use base64::engine::general_purpose::STANDARD;
    use base64::Engine;
    w.write_all(array_open(a).as_bytes())?;
    let blocks = a.bytes.div_ceil(BLOCK);
    let header_bytes = 8 * (3 + blocks);
    let header_chars = header_bytes.div_ceil(3) * 4;
    let header_at = w.stream_position()?;
    // a placeholder of the header's encoded length, overwritten below
    let fill = [b'A'; 4096];
    let mut left = header_chars;
    while left > 0 {
        let n = left.min(fill.len());
        w.write_all(&fill[..n])?;
        left -= n;
    }
    let mut sizes: Vec<u64> = Vec::with_capacity(blocks);
    {
        let mut enc = base64::write::EncoderWriter::new(&mut *w, &STANDARD);
        // a few blocks a thread at a time: parallel, and the memory stays a few blocks
        let group = 4 * rayon::current_num_threads().max(1);
        for first in (0..blocks).step_by(group) {
            let packed: Vec<io::Result<Vec<u8>>> = (first..(first + group).min(blocks))
                .into_par_iter()
                .map(|k| compress_block(a, k))
                .collect();
            for p in packed {
                let p = p?;
                sizes.push(p.len() as u64);
                enc.write_all(&p)?;
            }
        }
        enc.finish()?;
    }
    let end = w.stream_position()?;
    let mut header = Vec::with_capacity(header_bytes);
    // the last block's size: VTK's reader also takes 0 for a whole one, vtkio's only the size
    let last = a.bytes - blocks.saturating_sub(1) * BLOCK;
    for v in [blocks as u64, BLOCK as u64, last as u64]
        .into_iter()
        .chain(sizes)
    {
        header.extend_from_slice(&v.to_ne_bytes());
    }
    let encoded = STANDARD.encode(&header);
    debug_assert_eq!(encoded.len(), header_chars);
    w.seek(SeekFrom::Start(header_at))?;
    w.write_all(encoded.as_bytes())?;
    w.seek(SeekFrom::Start(end))?;
    w.write_all(b"</DataArray>\n")
}

/// The `VTKFile` element's attributes of the data set type `kind`.
fn file_open(kind: &str) -> String {
    let order = if cfg!(target_endian = "big") {
        "BigEndian"
    } else {
        "LittleEndian"
    };
    format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"{order}\" header_type=\"UInt64\" compressor=\"vtkZLibDataCompressor\">\n  <{kind}>\n"
    )
}

/// Writes the `PointData` element: the first scalar array is the active scalars, the normals
/// the active normals.
fn write_point_data(
    w: &mut BufWriter<File>,
    arrays: &[PointArray],
    order: Option<&[u32]>,
) -> io::Result<()> {
    w.write_all(point_data_open(arrays).as_bytes())?;
    for a in arrays {
        write_array(w, &Array::of_point_in(a, order))?;
    }
    writeln!(w, "      </PointData>")
}

/// The `PointData` element's opening tag (the active scalars and normals named).
fn point_data_open(arrays: &[PointArray]) -> String {
    let scalars = arrays.iter().find_map(|a| match a {
        PointArray::Scalar(n, _) | PointArray::Ids(n, _) | PointArray::Labels(n, _) => Some(n),
        _ => None,
    });
    let normals = arrays.iter().find_map(|a| match a {
        PointArray::Normals(n, _) => Some(n),
        _ => None,
    });
    let mut out = String::from("      <PointData");
    if let Some(s) = scalars {
        out += &format!(" Scalars=\"{s}\"");
    }
    if let Some(n) = normals {
        out += &format!(" Normals=\"{n}\"");
    }
    out + ">\n"
}

/// Writes particles `x` with point data as a `.vtu` with one vertex cell per point.
pub fn write_particles_vtu(path: &Path, x: &[Vec3], arrays: &[PointArray]) -> Result<(), IoError> {
    write_particles_vtu_in(path, x, arrays, None)
}

/// The arrays of a particle frame after the point data: the points, then the vertex cells
/// (connectivity, offsets, types) of the points `x`, the frame's points from `first` on;
/// `order` lists the points' indices in `x` ([`crate::io::id_order`]).
fn frame_arrays<'a>(x: &'a [Vec3], order: Option<&'a [u32]>, first: u64) -> [Array<'a>; 4] {
    let local = x.len();
    let types = Array {
        name: "types",
        ty: "UInt8",
        components: 1,
        bytes: local,
        // VTK_VERTEX
        src: Source::Fill(1),
    };
    [
        Array::vectors("Points", x).ordered(order),
        Array::ramp("connectivity", local, first, 1),
        Array::ramp("offsets", local, first + 1, 1),
        types,
    ]
}

/// The text between a frame's arrays: before the point data, after it (the points' opening),
/// after the points (the cells' opening) and after the cells.
fn frame_texts(n: usize, arrays: &[PointArray]) -> [String; 4] {
    [
        format!(
            "{}    <Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{n}\">\n{}",
            file_open("UnstructuredGrid"),
            point_data_open(arrays)
        ),
        "      </PointData>\n      <Points>\n".into(),
        "      </Points>\n      <Cells>\n".into(),
        "      </Cells>\n    </Piece>\n  </UnstructuredGrid>\n</VTKFile>\n".into(),
    ]
}

/// [`write_particles_vtu`] with the points listed in `order` (indices into `x` and the
/// arrays), the order of the time folders.
pub fn write_particles_vtu_in(
    path: &Path,
    x: &[Vec3],
    arrays: &[PointArray],
    order: Option<&[u32]>,
) -> Result<(), IoError> {
    if x.is_empty() {
        return write_empty(path, "UnstructuredGrid");
    }
    let n = x.len();
    let texts = frame_texts(n, arrays);
    write_atomic_with(path, |w| {
        w.write_all(texts[0].as_bytes())?;
        for a in arrays {
            write_array(w, &Array::of_point_in(a, order))?;
        }
        let [points, connectivity, offsets, types] = frame_arrays(x, order, 0);
        w.write_all(texts[1].as_bytes())?;
        write_array(w, &points)?;
        w.write_all(texts[2].as_bytes())?;
        for a in [connectivity, offsets, types] {
            write_array(w, &a)?;
        }
        w.write_all(texts[3].as_bytes())
    })
}

/// Writes a triangle mesh with point data as a `.vtp`. An empty mesh gives a valid empty file.
pub fn write_mesh_vtp(
    path: &Path,
    vertices: &[Vec3],
    triangles: &[[u32; 3]],
    arrays: &[PointArray],
) -> Result<(), IoError> {
    if vertices.is_empty() || triangles.is_empty() {
        return write_empty(path, "PolyData");
    }
    let (nv, nt) = (vertices.len(), triangles.len());
    write_atomic_with(path, |w| {
        w.write_all(file_open("PolyData").as_bytes())?;
        writeln!(
            w,
            "    <Piece NumberOfPoints=\"{nv}\" NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"{nt}\">"
        )?;
        write_point_data(w, arrays, None)?;
        writeln!(w, "      <Points>")?;
        write_array(w, &Array::vectors("Points", vertices))?;
        writeln!(w, "      </Points>\n      <Polys>")?;
        let corners = Array {
            name: "connectivity",
            ty: "UInt64",
            components: 1,
            bytes: nt * 3 * 8,
            src: Source::Corners(triangles),
        };
        write_array(w, &corners)?;
        write_array(w, &Array::ramp("offsets", nt, 3, 3))?;
        writeln!(w, "      </Polys>\n    </Piece>\n  </PolyData>\n</VTKFile>")
    })
}

/// A valid VTK XML file of the given type with zero points.
fn write_empty(path: &Path, kind: &str) -> Result<(), IoError> {
    write_atomic_with(path, |w| {
        let cells = if kind == "PolyData" {
            "NumberOfVerts=\"0\" NumberOfLines=\"0\" NumberOfStrips=\"0\" NumberOfPolys=\"0\""
        } else {
            "NumberOfCells=\"0\""
        };
        write!(
            w,
            "<?xml version=\"1.0\"?>\n<VTKFile type=\"{kind}\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n  <{kind}>\n    <Piece NumberOfPoints=\"0\" {cells}>\n      <Points>\n        <DataArray type=\"Float32\" Name=\"Points\" NumberOfComponents=\"3\" format=\"ascii\"></DataArray>\n      </Points>\n    </Piece>\n  </{kind}>\n</VTKFile>\n"
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use vtkio::model::{Attribute, DataSet, VertexNumbers};

    /// Reads `path` with vtkio (another implementation of the format than the writer's).
    fn import(path: &Path) -> vtkio::Vtk {
        vtkio::Vtk::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
    }

    fn point_array<'a>(attrs: &'a [Attribute], name: &str) -> &'a vtkio::model::IOBuffer {
        attrs
            .iter()
            .find_map(|a| match a {
                Attribute::DataArray(d) if d.name == name => Some(&d.data),
                _ => None,
            })
            .unwrap_or_else(|| panic!("no point array {name}"))
    }

    #[test]
    fn a_particle_frame_reads_back_with_its_arrays_names_types_and_values() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.vtu");
        // more than a block of every array, with a partial last block
        let n = 3 * BLOCK / 4 + 17;
        let x: Vec<Vec3> = (0..n)
            .map(|i| Vec3::new(i as f32, 0.5 * i as f32, -(i as f32)))
            .collect();
        let v: Vec<Vec3> = (0..n).map(|i| Vec3::new(1.0, i as f32, 2.0)).collect();
        let rho: Vec<f32> = (0..n).map(|i| 1000.0 + i as f32 * 1e-3).collect();
        let id: Vec<u32> = (0..n as u32).rev().collect();
        let owner: Vec<u16> = (0..n).map(|i| (i % 3) as u16).collect();
        let arrays = [
            PointArray::Vector("U", &v),
            PointArray::Scalar("rho", &rho),
            PointArray::Ids("origId", &id),
            PointArray::Labels("solid", &owner),
        ];
        write_particles_vtu(&path, &x, &arrays).unwrap();
        let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
        assert!(text.contains("<PointData Scalars=\"rho\">"));
        assert!(text.contains("type=\"Int32\" Name=\"origId\""));
        let vtk = import(&path);
        let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!("not an unstructured grid")
        };
        let p = pieces[0].load_piece_data(None).unwrap();
        assert_eq!(
            p.points.cast_into::<f32>().unwrap(),
            bytemuck::cast_slice::<_, f32>(&x)
        );
        let VertexNumbers::XML {
            connectivity,
            offsets,
        } = p.cells.cell_verts
        else {
            panic!("XML cells")
        };
        assert_eq!(connectivity, (0..n as u64).collect::<Vec<_>>());
        assert_eq!(offsets, (1..=n as u64).collect::<Vec<_>>());
        assert!(p
            .cells
            .types
            .iter()
            .all(|&t| t == vtkio::model::CellType::Vertex));
        let pd = &p.data.point;
        let u = point_array(pd, "U").cast_into::<f32>().unwrap();
        assert_eq!(u, bytemuck::cast_slice::<_, f32>(&v));
        assert_eq!(point_array(pd, "rho").cast_into::<f32>().unwrap(), rho);
        let ids = point_array(pd, "origId").cast_into::<i32>().unwrap();
        assert!(ids.iter().zip(&id).all(|(&a, &b)| a as u32 == b));
        let solid = point_array(pd, "solid").cast_into::<i32>().unwrap();
        assert!(solid.iter().zip(&owner).all(|(&a, &b)| a == b as i32));
        // and through the reader of `sph-surface --particles`
        let q = crate::io::particle_files::read_particles(&path).unwrap();
        assert_eq!(q.x, x);
        assert_eq!(q.rho.as_deref(), Some(&rho[..]));
    }

    #[test]
    fn a_mesh_reads_back_with_its_triangles_and_normals() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.vtp");
        let nv = 9000;
        let vertices: Vec<Vec3> = (0..nv).map(|i| Vec3::new(i as f32, 1.0, 2.0)).collect();
        let normals: Vec<Vec3> = (0..nv).map(|_| Vec3::new(0.0, 0.0, 1.0)).collect();
        let triangles: Vec<[u32; 3]> = (0..nv as u32 - 2).map(|i| [i, i + 1, i + 2]).collect();
        let arrays = [PointArray::Normals("Normals", &normals)];
        write_mesh_vtp(&path, &vertices, &triangles, &arrays).unwrap();
        let text = String::from_utf8_lossy(&std::fs::read(&path).unwrap()).into_owned();
        assert!(text.contains("<PointData Normals=\"Normals\">"));
        let vtk = import(&path);
        let DataSet::PolyData { pieces, .. } = vtk.data else {
            panic!("not poly data")
        };
        let p = pieces[0].load_piece_data(None).unwrap();
        assert_eq!(
            p.points.cast_into::<f32>().unwrap(),
            bytemuck::cast_slice::<_, f32>(&vertices)
        );
        let Some(VertexNumbers::XML {
            connectivity,
            offsets,
        }) = p.polys
        else {
            panic!("XML polys")
        };
        let flat: Vec<u64> = triangles.iter().flatten().map(|&i| i as u64).collect();
        assert_eq!(connectivity, flat);
        assert_eq!(
            offsets,
            (1..=triangles.len() as u64)
                .map(|k| 3 * k)
                .collect::<Vec<_>>()
        );
        let nrm = point_array(&p.data.point, "Normals")
            .cast_into::<f32>()
            .unwrap();
        assert_eq!(nrm, bytemuck::cast_slice::<_, f32>(&normals));
        // an empty mesh is a valid empty file
        write_mesh_vtp(&path, &[], &[], &[]).unwrap();
        assert!(std::fs::read_to_string(&path)
            .unwrap()
            .contains("NumberOfPoints=\"0\""));
    }

    #[test]
    fn a_whole_last_block_and_the_same_bytes_at_any_thread_count() {
        let dir = tempfile::tempdir().unwrap();
        // 4 · BLOCK / 12 points of 12 bytes: Points ends on a block boundary only if divisible
        let n = BLOCK / 4; // rho: exactly one whole block
        let x: Vec<Vec3> = (0..n).map(|i| Vec3::new(i as f32, 0.0, 0.0)).collect();
        let rho: Vec<f32> = (0..n).map(|i| i as f32).collect();
        let write = |threads: usize, name: &str| {
            let path = dir.path().join(name);
            crate::app::with_threads(Some(threads), || {
                write_particles_vtu(&path, &x, &[PointArray::Scalar("rho", &rho)]).unwrap()
            });
            std::fs::read(path).unwrap()
        };
        let one = write(1, "a.vtu");
        assert_eq!(one, write(3, "b.vtu"), "bytes independent of the threads");
        let vtk = import(&dir.path().join("a.vtu"));
        let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
            panic!()
        };
        let p = pieces[0].load_piece_data(None).unwrap();
        assert_eq!(
            point_array(&p.data.point, "rho")
                .cast_into::<f32>()
                .unwrap(),
            rho
        );
    }
}
