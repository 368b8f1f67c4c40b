//! The decomposed step over Open MPI (cargo feature `mpi`): every rank steps its subdomain of
//! damBreak and, for the check, the whole case serially too; the owned particles must equal the
//! serial ones bit for bit. Run by `tests/run_all.sh` as
//! `mpirun -np N target/release/examples/mpi_step_check CASE STEPS`; exit 1 on any difference.

use sphwater::case::Case;
use sphwater::parallel::{distributed::Decomposed, mpi_comm::MpiComm, Comm};
use sphwater::particles::ParticleSet;
use sphwater::solver::new_stepper;
use std::collections::HashMap;

fn main() {
    let universe = mpi::initialize().expect("MPI initialised once");
    let comm = MpiComm::new(mpi::traits::Communicator::duplicate(&universe.world()));
    let args: Vec<String> = std::env::args().collect();
    let (dir, steps) = (&args[1], args[2].parse::<u64>().expect("STEPS"));
    let case = Case::open(std::path::Path::new(dir)).expect("case");
    let setup = case.solver_setup();
    let (particles, _) = case.try_initial_particles(&setup).expect("seeding");
    let max_dt = case.control.max_delta_t;
    let (rank, size) = (comm.rank(), comm.size());
    let mut share = ParticleSet::default();
    for i in (rank..particles.len()).step_by(size) {
        share.x.push(particles.x[i]);
        share.v.push(particles.v[i]);
        share.rho.push(particles.rho[i]);
        share.p.push(particles.p[i]);
        share.id.push(particles.id[i]);
    }
    let mut serial = new_stepper(setup.clone(), particles);
    serial.compute();
    let mut d = Decomposed::new(&comm, setup.clone(), share).expect("decomposed");
    let mut t = 0.0f64;
    let mut dt_differs = 0u64;
    for step in 1..=steps {
        let (v, a) = serial.extremes();
        let dt = setup.limits.stable_dt(v, a).min(max_dt);
        let (vd, ad) = d.extremes();
        let dtd = setup.limits.stable_dt(vd, ad).min(max_dt);
        dt_differs += u64::from(dt.to_bits() != dtd.to_bits());
        t += dt;
        serial.advance(dt, step, t).expect("serial step");
        serial.compute();
        d.advance(dt, step, t).expect("decomposed step");
    }
    let ps = serial.particles();
    let at: HashMap<u32, usize> = ps.id.iter().enumerate().map(|(i, &id)| (id, i)).collect();
    let mine = d.owned_particles();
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
    let ok = counts[1] == 0 && counts[2] == 0 && counts[0] + counts[1] == ps.len() as u64;
    if !ok {
        std::process::exit(1);
    }
}
