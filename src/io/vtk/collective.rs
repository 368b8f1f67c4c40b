//! A particle frame written by all ranks of a decomposed run into one file, byte for byte the
//! file one process writes ([`super::write_particles_vtu`]).

use super::{array_open, compress_block, frame_arrays, frame_texts, write_empty};
use super::{Array, PointArray, BLOCK};
use crate::io::IoError;
use crate::math::Vec3;
use crate::parallel::Comm;
use rayon::prelude::*;
use std::fs;
use std::io;
use std::path::Path;

/// Points per rank share of a frame written by all ranks together
/// ([`write_particles_vtu_collective`]): every share but the last starts at a multiple of it,
/// so that each compressed block of every array lies within one rank's share (a block holds
/// 65 536 bytes: this many `Float32` or `Int32` values, half as many `UInt64`, a third as many
/// vectors). The `UInt8` cell types, four to a share's value, are all the same and rank 0
/// writes them all.
pub const COLLECTIVE_ALIGN: usize = BLOCK / 4;

/// One part of a frame's text: literal text, or an array's opening tag, encoded data and
/// closing tag.
enum Seg<'a> {
    Text(String),
    Array(Array<'a>),
}

/// What every rank learns of one array's compressed data: each rank's compressed length and
/// first two bytes (for the base64 groups that straddle two ranks).
struct Shares {
    len: Vec<u64>,
    lead: Vec<[u8; 2]>,
}

/// Any rank's failure is every rank's: so that all ranks leave at the same collective.
fn agree_io<T>(comm: &dyn Comm, r: io::Result<T>) -> io::Result<T> {
    let failed = comm.max_f64(if r.is_err() { 1.0 } else { 0.0 }) > 0.0;
    match r {
        Ok(_) if failed => Err(io::Error::other("another rank failed to write this file")),
        r => r,
    }
}

/// Writes a particle frame as [`write_particles_vtu`] does, with every rank writing its share
/// of the points into the same file: the result is the file one process would write of all
/// the points, byte for byte, and no rank holds more than its share. This rank holds the points
/// `first..first + x.len()` of `n` in all, in file order; `first` is a multiple of
/// [`COLLECTIVE_ALIGN`] (shares in rank order). Rank 0 writes the text and the arrays'
/// headers; each rank compresses and encodes its blocks and writes them at their offsets (the
/// base64 stream is cut at multiples of 3 bytes, the up to 2 bytes that straddle two ranks
/// exchanged beforehand). The file needs a file system every rank sees, as MPI-IO does.
pub fn write_particles_vtu_collective(
    comm: &dyn Comm,
    path: &Path,
    (x, arrays): (&[Vec3], &[PointArray]),
    (first, n): (u64, usize),
) -> Result<(), IoError> {
    let me = comm.rank();
    if n == 0 {
        let r = if me == 0 {
            write_empty(path, "UnstructuredGrid")
        } else {
            Ok(())
        };
        let failed = comm.max_f64(if r.is_err() { 1.0 } else { 0.0 }) > 0.0;
        return match (r, failed) {
            (Err(e), _) => Err(e),
            (Ok(()), true) => Err(IoError::os(
                path,
                io::Error::other("another rank failed to write this file"),
            )),
            (Ok(()), false) => Ok(()),
        };
    }
    let [t0, t1, t2, t3] = frame_texts(n, arrays);
    let [points, connectivity, offsets, types] = frame_arrays(x, None, first);
    let types = Array {
        bytes: if me == 0 { n } else { 0 },
        ..types
    };
    let mut segs = vec![Seg::Text(t0)];
    segs.extend(arrays.iter().map(|a| Seg::Array(Array::of_point(a))));
    segs.push(Seg::Text(t1));
    segs.push(Seg::Array(points));
    segs.push(Seg::Text(t2));
    segs.extend([connectivity, offsets, types].map(Seg::Array));
    segs.push(Seg::Text(t3));
    let name = path.file_name().unwrap_or_default().to_string_lossy();
    let tmp = path.with_file_name(format!(".{name}.collective.tmp"));
    let r = write_segments(comm, &tmp, &segs);
    let r = agree_io(
        comm,
        r.and_then(|()| match me {
            0 => crate::io::rename(&tmp, path),
            _ => Ok(()),
        }),
    );
    if r.is_err() && me == 0 {
        let _ = fs::remove_file(&tmp);
    }
    r.map_err(|e| IoError::os(path, e))?;
    if me == 0 {
        crate::io::sync_parent(path)?;
    }
    Ok(())
}

