//! Fallible allocation of the big per-particle buffers. A buffer the system cannot give (a
//! memory limit such as `ulimit -v`, or too little free memory) is an [`AllocError`] naming
//! the buffer, its size in bytes and the particle count, which the binaries report with exit
//! status 1, instead of Rust's default for a failed allocation (a message, a backtrace and
//! SIGABRT). The buffers are reserved once, at the start of a run, at their expected size
//! (`Vec::try_reserve_exact`); the step loop then grows them only by what a step adds.

/// A big buffer that could not be allocated.
#[derive(Debug, Clone, thiserror::Error)]
#[error(
    "cannot allocate {bytes} bytes ({mib:.1} MiB) for {what} of {particles} particles: the system refused the memory (a limit such as `ulimit -v`, or too little free memory); use a coarser particleSpacing, or a machine with more memory",
    mib = *bytes as f64 / (1024.0 * 1024.0)
)]
pub struct AllocError {
    /// The buffer, as a phrase ("the particle arrays").
    pub what: &'static str,
    /// Bytes asked for.
    pub bytes: usize,
    /// Particles the buffer was for.
    pub particles: usize,
}

/// Makes room for at least `len` elements in `v` (its length stays), or says which buffer of
/// how many `particles` could not be allocated. Reserves exactly `len`, so a buffer sized once
/// does not hold twice what it needs.
pub fn reserve<T>(
    v: &mut Vec<T>,
    len: usize,
    what: &'static str,
    particles: usize,
) -> Result<(), AllocError> {
    let more = len.saturating_sub(v.len());
    v.try_reserve_exact(more).map_err(|_| AllocError {
        what,
        bytes: len.saturating_mul(std::mem::size_of::<T>()),
        particles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_impossible_reservation_is_an_error_naming_the_bytes_and_the_particles() {
        let mut v: Vec<u64> = vec![1, 2];
        reserve(&mut v, 10, "a test buffer", 10).unwrap();
        assert!(v.capacity() >= 10 && v == [1, 2]);
        let e = reserve(&mut v, usize::MAX / 16, "a test buffer", 7).unwrap_err();
        let msg = e.to_string();
        println!("{msg}");
        assert_eq!(e.bytes, (usize::MAX / 16) * 8);
        assert!(msg.contains(&format!("{} bytes", e.bytes)) && msg.contains("of 7 particles"));
    }
}
