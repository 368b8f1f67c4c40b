//! Solver benchmark (not a test): particle-steps per second and peak memory per particle for
//! the damBreak set-up at two sizes.
//!
//! ```text
//! cargo run --release --example solver_bench [-- --steps 100 --threads 2 --sizes 0.006,0.0028]
//! ```
//! Each size seeds the damBreak case at the given particle spacing (0.006 m ≈ 28 k particles,
//! 0.0028 m ≈ 280 k), runs a warm-up step and then `--steps` steps of the full step (sort,
//! density, forces, CFL time step, integration) without writing files, and prints the
//! particle-steps/s and the process's peak resident memory (VmHWM) divided by the particles.
//! The seeded lattice is jittered by ±`--jitter` (default 0.25) of the spacing first: on a
//! perfect lattice the neighbour loops run about twice as fast as in a developed flow.
//! Run the sizes in separate processes for clean peak-memory figures (`--sizes` with one value).
//! `--boundaries penalty+none,akinci2012` runs each size with each boundary method side by side
//! (default: the case's own); `+METHOD` also sets `densityDiffusion` (`penalty+none` is the
//! previous default: penalty walls and summation density).
//! `--solver wcsph` selects the pressure solver (default: the case's, DFSPH; `wcsph` also sets
//! `fourtakas2019` density diffusion and no shifting, as tests/set_solver.py does). `--state FOLDER`
//! starts from a written time folder of `cases/damBreak` instead of the jittered lattice (the
//! developed flow: run the case to t = 0.3 s first, e.g. `endTime 0.3` in a copy, and pass
//! `COPY/0.3`; the spacing must be the case's, 0.006 m).

use sphwater::case::Case;
use sphwater::solver::new_stepper;
use std::time::Instant;

fn vm_hwm_bytes() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

fn vm_rss_bytes() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

fn main() {
    let mut steps = 100u64;
    let mut threads: Option<usize> = None;
    let mut sizes = vec![0.006, 0.0028];
    let mut jitter = 0.25f32;
    let mut boundaries: Vec<Option<String>> = vec![None];
    let mut solver: Option<String> = None;
    let mut state_dir: Option<std::path::PathBuf> = None;
    let args: Vec<String> = std::env::args().collect();
    let mut i = 1;
    while i < args.len() {
        match args[i].as_str() {
            "--steps" => steps = args[i + 1].parse().expect("--steps N"),
            "--threads" => threads = Some(args[i + 1].parse().expect("--threads N")),
            "--sizes" => {
                sizes = args[i + 1]
                    .split(',')
                    .map(|v| v.parse().expect("spacing in m"))
                    .collect()
            }
            "--jitter" => {
                jitter = args[i + 1]
                    .parse()
                    .expect("--jitter FRACTION of the spacing")
            }
            "--boundaries" => {
                boundaries = args[i + 1]
                    .split(',')
                    .map(|b| Some(b.to_string()))
                    .collect()
            }
            "--solver" => solver = Some(args[i + 1].clone()),
            "--state" => state_dir = Some(args[i + 1].clone().into()),
            other => panic!("unknown argument {other}"),
        }
        i += 2;
    }
    let src = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/damBreak");
    println!(
        "{:>10} {:>12} {:>10} {:>8} {:>14} {:>12} {:>14}",
        "spacing", "boundary", "particles", "steps", "p-steps/s", "ms/step", "peak B/part."
    );
    for dx in sizes {
        for bnd in &boundaries {
            // a copy of the case with the spacing changed, so every derived default follows it
            let tmp = tempfile::tempdir().expect("tempdir");
            for sub in ["system", "constant"] {
                std::fs::create_dir_all(tmp.path().join(sub)).unwrap();
                for e in std::fs::read_dir(src.join(sub)).unwrap().flatten() {
                    if e.path().is_file() {
                        let mut text = std::fs::read_to_string(e.path()).unwrap();
                        if e.file_name() == "sphDict" {
                            text = text
                                .lines()
                                .map(|l| {
                                    if l.starts_with("particleSpacing") {
                                        format!("particleSpacing {dx};")
                                    } else {
                                        l.to_string()
                                    }
                                })
                                .collect::<Vec<_>>()
                                .join("\n");
                            if let Some(b) = bnd {
                                // a later entry replaces the case's (last definition wins);
                                // `penalty+none` also sets the density method
                                let mut parts = b.split('+');
                                let bm = parts.next().unwrap();
                                text.push_str(&format!("\nboundary {bm};\n"));
                                if let Some(d) = parts.next() {
                                    text.push_str(&format!("densityDiffusion {d};\n"));
                                }
                            }
                            if let Some(p) = &solver {
                                text.push_str(&format!("\npressureSolver {p};\n"));
                                if p == "wcsph" {
                                    // its own settings, as tests/set_solver.py gives them
                                    text.push_str(
                                        "densityDiffusion { type fourtakas2019; delta 0.1; }\n",
                                    );
                                    text.push_str("particleShifting { type none; }\n");
                                }
                            }
                        }
                        std::fs::write(tmp.path().join(sub).join(e.file_name()), text).unwrap();
                    }
                }
            }
            let case = Case::open(tmp.path()).expect("case copy");
            sphwater::app::with_threads(threads, || {
                let base = vm_rss_bytes().unwrap_or(0.0);
                let setup = case.solver_setup();
                let mut ps = match &state_dir {
                    Some(folder) => {
                        sphwater::io::time_folder::read_state(folder, "water")
                            .expect("--state: a time folder of damBreak")
                            .0
                    }
                    None => case.initial_particles(&setup),
                };
                // A perfect lattice makes every neighbour test predictable and over-reports the
                // speed of a developed flow (measured: 1.4× on 28 k particles), so the particles
                // are displaced by up to ±jitter·Δx per axis (deterministic xorshift).
                let mut state: u64 = 0x2545F4914F6CDD1D;
                let mut rnd = || {
                    state ^= state << 13;
                    state ^= state >> 7;
                    state ^= state << 17;
                    (state >> 40) as f32 / (1u64 << 24) as f32 - 0.5
                };
                let amp = 2.0 * jitter * setup.spacing;
                if state_dir.is_none() {
                    for x in ps.x.iter_mut() {
                        *x += sphwater::math::Vec3::new(rnd(), rnd(), rnd()) * amp;
                    }
                }
                let n = ps.len();
                let limits = setup.limits;
                let mut s = new_stepper(setup, ps);
                s.compute();
                let (mut t, mut k) = (0.0f64, 0u64);
                let start = Instant::now();
                while k < steps {
                    let (v, a) = s.extremes();
                    let dt = limits.stable_dt(v, a);
                    s.advance(dt, k + 1, t + dt).expect("stable");
                    s.compute();
                    t += dt;
                    k += 1;
                }
                let wall = start.elapsed().as_secs_f64();
                let peak = vm_hwm_bytes().unwrap_or(0.0);
                println!(
                    "{dx:>10} {:>12} {n:>10} {steps:>8} {:>14.3e} {:>12.2} {:>14.0}",
                    bnd.as_deref().unwrap_or("case"),
                    (n as f64 * steps as f64) / wall,
                    1e3 * wall / steps as f64,
                    (peak - base) / n as f64
                );
            });
        }
    }
}
