//! Lab notes: surface reconstruction of analytic particle sets.
//!
//! Every test states its law, its tolerance and prints measured vs expected values
//! (`cargo test --test surface_reconstruction -- --nocapture`).
//!
//! Set-up shared by the tests: particles on a cubic lattice of spacing `d = 0.01 m`, mass
//! `ρ0 d³` (so `m/ρ0 = d³`), default parameters `SurfaceParams::for_spacing(d)` (h = 2d,
//! cell = d/2, iso = 0.5, cubic spline).

use sphwater::math::{Real, Vec3};
use sphwater::surface::{
    reconstruct, topology, Mesh, Method, ParticleInput, SurfaceParams, SurfaceStats, YuTurk2010,
};

const D: Real = 0.01;
const RHO0: Real = 1000.0;

/// Lattice points (spacing d, lattice offset `off`) with `inside(p)`, within the box ±`half`.
fn lattice(half: Vec3, off: Vec3, inside: impl Fn(&Vec3) -> bool) -> Vec<Vec3> {
    let n = |h: Real| (h / D).ceil() as i32 + 1;
    let mut out = Vec::new();
    for k in -n(half.z)..=n(half.z) {
        for j in -n(half.y)..=n(half.y) {
            for i in -n(half.x)..=n(half.x) {
                let p = Vec3::new(i as Real, j as Real, k as Real) * D + off;
                if inside(&p) {
                    out.push(p);
                }
            }
        }
    }
    out
}

fn sphere(r: Real, centre: Vec3) -> Vec<Vec3> {
    // lattice offset by a non-symmetric fraction so that no lattice plane hits the centre
    let off = centre + Vec3::new(0.13, 0.37, 0.61) * D;
    lattice(Vec3::repeat(r), off, |p| (p - centre).norm() <= r)
}

fn run(x: &[Vec3], params: &SurfaceParams) -> (Mesh, SurfaceStats) {
    let input = ParticleInput {
        x,
        rho: None,
        v: None,
        mass: RHO0 * D * D * D,
        rho0: RHO0,
    };
    reconstruct(&input, params).expect("reconstruction")
}

/// A small deterministic generator of uniform numbers in [−½, ½).
fn uniform(seed: u64) -> impl FnMut() -> Real {
    let mut s = seed;
    move || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as Real / (1u64 << 24) as Real - 0.5
    }
}

/// Returns (mesh radius − R_eq [d], area excess over the sphere of equal volume, mean normal
/// error [deg], volume error vs N d³ [%]) for a lattice sphere of radius `r_d` d whose
/// particles are jittered by up to ±`jitter`/2 d.
fn sphere_case(method: Method, label: &str) -> (f64, f64, f64) {
    let (dr, ex, ang, _) = sphere_case_at(method, 10.0, 0.0, label);
    (dr, ex, ang)
}

