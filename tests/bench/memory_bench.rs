//! Benchmarks of issue 28's out-of-memory work, side by side in one process:
//!
//! * `vtu FOLDER [REPEATS [KEEP_DIR]]`: the particle frame of a time folder's `lagrangian/water`, written
//!   by the streaming writer (`sphwater::io::vtk`) and by the `vtkio` path it replaced (the
//!   model built in memory, as `src/io/vtk.rs` did before), alternated; wall time and the peak
//!   of the heap above what the particles hold (a counting allocator), and a check that both
//!   files read back (vtkio) to the same arrays.
//! * `alloc [N]`: the cost of the out-of-memory backstop on the success path: `N` allocations
//!   and frees of small and large sizes through `System` and through `Backstop`, alternated.
//!
//! `cargo run --release --example memory_bench -- vtu cases/damBreak/0.3`

use sphwater::io::vtk::{write_particles_vtu, PointArray};
use sphwater::memory::Backstop;
use std::alloc::{GlobalAlloc, Layout, System};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

/// The system allocator, counting the bytes live and their peak.
struct Counting;

static LIVE: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);

fn grew(n: usize) {
    let now = LIVE.fetch_add(n, Ordering::Relaxed) + n;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        grew(l.size());
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        grew(l.size());
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        LIVE.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        if n > l.size() {
            grew(n - l.size());
        } else {
            LIVE.fetch_sub(l.size() - n, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Runs `f` and returns (its seconds, the heap's peak above the bytes live before it).
fn measured(f: impl FnOnce()) -> (f64, usize) {
    let base = LIVE.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    let t = Instant::now();
    f();
    (
        t.elapsed().as_secs_f64(),
        PEAK.load(Ordering::Relaxed) - base,
    )
}

/// The writer this replaced: vtkio's model of the frame, its XML in memory, then the file.
fn vtkio_frame(path: &Path, ps: &sphwater::particles::ParticleSet) {
    use vtkio::model::*;
    let flat = |v: &[sphwater::math::Vec3]| -> Vec<f32> {
        v.iter().flat_map(|p| [p.x, p.y, p.z]).collect()
    };
    let n = ps.x.len() as u64;
    let piece = UnstructuredGridPiece {
        points: flat(&ps.x).into(),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity: (0..n).collect(),
                offsets: (1..=n).collect(),
            },
            types: vec![CellType::Vertex; ps.x.len()],
        },
        data: Attributes {
            point: vec![
                Attribute::generic("U", 3).with_data(flat(&ps.v)),
                Attribute::scalars("rho", 1).with_data(ps.rho.clone()),
                Attribute::scalars("p", 1).with_data(ps.p.clone()),
                Attribute::scalars("origId", 1)
                    .with_data(ps.id.iter().map(|&i| i as i32).collect::<Vec<_>>()),
            ],
            cell: Vec::new(),
        },
    };
    let vtk = Vtk {
        version: Version::new_xml(1, 0),
        byte_order: ByteOrder::LittleEndian,
        title: String::new(),
        file_path: None,
        data: DataSet::inline(piece),
    };
    let file = vtk
        .try_into_xml_format(vtkio::xml::Compressor::ZLib, 1)
        .unwrap();
    let mut bytes = Vec::new();
    file.write(&mut bytes).unwrap();
    sphwater::io::write_atomic(path, &bytes).unwrap();
}

fn streamed_frame(path: &Path, ps: &sphwater::particles::ParticleSet) {
    let arrays = [
        PointArray::Vector("U", &ps.v),
        PointArray::Scalar("rho", &ps.rho),
        PointArray::Scalar("p", &ps.p),
        PointArray::Ids("origId", &ps.id),
    ];
    write_particles_vtu(path, &ps.x, &arrays).unwrap();
}

/// The point arrays and points of a `.vtu` as read back by vtkio, as f64.
fn arrays_of(path: &Path) -> Vec<(String, Vec<f64>)> {
    use vtkio::model::*;
    let vtk = Vtk::import(path).unwrap();
    let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else {
        panic!("{}: not an unstructured grid", path.display())
    };
    let p = pieces[0].load_piece_data(None).unwrap();
    let mut out = vec![("Points".to_string(), p.points.cast_into::<f64>().unwrap())];
    for a in &p.data.point {
        if let Attribute::DataArray(d) = a {
            out.push((d.name.clone(), d.data.cast_into::<f64>().unwrap()));
        }
    }
    out
}

fn vtu(folder: &Path, repeats: usize, keep: Option<&Path>) {
    let (ps, t, _) = sphwater::io::time_folder::read_state(folder, "water").unwrap();
    let n = ps.len();
    let held = LIVE.load(Ordering::Relaxed);
    println!(
        "frame: {} (t = {t} s), {n} particles, {:.1} MiB on the heap ({:.0} B/particle), {} threads",
        folder.display(),
        held as f64 / 1048576.0,
        held as f64 / n as f64,
        rayon::current_num_threads()
    );
    let dir = tempfile::tempdir().unwrap();
    let out = keep.unwrap_or(dir.path());
    let (a, b) = (out.join("streamed.vtu"), out.join("vtkio.vtu"));
    let mut rows = Vec::new();
    for r in 0..repeats {
        let s = measured(|| streamed_frame(&a, &ps));
        let v = measured(|| vtkio_frame(&b, &ps));
        println!(
            "  round {r}: streamed {:.3} s, peak {:.1} MiB | vtkio {:.3} s, peak {:.1} MiB",
            s.0,
            s.1 as f64 / 1048576.0,
            v.0,
            v.1 as f64 / 1048576.0
        );
        rows.push((s, v));
    }
    let median = |mut x: Vec<f64>| {
        x.sort_by(f64::total_cmp);
        x[x.len() / 2]
    };
    let (ts, tv) = (
        median(rows.iter().map(|r| r.0 .0).collect()),
        median(rows.iter().map(|r| r.1 .0).collect()),
    );
    let (ms, mv) = (
        rows.iter().map(|r| r.0 .1).max().unwrap_or(0),
        rows.iter().map(|r| r.1 .1).max().unwrap_or(0),
    );
    let size = |p: &PathBuf| std::fs::metadata(p).unwrap().len() as f64 / 1048576.0;
    println!(
        "median of {repeats}: streamed {ts:.3} s ({:.1} M particles/s), vtkio {tv:.3} s: {:.2}x",
        n as f64 / ts / 1e6,
        tv / ts
    );
    println!(
        "peak heap: streamed {:.2} MiB ({:.1} B/particle), vtkio {:.1} MiB ({:.1} B/particle)",
        ms as f64 / 1048576.0,
        ms as f64 / n as f64,
        mv as f64 / 1048576.0,
        mv as f64 / n as f64
    );
    println!(
        "file: streamed {:.2} MiB, vtkio {:.2} MiB",
        size(&a),
        size(&b)
    );
    let (x, y) = (arrays_of(&a), arrays_of(&b));
    assert_eq!(x.len(), y.len(), "the same arrays");
    for ((na, va), (nb, vb)) in x.iter().zip(&y) {
        assert_eq!(na, nb);
        assert!(va == vb, "{na}: the values differ");
    }
    println!(
        "read back (vtkio): the same {} arrays, the same values",
        x.len()
    );
}

/// `n` allocations and frees of `layout` through `a`, in ns per pair. Not inlined, and one copy
/// per allocator, so that an instruction profile (`valgrind --tool=callgrind`) shows the
/// backstop's own instructions as the difference of the two copies' costs.
#[inline(never)]
fn pairs<A: GlobalAlloc>(a: &A, n: usize, layout: Layout) -> f64 {
    let t = Instant::now();
    for _ in 0..n {
        // SAFETY: a fresh block of `layout`, freed at once
        unsafe {
            let p = a.alloc(layout);
            std::hint::black_box(p);
            a.dealloc(p, layout);
        }
    }
    t.elapsed().as_secs_f64() / n as f64 * 1e9
}

fn alloc(n: usize) {
    let backstop = Backstop::new("memory_bench");
    let sizes = [24usize, 256, 4096, 1 << 20];
    for round in 0..3 {
        for &size in &sizes {
            let layout = Layout::from_size_align(size, 8).unwrap();
            let (s, b) = (pairs(&System, n, layout), pairs(&backstop, n, layout));
            println!(
                "round {round}, {size:>8} bytes: System {s:6.1} ns, Backstop {b:6.1} ns per alloc+free ({:+.1} %)",
                100.0 * (b - s) / s
            );
        }
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("vtu") => {
            let folder = PathBuf::from(args.get(1).expect("vtu FOLDER [REPEATS]"));
            let repeats = args.get(2).and_then(|r| r.parse().ok()).unwrap_or(5);
            let keep = args.get(3).map(PathBuf::from);
            vtu(&folder, repeats, keep.as_deref());
        }
        Some("alloc") => alloc(
            args.get(1)
                .and_then(|r| r.parse().ok())
                .unwrap_or(2_000_000),
        ),
        _ => eprintln!("usage: memory_bench vtu FOLDER [REPEATS [KEEP_DIR]] | alloc [N]"),
    }
}
