//! Lab notes: the cell grid finds exactly the neighbours a brute-force O(N²) search finds,
//! for radii below, at and above the cell size, and its counting sort is a stable permutation.

use sphwater::math::{Real, Vec3};
use sphwater::neighbors::{brute_force_neighbors, CellGrid};
use sphwater::particles::permute;

/// A deterministic pseudo-random cloud (xorshift), with some points outside the box.
fn cloud(n: usize) -> Vec<Vec3> {
    let mut s: u64 = 0x9E3779B97F4A7C15;
    let mut r = || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as Real / (1u64 << 53) as Real
    };
    (0..n)
        .map(|_| Vec3::new(r() * 1.2 - 0.1, r() * 0.5, r() * 0.3))
        .collect()
}

#[test]
fn grid_matches_brute_force() {
    let pts = cloud(3000);
    for (cell, radius) in [(0.05, 0.05), (0.05, 0.03), (0.04, 0.09)] {
        let mut grid = CellGrid::new(Vec3::zeros(), Vec3::new(1.0, 0.5, 0.3), cell);
        let mut perm = Vec::new();
        grid.sort(&pts, &mut perm);
        let mut sorted = pts.clone();
        let mut buf = Vec::new();
        permute(&perm, &mut sorted, &mut buf);
        let mut total = 0;
        for q in cloud(200) {
            let mut got: Vec<u32> = Vec::new();
            grid.for_each_neighbor(&sorted, &q, radius, |j, d, d2| {
                assert!((d.norm_squared() - d2).abs() < 1e-6);
                got.push(perm[j]);
            });
            got.sort();
            let want: Vec<u32> = brute_force_neighbors(&pts, &q, radius)
                .into_iter()
                .map(|j| j as u32)
                .collect();
            assert_eq!(got, want, "cell {cell}, radius {radius}, query {q:?}");
            total += want.len();
        }
        println!(
            "cell {cell} m, radius {radius} m: {total} neighbour pairs, identical to brute force"
        );
        assert!(total > 100);
    }
}

#[test]
fn counting_sort_is_a_stable_permutation_in_cell_order() {
    let pts = cloud(5000);
    let mut grid = CellGrid::new(Vec3::zeros(), Vec3::new(1.0, 0.5, 0.3), 0.07);
    let mut perm = Vec::new();
    grid.sort(&pts, &mut perm);
    let mut seen = vec![false; pts.len()];
    for &p in &perm {
        assert!(!seen[p as usize]);
        seen[p as usize] = true;
    }
    for w in perm.windows(2) {
        let (a, b) = (
            grid.cell_index(&pts[w[0] as usize]),
            grid.cell_index(&pts[w[1] as usize]),
        );
        assert!(
            a < b || (a == b && w[0] < w[1]),
            "not sorted by (cell, original index)"
        );
    }
}

#[test]
fn the_vectorised_gather_files_the_same_neighbours_in_the_same_order() {
    // rows of every length modulo the four lanes, the query itself left out, and a query
    // point that is not a particle
    // (and, in the last two, a clump whose rows hold over 64 candidates, the sparse layout)
    use sphwater::neighbors::{Gathered, SoaPositions};
    let mut clumped = cloud(4000);
    clumped.extend(
        cloud(1500)
            .iter()
            .map(|p| Vec3::new(0.4, 0.2, 0.1) + p * 0.03),
    );
    for (pts, cell, radius, sparse) in [
        (cloud(4000), 0.05, 0.05, false),
        (cloud(4000), 0.025, 0.05, false),
        (cloud(4000), 0.04, 0.09, false),
        (clumped.clone(), 0.025, 0.05, false),
        (clumped, 0.025, 0.05, true),
    ] {
        let mut grid = CellGrid::new(Vec3::zeros(), Vec3::new(1.0, 0.5, 0.3), cell);
        if sparse {
            grid = grid.with_dense_budget(0, 0);
        }
        let mut perm = Vec::new();
        grid.sort(&pts, &mut perm);
        let mut sorted = pts.clone();
        permute(&perm, &mut sorted, &mut Vec::new());
        let mut soa = SoaPositions::default();
        soa.update(&sorted);
        assert_eq!(grid.is_sparse(), sparse);
        let mut out = Gathered::default();
        let (mut pairs, mut queries) = (0, 0);
        for i in (0..sorted.len()).step_by(7) {
            for (q, skip) in [
                (sorted[i], i),
                (sorted[i] + Vec3::repeat(0.003), usize::MAX),
            ] {
                let mut want = Vec::new();
                grid.for_each_neighbor(&sorted, &q, radius, |j, _, _| {
                    if j != skip {
                        want.push(j as u32)
                    }
                });
                grid.gather_neighbors(&soa, &q, radius, skip, &mut out);
                assert_eq!(
                    &out.j[..out.len],
                    &want[..],
                    "query {i}, cell {cell}, sparse {sparse}"
                );
                pairs += want.len();
                queries += 1;
            }
        }
        println!(
            "cell {cell}, radius {radius}, {} particles, sparse {sparse}: {queries} queries, \
             {pairs} neighbours, all equal",
            sorted.len()
        );
    }
}

#[test]
fn the_reach_table_never_hides_a_neighbour() {
    // a hollow box of particles (walls) queried from points inside and beyond it: where
    // the table says "nothing in reach", a brute-force search must find nothing
    let wall: Vec<Vec3> = cloud(6000)
        .into_iter()
        .enumerate()
        .map(|(k, p)| {
            // the six faces of a box 1 × 0.5 × 0.3, 0.02 thick
            let t = 0.02 * (p.x + 0.1) / 1.2;
            let (u, v) = (p.y / 0.5, p.z / 0.3);
            match k % 6 {
                0 => Vec3::new(t, 0.5 * u, 0.3 * v),
                1 => Vec3::new(1.0 - t, 0.5 * u, 0.3 * v),
                2 => Vec3::new(u, t, 0.3 * v),
                3 => Vec3::new(u, 0.5 - t, 0.3 * v),
                4 => Vec3::new(u, 0.5 * v, t),
                _ => Vec3::new(u, 0.5 * v, 0.3 - t),
            }
        })
        .collect();
    let radius = 0.05;
    let mut grid = CellGrid::around(&wall, 0.5 * radius);
    let mut perm = Vec::new();
    grid.sort(&wall, &mut perm);
    let mut sorted = wall.clone();
    permute(&perm, &mut sorted, &mut Vec::new());
    grid.build_reach(radius);
    let (mut skipped, mut queried) = (0, 0);
    for q in cloud(20_000) {
        let q = Vec3::new(q.x * 1.1 - 0.05, q.y * 1.2 - 0.05, q.z * 1.3 - 0.05);
        if grid.may_reach(&q, radius) {
            queried += 1;
        } else {
            skipped += 1;
            let found = brute_force_neighbors(&sorted, &q, radius);
            assert!(
                found.is_empty(),
                "{q:?}: the table hid {} neighbours",
                found.len()
            );
        }
        // a larger radius than the table's is always queried
        assert!(grid.may_reach(&q, 1.5 * radius));
    }
    println!("{skipped} queries spared, {queried} made; none of the spared had a neighbour");
    assert!(skipped > 1_000, "the table should spare the far queries");
    // a re-sort drops the table
    grid.sort(&sorted, &mut perm);
    assert!(grid.may_reach(&Vec3::repeat(10.0), radius));
}