fn sphere_case_at(method: Method, r_d: Real, jitter: Real, label: &str) -> (f64, f64, f64, f64) {
    let r = r_d * D;
    let c = Vec3::new(0.3, -0.2, 0.1);
    let mut x = sphere(r, c);
    let mut rnd = uniform(11);
    for p in x.iter_mut() {
        *p += Vec3::new(rnd(), rnd(), rnd()) * (jitter * D);
    }
    let mut p = SurfaceParams::for_spacing(D);
    p.method = method;
    let (m, s) = run(&x, &p);
    let t = topology(&m);
    let pi = std::f64::consts::PI;
    let d = D as f64;
    let v_sphere = 4.0 / 3.0 * pi * (r as f64).powi(3);
    let v_particles = x.len() as f64 * d.powi(3);
    // radius of the sphere holding the particles' volume, and its area
    let r_eq = (v_particles / (4.0 / 3.0 * pi)).cbrt();
    let a_eq = 4.0 * pi * r_eq * r_eq;
    let r_mesh = (t.volume / (4.0 / 3.0 * pi)).cbrt();
    let a_same_volume = 4.0 * pi * r_mesh * r_mesh;
    println!(
        "[{label}] sphere R = 10 d, {} particles, {} triangles, {} blocks: closed {} manifold {} \
         oriented {} components {} Euler {}",
        x.len(),
        m.triangles.len(),
        s.blocks,
        t.closed,
        t.manifold,
        t.oriented,
        t.components,
        t.euler
    );
    println!(
        "[{label}]   volume {:.4e} m³ vs particle volume N d³ = {:.4e} ({:+.2} %), vs 4/3 π R³ = \
         {:.4e} ({:+.2} %)",
        t.volume,
        v_particles,
        100.0 * (t.volume / v_particles - 1.0),
        v_sphere,
        100.0 * (t.volume / v_sphere - 1.0)
    );
    println!(
        "[{label}]   radius of equal volume {:.3} d vs R_eq = {:.3} d (R = 10 d): {:+.3} d",
        r_mesh / d,
        r_eq / d,
        (r_mesh - r_eq) / d
    );
    println!(
        "[{label}]   area {:.4e} m² vs 4π R_eq² = {:.4e} ({:+.2} %); excess over the sphere of the \
         mesh's own volume {:+.2} %",
        t.area,
        a_eq,
        100.0 * (t.area / a_eq - 1.0),
        100.0 * (t.area / a_same_volume - 1.0)
    );
    let mut max_ang: f64 = 0.0;
    let mut mean_ang = 0.0;
    for (v, n) in m.vertices.iter().zip(&m.normals) {
        let radial = (v - c).normalize();
        let ang = (n.dot(&radial) as f64).clamp(-1.0, 1.0).acos().to_degrees();
        max_ang = max_ang.max(ang);
        mean_ang += ang / m.vertices.len() as f64;
    }
    println!(
        "[{label}]   vertex normal vs radial direction: mean {mean_ang:.2}°, max {max_ang:.2}°"
    );
    assert!(t.closed && t.manifold && t.oriented, "{t:?}");
    assert_eq!(t.components, 1);
    assert_eq!(t.euler, 2);
    (
        (r_mesh - r_eq) / d,
        t.area / a_same_volume - 1.0,
        mean_ang,
        100.0 * (t.volume / v_particles - 1.0),
    )
}

/// Law: the surface encloses the particles' volume N d³ (iso 0.5 puts a flat surface d/2
/// beyond the last layer, where the particles' volume ends) — for isotropic kernels, and for
/// the anisotropic ones with their centre smoothing because the mesh is moved back by the
/// smoothing's half-space bias (`volumeCorrection`, see `anisotropic_yu_turk2010`). Set-up:
/// lattice sphere R = 12 d (issue 9's case), on the lattice and jittered by ±0.1 d, case
/// defaults. Tolerance: ±1 %, one closed component of genus 0. The paper's method (no
/// correction) must lose more than 10 %: what the correction is for.
#[test]
fn sphere_volume_is_the_particle_volume() {
    for jitter in [0.0, 0.2] {
        for (method, label) in [
            (Method::Isotropic, "isotropic"),
            (Method::Anisotropic(YuTurk2010::default()), "anisotropic"),
        ] {
            let (.., err) = sphere_case_at(
                method,
                12.0,
                jitter,
                &format!("{label}, jitter ±{} d", jitter / 2.0),
            );
            println!(
                "R = 12 d, {label}, jitter ±{} d: volume error {err:+.2} % (expected within ±1 %)",
                jitter / 2.0
            );
            assert!(err.abs() < 1.0, "{label}: volume error {err:+.2} %");
        }
    }
    let paper = Method::Anisotropic(YuTurk2010 {
        volume_correction: false,
        ..Default::default()
    });
    let (.., err) = sphere_case_at(paper, 12.0, 0.0, "paper");
    println!(
        "R = 12 d, Yu & Turk without the correction: volume error {err:+.2} % (expected < −10 %)"
    );
    assert!(err < -10.0);
}

/// Law: iso = 0.5 puts a flat surface d/2 beyond the last particle layer, where the particles'
/// volume ends, so the mesh encloses N d³ up to the curvature correction (the kernel sees
/// less fluid outside a convex surface: O(h²/R) inward). Tolerances: radius within 0.1 d of
/// R_eq (volume ±3 %); area within 3 % of the sphere of the mesh's own volume.
#[test]
fn sphere_isotropic() {
    let (dr, excess, _) = sphere_case(Method::Isotropic, "isotropic");
    assert!(dr.abs() < 0.1, "radius off by {dr} d");
    assert!(excess < 0.03, "area excess {excess}");
}

