//! Loading speed (issue 9: "loading a 1M-face OBJ or PLY takes <= 1 s"): writes one ~1M-face
//! mesh (a bumpy grid of `n x n` quads, two triangles each) as OBJ, binary PLY, ASCII PLY, OFF
//! and binary STL into a folder, then times, best of `--repeat` runs each:
//! * `read`: [`harmseg::io::read_mesh`], the parse alone (file read included);
//! * `load`: [`Mesh::load`], the parse and the default repair (weld, checks, maps, topology).
//!
//! ```text
//! cargo run --release -p harmseg --example load_timing -- [--n 708] [--dir /tmp/harmseg-load] [--repeat 3]
//! ```
//! `--n 708` gives 2 x 708^2 = 1,002,528 triangles on 502,681 vertices. Coordinates are written
//! with 6 decimals in the text formats, as exporters do; PLY binary stores `float` x, y, z and
//! `uchar int` lists, the most common layout.

use harmseg::io::read_mesh;
use harmseg::Mesh;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter().position(|a| a == name).and_then(|i| args.get(i + 1).cloned())
}

fn grid(n: usize) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
    let mut v = Vec::with_capacity((n + 1) * (n + 1));
    for j in 0..=n {
        for i in 0..=n {
            let (x, y) = (i as f32 / n as f32, j as f32 / n as f32);
            let z = 0.05 * (7.0 * x).sin() * (5.0 * y).cos();
            v.push([x, y, z]);
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut f = Vec::with_capacity(2 * n * n);
    for j in 0..n {
        for i in 0..n {
            f.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            f.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    (v, f)
}

fn create(path: &Path) -> BufWriter<std::fs::File> {
    BufWriter::with_capacity(1 << 20, std::fs::File::create(path).expect("create the file"))
}

fn write_obj(path: &Path, v: &[[f32; 3]], f: &[[u32; 3]]) -> std::io::Result<()> {
    let mut w = create(path);
    writeln!(w, "# load_timing grid\no grid")?;
    for p in v {
        writeln!(w, "v {:.6} {:.6} {:.6}", p[0], p[1], p[2])?;
    }
    for t in f {
        writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
    }
    w.flush()
}

fn write_off(path: &Path, v: &[[f32; 3]], f: &[[u32; 3]]) -> std::io::Result<()> {
    let mut w = create(path);
    writeln!(w, "OFF\n{} {} 0", v.len(), f.len())?;
    for p in v {
        writeln!(w, "{:.6} {:.6} {:.6}", p[0], p[1], p[2])?;
    }
    for t in f {
        writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
    }
    w.flush()
}

fn write_ply(path: &Path, v: &[[f32; 3]], f: &[[u32; 3]], binary: bool) -> std::io::Result<()> {
    let mut w = create(path);
    let format = if binary { "binary_little_endian" } else { "ascii" };
    write!(
        w,
        "ply\nformat {format} 1.0\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nelement face {}\nproperty list uchar int vertex_indices\nend_header\n",
        v.len(),
        f.len()
    )?;
    if binary {
        for p in v {
            for c in p {
                w.write_all(&c.to_le_bytes())?;
            }
        }
        for t in f {
            w.write_all(&[3])?;
            for &i in t {
                w.write_all(&(i as i32).to_le_bytes())?;
            }
        }
    } else {
        for p in v {
            writeln!(w, "{:.6} {:.6} {:.6}", p[0], p[1], p[2])?;
        }
        for t in f {
            writeln!(w, "3 {} {} {}", t[0], t[1], t[2])?;
        }
    }
    w.flush()
}

fn write_stl(path: &Path, v: &[[f32; 3]], f: &[[u32; 3]]) -> std::io::Result<()> {
    let mut w = create(path);
    w.write_all(&[b' '; 80])?;
    w.write_all(&(f.len() as u32).to_le_bytes())?;
    for t in f {
        w.write_all(&[0u8; 12])?;
        for &i in t {
            for c in v[i as usize] {
                w.write_all(&c.to_le_bytes())?;
            }
        }
        w.write_all(&[0, 0])?;
    }
    w.flush()
}

/// This thread's CPU time (Linux `/proc/thread-self/schedstat`), which a busy machine inflates
/// less than the wall clock; zero elsewhere.
fn thread_cpu() -> Duration {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next().and_then(|x| x.parse::<u64>().ok()))
        .map_or(Duration::ZERO, Duration::from_nanos)
}

/// Best of `repeat` runs: (wall, CPU of this thread). The load is single-threaded.
fn best(repeat: usize, mut f: impl FnMut()) -> (Duration, Duration) {
    let mut out = (Duration::MAX, Duration::MAX);
    for _ in 0..repeat {
        let (t, c) = (Instant::now(), thread_cpu());
        f();
        out = (out.0.min(t.elapsed()), out.1.min(thread_cpu() - c));
    }
    out
}

fn secs((wall, cpu): (Duration, Duration)) -> String {
    format!("{:.3} s ({:.3} s CPU)", wall.as_secs_f64(), cpu.as_secs_f64())
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: usize = arg(&args, "--n").and_then(|s| s.parse().ok()).unwrap_or(708);
    let repeat: usize = arg(&args, "--repeat").and_then(|s| s.parse().ok()).unwrap_or(3).max(1);
    let dir = PathBuf::from(arg(&args, "--dir").unwrap_or_else(|| "/tmp/harmseg-load".into()));
    std::fs::create_dir_all(&dir).expect("create the folder");
    let (v, f) = grid(n);
    println!("mesh: {} vertices, {} triangles (grid n = {n}); best of {repeat}", v.len(), f.len());
    let files: Vec<(&str, PathBuf)> = vec![
        ("OBJ", dir.join("grid.obj")),
        ("PLY binary", dir.join("grid_bin.ply")),
        ("PLY ASCII", dir.join("grid_ascii.ply")),
        ("OFF", dir.join("grid.off")),
        ("STL binary", dir.join("grid.stl")),
    ];
    for (name, path) in &files {
        let r = match *name {
            "OBJ" => write_obj(path, &v, &f),
            "PLY binary" => write_ply(path, &v, &f, true),
            "PLY ASCII" => write_ply(path, &v, &f, false),
            "OFF" => write_off(path, &v, &f),
            _ => write_stl(path, &v, &f),
        };
        r.expect("write the mesh");
    }
    println!("| format | file size | read_mesh (parse) | Mesh::load (parse + repair) | repair alone | repairs |");
    println!("|---|---:|---:|---:|---:|---|");
    for (name, path) in &files {
        let size = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
        let mut faces = 0;
        let read = best(repeat, || {
            let (_, fs) = read_mesh(path).expect("read");
            faces = fs.len();
        });
        assert_eq!(faces, f.len(), "{name}: triangles read");
        let mut report = String::new();
        let load = best(repeat, || {
            let m = Mesh::load(path).expect("load");
            report = m.repairs().to_string();
        });
        let (vv, ff) = read_mesh(path).expect("read");
        let repair = best(repeat, || {
            Mesh::from_arrays(vv.clone(), ff.clone(), &harmseg::LoadOptions::default()).expect("repair");
        });
        println!("| {name} | {:.1} MB | {} | {} | {} | {report} |", size as f64 / 1e6, secs(read), secs(load), secs(repair));
    }
}