/// Compresses this rank's blocks of every array, lays the file out (the same on every rank)
/// and writes this rank's parts into `tmp`, which rank 0 creates.
fn write_segments(comm: &dyn Comm, tmp: &Path, segs: &[Seg]) -> io::Result<()> {
    use base64::engine::general_purpose::STANDARD;
    use base64::Engine;
    use std::os::unix::fs::FileExt;
    let (me, size) = (comm.rank(), comm.size());
    let mut pieces: Vec<(u64, Vec<u8>)> = Vec::new();
    let mut at = 0u64;
    for seg in segs {
        let a = match seg {
            Seg::Text(t) => {
                if me == 0 {
                    pieces.push((at, t.as_bytes().to_vec()));
                }
                at += t.len() as u64;
                continue;
            }
            Seg::Array(a) => a,
        };
        let blocks = agree_io(
            comm,
            (0..a.bytes.div_ceil(BLOCK))
                .into_par_iter()
                .map(|k| compress_block(a, k))
                .collect::<io::Result<Vec<_>>>(),
        )?;
        let sizes: Vec<u64> = blocks.iter().map(|b| b.len() as u64).collect();
        let data: Vec<u8> = blocks.concat();
        let shares = share_lengths(comm, &data);
        // the block sizes go to rank 0, which writes the header
        let mut out = vec![Vec::new(); size];
        out[0] = sizes.iter().flat_map(|v| v.to_le_bytes()).collect();
        let got = comm.exchange(out);
        let total_bytes = comm_sum(comm, a.bytes as u64);
        let nblocks = total_bytes.div_ceil(BLOCK as u64) as usize;
        let open = array_open(a);
        let header_chars = ((8 * (3 + nblocks)).div_ceil(3) * 4) as u64;
        if me == 0 {
            pieces.push((at, open.as_bytes().to_vec()));
            let last = total_bytes - (nblocks as u64 - 1) * BLOCK as u64;
            let mut header = Vec::with_capacity(8 * (3 + nblocks));
            for v in [nblocks as u64, BLOCK as u64, last] {
                header.extend_from_slice(&v.to_ne_bytes());
            }
            for b in &got {
                for c in b.chunks_exact(8) {
                    let v = u64::from_le_bytes(c.try_into().expect("8 bytes"));
                    header.extend_from_slice(&v.to_ne_bytes());
                }
            }
            pieces.push((
                at + open.len() as u64,
                STANDARD.encode(&header).into_bytes(),
            ));
        }
        let data_at = at + open.len() as u64 + header_chars;
        let total: u64 = shares.len.iter().sum();
        let start: u64 = shares.len[..me].iter().sum();
        let end = start + data.len() as u64;
        // this rank encodes the stream's bytes [ceil3(start), ceil3(end)), the last rank with
        // data to the stream's end; the up to 2 bytes past its own come from the next ranks
        let up3 = |v: u64| v.div_ceil(3) * 3;
        let from = up3(start);
        let to = if end == total { total } else { up3(end) };
        if from < to && !data.is_empty() {
            let mut bytes = data[(from - start) as usize..].to_vec();
            let mut r = me + 1;
            while (bytes.len() as u64) < to - from && r < size {
                let need = (to - from) as usize - bytes.len();
                let have = (shares.len[r] as usize).min(2);
                bytes.extend_from_slice(&shares.lead[r][..have.min(need)]);
                r += 1;
            }
            pieces.push((data_at + from / 3 * 4, STANDARD.encode(&bytes).into_bytes()));
        }
        let data_chars = total.div_ceil(3) * 4;
        if me == 0 {
            pieces.push((data_at + data_chars, b"</DataArray>\n".to_vec()));
        }
        at = data_at + data_chars + "</DataArray>\n".len() as u64;
    }
    // rank 0 creates the file; the others open it once it exists
    let created = agree_io(
        comm,
        match me {
            0 => fs::File::create(tmp).map(Some),
            _ => Ok(None),
        },
    )?;
    let file = match created {
        Some(f) => Ok(f),
        None => fs::File::options().write(true).open(tmp),
    };
    let written = file.and_then(|f| {
        for (off, bytes) in &pieces {
            f.write_all_at(bytes, *off)?;
        }
        f.sync_data()
    });
    agree_io(comm, written)
}

/// Every rank's length and first two bytes of its compressed data.
fn share_lengths(comm: &dyn Comm, data: &[u8]) -> Shares {
    let mut msg = (data.len() as u64).to_le_bytes().to_vec();
    msg.extend_from_slice(&[
        data.first().copied().unwrap_or(0),
        data.get(1).copied().unwrap_or(0),
    ]);
    let got = comm.exchange(vec![msg; comm.size()]);
    Shares {
        len: got
            .iter()
            .map(|b| u64::from_le_bytes(b[..8].try_into().expect("8 bytes")))
            .collect(),
        lead: got.iter().map(|b| [b[8], b[9]]).collect(),
    }
}

/// The sum of `v` over the ranks.
fn comm_sum(comm: &dyn Comm, v: u64) -> u64 {
    let mut s = [v];
    comm.sum_u64(&mut s);
    s[0]
}