/// Law: the anisotropic surface hugs the (smoothed) outer particle layer. The centre
/// smoothing (λ) pulls the outer layer inwards by ≈ λ r_i/3 ≈ 1.1 d (the paper); the default
/// volume correction moves the mesh back. Tolerances: radius within 0.2 d of R_eq (default),
/// within 1.3 d for the paper; area within 3 % of the sphere of the mesh's own volume
/// (marching cubes alone gives ≈ +2 %: its cell-scale zig-zag); mean vertex-normal error
/// w.r.t. the radial direction smaller than isotropic.
#[test]
fn sphere_anisotropic() {
    let (dr_iso, ex_iso, ang_iso) = sphere_case(Method::Isotropic, "isotropic (reference)");
    let (dr, excess, ang) = sphere_case(
        Method::Anisotropic(YuTurk2010::default()),
        "anisotropic (default)",
    );
    let (dr1, excess1, ang1) = sphere_case(
        Method::Anisotropic(YuTurk2010 {
            volume_correction: false,
            ..Default::default()
        }),
        "anisotropic (paper, no volume correction)",
    );
    println!(
        "summary: radius error iso {dr_iso:+.3} d, aniso {dr:+.3} d, paper {dr1:+.3} d; \
         area excess iso {:.2} %, aniso {:.2} %, paper {:.2} %; mean normal error iso {ang_iso:.2}°, \
         aniso {ang:.2}°, paper {ang1:.2}°",
        100.0 * ex_iso,
        100.0 * excess,
        100.0 * excess1
    );
    assert!(dr.abs() < 0.2, "radius off by {dr} d");
    assert!(dr1.abs() < 1.3, "radius off by {dr1} d");
    // the area excess (~2 %) is dominated by marching cubes' cell-scale zig-zag, not by bumps
    assert!(excess < 0.03 && excess1 < 0.03);
    assert!(ang < ang_iso && ang1 < ang_iso);
}

/// A flat slab 40 d × 40 d × 8 d of lattice particles jittered by up to ±0.15 d (SPH particles
/// are never on a perfect lattice); returns the mean and max angle between the top-face vertex
/// normals and +z [deg] (vertices within 1 d of the mesh top, 8 d away from the side walls).
fn slab_top_angles(method: Method) -> (f64, f64, usize) {
    let half = Vec3::new(20.0 * D, 20.0 * D, 4.0 * D);
    let off = Vec3::new(0.5, 0.5, 0.5) * D;
    let mut x = lattice(half, off, |p| {
        p.x.abs() < half.x && p.y.abs() < half.y && p.z.abs() < half.z
    });
    let mut s = 7u64;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as Real / (1u64 << 24) as Real - 0.5
    };
    for p in x.iter_mut() {
        *p += Vec3::new(rnd(), rnd(), rnd()) * (0.3 * D);
    }
    let mut p = SurfaceParams::for_spacing(D);
    p.method = method;
    let (m, _) = run(&x, &p);
    let t = topology(&m);
    assert!(
        t.closed && t.manifold && t.components == 1 && t.euler == 2,
        "{t:?}"
    );
    let zmax = m.vertices.iter().map(|p| p.z).fold(Real::MIN, Real::max);
    let mut sum = 0.0;
    let mut max: f64 = 0.0;
    let mut n = 0;
    for (v, nrm) in m.vertices.iter().zip(&m.normals) {
        if v.z > zmax - D && v.x.abs() < half.x - 8.0 * D && v.y.abs() < half.y - 8.0 * D {
            let a = (nrm.z as f64).clamp(-1.0, 1.0).acos().to_degrees();
            sum += a;
            max = max.max(a);
            n += 1;
        }
    }
    (sum / n as f64, max, n)
}

