//! The decomposition's transport over MPI (the `mpi` crate, rsmpi, on the system's Open MPI):
//! `MPI_Alltoall` for the message sizes, `MPI_Alltoallv` for the particles, `MPI_Allreduce`
//! for the maxima and the integer sums.

use super::Comm;
use mpi::collective::SystemOperation;
use mpi::datatype::{Partition, PartitionMut};
use mpi::topology::SimpleCommunicator;
use mpi::traits::*;
use mpi::Count;

/// A rank of `MPI_COMM_WORLD`.
pub struct MpiComm {
    world: SimpleCommunicator,
}

impl MpiComm {
    /// The world communicator of an initialised MPI universe.
    pub fn new(world: SimpleCommunicator) -> Self {
        Self { world }
    }
}

impl Comm for MpiComm {
    fn rank(&self) -> usize {
        self.world.rank() as usize
    }
    fn size(&self) -> usize {
        self.world.size() as usize
    }
    fn exchange(&self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        // MPI counts and displacements are 32-bit: the messages go in rounds of at most
        // ROUND / size bytes each, so that no count or displacement passes 2³¹
        let size = self.size();
        let step = (ROUND / size).max(1);
        let mut sent = vec![0usize; size];
        let mut got = vec![Vec::new(); size];
        loop {
            let part: Vec<&[u8]> = out
                .iter()
                .zip(&sent)
                .map(|(m, &s)| &m[s..(s + step).min(m.len())])
                .collect();
            let left = out.iter().zip(&sent).any(|(m, &s)| m.len() - s > step);
            for (r, g) in self.exchange_once(&part).into_iter().enumerate() {
                got[r].extend_from_slice(&g);
            }
            for (s, p) in sent.iter_mut().zip(&part) {
                *s += p.len();
            }
            if self.max_f64(if left { 1.0 } else { 0.0 }) == 0.0 {
                return got;
            }
        }
    }
    fn max_f64(&self, v: f64) -> f64 {
        let mut m = 0.0f64;
        self.world
            .all_reduce_into(&v, &mut m, SystemOperation::max());
        m
    }
    fn sum_u64(&self, v: &mut [u64]) {
        let send = v.to_vec();
        self.world
            .all_reduce_into(&send[..], v, SystemOperation::sum());
    }
}

/// Bytes a rank receives at most in one round of [`MpiComm::exchange`].
const ROUND: usize = 1 << 30;

impl MpiComm {
    /// One `MPI_Alltoallv` round of messages that fit 32-bit counts.
    fn exchange_once(&self, out: &[&[u8]]) -> Vec<Vec<u8>> {
        let size = self.size();
        let counts: Vec<Count> = out.iter().map(|m| m.len() as Count).collect();
        let mut rcounts = vec![0 as Count; size];
        self.world.all_to_all_into(&counts[..], &mut rcounts[..]);
        let displs = offsets(&counts);
        let rdispls = offsets(&rcounts);
        // one spare byte each: Open MPI refuses the dangling pointer of an empty buffer
        let mut send: Vec<u8> = out.concat();
        send.push(0);
        let total: usize = rcounts.iter().map(|&c| c as usize).sum();
        let mut recv = vec![0u8; total + 1];
        {
            let sp = Partition::new(&send[..], &counts[..], &displs[..]);
            let mut rp = PartitionMut::new(&mut recv[..], &rcounts[..], &rdispls[..]);
            self.world.all_to_all_varcount_into(&sp, &mut rp);
        }
        (0..size)
            .map(|r| {
                let s = rdispls[r] as usize;
                recv[s..s + rcounts[r] as usize].to_vec()
            })
            .collect()
    }
}

fn offsets(counts: &[Count]) -> Vec<Count> {
    counts
        .iter()
        .scan(0, |acc, &c| {
            let s = *acc;
            *acc += c;
            Some(s)
        })
        .collect()
}
