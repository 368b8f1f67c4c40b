//! The decomposed solver (issue 26, stage 1): damBreak stepped on 1–4 ranks (in-process, over
//! `parallel::thread_comm`), with WCSPH and with DFSPH, gives every particle the serial run's
//! state bit for bit, and takes the serial run's time steps, while the water collapses across
//! the ranks' boxes.

mod common;
use common::{copy_case, set_entry};
use sphwater::case::Case;
use sphwater::parallel::{distributed::Decomposed, thread_comm};
use sphwater::particles::ParticleSet;
use sphwater::solver::new_stepper;

/// The particles sorted by id: (id, x, v, ρ, p) as bit patterns.
fn by_id(ps: &ParticleSet) -> Vec<(u32, [u32; 8])> {
    let mut out: Vec<(u32, [u32; 8])> = (0..ps.len())
        .map(|i| {
            let (x, v) = (ps.x[i], ps.v[i]);
            let b = [x.x, x.y, x.z, v.x, v.y, v.z, ps.rho[i], ps.p[i]].map(f32::to_bits);
            (ps.id[i], b)
        })
        .collect();
    out.sort_unstable_by_key(|p| p.0);
    out
}

#[test]
fn wcsph_on_one_to_four_ranks_is_the_serial_run_bit_for_bit() {
    let rebalanced = one_to_four_ranks("damBreak", &[("particleSpacing", "0.01")], 200);
    assert!(rebalanced > 0, "no rank count cut its boxes again");
}

/// DFSPH's solves exchange the halo's velocities after every sweep and reduce their errors
/// exactly, so the iterations stop at the same sweep on any number of ranks.
#[test]
fn dfsph_on_one_to_four_ranks_is_the_serial_run_bit_for_bit() {
    let edits = [
        ("particleSpacing", "0.01"),
        ("pressureSolver", "{ type dfsph; }"),
    ];
    let rebalanced = one_to_four_ranks("damBreak", &edits, 60);
    assert!(rebalanced > 0, "no rank count cut its boxes again");
}

/// The deepest chain of passes the methods have: no-slip walls (the samples' mirrored
/// velocities), Lind et al.'s shifting (the concentration's gradient) and a closed-surface
/// obstacle, on the cylinder case.
#[test]
fn shifting_no_slip_and_a_mesh_obstacle_on_one_to_four_ranks_are_the_serial_run() {
    let edits = [
        ("wallFriction", "{ type noSlip; }"),
        ("particleShifting", "{ type lind2012; }"),
    ];
    one_to_four_ranks("damBreakCylinder", &edits, 150);
}

/// Steps `case` (with `edits` to its sphDict) serially and on 1–4 ranks, asserts the ranks'
/// particles and time steps are the serial run's bit for bit, and returns how many rank counts
/// cut their boxes again.
fn one_to_four_ranks(case: &str, edits: &[(&str, &str)], steps: u64) -> usize {
    let (_tmp, dir) = copy_case(case);
    let solver = format!("{case} {edits:?}");
    for (k, v) in edits {
        set_entry(&dir.join("system/sphDict"), k, v);
    }
    let case = Case::open(&dir).expect("case");
    let setup = case.solver_setup();
    let (particles, _) = case.try_initial_particles(&setup).expect("seeding");
    let max_dt = case.control.max_delta_t;
    // the serial run: the time loop's adjustable step without write times
    let mut serial = new_stepper(setup.clone(), particles.clone());
    serial.compute();
    let mut t = 0.0f64;
    let mut dts = Vec::new();
    for step in 1..=steps {
        let (v, a) = serial.extremes();
        let dt = setup.limits.stable_dt(v, a).min(max_dt);
        t += dt;
        serial.advance(dt, step, t).expect("serial step");
        serial.compute();
        dts.push(dt);
    }
    let expected = by_id(serial.particles());
    println!(
        "{solver} serial: {} particles, {steps} steps to t = {t:.4} s",
        expected.len()
    );
    let mut rebalanced = 0;
    for size in 1..=4usize {
        let results: Vec<_> = std::thread::scope(|s| {
            let handles: Vec<_> = thread_comm::ranks(size)
                .into_iter()
                .map(|comm| {
                    let (setup, particles, dts) = (setup.clone(), &particles, &dts);
                    s.spawn(move || {
                        // each rank starts from a different share, every size-th particle
                        let mut share = ParticleSet::default();
                        let r = comm_rank(&comm);
                        for i in (r..particles.len()).step_by(size) {
                            share.x.push(particles.x[i]);
                            share.v.push(particles.v[i]);
                            share.rho.push(particles.rho[i]);
                            share.p.push(particles.p[i]);
                            share.id.push(particles.id[i]);
                            if !particles.kappa.is_empty() {
                                share.kappa.push(particles.kappa[i]);
                                share.kappa_v.push(particles.kappa_v[i]);
                            }
                        }
                        let mut d = Decomposed::new(&comm, setup.clone(), share).unwrap();
                        let (mut t, mut same_dt, mut windows) = (0.0f64, true, 0usize);
                        for step in 1..=steps {
                            let (v, a) = d.extremes();
                            let dt = setup.limits.stable_dt(v, a).min(max_dt);
                            same_dt &= dt.to_bits() == dts[step as usize - 1].to_bits();
                            t += dt;
                            d.advance(dt, step, t).expect("decomposed step");
                            windows = windows.max(d.window_len());
                        }
                        let samples = d.stepper().boundary().map_or(0, |b| b.len());
                        (
                            d.owned_particles(),
                            same_dt,
                            windows,
                            d.rebalances(),
                            samples,
                        )
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        let mut all = ParticleSet::default();
        for (ps, ..) in &results {
            all.x.extend(&ps.x);
            all.v.extend(&ps.v);
            all.rho.extend(&ps.rho);
            all.p.extend(&ps.p);
            all.id.extend(&ps.id);
        }
        let got = by_id(&all);
        let differing = got.iter().zip(&expected).filter(|(a, b)| a != b).count();
        let owned: Vec<usize> = results.iter().map(|r| r.0.len()).collect();
        let windows: Vec<usize> = results.iter().map(|r| r.2).collect();
        let samples: Vec<usize> = results.iter().map(|r| r.4).collect();
        let all_samples = serial.boundary().map_or(0, |b| b.len());
        println!(
            "{size} ranks: owned {owned:?}, largest windows {windows:?}, boundary samples \
             {samples:?} of {all_samples}, rebalances {}, steps equal to the serial run's: {}, \
             particles differing from it: {differing}",
            results[0].3,
            results.iter().all(|r| r.1)
        );
        assert_eq!(got.len(), expected.len(), "{size} ranks: particle count");
        assert!(
            results.iter().all(|r| r.1),
            "{size} ranks: the time steps differ"
        );
        assert_eq!(
            differing, 0,
            "{size} ranks: states differ from the serial run"
        );
        if size > 1 {
            // each rank holds the samples its window reaches, not all of them
            assert!(samples.iter().all(|&s| s < all_samples), "{samples:?}");
        }
        rebalanced += usize::from(results[0].3 > 0);
    }
    rebalanced
}

fn comm_rank(c: &thread_comm::ThreadComm) -> usize {
    use sphwater::parallel::Comm;
    c.rank()
}