/// Law: on a flat free surface the exact normal is +z; the isotropic colour field of a lattice
/// is bumpy at the particle scale, the anisotropic kernels are flattened along the surface and
/// must give a smaller mean deviation. Tolerance: strict inequality.
#[test]
fn slab_top_normals_are_smoother_with_anisotropic_kernels() {
    let (iso, iso_max, n_iso) = slab_top_angles(Method::Isotropic);
    let (ani, ani_max, n_ani) = slab_top_angles(Method::Anisotropic(YuTurk2010::default()));
    println!(
        "slab top face: mean |n − ẑ| angle isotropic {iso:.3}° (max {iso_max:.3}°, {n_iso} \
         vertices), anisotropic {ani:.3}° (max {ani_max:.3}°, {n_ani} vertices); exact 0°"
    );
    assert!(
        ani < iso,
        "anisotropic {ani}° not smoother than isotropic {iso}°"
    );
}

/// Law: two drops whose kernels do not overlap (gap > 2 h) are two closed components, each
/// of Euler characteristic 2 (total 4). Tolerance: exact.
#[test]
fn two_separated_drops_give_two_components() {
    let r = 5.0 * D;
    let mut x = sphere(r, Vec3::zeros());
    x.extend(sphere(r, Vec3::new(2.0 * r + 6.0 * D, 0.0, 0.0)));
    for method in [
        Method::Isotropic,
        Method::Anisotropic(YuTurk2010::default()),
    ] {
        let (m, _) = run(
            &x,
            &SurfaceParams {
                method,
                ..SurfaceParams::for_spacing(D)
            },
        );
        let t = topology(&m);
        println!(
            "two drops ({method:?}): components {} (expected 2), Euler {} (expected 4), closed {}",
            t.components, t.euler, t.closed
        );
        assert!(t.closed && t.manifold && t.oriented);
        assert_eq!(t.components, 2);
        assert_eq!(t.euler, 4);
    }
}

/// Law: the result does not depend on the number of threads. Tolerance: bitwise equality of
/// vertices, normals, triangles and velocities between 1 and 2 rayon threads.
#[test]
fn one_and_two_threads_give_bitwise_identical_meshes() {
    // an irregular cloud: jittered sphere plus a few sparse droplets, with velocities
    let mut x = sphere(8.0 * D, Vec3::zeros());
    let mut s = 42u64;
    let mut rnd = || {
        s = s
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (s >> 40) as Real / (1u64 << 24) as Real - 0.5
    };
    for p in x.iter_mut() {
        *p += Vec3::new(rnd(), rnd(), rnd()) * (0.3 * D);
    }
    for k in 0..5 {
        x.push(Vec3::new(12.0 * D + k as Real * 3.0 * D, 0.0, 0.0));
    }
    let v: Vec<Vec3> = x.iter().map(|p| Vec3::new(-p.y, p.x, 0.1)).collect();
    for method in [
        Method::Isotropic,
        Method::Anisotropic(YuTurk2010::default()),
    ] {
        let mut params = SurfaceParams {
            method,
            attributes: true,
            ..SurfaceParams::for_spacing(D)
        };
        params.post.min_piece_particles = 0.0;
        let input = ParticleInput {
            x: &x,
            rho: None,
            v: Some(&v),
            mass: RHO0 * D * D * D,
            rho0: RHO0,
        };
        let go = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| reconstruct(&input, &params).unwrap().0)
        };
        let a = go(1);
        let b = go(2);
        let bits = |m: &Mesh| -> Vec<u32> {
            m.vertices
                .iter()
                .chain(&m.normals)
                .chain(m.velocity.as_ref().unwrap())
                .flat_map(|p| p.iter().map(|c| c.to_bits()).collect::<Vec<_>>())
                .collect()
        };
        println!(
            "threads ({method:?}): 1 thread {} vertices / {} triangles, 2 threads {} / {}; \
             identical: {}",
            a.vertices.len(),
            a.triangles.len(),
            b.vertices.len(),
            b.triangles.len(),
            a.triangles == b.triangles && bits(&a) == bits(&b)
        );
        assert_eq!(a.triangles, b.triangles);
        assert_eq!(bits(&a), bits(&b));
        let t = topology(&a);
        assert!(t.closed && t.manifold && t.oriented);
    }
}

