//! A decomposed run's time folders and frames, written by all ranks together and byte for
//! byte as the serial run writes them, with no rank holding more than its share of the
//! particles.
//!
//! Every output lists the particles in id order ([`crate::io::id_order`]), which does not
//! depend on the ranks. At a write, the owned particles go to **writer blocks**: rank `r`
//! gets the ids `r·B .. (r+1)·B`, with `B` the particles per rank rounded up to a multiple of
//! [`COLLECTIVE_ALIGN`] (ids are 0..N−1 as seeded, so a block's first id is its first place
//! in the file). Each rank formats its block; the byte lengths are exchanged, so every rank
//! knows where its bytes go; rank 0 creates the file and writes the header and the end, and
//! every rank writes its part at its offset (positional writes into a file on a file system
//! all ranks see, as MPI-IO's shared files need). The VTU frame works the same way with its
//! compressed blocks ([`write_particles_vtu_collective`]). Rank 0 keeps the folder names, the
//! series indices and `purgeWrite`, and renames the temporary folder into place once every
//! rank's writes are on the disk.

use super::{pack, packed_len, unpack, Comm};
use crate::error::{Error, Result};
use crate::io::foam_fields::FIELD_TAIL;
use crate::io::time_folder::{
    cloud_fields, frame_point_arrays, sync_folder, write_uniform, FolderFormat, Snapshot,
    TimeFolderWriter, WriteTarget, Written,
};
use crate::io::vtk::{write_particles_vtu_collective, COLLECTIVE_ALIGN};
use crate::io::IoError;
use crate::particles::{ParticleSet, PermuteScratch};
use std::fs;
use std::os::unix::fs::FileExt;
use std::path::Path;

/// Any rank's failure is every rank's, so that all ranks leave at the same collective; the
/// ranks that did not fail report [`super::distributed::DecomposeError::OtherRank`].
pub fn agree<T>(comm: &dyn Comm, r: Result<T>) -> Result<T> {
    let failed = comm.max_f64(if r.is_err() { 1.0 } else { 0.0 }) > 0.0;
    match r {
        Ok(_) if failed => Err(super::distributed::DecomposeError::OtherRank.into()),
        r => r,
    }
}

/// This rank's writer block: the particles whose ids it writes, in id order, with the place
/// of the first in the files and the particle count of all ranks.
pub struct WriterBlock {
    /// The particles, ordered by id.
    pub particles: ParticleSet,
    /// Place of the first in the files (its id).
    pub first: u64,
    /// Particles over all ranks.
    pub total: u64,
}

/// Sends every owned particle to the rank that writes it ([`WriterBlock`]). Ids must be
/// 0..N−1, each on one rank (seeding gives them so, and particles are never removed).
pub fn writer_block(comm: &dyn Comm, owned: &ParticleSet, implicit: bool) -> Result<WriterBlock> {
    let size = comm.size();
    let mut n = [owned.len() as u64];
    comm.sum_u64(&mut n);
    let total = n[0];
    let bad = owned.id.iter().find(|&&id| id as u64 >= total);
    let checked = match bad {
        Some(id) => Err(Error::Setup(format!(
            "particle id {id} is not below the particle count {total}: a decomposed run needs the ids 0..N-1 that seeding gives (lagrangian/*/origId)"
        ))),
        None => Ok(()),
    };
    agree(comm, checked)?;
    let per = total.div_ceil(size as u64).max(1);
    let block = per.div_ceil(COLLECTIVE_ALIGN as u64) * COLLECTIVE_ALIGN as u64;
    let mut out = vec![Vec::new(); size];
    for i in 0..owned.len() {
        let r = (owned.id[i] as u64 / block) as usize;
        pack(owned, i, implicit, &mut out[r.min(size - 1)]);
    }
    let got = comm.exchange(out);
    let mut mine = ParticleSet::default();
    for b in &got {
        unpack(b, implicit, &mut mine);
    }
    let mut particles = mine;
    particles.permute(
        &crate::io::id_order(&particles.id),
        &mut PermuteScratch::default(),
    );
    let len = particles.len();
    debug_assert_eq!(
        packed_len(implicit) * len,
        got.iter().map(Vec::len).sum::<usize>()
    );
    let first = (comm.rank() as u64 * block).min(total);
    // every id once: the block holds exactly the ids first.. in order (duplicated ids would
    // misalign the frame's blocks)
    let whole = particles
        .id
        .iter()
        .enumerate()
        .all(|(k, &id)| id as u64 == first + k as u64)
        && len as u64 == block.min(total - first);
    let whole = match whole {
        true => Ok(()),
        false => Err(Error::Setup(format!(
            "the particle ids are not 0..{total} each once (lagrangian/*/origId): a decomposed run needs them so"
        ))),
    };
    agree(comm, whole)?;
    Ok(WriterBlock {
        particles,
        first,
        total,
    })
}

