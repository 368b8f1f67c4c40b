//! Lab notes: every kernel set is normalised (∫W dV = 1), its gradient is the derivative of
//! the kernel it comes from, it is antisymmetric, and its Laplacians agree with finite
//! differences. One helper checks them all.

use sphwater::kernel::{CubicSpline, KernelSet, Muller2003, WendlandC2};
use sphwater::math::{Real, Vec3};

/// 4π ∫ r² f(r) dr over [0, h] by the composite Simpson rule in f64.
fn radial_integral(h: f64, f: impl Fn(f64) -> f64) -> f64 {
    let n = 20_000;
    let dr = h / n as f64;
    let mut s = 0.0;
    for k in 0..=n {
        let r = k as f64 * dr;
        let w = if k == 0 || k == n {
            1.0
        } else if k % 2 == 1 {
            4.0
        } else {
            2.0
        };
        s += w * r * r * f(r);
    }
    4.0 * std::f64::consts::PI * s * dr / 3.0
}

fn check_kernel<K: KernelSet>() {
    let h: Real = 0.1;
    let k = K::new(h);
    println!("--- kernel {} (h = {h} m)", K::NAME);

    // 1. normalisation of W and of the kernel behind ∇W (and the viscosity kernel if exact)
    let int_w = radial_integral(h as f64, |r| k.w((r * r) as Real) as f64);
    println!("∫W dV          = {int_w:.6} (expected 1 ± 1e-4)");
    assert!((int_w - 1.0).abs() < 1e-4, "{}: ∫W = {int_w}", K::NAME);
    let int_g = radial_integral(h as f64, |r| k.grad_profile(r as Real) as f64);
    println!("∫W_grad dV     = {int_g:.6} (expected 1 ± 1e-4)");
    assert!((int_g - 1.0).abs() < 1e-4);
    if k.lap_profile(0.5 * h).is_some() {
        let int_l = radial_integral(h as f64, |r| {
            k.lap_profile(r.max(1e-9) as Real).unwrap() as f64
        });
        println!("∫W_visc dV     = {int_l:.5} (expected 1 ± 2e-3, integrable 1/r singularity)");
        assert!((int_l - 1.0).abs() < 2e-3);
    }

    // 2. gradient = −d/dr of the gradient kernel along r̂, antisymmetric; and zero at/after h
    let dirs = [
        Vec3::new(1.0, 0.0, 0.0),
        Vec3::new(0.3, -0.5, 0.8).normalize(),
    ];
    let mut worst: f64 = 0.0;
    for q in [0.1, 0.3, 0.45, 0.55, 0.7, 0.9] {
        let r = q * h;
        for d in &dirs {
            let g = k.grad_w(d * r, r);
            let e = 1e-3 * h as f64;
            let fd = (k.grad_profile((r as f64 + e) as Real) as f64
                - k.grad_profile((r as f64 - e) as Real) as f64)
                / (2.0 * e);
            let expect = d.map(|c| c as f64) * fd;
            let err = (g.map(|c| c as f64) - expect).norm() / expect.norm().max(1e-12);
            worst = worst.max(err);
            let g_neg = k.grad_w(-d * r, r);
            assert!(
                (g + g_neg).norm() <= 1e-6 * g.norm(),
                "∇W not antisymmetric"
            );
        }
        // W is radial: same value along every direction; dw_dr matches FD of w
        let e = 1e-3 * h;
        let fd_w = (k.w((r + e) * (r + e)) - k.w((r - e) * (r - e))) / (2.0 * e);
        assert!(
            (k.dw_dr(r) - fd_w).abs() <= 2e-3 * fd_w.abs().max(1.0),
            "dW/dr at q={q}: {} vs FD {fd_w}",
            k.dw_dr(r)
        );
        // Laplacian of W: W'' + 2W'/r by finite differences
        let wp = |s: Real| k.dw_dr(s);
        let lap_fd = (wp(r + e) - wp(r - e)) / (2.0 * e) + 2.0 * wp(r) / r;
        let lap = k.lap_value(r);
        assert!(
            (lap - lap_fd).abs() <= 5e-3 * lap_fd.abs().max(k.w(0.0) / (h * h)),
            "∇²W at q={q}: {lap} vs FD {lap_fd}"
        );
        assert!(k.lap_w(r) >= 0.0, "viscosity Laplacian must be positive");
    }
    println!("max relative error of ∇W vs finite differences = {worst:.2e} (tolerance 1e-3)");
    assert!(worst < 1e-3);
    for r in [h, 1.01 * h, 2.0 * h] {
        assert_eq!(k.w(r * r), 0.0);
        assert_eq!(k.grad_w(Vec3::new(r, 0.0, 0.0), r), Vec3::zeros());
        assert_eq!(k.lap_w(r), 0.0);
    }
}