/// Law: velocity attributes are Shepard-normalised, so a uniform particle velocity is
/// reproduced at every vertex. Tolerance: 1e-5 relative (f32 sums).
#[test]
fn uniform_velocity_is_reproduced_exactly() {
    let x = sphere(6.0 * D, Vec3::zeros());
    let u = Vec3::new(0.3, -1.2, 2.5);
    let v = vec![u; x.len()];
    let input = ParticleInput {
        x: &x,
        rho: None,
        v: Some(&v),
        mass: RHO0 * D * D * D,
        rho0: RHO0,
    };
    let params = SurfaceParams {
        attributes: true,
        ..SurfaceParams::for_spacing(D)
    };
    let (m, _) = reconstruct(&input, &params).unwrap();
    let vel = m.velocity.as_ref().unwrap();
    let err = vel
        .iter()
        .map(|w| (w - u).norm() / u.norm())
        .fold(0.0, Real::max);
    println!(
        "uniform velocity: max relative error at {} vertices {err:.2e} (≤ 1e-5)",
        vel.len()
    );
    assert!(err < 1e-5);
}

/// Law: no particles → an empty mesh, not an error; bad input → an error.
#[test]
fn empty_input_and_errors() {
    let (m, s) = run(&[], &SurfaceParams::for_spacing(D));
    assert!(m.vertices.is_empty() && m.triangles.is_empty() && s.particles == 0);
    let x = [Vec3::zeros()];
    let rho = [1.0, 2.0];
    let input = ParticleInput {
        x: &x,
        rho: Some(&rho),
        v: None,
        mass: 1.0,
        rho0: 1.0,
    };
    assert!(reconstruct(&input, &SurfaceParams::for_spacing(D)).is_err());
    let mut p = SurfaceParams::for_spacing(D);
    p.cell_size = 0.0;
    assert!(reconstruct(&ParticleInput { rho: None, ..input }, &p).is_err());
}

/// Law: pieces enclosing fewer than `minPieceParticles` particle volumes (default 8) are
/// removed, and only those: a sphere of 2 109 particles plus, far from it, one lone particle
/// and a pair gives one piece by default and three with `minPieceParticles 0`. Tolerance:
/// exact counts; the sphere's triangles are untouched.
#[test]
fn small_pieces_are_removed_unless_asked_for() {
    let mut x = sphere(8.0 * D, Vec3::zeros());
    let n_sphere = x.len();
    x.push(Vec3::new(20.0 * D, 0.0, 0.0));
    x.push(Vec3::new(0.0, 20.0 * D, 0.0));
    x.push(Vec3::new(0.0, 21.0 * D, 0.0));
    let mut p = SurfaceParams::for_spacing(D);
    let (kept, stats) = run(&x, &p);
    p.post.min_piece_particles = 0.0;
    let (all, _) = run(&x, &p);
    let (tk, ta) = (topology(&kept), topology(&all));
    println!(
        "sphere of {n_sphere} particles + 1 + 2 far away: default {} piece(s) ({} removed), \
         minPieceParticles 0: {} pieces (expected 1 and 3)",
        tk.components, stats.pieces_removed, ta.components
    );
    assert_eq!(tk.components, 1);
    assert_eq!(stats.pieces_removed, 2);
    assert_eq!(ta.components, 3);
    assert!(tk.closed && ta.closed);
}

/// Law (Taubin 1995): λ|μ smoothing damps the particle-scale bumps without shrinking: on the
/// jittered slab the top-face normals get closer to +z and the volume changes by < 0.5 %.
#[test]
fn taubin_smoothing_flattens_without_shrinking() {
    let half = Vec3::new(20.0 * D, 20.0 * D, 4.0 * D);
    let mut x = lattice(half, Vec3::repeat(0.5 * D), |p| {
        p.x.abs() < half.x && p.y.abs() < half.y && p.z.abs() < half.z
    });
    let mut rnd = uniform(7);
    for p in x.iter_mut() {
        *p += Vec3::new(rnd(), rnd(), rnd()) * (0.3 * D);
    }
    let top_tilt = |m: &Mesh| {
        let zmax = m.vertices.iter().map(|p| p.z).fold(Real::MIN, Real::max);
        let n = m.face_normals_at_vertices();
        let (mut s, mut k) = (0.0, 0);
        for (v, n) in m.vertices.iter().zip(&n) {
            if v.z > zmax - D && v.x.abs() < half.x - 8.0 * D && v.y.abs() < half.y - 8.0 * D {
                s += (n.z as f64).clamp(-1.0, 1.0).acos().to_degrees();
                k += 1;
            }
        }
        s / k as f64
    };
    let mut p = SurfaceParams::for_spacing(D);
    let (smooth, _) = run(&x, &p);
    p.post.smoothing = sphwater::surface::Smoothing::None;
    let (raw, _) = run(&x, &p);
    let (vs, vr) = (topology(&smooth).volume, topology(&raw).volume);
    let (ts, tr) = (top_tilt(&smooth), top_tilt(&raw));
    println!(
        "jittered slab: top-face tilt {tr:.3}° unsmoothed, {ts:.3}° after Taubin; volume \
         change {:+.3} % (expected tilt smaller, |change| < 0.5 %)",
        100.0 * (vs / vr - 1.0)
    );
    assert!(ts < tr);
    assert!((vs / vr - 1.0).abs() < 0.005);
}

