//! The decomposed step over Open MPI (cargo feature `mpi`).
//!
//! * `mpi_step_check check CASE STEPS`: every rank steps its subdomain of the case from its
//!   seeding and, for the check, the whole case serially too; the owned particles must equal the
//!   serial ones bit for bit (exit 1 otherwise). `tests/run_all.sh` runs it on 1–4 ranks.
//! * `mpi_step_check bench CASE FOLDER STEPS`: STEPS steps from the state of time folder
//!   FOLDER, decomposed over the ranks, or serially with `-np 1 ... bench-serial`; prints the
//!   step loop's wall time (the slowest rank's), the windows and the exchange volume.

use sphwater::case::Case;
use sphwater::parallel::{distributed::Decomposed, mpi_comm::MpiComm, Comm};
use sphwater::particles::ParticleSet;
use sphwater::solver::new_stepper;
use std::collections::HashMap;
use std::time::Instant;

fn share(particles: &ParticleSet, rank: usize, size: usize) -> ParticleSet {
    let mut s = ParticleSet::default();
    for i in (rank..particles.len()).step_by(size) {
        s.x.push(particles.x[i]);
        s.v.push(particles.v[i]);
        s.rho.push(particles.rho[i]);
        s.p.push(particles.p[i]);
        s.id.push(particles.id[i]);
        if !particles.kappa.is_empty() {
            s.kappa.push(particles.kappa[i]);
            s.kappa_v.push(particles.kappa_v[i]);
        }
    }
    s
}

fn main() {
    let universe = mpi::initialize().expect("MPI initialised once");
    let comm = MpiComm::new(mpi::traits::Communicator::duplicate(&universe.world()));
    let args: Vec<String> = std::env::args().collect();
    let mode = args[1].as_str();
    let case = Case::open(std::path::Path::new(&args[2])).expect("case");
    let setup = case.solver_setup();
    let max_dt = case.control.max_delta_t;
    let (rank, size) = (comm.rank(), comm.size());
    let (particles, steps) = if mode == "check" {
        let (p, _) = case.try_initial_particles(&setup).expect("seeding");
        (p, args[3].parse::<u64>().expect("STEPS"))
    } else {
        let folder = case.dir.join(&args[3]);
        let (p, _, _) =
            sphwater::io::time_folder::read_state(&folder, &case.sph.cloud).expect("state");
        (p, args[4].parse::<u64>().expect("STEPS"))
    };
    let dt_of = |(v, a): (f64, f64)| setup.limits.stable_dt(v, a).min(max_dt);
    if mode == "bench-serial" {
        let mut s = new_stepper(setup.clone(), particles);
        s.compute();
        let start = Instant::now();
        for step in 1..=steps {
            let dt = dt_of(s.extremes());
            s.advance(dt, step, step as f64 * dt).expect("step");
            s.compute();
        }
        let w = start.elapsed().as_secs_f64();
        println!(
            "serial, {} threads: {} particles, {steps} steps in {w:.3} s ({:.2} ms/step); solver bytes/particle {}",
            rayon::current_num_threads(),
            s.particles().len(),
            1e3 * w / steps as f64,
            s.memory_bytes() / s.particles().len().max(1)
        );
        return;
    }
    let n_all = particles.len();
    let mut serial = (mode == "check").then(|| {
        let mut s = new_stepper(setup.clone(), particles.clone());
        s.compute();
        s
    });
    let mut d =
        Decomposed::new(&comm, setup.clone(), share(&particles, rank, size)).expect("decomposed");
    drop(particles);
    let (mut t, mut dt_differs) = (0.0f64, 0u64);
    let start = Instant::now();
    for step in 1..=steps {
        let dt = dt_of(d.extremes());
        if let Some(s) = serial.as_mut() {
            let dts = dt_of(s.extremes());
            dt_differs += u64::from(dt.to_bits() != dts.to_bits());
            s.advance(dts, step, t + dts).expect("serial step");
            s.compute();
        }
        t += dt;
        d.advance(dt, step, t).expect("decomposed step");
    }
    let wall = comm.max_f64(start.elapsed().as_secs_f64());
    let mine = d.owned_particles();
    if let Some(s) = serial.as_ref() {
        let ps = s.particles();
        let at: HashMap<u32, usize> = ps.id.iter().enumerate().map(|(i, &id)| (id, i)).collect();
        let mut counts = [0u64; 3];
        for k in 0..mine.len() {
            let i = at[&mine.id[k]];
            let same = mine.x[k].map(f32::to_bits) == ps.x[i].map(f32::to_bits)
                && mine.v[k].map(f32::to_bits) == ps.v[i].map(f32::to_bits)
                && mine.rho[k].to_bits() == ps.rho[i].to_bits()
                && mine.p[k].to_bits() == ps.p[i].to_bits();
            counts[usize::from(!same)] += 1;
        }
        counts[2] = dt_differs;
        comm.sum_u64(&mut counts);
        if rank == 0 {
            println!(
                "{size} MPI ranks, {steps} steps to t = {t:.4} s: {} particles owned, {} differ from the serial run, {} time steps differ",
                counts[0] + counts[1],
                counts[1],
                counts[2]
            );
        }
        if !(counts[1] == 0 && counts[2] == 0 && counts[0] + counts[1] == n_all as u64) {
            std::process::exit(1);
        }
        return;
    }
    let mut stats = vec![0u64; 4 * size];
    stats[4 * rank] = mine.len() as u64;
    stats[4 * rank + 1] = d.window_len() as u64;
    stats[4 * rank + 2] = d.sent_bytes() / steps.max(1);
    stats[4 * rank + 3] = d.stepper().memory_bytes() as u64 / (mine.len() as u64).max(1);
    comm.sum_u64(&mut stats);
    if rank == 0 {
        let col = |k: usize| -> Vec<u64> { stats.chunks(4).map(|c| c[k]).collect() };
        println!(
            "{size} ranks x {} threads: {n_all} particles, {steps} steps in {wall:.3} s ({:.2} ms/step); owned {:?}, windows {:?}, bytes sent per step {:?}, solver bytes per owned particle {:?}, rebalances {}",
            rayon::current_num_threads(),
            1e3 * wall / steps as f64,
            col(0),
            col(1),
            col(2),
            col(3),
            d.rebalances()
        );
    }
}