#[test]
fn muller2003_poly6_spiky_viscosity() {
    check_kernel::<Muller2003>();
    // the viscosity kernel's Laplacian is that of its profile: check at q = 0.5 by FD
    let h = 0.1;
    let k = Muller2003::new(h);
    let f = |r: f64| k.lap_profile(r as Real).unwrap() as f64;
    let (r, e) = (0.05f64, 1e-4f64);
    let d1 = |r: f64| (f(r + e) - f(r - e)) / (2.0 * e);
    let lap_fd = (d1(r + e) - d1(r - e)) / (2.0 * e) + 2.0 * d1(r) / r;
    println!(
        "viscosity kernel ∇² at r = h/2: {} vs FD {lap_fd:.3}",
        k.lap_w(r as Real)
    );
    assert!((k.lap_w(r as Real) as f64 - lap_fd).abs() < 1e-2 * lap_fd.abs());
}

#[test]
fn cubic_spline() {
    check_kernel::<CubicSpline>();
}

#[test]
fn wendland_c2() {
    check_kernel::<WendlandC2>();
}

/// The four-lane kernel functions of the vectorised pair loops give, lane for lane, the bits
/// of the scalar ones (inside the support, at its edge, beyond it).
fn check_lanes<K: KernelSet>() {
    use sphwater::math::Lanes;
    let h: Real = 0.012;
    let k = K::new(h);
    let mut checked = 0;
    for s in 0..200 {
        let r: [Real; 4] = [0, 1, 2, 3].map(|q| h * (0.013 + (4 * s + q) as Real * 0.00141));
        let r2 = r.map(|r| r * r);
        let inv_r = r.map(|r| 1.0 / r);
        let w = k.w_lanes(Lanes::from(r2)).to_array();
        let g = k
            .grad_scale_lanes(Lanes::from(r), Lanes::from(inv_r))
            .to_array();
        for q in 0..4 {
            assert_eq!(
                w[q].to_bits(),
                k.w(r2[q]).to_bits(),
                "{} w at r = {}",
                K::NAME,
                r[q]
            );
            assert_eq!(
                g[q].to_bits(),
                k.grad_scale(r[q], inv_r[q]).to_bits(),
                "{} grad_scale at r = {}",
                K::NAME,
                r[q]
            );
            checked += 1;
        }
    }
    println!(
        "{}: {checked} distances up to 1.14 h, lanes == scalar bit for bit",
        K::NAME
    );
}

#[test]
fn four_lane_kernels_equal_the_scalar_ones() {
    check_lanes::<Muller2003>();
    check_lanes::<CubicSpline>();
    check_lanes::<WendlandC2>();
}

#[test]
fn transposed_loads_give_each_neighbours_components() {
    // `vec3_lanes` reads four vectors with one 16-byte load each and a transpose: every lane
    // must hold exactly its vector's x, y, z, for any four indices but the last vector's
    use sphwater::math::{flat, vec3_lanes, Vec3};
    let v: Vec<Vec3> = (0..50)
        .map(|k| Vec3::new(k as f32 + 0.25, -(k as f32) * 1.5, 1e-3 * k as f32))
        .collect();
    let mut checked = 0;
    for a in 0..48 {
        let j = [a, 48 - a, (a * 7) % 49, (a * 13 + 5) % 49];
        let [x, y, z] = vec3_lanes(flat(&v), j);
        for q in 0..4 {
            assert_eq!(
                [x.to_array()[q], y.to_array()[q], z.to_array()[q]],
                [v[j[q]].x, v[j[q]].y, v[j[q]].z],
                "indices {j:?}, lane {q}"
            );
            checked += 1;
        }
    }
    // the last vector has no fourth float after it: refused, not read past the end
    let last = std::panic::catch_unwind(|| vec3_lanes(flat(&v), [0, 1, 2, 49]));
    assert!(last.is_err(), "the last vector must be refused");
    println!("{checked} lanes equal their vectors' components; the last vector refused");
}