/// Law: skipping the deep particles (`surface::interior`: no anisotropy, their kernels only
/// mark the grid as inside) leaves a jittered block of water one closed surface of genus 0,
/// with no inner bubble, at the volume N d³. Tolerance: exactly one component, Euler
/// characteristic 2, volume within 2 % isotropic and 6 % anisotropic (the flattened kernels
/// round this small block's 12 edges and 8 corners: −4.5 % measured before the deep skip
/// existed, and the same after).
#[test]
fn deep_interior_leaves_one_closed_surface_without_inner_bubbles() {
    let half = Vec3::new(14.0, 11.0, 9.0) * D;
    let mut x = lattice(half, Vec3::new(0.13, 0.37, 0.61) * D, |p| {
        (0..3).all(|a| p[a].abs() <= half[a])
    });
    let mut rnd = uniform(7);
    // ±0.25 d: more disorder than a resting simulation shows
    for p in x.iter_mut() {
        *p += Vec3::new(rnd(), rnd(), rnd()) * (0.5 * D);
    }
    let vp = x.len() as f64 * (D as f64).powi(3);
    for method in [
        Method::Isotropic,
        Method::Anisotropic(YuTurk2010::default()),
    ] {
        let (m, st) = run(
            &x,
            &SurfaceParams {
                method,
                ..SurfaceParams::for_spacing(D)
            },
        );
        let t = topology(&m);
        let vol_err = 100.0 * (t.volume / vp - 1.0);
        let tol = if matches!(method, Method::Isotropic) {
            2.0
        } else {
            6.0
        };
        println!(
            "jittered block, {} particles ({method:?}): {} deep; components {} (expected 1), \
             Euler {} (expected 2), closed {}, volume {vol_err:+.2} % of N d³ (expected within ±{tol})",
            x.len(),
            st.deep_particles,
            t.components,
            t.euler,
            t.closed
        );
        assert!(
            st.deep_particles > x.len() / 10,
            "the test needs deep particles"
        );
        assert!(t.closed && t.manifold && t.oriented);
        assert_eq!(t.components, 1);
        assert_eq!(t.euler, 2);
        assert!(vol_err.abs() < tol);
    }
}