/// Writes one file of `head` (rank 0's), every rank's `body` in rank order and `tail` (rank
/// 0's) into `path`, each rank at its offset.
fn write_shared(comm: &dyn Comm, path: &Path, head: &[u8], body: &[u8], tail: &[u8]) -> Result<()> {
    let me = comm.rank();
    let got = comm.exchange(vec![
        (body.len() as u64).to_le_bytes().to_vec();
        comm.size()
    ]);
    let lens: Vec<u64> = got
        .iter()
        .map(|b| u64::from_le_bytes(b[..8].try_into().expect("8 bytes")))
        .collect();
    let at = head.len() as u64 + lens[..me].iter().sum::<u64>();
    let end = head.len() as u64 + lens.iter().sum::<u64>();
    let os = |e| Error::from(IoError::os(path, e));
    let created = match me {
        0 => fs::File::create(path).map(Some).map_err(os),
        _ => Ok(None),
    };
    let created = agree(comm, created)?;
    let written = (|| {
        let f = match created {
            Some(f) => f,
            None => fs::File::options().write(true).open(path)?,
        };
        f.write_all_at(body, at)?;
        if me == 0 {
            f.write_all_at(head, 0)?;
            f.write_all_at(tail, end)?;
        }
        f.sync_data()
    })();
    agree(comm, written.map_err(os))
}

/// The write's target, chosen by rank 0 (`Some` there) and sent to every rank as the folder's
/// name and the frame's index; each rank makes the paths in its own view of the case.
fn share_target(
    comm: &dyn Comm,
    writer: &TimeFolderWriter,
    target: Option<&WriteTarget>,
) -> WriteTarget {
    let mut out = vec![Vec::new(); comm.size()];
    if let Some(t) = target {
        let mut msg = (t.index as u64).to_le_bytes().to_vec();
        msg.extend_from_slice(t.name.as_bytes());
        out = vec![msg; comm.size()];
    }
    let got = comm.exchange(out);
    let msg = &got[0];
    let index = u64::from_le_bytes(msg[..8].try_into().expect("8 bytes")) as usize;
    // the names are OpenFOAM time names: ASCII digits, '.', 'e', '-'
    let name = String::from_utf8_lossy(&msg[8..]).into_owned();
    writer.target(name, None, index)
}

/// Writes a time folder and its frame from every rank's owned particles (`snap.particles`):
/// the serial run's files, byte for byte. Rank 0's `writer` names the folder, keeps the
/// series and purges; the other ranks' writers only make the paths. Returns what was written.
pub fn write_time_folder(
    comm: &dyn Comm,
    writer: &mut TimeFolderWriter,
    cloud: &str,
    snap: &Snapshot,
    fmt: FolderFormat,
) -> Result<Written> {
    if fmt.compressed {
        // refused at the start (check_supported); kept here so no path writes a wrong file
        return Err(super::distributed::DecomposeError::Unsupported("writeCompression on").into());
    }
    let me = comm.rank();
    // from every rank: one may own no particle
    let implicit = comm.max_f64(if snap.particles.kappa.is_empty() {
        0.0
    } else {
        1.0
    }) > 0.0;
    let block = writer_block(comm, snap.particles, implicit)?;
    let target = match me {
        0 => writer.begin(snap.time).map(Some),
        _ => Ok(None),
    };
    let target = agree(comm, target)?;
    let shared = share_target(comm, writer, target.as_ref());
    let (name, tmp, frame) = (
        shared.name.clone(),
        shared.tmp.clone(),
        shared.frame.clone(),
    );
    let lag = tmp.join("lagrangian").join(cloud);
    let made = match me {
        0 => [lag.clone(), tmp.join("uniform")]
            .iter()
            .try_for_each(|d| fs::create_dir_all(d).map_err(|e| IoError::os(d, e).into())),
        _ => Ok(()),
    };
    agree(comm, made)?;
    let loc = format!("{name}/lagrangian/{cloud}");
    for (object, data) in cloud_fields(&block.particles, implicit) {
        let head = data.head(fmt.format, &loc, object, block.total);
        let mut body = Vec::new();
        let formatted = data.write_values(&mut body, fmt.format, None, 0..data.len());
        agree(
            comm,
            formatted.map_err(|e| IoError::os(&lag.join(object), e).into()),
        )?;
        write_shared(comm, &lag.join(object), &head, &body, FIELD_TAIL)?;
    }
    let published = match &target {
        Some(t) => write_uniform(&tmp, &name, snap)
            .and_then(|_| sync_folder(&tmp))
            .and_then(|_| writer.publish(t)),
        None => Ok(()),
    };
    agree(comm, published)?;
    let frame_done = write_particles_vtu_collective(
        comm,
        &frame,
        (&block.particles.x, &frame_point_arrays(&block.particles)),
        (block.first, block.total as usize),
    );
    agree(comm, frame_done.map_err(Error::from))?;
    let finished = match target {
        Some(t) => writer.finish(t, snap.time, fmt),
        None => {
            writer.written.push(name.clone());
            Ok(Written { name, notice: None })
        }
    };
    agree(comm, finished)
}
