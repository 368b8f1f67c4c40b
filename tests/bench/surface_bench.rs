//! Benchmark / command-line harness for the surface reconstruction: reads a particle file,
//! reconstructs, writes a PLY, prints one `key=value` stats line (parsed by
//! `tests/bench/surface_vs_splashsurf.py`).
//!
//! ```text
//! cargo run --release --example surface_bench -- IN OUT.ply --spacing D [--method iso|aniso]
//!     [--h-factor 2] [--cell-factor 0.5] [--iso 0.5] [--kernel cubicSpline] [--lambda 0.9]
//!     [--mu -0.95] [--threads N] [--mass M --rho0 R] [--min-edge 0.2 (0: no decimation)]
//!     [--smoothing-iters 20] [--min-piece 8] [--normal-smoothing 0]
//! ```
//! `--h-factor` and `--cell-factor` are multiples of the spacing `D`.

use std::time::Instant;

use sphwater::io::particle_files::read_particles;
use sphwater::io::ply::write_mesh;
use sphwater::kernel::KernelChoice;
use sphwater::surface::{
    postprocess::{Decimation, EdgeCollapse},
    reconstruct, topology, Method, ParticleInput, PostProcess, Smoothing, SurfaceParams,
    Taubin1995, YuTurk2010,
};

fn post(num: &dyn Fn(&str, f32) -> f32) -> PostProcess {
    let mut p = PostProcess::default();
    let it = num("--smoothing-iters", 20.0) as usize;
    p.smoothing = if it == 0 {
        Smoothing::None
    } else {
        Smoothing::Taubin(Taubin1995 {
            iterations: it,
            ..Default::default()
        })
    };
    p.min_piece_particles = num("--min-piece", p.min_piece_particles);
    p.normal_smoothing = num("--normal-smoothing", 0.0) as usize;
    let me = num("--min-edge", 0.2);
    p.decimation = if me == 0.0 {
        Decimation::None
    } else {
        Decimation::EdgeCollapse(EdgeCollapse {
            min_edge_cells: me,
            ..Default::default()
        })
    };
    p
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: surface_bench IN OUT.ply --spacing D [options]");
        std::process::exit(2);
    }
    let get = |k: &str| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let num = |k: &str, d: f32| get(k).map(|v| v.parse::<f32>().expect(k)).unwrap_or(d);
    let d = num("--spacing", f32::NAN);
    assert!(d > 0.0, "--spacing is required");
    let mut yt = YuTurk2010::default();
    yt.lambda = num("--lambda", yt.lambda);
    yt.mu = num("--mu", yt.mu);
    yt.kr = num("--kr", yt.kr);
    yt.ks = num("--ks", yt.ks);
    yt.radius_factor = num("--radius-factor", yt.radius_factor);
    yt.volume_correction = num("--volume-correction", 1.0) != 0.0;
    let method = match get("--method").as_deref().unwrap_or("aniso") {
        "iso" => Method::Isotropic,
        _ => Method::Anisotropic(yt),
    };
    let kernel = get("--kernel")
        .map(|n| KernelChoice::from_name(&n).expect("kernel name"))
        .unwrap_or(KernelChoice::CubicSpline);
    let params = SurfaceParams {
        method,
        kernel,
        kernel_radius: num("--h-factor", 2.0) * d,
        cell_size: num("--cell-factor", 0.5) * d,
        iso_value: num("--iso", 0.5),
        post: post(&num),
        ..SurfaceParams::for_spacing(d)
    };
    let threads = num("--threads", 0.0) as usize;
    let rho0 = num("--rho0", 1000.0);
    let mass = num("--mass", rho0 * d * d * d);

    let t0 = Instant::now();
    let p = read_particles(&args[0]).expect("read particles");
    let t_read = t0.elapsed().as_secs_f64();
    let input = ParticleInput {
        x: &p.x,
        rho: None,
        v: p.v.as_deref(),
        mass,
        rho0,
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let (mesh, s) = pool
        .install(|| reconstruct(&input, &params))
        .expect("reconstruct");
    let t1 = Instant::now();
    write_mesh(
        &args[1],
        &mesh,
        &format!("sphwater surface_bench {params:?}"),
    )
    .expect("write");
    let t_write = t1.elapsed().as_secs_f64();
    let t = topology(&mesh);
    let angles = mesh.min_angles();
    let below =
        |deg: f64| angles.iter().filter(|&&a| a < deg).count() as f64 / angles.len().max(1) as f64;
    println!(
        "quality: triangles with min angle < 5°: {:.2} %, < 10°: {:.2} %, < 20°: {:.2} %",
        100.0 * below(5.0),
        100.0 * below(10.0),
        100.0 * below(20.0)
    );
    println!(
        "particles={} vertices={} triangles={} blocks={} kernel_evals={} closed={} manifold={} \
         components={} euler={} volume={:.6e} area={:.6e} t_read={:.3} t_neighbors={:.3} \
         t_anisotropy={:.3} t_blocks={:.3} t_splat={:.3} t_mc={:.3} t_assemble={:.3} \
         t_reconstruct={:.3} t_write={:.3} threads={}",
        s.particles,
        s.vertices,
        s.triangles,
        s.blocks,
        s.kernel_evaluations,
        t.closed,
        t.manifold,
        t.components,
        t.euler,
        t.volume,
        t.area,
        t_read,
        s.t_neighbors,
        s.t_anisotropy,
        s.t_blocks,
        s.t_splat,
        s.t_mc,
        s.t_assemble,
        s.t_total,
        t_write,
        pool.current_num_threads()
    );
}