/// Law (Hoppe et al. 1993 edge collapse under Dey et al. 1999's link condition): contracting
/// the marching-cubes slivers (edges under 0.2 cells) and valence-3 barnacles keeps each
/// surface closed, manifold and oriented with the same Euler characteristic, changes the
/// enclosed volume by less than 0.05 %, and removes most thin triangles. Measured on a jittered
/// sphere with smoothing off (smoothing alone regularises the triangles too): triangles with a
/// smallest angle under 5° go from 5.8 % (isotropic) and 5.1 % (anisotropic) to 0.17 % and
/// 0.12 %; tolerance: below 0.3 % and a tenth of the raw share, and fewer triangles.
#[test]
fn sliver_removal_keeps_topology_and_volume() {
    use sphwater::surface::postprocess::Decimation;
    let mut x = sphere(12.0 * D, Vec3::zeros());
    let mut rnd = uniform(11);
    for p in x.iter_mut() {
        *p += Vec3::new(rnd(), rnd(), rnd()) * (0.3 * D);
    }
    for method in [
        Method::Isotropic,
        Method::Anisotropic(YuTurk2010::default()),
    ] {
        let mut p = SurfaceParams {
            method,
            ..SurfaceParams::for_spacing(D)
        };
        p.post.smoothing = sphwater::surface::Smoothing::None;
        let (clean, _) = run(&x, &p);
        p.post.decimation = Decimation::None;
        let (raw, _) = run(&x, &p);
        let (tc, tr) = (topology(&clean), topology(&raw));
        let thin = |m: &Mesh| {
            let a = m.min_angles();
            100.0 * a.iter().filter(|&&v| v < 5.0).count() as f64 / a.len() as f64
        };
        let (fc, fr) = (thin(&clean), thin(&raw));
        let dv = 100.0 * (tc.volume / tr.volume - 1.0);
        println!(
            "jittered sphere R = 12 d ({method:?}): triangles {} -> {}, under 5°: {fr:.2} % -> \
             {fc:.2} % (expected < 0.3 % and < a tenth), Euler {} -> {} (expected equal), volume change \
             {dv:+.4} % (expected |·| < 0.05 %)",
            raw.triangles.len(),
            clean.triangles.len(),
            tr.euler,
            tc.euler
        );
        assert!(tc.closed && tc.manifold && tc.oriented);
        assert_eq!(tc.degenerate_triangles, 0);
        assert_eq!((tc.euler, tc.components), (tr.euler, tr.components));
        assert!(dv.abs() < 0.05);
        assert!(fr > 0.5, "the raw mesh should have slivers to remove");
        assert!(fc < 0.3 && fc < 0.1 * fr);
        assert!(clean.triangles.len() < raw.triangles.len());
    }
}

/// Law: with `spray drop`, particles with fewer than `minNeighbours` (6) others within the
/// kernel support are left out, and with `spray spheres` each becomes a closed icosphere
/// enclosing exactly its volume d³, kept whatever `minPieceParticles` says. Set-up: a lattice
/// sphere (every particle has ≥ 7 neighbours within 2d, even on its surface) plus three lone
/// particles and a pair 1.5 d apart, all far from it. Expected: 5 spray particles; `drop`
/// leaves 1 piece of the sphere's volume, `spheres` 1 + 5 pieces whose volume exceeds it by
/// 5 d³ (to 1e-4 relative per sphere).
#[test]
fn spray_is_dropped_or_meshed_as_spheres_of_its_volume() {
    use sphwater::surface::spray::Spray;
    let mut x = sphere(8.0 * D, Vec3::zeros());
    x.push(Vec3::new(20.0 * D, 0.0, 0.0));
    x.push(Vec3::new(0.0, 20.0 * D, 0.0));
    x.push(Vec3::new(0.0, -20.0 * D, 0.0));
    x.push(Vec3::new(0.0, 0.0, 20.0 * D));
    x.push(Vec3::new(0.0, 0.0, 21.5 * D));
    let mut p = SurfaceParams::for_spacing(D);
    p.spray = Spray::Drop { min_neighbours: 6 };
    let (dropped, sd) = run(&x, &p);
    p.spray = Spray::Spheres {
        min_neighbours: 6,
        subdivisions: 1,
    };
    let (spheres, ss) = run(&x, &p);
    let (td, ts) = (topology(&dropped), topology(&spheres));
    let d3 = (D as f64).powi(3);
    let extra = (ts.volume - td.volume) / d3;
    println!(
        "sphere of {} particles + 5 far away: spray {} / {} (expected 5); drop: {} piece(s) \
         (expected 1); spheres: {} pieces (expected 6), {} triangles more (expected 5 × 80), \
         volume more by {extra:.5} d³ (expected 5)",
        x.len() - 5,
        sd.spray_particles,
        ss.spray_particles,
        td.components,
        ts.components,
        spheres.triangles.len() - dropped.triangles.len()
    );
    assert_eq!((sd.spray_particles, ss.spray_particles), (5, 5));
    assert_eq!(td.components, 1);
    assert_eq!(ts.components, 6);
    assert_eq!(spheres.triangles.len() - dropped.triangles.len(), 400);
    assert!(ts.closed && ts.manifold && ts.oriented);
    assert!((extra - 5.0).abs() < 5e-4);
    assert_eq!(spheres.normals.len(), spheres.vertices.len());
}
