//! Ranks as threads of one process: the transport of the decomposition's tests, so that the
//! suite checks the decomposed step on 1–4 ranks without an MPI installation. Runs use Open MPI
//! (`mpi_comm`, cargo feature `mpi`).

use super::Comm;
use std::sync::{Arc, Barrier, Mutex};

struct Shared {
    barrier: Barrier,
    /// `mail[from][to]`: the message in flight.
    mail: Mutex<Vec<Vec<Option<Vec<u8>>>>>,
}

/// One rank of an in-process group; move each to its own thread.
pub struct ThreadComm {
    rank: usize,
    size: usize,
    shared: Arc<Shared>,
}

/// A group of `size` ranks.
pub fn ranks(size: usize) -> Vec<ThreadComm> {
    let shared = Arc::new(Shared {
        barrier: Barrier::new(size),
        mail: Mutex::new(vec![vec![None; size]; size]),
    });
    (0..size)
        .map(|rank| ThreadComm {
            rank,
            size,
            shared: shared.clone(),
        })
        .collect()
}

impl Comm for ThreadComm {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn exchange(&self, out: Vec<Vec<u8>>) -> Vec<Vec<u8>> {
        assert_eq!(out.len(), self.size, "one message per rank");
        {
            let mut mail = self.shared.mail.lock().unwrap();
            for (to, m) in out.into_iter().enumerate() {
                mail[self.rank][to] = Some(m);
            }
        }
        self.shared.barrier.wait();
        let got = {
            let mut mail = self.shared.mail.lock().unwrap();
            (0..self.size)
                .map(|from| mail[from][self.rank].take().unwrap_or_default())
                .collect()
        };
        // nobody posts the next round before everyone has collected this one
        self.shared.barrier.wait();
        got
    }
    fn max_f64(&self, v: f64) -> f64 {
        let got = self.exchange(vec![v.to_le_bytes().to_vec(); self.size]);
        got.iter()
            .map(|b| f64::from_le_bytes(b[..8].try_into().unwrap()))
            .fold(f64::NEG_INFINITY, f64::max)
    }
    fn sum_u64(&self, v: &mut [u64]) {
        let bytes: Vec<u8> = v.iter().flat_map(|x| x.to_le_bytes()).collect();
        let got = self.exchange(vec![bytes; self.size]);
        v.fill(0);
        for b in &got {
            for (s, c) in v.iter_mut().zip(b.chunks_exact(8)) {
                *s += u64::from_le_bytes(c.try_into().unwrap());
            }
        }
    }
}
