//! Property tests for every reader (issue 9 item 4): OBJ, OFF, PLY (ASCII, binary little- and
//! big-endian), STL (ASCII and binary), glTF (JSON with an embedded buffer) and GLB, `.seg` and
//! session JSON.
//!
//! Each input is fed to the reader on a thread of its own, under three watches:
//! * **no panic**: a panic on the reader's thread fails the case;
//! * **no hang**: a reader that has not answered within [`HANG_LIMIT`] fails the case;
//! * **no allocation beyond what the file's size justifies**: this test binary's global allocator
//!   counts the bytes the reader's thread holds; their peak must stay under
//!   [`MEM_BASE`] + [`MEM_PER_BYTE`] x the file's size (a reader that trusts a declared count,
//!   `Vec::with_capacity(4_000_000_000)`, fails it by gigabytes), and any single request over
//!   [`MEM_REFUSE`] is refused outright so that the test fails instead of the machine swapping.
//!
//! and the answer must be `Ok` or a typed [`HarmsegError`] whose message names the file. A mesh a
//! reader returns is also handed to the repair ([`Mesh::from_arrays`], default, strict and without
//! welding), which must give a mesh or [`HarmsegError::InvalidMesh`].
//!
//! Inputs: random bytes, random bytes after a format's magic, token soups of each text format,
//! valid files of random meshes (checked to read back exactly), those files truncated and
//! mutated (bit flips, byte edits, insertions, deletions, numbers replaced by huge, negative or
//! non-finite ones, u32 fields overwritten), and headers that declare huge counts.
//!
//! The runs are deterministic (a fixed seed per test, no failure persistence) and bounded: see
//! [`CASES`]. `HARMSEG_PROP_CASES` multiplies the case counts for a longer local run.

use harmseg::io::{read_mesh, read_seg};
use harmseg::session::{Session, SessionParams};
use harmseg::{Boundary, HarmsegError, LoadOptions, Mesh, Params};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::io::Write as _;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc;
use std::time::{Duration, Instant};

// ---------------------------------------------------------------------------------------------
// The watches: a per-thread allocation counter, a thread per case, a time limit
// ---------------------------------------------------------------------------------------------

/// A reader that has not answered by then hangs.
const HANG_LIMIT: Duration = Duration::from_secs(20);
/// Peak bytes a reader may hold: a floor for the small files ...
const MEM_BASE: isize = 4 << 20;
/// ... plus this many bytes per byte of the file.
const MEM_PER_BYTE: isize = 96;
/// Peak bytes the repair may hold per file vertex and triangle (on top of [`MEM_BASE`]).
const MEM_PER_ELEMENT: isize = 2048;
/// A single request this large while a reader runs is refused (the reader then aborts the
/// test binary with "memory allocation failed", which fails the suite).
const MEM_REFUSE: usize = 1 << 30;

struct Counting;

thread_local! {
    static TRACK: Cell<bool> = const { Cell::new(false) };
    static LIVE: Cell<isize> = const { Cell::new(0) };
    static PEAK: Cell<isize> = const { Cell::new(0) };
}

fn tracking() -> bool {
    TRACK.try_with(Cell::get).unwrap_or(false)
}

fn note(delta: isize) {
    if tracking() {
        let _ = LIVE.try_with(|l| {
            let v = l.get() + delta;
            l.set(v);
            let _ = PEAK.try_with(|p| p.set(p.get().max(v)));
        });
    }
}

fn refuse(size: usize) -> bool {
    if size > MEM_REFUSE && tracking() {
        let _ = TRACK.try_with(|t| t.set(false));
        // Straight to the process's stderr: the test harness's capture is lost on the abort.
        let thread = std::thread::current();
        let _ = writeln!(std::io::stderr(), "prop_parsers: {} asked for {size} bytes at once: refused", thread.name().unwrap_or("?"));
        return true;
    }
    false
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if refuse(layout.size()) {
            return std::ptr::null_mut();
        }
        note(layout.size() as isize);
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        if refuse(layout.size()) {
            return std::ptr::null_mut();
        }
        note(layout.size() as isize);
        System.alloc_zeroed(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note(-(layout.size() as isize));
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if refuse(new_size) {
            return std::ptr::null_mut();
        }
        note(new_size as isize - layout.size() as isize);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Runs `f` on a thread of its own; returns its answer, the peak bytes it held, and its time.
/// Panics (failing the case) when `f` panics or takes longer than [`HANG_LIMIT`].
fn watched<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> (T, isize, Duration) {
    let (tx, rx) = mpsc::channel();
    let handle = std::thread::Builder::new()
        .name(format!("reader: {what}"))
        .spawn(move || {
            LIVE.with(|l| l.set(0));
            PEAK.with(|p| p.set(0));
            TRACK.with(|t| t.set(true));
            let t0 = Instant::now();
            let out = f();
            let elapsed = t0.elapsed();
            TRACK.with(|t| t.set(false));
            let peak = PEAK.with(Cell::get);
            let _ = tx.send((out, peak, elapsed));
        })
        .expect("spawn the reader's thread");
    match rx.recv_timeout(HANG_LIMIT) {
        Ok(answer) => {
            let _ = handle.join();
            answer
        }
        Err(mpsc::RecvTimeoutError::Timeout) => panic!("{what}: no answer after {HANG_LIMIT:?} (a hang)"),
        Err(mpsc::RecvTimeoutError::Disconnected) => {
            let _ = handle.join();
            panic!("{what}: the reader panicked (see its message above)")
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Formats and the one check every input goes through
// ---------------------------------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Fmt {
    Obj,
    Off,
    PlyAscii,
    PlyLe,
    PlyBe,
    StlAscii,
    StlBinary,
    Gltf,
    Glb,
    Seg,
    Session,
}

impl Fmt {
    fn ext(self) -> &'static str {
        match self {
            Fmt::Obj => "obj",
            Fmt::Off => "off",
            Fmt::PlyAscii | Fmt::PlyLe | Fmt::PlyBe => "ply",
            Fmt::StlAscii | Fmt::StlBinary => "stl",
            Fmt::Gltf => "gltf",
            Fmt::Glb => "glb",
            Fmt::Seg => "seg",
            Fmt::Session => "json",
        }
    }
}

/// What a reader gave back.
#[derive(Debug)]
enum Read {
    Mesh { n_vertices: usize, triangles: Vec<[usize; 3]>, vertices: Vec<[f64; 3]> },
    Labels(Vec<usize>),
    Session(Box<Session>),
}

static CASES_RUN: AtomicUsize = AtomicUsize::new(0);
static MAX_MS: AtomicUsize = AtomicUsize::new(0);

/// Every test's files live in one folder of this process, one file per test.
fn case_path(test: &str, fmt: Fmt) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("harmseg-prop-parsers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create the test folder");
    dir.join(format!("{test}.{}", fmt.ext()))
}

/// Feeds `bytes` to the reader of `fmt`, under the watches; returns what it read, or the error.
fn check(test: &str, fmt: Fmt, bytes: &[u8]) -> Result<Read, HarmsegError> {
    let path = case_path(test, fmt);
    std::fs::write(&path, bytes).expect("write the case's file");
    let len = bytes.len() as isize;
    let p = path.clone();
    let ((answer, repair_peak), peak, elapsed) = watched(test, move || {
        let read = match fmt {
            Fmt::Seg => read_seg(&p).map(Read::Labels),
            Fmt::Session => Session::load(&p).map(|s| Read::Session(Box::new(s))),
            _ => read_mesh(&p).map(|(v, f)| Read::Mesh { n_vertices: v.len(), triangles: f, vertices: v }),
        };
        // The read's peak, then the repair's on its own.
        let read_peak = PEAK.with(Cell::get);
        LIVE.with(|l| l.set(0));
        PEAK.with(|pk| pk.set(0));
        let mut repair_peak = 0;
        if let Ok(Read::Mesh { vertices, triangles, .. }) = &read {
            for opts in [LoadOptions::default(), LoadOptions::strict(), LoadOptions { strict: false, weld: false }] {
                match Mesh::from_arrays(vertices.clone(), triangles.clone(), &opts) {
                    Ok(m) => {
                        assert_eq!(m.n_file_faces(), triangles.len(), "the repaired mesh counts the file's triangles");
                        assert_eq!(m.labels_to_file(&vec![0; m.n_faces()]).len(), triangles.len());
                    }
                    Err(HarmsegError::InvalidMesh(msg)) => assert!(!msg.is_empty()),
                    Err(e) => panic!("the repair of a read mesh gave an error that is not InvalidMesh: {e:?}"),
                }
            }
            repair_peak = PEAK.with(Cell::get);
        }
        PEAK.with(|pk| pk.set(read_peak));
        (read, repair_peak)
    });
    CASES_RUN.fetch_add(1, Ordering::Relaxed);
    MAX_MS.fetch_max(elapsed.as_millis() as usize, Ordering::Relaxed);
    let limit = MEM_BASE + MEM_PER_BYTE * len;
    assert!(peak <= limit, "{test}: the reader held {peak} bytes for a file of {len} bytes (limit {limit})");
    if let Ok(Read::Mesh { n_vertices, triangles, .. }) = &answer {
        let limit = MEM_BASE + MEM_PER_ELEMENT * (*n_vertices + triangles.len()) as isize;
        assert!(repair_peak <= limit, "{test}: the repair held {repair_peak} bytes for {n_vertices} vertices and {} triangles", triangles.len());
    }
    if let Err(e) = &answer {
        let typed = match e {
            HarmsegError::Parse { path: ep, message } | HarmsegError::UnsupportedFormat { path: ep, message } => {
                ep == &path && !message.is_empty()
            }
            // A glTF may name a buffer file that does not exist (the error names that file).
            HarmsegError::Io { .. } => matches!(fmt, Fmt::Gltf | Fmt::Glb),
            _ => false,
        };
        assert!(typed, "{test}: an error of the wrong kind, or not naming the file: {e:?}");
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let names_it = e.to_string().contains(&name) || matches!(e, HarmsegError::Io { .. });
        assert!(names_it, "{test}: the message does not name the file: {e}");
    }
    answer
}

fn cases(n: u32) -> Config {
    let scale: u32 = std::env::var("HARMSEG_PROP_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(1);
    Config {
        cases: n * scale.max(1),
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(0x4a52_5345_4739), // "HARMSEG9"
        max_shrink_iters: 2000,
        ..Config::default()
    }
}

/// The case count of each property (there are 50 of them); the whole file runs in a few seconds.
const CASES: u32 = 192;

// ---------------------------------------------------------------------------------------------
// Valid files of random meshes
// ---------------------------------------------------------------------------------------------

/// A random polygon soup: vertices (some coincident: coordinates on a coarse grid, or any
/// finite double) and polygons of 3 to 6 vertex ids in range.
#[derive(Debug, Clone)]
struct Soup {
    v: Vec<[f64; 3]>,
    polys: Vec<Vec<usize>>,
}

impl Soup {
    fn triangles(&self) -> Vec<[usize; 3]> {
        self.polys.iter().flat_map(|p| (2..p.len()).map(move |k| [p[0], p[k - 1], p[k]])).collect()
    }
    fn v32(&self) -> Vec<[f32; 3]> {
        self.v.iter().map(|p| p.map(|c| c as f32)).collect()
    }
}

fn coord() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => (-4i32..=4).prop_map(|i| f64::from(i) * 0.5),
        2 => -1e3f64..1e3,
        // Any double that stays finite as an f32 (STL and glTF store f32).
        1 => (prop::num::f64::NORMAL | prop::num::f64::SUBNORMAL | prop::num::f64::ZERO).prop_map(|x| x.clamp(-1e30, 1e30)),
    ]
}

fn soup() -> impl Strategy<Value = Soup> {
    (3usize..24).prop_flat_map(|nv| {
        let v = prop::collection::vec([coord(), coord(), coord()], nv);
        let polys = prop::collection::vec(prop::collection::vec(0..nv, 3..7), 1..20);
        (v, polys).prop_map(|(v, polys)| Soup { v, polys })
    })
}

/// Switches of the writers: which optional parts of each format a file uses.
#[derive(Debug, Clone, Copy)]
struct Style {
    bits: u32,
}

impl Style {
    fn on(&self, k: u32) -> bool {
        self.bits >> k & 1 == 1
    }
}

fn style() -> impl Strategy<Value = Style> {
    any::<u32>().prop_map(|bits| Style { bits })
}

fn write_obj(s: &Soup, st: Style) -> Vec<u8> {
    let nl = if st.on(0) { "\r\n" } else { "\n" };
    let mut out = String::new();
    if st.on(1) {
        out.push_str(&format!("# written by prop_parsers{nl}mtllib missing.mtl{nl}"));
    }
    for (i, p) in s.v.iter().enumerate() {
        if st.on(2) && i % 3 == 0 {
            out.push_str(&format!("v {} {} {} 1.0{nl}", p[0], p[1], p[2]));
        } else {
            out.push_str(&format!("v {} {} {}{nl}", p[0], p[1], p[2]));
        }
        if st.on(3) {
            out.push_str(&format!("vt 0.{i} 0.5{nl}vn 0 0 1{nl}"));
        }
    }
    let nv = s.v.len() as i64;
    for (k, poly) in s.polys.iter().enumerate() {
        if st.on(4) && k % 4 == 0 {
            out.push_str(&format!("o part{k}{nl}"));
        }
        if st.on(5) && k % 3 == 1 {
            out.push_str(&format!("g group{k}{nl}usemtl m{k}{nl}s off{nl}"));
        }
        out.push('f');
        for (j, &i) in poly.iter().enumerate() {
            // All `v` lines come first: relative index -(nv - i) is vertex i.
            let idx = if st.on(6) && (j + k) % 2 == 0 { i as i64 - nv } else { i as i64 + 1 };
            match (st.on(3), st.on(7)) {
                (true, true) => out.push_str(&format!(" {idx}/{idx}/{idx}")),
                (true, false) => out.push_str(&format!(" {idx}//{idx}")),
                _ => out.push_str(&format!(" {idx}")),
            }
        }
        if st.on(8) {
            out.push_str(" # a comment");
        }
        out.push_str(nl);
        if st.on(9) && k == 0 {
            out.push_str(&format!("l 1 2{nl}p 1{nl}"));
        }
    }
    out.into_bytes()
}

fn write_off(s: &Soup, st: Style) -> Vec<u8> {
    let mut out = String::new();
    let colour = st.on(0);
    out.push_str(if colour { "COFF" } else { "OFF" });
    if st.on(1) {
        out.push_str(&format!(" {} {} 0\n", s.v.len(), s.polys.len()));
    } else {
        out.push_str("\n# a comment\n\n");
        out.push_str(&format!("{} {} {}\n", s.v.len(), s.polys.len(), 0));
    }
    for p in &s.v {
        out.push_str(&format!("{} {} {}", p[0], p[1], p[2]));
        out.push_str(if colour { " 255 0 0 255\n" } else { "\n" });
    }
    for poly in &s.polys {
        out.push_str(&poly.len().to_string());
        for i in poly {
            out.push_str(&format!(" {i}"));
        }
        out.push_str(if st.on(2) { " 0.5 0.5 0.5\n" } else { "\n" });
    }
    out.into_bytes()
}

#[derive(Clone, Copy, PartialEq)]
enum Enc {
    Ascii,
    Le,
    Be,
}

fn write_ply(s: &Soup, st: Style, enc: Enc) -> Vec<u8> {
    // Coordinates as double, or as float when the style says so (then the soup must be read
    // back as f32).
    let double = !st.on(0);
    let (count_t, index_t) = match st.bits >> 1 & 3 {
        0 => ("uchar", "int"),
        1 => ("uchar", "uint"),
        2 => ("int", "int"),
        _ => ("ushort", "ushort"),
    };
    let extra_vertex = st.on(3);
    let extra_face = st.on(4);
    let extra_element = st.on(5);
    let list_name = if st.on(6) { "vertex_index" } else { "vertex_indices" };
    let mut h = String::from("ply\n");
    h.push_str(match enc {
        Enc::Ascii => "format ascii 1.0\n",
        Enc::Le => "format binary_little_endian 1.0\n",
        Enc::Be => "format binary_big_endian 1.0\n",
    });
    h.push_str("comment written by prop_parsers\nobj_info random soup\n");
    if extra_element {
        h.push_str("element material 2\nproperty uchar ambient_red\nproperty float shine\n");
    }
    h.push_str(&format!("element vertex {}\n", s.v.len()));
    let ct = if double { "double" } else { "float" };
    if extra_vertex {
        h.push_str("property uchar red\n");
    }
    h.push_str(&format!("property {ct} x\nproperty {ct} y\nproperty {ct} z\n"));
    if extra_vertex {
        h.push_str("property float nx\nproperty list uchar float texcoord\n");
    }
    h.push_str(&format!("element face {}\n", s.polys.len()));
    if extra_face {
        h.push_str("property int flags\n");
    }
    h.push_str(&format!("property list {count_t} {index_t} {list_name}\n"));
    if extra_face {
        h.push_str("property uchar red\n");
    }
    h.push_str("end_header\n");
    let mut out = h.into_bytes();
    let num = |out: &mut Vec<u8>, t: &str, x: f64| match enc {
        Enc::Ascii => out.extend_from_slice(format!("{} ", if t == "float" { (x as f32).to_string() } else if t == "double" { x.to_string() } else { (x as i64).to_string() }).as_bytes()),
        _ => {
            let be = enc == Enc::Be;
            macro_rules! put {
                ($v:expr) => {
                    if be { out.extend_from_slice(&$v.to_be_bytes()) } else { out.extend_from_slice(&$v.to_le_bytes()) }
                };
            }
            match t {
                "uchar" => put!(x as u8),
                "ushort" => put!(x as u16),
                "int" => put!(x as i32),
                "uint" => put!(x as u32),
                "float" => put!(x as f32),
                _ => put!(x),
            }
        }
    };
    let eol = |out: &mut Vec<u8>| {
        if enc == Enc::Ascii {
            out.pop();
            out.push(b'\n');
        }
    };
    if extra_element {
        for k in 0..2 {
            num(&mut out, "uchar", 7.0 + f64::from(k));
            num(&mut out, "float", 0.25);
            eol(&mut out);
        }
    }
    for p in &s.v {
        if extra_vertex {
            num(&mut out, "uchar", 200.0);
        }
        for &c in p {
            num(&mut out, ct, c);
        }
        if extra_vertex {
            num(&mut out, "float", -0.5);
            num(&mut out, "uchar", 2.0);
            num(&mut out, "float", 0.125);
            num(&mut out, "float", 0.75);
        }
        eol(&mut out);
    }
    for poly in &s.polys {
        if extra_face {
            num(&mut out, "int", -3.0);
        }
        num(&mut out, count_t, poly.len() as f64);
        for &i in poly {
            num(&mut out, index_t, i as f64);
        }
        if extra_face {
            num(&mut out, "uchar", 9.0);
        }
        eol(&mut out);
    }
    out
}

/// Whether [`write_ply`] wrote the coordinates as `float`.
fn ply_is_float(st: Style) -> bool {
    st.on(0)
}

fn write_stl_ascii(s: &Soup, st: Style) -> Vec<u8> {
    let v = s.v32();
    let mut out = String::from(if st.on(0) { "solid\n" } else { "solid soup\n" });
    for t in s.triangles() {
        out.push_str("  facet normal 0 0 1\n    outer loop\n");
        for i in t {
            out.push_str(&format!("      vertex {:e} {:e} {:e}\n", v[i][0], v[i][1], v[i][2]));
        }
        out.push_str("    endloop\n  endfacet\n");
    }
    out.push_str(if st.on(0) { "endsolid\n" } else { "endsolid soup\n" });
    out.into_bytes()
}

fn write_stl_binary(s: &Soup, st: Style) -> Vec<u8> {
    let v = s.v32();
    let tris = s.triangles();
    let mut out = vec![b' '; 80];
    if st.on(0) {
        // Some exporters start the binary header with "solid".
        out[..11].copy_from_slice(b"solid fake ");
    }
    out.extend_from_slice(&(tris.len() as u32).to_le_bytes());
    for t in tris {
        for x in [0.0f32, 0.0, 1.0] {
            out.extend_from_slice(&x.to_le_bytes());
        }
        for i in t {
            for c in v[i] {
                out.extend_from_slice(&c.to_le_bytes());
            }
        }
        out.extend_from_slice(&[0, 0]);
    }
    out
}

/// A glTF document of the soup: one mesh of one triangle primitive (u8/u16/u32 indices, or none:
/// then the positions are the triangles' corners), on a node with a translation, possibly the
/// child of a node with a scale. Returns the JSON (with the buffer embedded as base64 when
/// `embed`) and the binary buffer.
fn gltf_parts(s: &Soup, st: Style, embed: bool) -> (String, Vec<u8>, Vec<[f64; 3]>, Vec<[usize; 3]>) {
    use base64::Engine as _;
    let tris = s.triangles();
    let indexed = !st.on(0);
    let (pos, idx): (Vec<[f32; 3]>, Vec<usize>) = if indexed {
        (s.v32(), tris.iter().flatten().copied().collect())
    } else {
        let v = s.v32();
        (tris.iter().flatten().map(|&i| v[i]).collect(), Vec::new())
    };
    let mut bin = Vec::new();
    for p in &pos {
        for c in p {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let pos_len = bin.len();
    let (ctype, isize_) = match st.bits >> 1 & 3 {
        0 if pos.len() <= 256 => (5121, 1),
        1 => (5123, 2),
        _ => (5125, 4),
    };
    for &i in &idx {
        match isize_ {
            1 => bin.push(i as u8),
            2 => bin.extend_from_slice(&(i as u16).to_le_bytes()),
            _ => bin.extend_from_slice(&(i as u32).to_le_bytes()),
        }
    }
    let idx_len = bin.len() - pos_len;
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
    for p in &pos {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let f = |x: f32| serde_json::to_string(&x).unwrap();
    let uri = if embed {
        format!(r#","uri":"data:application/octet-stream;base64,{}""#, base64::engine::general_purpose::STANDARD.encode(&bin))
    } else {
        String::new()
    };
    let scaled = st.on(3);
    let nodes = if scaled {
        r#"[{"children":[1],"scale":[2,2,2]},{"mesh":0,"translation":[1,0,-0.5]}]"#
    } else {
        r#"[{"mesh":0,"translation":[1,0,-0.5]}]"#
    };
    let mut accessors = format!(
        r#"{{"bufferView":0,"componentType":5126,"count":{},"type":"VEC3","min":[{},{},{}],"max":[{},{},{}]}}"#,
        pos.len(),
        f(lo[0]),
        f(lo[1]),
        f(lo[2]),
        f(hi[0]),
        f(hi[1]),
        f(hi[2])
    );
    let mut views = format!(r#"{{"buffer":0,"byteOffset":0,"byteLength":{pos_len}}}"#);
    let mut indices = String::new();
    if indexed {
        accessors.push_str(&format!(r#",{{"bufferView":1,"componentType":{ctype},"count":{},"type":"SCALAR"}}"#, idx.len()));
        views.push_str(&format!(r#",{{"buffer":0,"byteOffset":{pos_len},"byteLength":{idx_len}}}"#));
        indices = r#","indices":1"#.to_string();
    }
    let json = format!(
        r#"{{"asset":{{"version":"2.0","generator":"prop_parsers"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":{nodes},"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}{indices},"mode":4}}]}}],"buffers":[{{"byteLength":{}{uri}}}],"bufferViews":[{views}],"accessors":[{accessors}]}}"#,
        bin.len()
    );
    let k = if scaled { 2.0 } else { 1.0 };
    let verts = pos.iter().map(|p| [k * (f64::from(p[0]) + 1.0), k * f64::from(p[1]), k * (f64::from(p[2]) - 0.5)]).collect();
    let faces = if indexed { tris } else { (0..tris.len()).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect() };
    (json, bin, verts, faces)
}

fn write_gltf(s: &Soup, st: Style) -> Vec<u8> {
    gltf_parts(s, st, true).0.into_bytes()
}

fn glb(json: &[u8], bin: Option<&[u8]>) -> Vec<u8> {
    let mut j = json.to_vec();
    while j.len() % 4 != 0 {
        j.push(b' ');
    }
    let mut out = Vec::new();
    let total = 12 + 8 + j.len() + bin.map_or(0, |b| 8 + b.len());
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(j.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&j);
    if let Some(b) = bin {
        out.extend_from_slice(&(b.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(b);
    }
    out
}

fn write_glb(s: &Soup, st: Style) -> Vec<u8> {
    let (json, bin, _, _) = gltf_parts(s, st, false);
    glb(json.as_bytes(), Some(&bin))
}

fn write_seg(labels: &[usize], st: Style) -> Vec<u8> {
    let nl = if st.on(0) { "\r\n" } else { "\n" };
    let mut out: String = labels.iter().map(|l| format!("{l}{nl}")).collect();
    if st.on(1) {
        out.push_str(nl);
    }
    out.into_bytes()
}

/// A session file of the current version 2, or (style bit 1) of the library's version 1.
fn session_of(labels: &[usize], cuts: &[Vec<Vec<usize>>], st: Style) -> serde_json::Value {
    let boundary = if st.on(0) { Boundary::Optimize { levels: 2, eta: 0.25, lambda: 0.5 } } else { Boundary::AsCut };
    let params = serde_json::to_value(SessionParams::new(&Params::default(), boundary)).unwrap();
    if st.on(1) {
        serde_json::json!({
            "format": "harmseg-session", "version": 1,
            "mesh": { "path": "mesh.off", "sha256": "00".repeat(32), "n_vertices": 40, "n_faces": labels.len() },
            "params": params,
            "cuts": cuts.iter().map(|c| serde_json::json!({ "strokes": c })).collect::<Vec<_>>(),
            "labels": labels,
        })
    } else {
        serde_json::json!({
            "format": "harmseg-session", "version": 2,
            "mesh": { "path": "mesh.off", "sha256": "00".repeat(32), "n_vertices": 40, "n_faces": labels.len() },
            "params": params,
            "cuts": cuts.iter().enumerate().map(|(i, c)| serde_json::json!({
                "strokes": c, "params": params, "row": if i % 2 == 0 { None } else { Some(i) } })).collect::<Vec<_>>(),
            "parts": [{ "name": "part 0", "color": null, "visible": true }, { "name": "head", "color": [1, 2, 3], "visible": false }],
            "labels": labels,
        })
    }
}

/// The valid file of `fmt` for a soup (meshes), or for the labels and cuts (`.seg`, sessions).
fn valid_file(fmt: Fmt, s: &Soup, st: Style) -> Vec<u8> {
    let labels: Vec<usize> = s.v.iter().map(|p| p[0].abs() as usize % 7).collect();
    match fmt {
        Fmt::Obj => write_obj(s, st),
        Fmt::Off => write_off(s, st),
        Fmt::PlyAscii => write_ply(s, st, Enc::Ascii),
        Fmt::PlyLe => write_ply(s, st, Enc::Le),
        Fmt::PlyBe => write_ply(s, st, Enc::Be),
        Fmt::StlAscii => write_stl_ascii(s, st),
        Fmt::StlBinary => write_stl_binary(s, st),
        Fmt::Gltf => write_gltf(s, st),
        Fmt::Glb => write_glb(s, st),
        Fmt::Seg => write_seg(&labels, st),
        Fmt::Session => {
            let cuts = s.polys.iter().map(|p| vec![p.clone()]).collect::<Vec<_>>();
            serde_json::to_vec_pretty(&session_of(&labels, &cuts, st)).unwrap()
        }
    }
}

/// What reading `valid_file(fmt, s, st)` must give back (meshes: vertices and triangles).
fn expected_mesh(fmt: Fmt, s: &Soup, st: Style) -> (Vec<[f64; 3]>, Vec<[usize; 3]>) {
    let f32s = |v: &[[f64; 3]]| v.iter().map(|p| p.map(|c| f64::from(c as f32))).collect::<Vec<_>>();
    match fmt {
        Fmt::Obj | Fmt::Off => (s.v.clone(), s.triangles()),
        Fmt::PlyAscii | Fmt::PlyLe | Fmt::PlyBe => {
            (if ply_is_float(st) { f32s(&s.v) } else { s.v.clone() }, s.triangles())
        }
        Fmt::StlAscii | Fmt::StlBinary => {
            let v = f32s(&s.v);
            let tris = s.triangles();
            (tris.iter().flatten().map(|&i| v[i]).collect(), (0..tris.len()).map(|t| [3 * t, 3 * t + 1, 3 * t + 2]).collect())
        }
        Fmt::Gltf | Fmt::Glb => {
            let (_, _, v, f) = gltf_parts(s, st, false);
            (v, f)
        }
        Fmt::Seg | Fmt::Session => unreachable!("not a mesh format"),
    }
}

// ---------------------------------------------------------------------------------------------
// Mutations
// ---------------------------------------------------------------------------------------------

const NUMBERS: &[&str] = &[
    "0",
    "-1",
    "-0",
    "1",
    "3",
    "255",
    "65535",
    "2147483647",
    "-2147483648",
    "4294967295",
    "4294967296",
    "18446744073709551615",
    "99999999999999999999999",
    "1e308",
    "-1e308",
    "1e999",
    "nan",
    "NaN",
    "inf",
    "-inf",
    "0x10",
    "1.5",
    "",
];

const U32S: &[u32] = &[0, 1, 2, 3, 11, 12, 0x7fff_ffff, 0x8000_0000, 0xffff_fffe, 0xffff_ffff];

#[derive(Debug, Clone)]
enum Mutation {
    Truncate(f64),
    Flip(f64, u8),
    Set(f64, u8),
    Insert(f64, Vec<u8>),
    Delete(f64, usize),
    /// Copies a span of the file to another place (a repeated line, a repeated chunk).
    Duplicate(f64, usize, f64),
    /// Replaces the k-th run of digits (counted modulo their number) with one of [`NUMBERS`].
    Number(usize, &'static str),
    /// Overwrites the 4 bytes at a 4-aligned offset with one of [`U32S`] (little-endian).
    U32(f64, u32),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let frac = 0.0f64..1.0;
    let interesting = prop::collection::vec(
        prop_oneof![any::<u8>(), prop::sample::select(b"\n\r \t#/-.0123456789eE{}[]\",:\x00\xff".to_vec())],
        1..12,
    );
    prop_oneof![
        1 => frac.clone().prop_map(Mutation::Truncate),
        2 => (frac.clone(), 1u8..=255).prop_map(|(p, x)| Mutation::Flip(p, x)),
        2 => (frac.clone(), any::<u8>()).prop_map(|(p, x)| Mutation::Set(p, x)),
        1 => (frac.clone(), interesting).prop_map(|(p, b)| Mutation::Insert(p, b)),
        1 => (frac.clone(), 1usize..64).prop_map(|(p, n)| Mutation::Delete(p, n)),
        1 => (frac.clone(), 1usize..80, frac.clone()).prop_map(|(p, n, q)| Mutation::Duplicate(p, n, q)),
        3 => (any::<usize>(), prop::sample::select(NUMBERS)).prop_map(|(k, s)| Mutation::Number(k, s)),
        2 => (frac, prop::sample::select(U32S)).prop_map(|(p, x)| Mutation::U32(p, x)),
    ]
}

fn at(len: usize, p: f64) -> usize {
    ((len as f64 * p) as usize).min(len)
}

fn mutate(mut b: Vec<u8>, ms: &[Mutation]) -> Vec<u8> {
    for m in ms {
        let len = b.len();
        match m {
            Mutation::Truncate(p) => b.truncate(at(len, *p)),
            Mutation::Flip(p, x) if len > 0 => b[at(len - 1, *p)] ^= x,
            Mutation::Set(p, x) if len > 0 => b[at(len - 1, *p)] = *x,
            Mutation::Insert(p, bytes) => {
                let i = at(len, *p);
                b.splice(i..i, bytes.iter().copied());
            }
            Mutation::Delete(p, n) => {
                let i = at(len, *p);
                b.drain(i..(i + n).min(len));
            }
            Mutation::Duplicate(p, n, q) => {
                let i = at(len, *p);
                let chunk: Vec<u8> = b[i..(i + n).min(len)].to_vec();
                let j = at(b.len(), *q);
                b.splice(j..j, chunk);
            }
            Mutation::Number(k, s) => {
                let mut runs = Vec::new();
                let mut i = 0;
                while i < len {
                    if b[i].is_ascii_digit() {
                        let j = (i..len).find(|&j| !b[j].is_ascii_digit()).unwrap_or(len);
                        runs.push((i, j));
                        i = j;
                    } else {
                        i += 1;
                    }
                }
                if !runs.is_empty() {
                    let (i, j) = runs[k % runs.len()];
                    b.splice(i..j, s.bytes());
                }
            }
            Mutation::U32(p, x) if len >= 4 => {
                let i = at(len / 4 - 1, *p) * 4;
                b[i..i + 4].copy_from_slice(&x.to_le_bytes());
            }
            _ => {}
        }
    }
    b
}

// ---------------------------------------------------------------------------------------------
// Token soups of the text formats, and magic prefixes
// ---------------------------------------------------------------------------------------------

fn token_lines(vocab: &'static [&'static str]) -> impl Strategy<Value = Vec<u8>> {
    let tok = prop_oneof![
        3 => prop::sample::select(vocab).prop_map(String::from),
        2 => prop::sample::select(NUMBERS).prop_map(String::from),
        1 => (-30i32..30).prop_map(|i| i.to_string()),
    ];
    prop::collection::vec(prop::collection::vec(tok, 0..8), 0..40).prop_map(|lines| {
        let mut out = String::new();
        for l in lines {
            out.push_str(&l.join(" "));
            out.push('\n');
        }
        out.into_bytes()
    })
}

const OBJ_WORDS: &[&str] = &["v", "v", "f", "f", "vt", "vn", "vp", "o", "g", "s", "usemtl", "mtllib", "l", "p", "#", "1/2/3", "1//1", "-1/-1", "/", "//", "1/", "x"];
const OFF_WORDS: &[&str] = &["OFF", "COFF", "NOFF", "STOFF", "4OFF", "nOFF", "BINARY", "#", "3", "4", "0", "1", "2", "0.5"];
const PLY_WORDS: &[&str] = &[
    "ply", "format", "ascii", "binary_little_endian", "binary_big_endian", "1.0", "element", "vertex", "face", "edge",
    "property", "list", "uchar", "char", "short", "ushort", "int", "uint", "float", "double", "int8", "uint8", "int32",
    "float32", "float64", "x", "y", "z", "vertex_indices", "vertex_index", "end_header", "comment", "obj_info",
];
const STL_WORDS: &[&str] = &["solid", "endsolid", "facet", "normal", "outer", "loop", "vertex", "endloop", "endfacet", "name"];

/// Random bytes behind each format's opening, so that the readers get past their first check.
fn magic(fmt: Fmt) -> &'static [&'static [u8]] {
    match fmt {
        Fmt::Obj => &[b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", b"f "],
        Fmt::Off => &[b"OFF\n", b"OFF\n3 1 0\n", b"COFF 4 2 0\n"],
        Fmt::PlyAscii => &[b"ply\nformat ascii 1.0\n", b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"],
        Fmt::PlyLe => &[b"ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"],
        Fmt::PlyBe => &[b"ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\nproperty double z\nelement face 2\nproperty list uint uint vertex_indices\nend_header\n"],
        Fmt::StlAscii => &[b"solid x\n", b"solid\nfacet normal 0 0 1\nouter loop\n"],
        Fmt::StlBinary => &[b"                                                                                \x02\x00\x00\x00"],
        Fmt::Gltf => &[b"{\"asset\":{\"version\":\"2.0\"},", b"{"],
        Fmt::Glb => &[b"glTF\x02\x00\x00\x00", b"glTF\x02\x00\x00\x00\xff\xff\x00\x00\x10\x00\x00\x00JSON"],
        Fmt::Seg => &[b"0\n1\n"],
        Fmt::Session => &[b"{\"format\":\"harmseg-session\",\"version\":1,", b"{\"format\":\"harmseg-session\",\"version\":1,\"mesh\":{\"path\":\"m.off\",\"sha256\":\"\",\"n_vertices\":1,\"n_faces\":1},"],
    }
}

fn vocab(fmt: Fmt) -> &'static [&'static str] {
    match fmt {
        Fmt::Obj => OBJ_WORDS,
        Fmt::Off => OFF_WORDS,
        Fmt::PlyAscii | Fmt::PlyLe | Fmt::PlyBe => PLY_WORDS,
        Fmt::StlAscii | Fmt::StlBinary => STL_WORDS,
        Fmt::Gltf | Fmt::Glb | Fmt::Session => &["{", "}", "[", "]", ":", ",", "\"asset\"", "\"version\"", "\"2.0\"", "\"format\"", "\"harmseg-session\"", "\"labels\"", "\"cuts\"", "\"strokes\"", "\"nodes\"", "\"meshes\"", "null", "true"],
        Fmt::Seg => &["0", "1", "-1", " ", "\t", "x", "18446744073709551616"],
    }
}

// ---------------------------------------------------------------------------------------------
// The properties, one set per format
// ---------------------------------------------------------------------------------------------

fn assert_close(a: &[[f64; 3]], b: &[[f64; 3]], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}: vertex count");
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        for k in 0..3 {
            let tol = 1e-12 * (1.0 + q[k].abs());
            assert!((p[k] - q[k]).abs() <= tol, "{what}: vertex {i} read as {p:?}, written as {q:?}");
        }
    }
}

/// A valid file reads back exactly (the vertices, the fan-triangulated polygons in file order).
fn check_valid(test: &str, fmt: Fmt, s: &Soup, st: Style) {
    let bytes = valid_file(fmt, s, st);
    let got = check(test, fmt, &bytes).unwrap_or_else(|e| panic!("{test}: a valid file was refused: {e}"));
    match got {
        Read::Mesh { vertices, triangles, .. } => {
            let (v, f) = expected_mesh(fmt, s, st);
            assert_close(&vertices, &v, test);
            assert_eq!(triangles, f, "{test}: triangles");
        }
        Read::Labels(l) => assert_eq!(l, s.v.iter().map(|p| p[0].abs() as usize % 7).collect::<Vec<_>>()),
        Read::Session(sess) => {
            // Either version reads as the same cuts and labels, the mesh path resolved against
            // the session file's folder.
            let labels: Vec<usize> = s.v.iter().map(|p| p[0].abs() as usize % 7).collect();
            let cuts: Vec<Vec<Vec<usize>>> = s.polys.iter().map(|p| vec![p.clone()]).collect();
            assert_eq!(sess.labels, labels);
            assert_eq!(sess.cuts.iter().map(|c| c.strokes.clone()).collect::<Vec<_>>(), cuts);
            assert!(sess.mesh_path().is_some_and(|p| p.ends_with("mesh.off")));
            assert_eq!(sess.version, 2);
        }
    }
}

macro_rules! format_properties {
    ($($name:ident => $fmt:expr),* $(,)?) => {
        mod by_format {
            use super::*;
            $(
            pub mod $name {
                use super::*;
                proptest! {
                    #![proptest_config(cases(CASES))]

                    /// Valid files of random soups read back exactly.
                    #[test]
                    fn valid_files_read_back(s in soup(), st in style()) {
                        check_valid(concat!(stringify!($name), "_valid"), $fmt, &s, st);
                    }

                    /// Valid files, truncated and mutated: a result or a typed error.
                    #[test]
                    fn mutated_files(s in soup(), st in style(), ms in prop::collection::vec(mutation(), 1..5)) {
                        let bytes = mutate(valid_file($fmt, &s, st), &ms);
                        let _ = check(concat!(stringify!($name), "_mutated"), $fmt, &bytes);
                    }

                    /// Random bytes, alone or behind the format's opening.
                    #[test]
                    fn random_bytes(k in any::<usize>(), tail in prop::collection::vec(any::<u8>(), 0..1500)) {
                        let m = magic($fmt);
                        let mut bytes = if k % 3 == 0 { Vec::new() } else { m[k % m.len()].to_vec() };
                        bytes.extend_from_slice(&tail);
                        let _ = check(concat!(stringify!($name), "_bytes"), $fmt, &bytes);
                    }

                    /// Lines of the format's own words and of odd numbers.
                    #[test]
                    fn token_soup(k in any::<usize>(), body in token_lines(vocab($fmt))) {
                        let m = magic($fmt);
                        let mut bytes = if k % 2 == 0 { Vec::new() } else { m[k % m.len()].to_vec() };
                        bytes.extend_from_slice(&body);
                        let _ = check(concat!(stringify!($name), "_tokens"), $fmt, &bytes);
                    }
                }
            }
            )*
        }
    };
}

format_properties! {
    obj => Fmt::Obj,
    off => Fmt::Off,
    ply_ascii => Fmt::PlyAscii,
    ply_le => Fmt::PlyLe,
    ply_be => Fmt::PlyBe,
    stl_ascii => Fmt::StlAscii,
    stl_binary => Fmt::StlBinary,
    gltf => Fmt::Gltf,
    glb => Fmt::Glb,
    seg => Fmt::Seg,
    session => Fmt::Session,
}

// glTF documents are JSON: mutate them as JSON too (values swapped for odd ones), which reaches
// the crate's validation and our accessor checks far more often than byte edits do.

const JSON_VALUES: &[&str] = &[
    "0", "-1", "1", "2", "3", "4", "5", "6", "7", "12", "4294967295", "4294967296", "18446744073709551615",
    "1e300", "-1e300", "0.5", "5120", "5121", "5122", "5123", "5125", "5126", "null", "true", "\"\"",
    "\"VEC3\"", "\"SCALAR\"", "\"VEC2\"", "\"MAT4\"", "\"x.bin\"", "\"data:,\"", "[]", "{}", "[0]", "[0,0]",
    "[1,1,1]", "[0,1,0,0,0,0,1,0,0,0,0,1,0,0,0,0]",
];

/// Replaces the k-th JSON scalar value (after a ':' or in an array) with `value`.
fn json_replace(json: &str, k: usize, value: &str) -> String {
    let b = json.as_bytes();
    let mut spots = Vec::new();
    let mut in_str = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        if in_str {
            if c == b'\\' {
                i += 1;
            } else if c == b'"' {
                in_str = false;
            }
        } else if c == b'"' {
            in_str = true;
        } else if matches!(c, b':' | b'[' | b',') {
            let start = i + 1;
            let mut j = start;
            if j < b.len() && b[j] == b'"' {
                j += 1;
                while j < b.len() && b[j] != b'"' {
                    j += 1;
                }
                j = (j + 1).min(b.len());
            } else {
                while j < b.len() && !matches!(b[j], b',' | b'}' | b']' | b'{' | b'[') {
                    j += 1;
                }
            }
            if j > start {
                spots.push((start, j));
            }
        }
        i += 1;
    }
    if spots.is_empty() {
        return json.to_string();
    }
    let (s, e) = spots[k % spots.len()];
    format!("{}{}{}", &json[..s], value, &json[e..])
}

proptest! {
    #![proptest_config(cases(4 * CASES))]

    /// glTF and GLB with 1 to 4 JSON values replaced (counts, offsets, strides, component types,
    /// modes, indices, node graphs, transforms).
    #[test]
    fn gltf_json_values_replaced(
        s in soup(),
        st in style(),
        edits in prop::collection::vec((any::<usize>(), prop::sample::select(JSON_VALUES)), 1..5),
        as_glb in any::<bool>(),
    ) {
        let (mut json, bin, _, _) = gltf_parts(&s, st, !as_glb);
        for (k, v) in &edits {
            json = json_replace(&json, *k, v);
        }
        if as_glb {
            let _ = check("gltf_json_glb", Fmt::Glb, &glb(json.as_bytes(), Some(&bin)));
        } else {
            let _ = check("gltf_json_gltf", Fmt::Gltf, json.as_bytes());
        }
    }

    /// Sessions with JSON values replaced.
    #[test]
    fn session_json_values_replaced(
        s in soup(),
        st in style(),
        edits in prop::collection::vec((any::<usize>(), prop::sample::select(JSON_VALUES)), 1..4),
    ) {
        let mut json = String::from_utf8(valid_file(Fmt::Session, &s, st)).unwrap();
        for (k, v) in &edits {
            json = json_replace(&json, *k, v);
        }
        let _ = check("session_json", Fmt::Session, json.as_bytes());
    }
}

// ---------------------------------------------------------------------------------------------
// Headers that declare huge counts (each must be refused quickly, without a large allocation)
// ---------------------------------------------------------------------------------------------

fn refused(test: &str, fmt: Fmt, bytes: &[u8]) {
    let t0 = Instant::now();
    let r = check(test, fmt, bytes);
    assert!(r.is_err(), "{test}: a file that declares more than it holds was accepted: {r:?}");
    assert!(t0.elapsed() < Duration::from_secs(5), "{test}: took {:?}", t0.elapsed());
}

fn ply_header(enc: &str, nv: &str, nf: &str, list: &str) -> String {
    format!(
        "ply\nformat {enc} 1.0\nelement vertex {nv}\nproperty float x\nproperty float y\nproperty float z\nelement face {nf}\nproperty list {list} vertex_indices\nend_header\n"
    )
}

#[test]
fn huge_counts_off() {
    refused("huge_off_1", Fmt::Off, b"OFF\n999999999 999999999 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    refused("huge_off_2", Fmt::Off, b"OFF 18446744073709551615 1 0\n0 0 0\n");
    refused("huge_off_3", Fmt::Off, b"OFF\n3 999999999 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    refused("huge_off_4", Fmt::Off, b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n");
}

#[test]
fn huge_counts_ply() {
    for enc in ["ascii", "binary_little_endian", "binary_big_endian"] {
        let body: &[u8] = if enc == "ascii" { b"0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n" } else { &[0u8; 40] };
        for (nv, nf) in [("4000000000", "1"), ("3", "4000000000"), ("18446744073709551615", "1"), ("3", "18446744073709551615")] {
            let mut b = ply_header(enc, nv, nf, "uchar int").into_bytes();
            b.extend_from_slice(body);
            refused(&format!("huge_ply_{enc}_{nv}_{nf}"), Fmt::PlyAscii, &b);
        }
        // A list that declares 4e9 entries.
        let mut b = ply_header(enc, "3", "1", "uint int").into_bytes();
        if enc == "ascii" {
            b.extend_from_slice(b"0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n");
        } else {
            b.extend_from_slice(&[0u8; 36]);
            b.extend_from_slice(&[0xff, 0xff, 0xff, 0xee]);
            b.extend_from_slice(&[0u8; 12]);
        }
        refused(&format!("huge_ply_list_{enc}"), Fmt::PlyAscii, &b);
    }
    // An element without properties and 4e9 entries, before the vertices: nothing to read per
    // entry in binary, so only a check of the count against the file's size stops it.
    for enc in ["ascii", "binary_little_endian"] {
        let mut b = format!(
            "ply\nformat {enc} 1.0\nelement nothing 4000000000\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        )
        .into_bytes();
        b.extend_from_slice(&[0u8; 64]);
        refused(&format!("huge_ply_empty_element_{enc}"), Fmt::PlyAscii, &b);
    }
}

#[test]
fn huge_counts_stl() {
    let mut b = vec![b' '; 80];
    b.extend_from_slice(&u32::MAX.to_le_bytes());
    b.extend_from_slice(&[0u8; 50]);
    refused("huge_stl", Fmt::StlBinary, &b);
    let mut b = b"solid x".to_vec();
    b.resize(80, b' ');
    b.extend_from_slice(&0x7fff_ffffu32.to_le_bytes());
    b.extend_from_slice(&[0u8; 100]);
    refused("huge_stl_solid", Fmt::StlBinary, &b);
}

#[test]
fn huge_counts_glb() {
    let json = br#"{"asset":{"version":"2.0"}}   "#;
    // Total length, JSON chunk length and BIN chunk length past the file; a total below the header's.
    for (total, jlen, blen) in [(u32::MAX, 32, None), (60, u32::MAX, None), (80, 32, Some(u32::MAX)), (0, 32, None), (11, 32, None)] {
        let mut b = b"glTF".to_vec();
        b.extend_from_slice(&2u32.to_le_bytes());
        b.extend_from_slice(&total.to_le_bytes());
        b.extend_from_slice(&jlen.to_le_bytes());
        b.extend_from_slice(b"JSON");
        b.extend_from_slice(json);
        if let Some(l) = blen {
            b.extend_from_slice(&l.to_le_bytes());
            b.extend_from_slice(b"BIN\0");
            b.extend_from_slice(&[0u8; 8]);
        }
        refused(&format!("huge_glb_{total}_{jlen}"), Fmt::Glb, &b);
    }
}

/// A glTF document for the huge-count cases: positions and indices, with `edit` applied.
fn small_gltf(count: &str, index_count: &str, byte_length: &str, stride: &str) -> String {
    use base64::Engine as _;
    let mut bin = Vec::new();
    for c in [0.0f32, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0] {
        bin.extend_from_slice(&c.to_le_bytes());
    }
    for i in [0u16, 1, 2, 0] {
        bin.extend_from_slice(&i.to_le_bytes());
    }
    let b64 = base64::engine::general_purpose::STANDARD.encode(&bin);
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":1}}]}}],"buffers":[{{"byteLength":{byte_length},"uri":"data:application/octet-stream;base64,{b64}"}}],"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":36{stride}}},{{"buffer":0,"byteOffset":36,"byteLength":8}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":{count},"type":"VEC3","min":[0,0,0],"max":[1,1,0]}},{{"bufferView":1,"componentType":5123,"count":{index_count},"type":"SCALAR"}}]}}"#
    )
}

#[test]
fn huge_counts_gltf() {
    // The plain document reads.
    match check("gltf_small", Fmt::Gltf, small_gltf("3", "3", "44", "").as_bytes()) {
        Ok(Read::Mesh { triangles, n_vertices, .. }) => {
            assert_eq!(n_vertices, 3);
            assert_eq!(triangles, vec![[0, 1, 2]]);
        }
        other => panic!("the small glTF does not read: {other:?}"),
    }
    for (name, doc) in [
        ("count", small_gltf("4000000000", "3", "44", "")),
        ("count_max", small_gltf("18446744073709551615", "3", "44", "")),
        ("index_count", small_gltf("3", "4000000000", "44", "")),
        ("byte_length", small_gltf("3", "3", "4000000000", "")),
        ("stride", small_gltf("3", "3", "44", r#","byteStride":252"#)),
    ] {
        let r = check(&format!("huge_gltf_{name}"), Fmt::Gltf, doc.as_bytes());
        assert!(r.is_err() || matches!(&r, Ok(Read::Mesh { n_vertices, .. }) if *n_vertices <= 3), "{name}: {r:?}");
    }
    // A stride smaller than the element (positions read as 12-byte items every 4 bytes).
    let r = check("gltf_small_stride", Fmt::Gltf, small_gltf("3", "3", "44", r#","byteStride":4"#).as_bytes());
    assert!(r.is_err() || matches!(&r, Ok(Read::Mesh { n_vertices, .. }) if *n_vertices <= 3), "{r:?}");
    // Indices of a float type, and positions of an integer type.
    let float_indices = small_gltf("3", "3", "44", "").replace(r#""componentType":5123"#, r#""componentType":5126"#);
    let _ = check("gltf_float_indices", Fmt::Gltf, float_indices.as_bytes());
    let int_positions = small_gltf("3", "3", "44", "").replacen(r#""componentType":5126"#, r#""componentType":5121"#, 1);
    let _ = check("gltf_int_positions", Fmt::Gltf, int_positions.as_bytes());
    // A node graph that is not a tree: each of 40 nodes has node k+1 twice as its child, which a
    // walk that follows every edge visits 2^40 times.
    let mut nodes: Vec<String> = (0..40).map(|k| format!(r#"{{"children":[{},{}]}}"#, k + 1, k + 1)).collect();
    nodes.push(r#"{"mesh":0}"#.to_string());
    let dag = small_gltf("3", "3", "44", "").replace(r#""nodes":[{"mesh":0}]"#, &format!(r#""nodes":[{}]"#, nodes.join(",")));
    let _ = check("gltf_dag", Fmt::Gltf, dag.as_bytes());
}

#[test]
fn huge_numbers_obj_seg_session() {
    let _ = check("huge_obj_1", Fmt::Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n");
    let _ = check("huge_obj_2", Fmt::Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf -999999999 1 2\n");
    let _ = check("huge_obj_3", Fmt::Obj, b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4294967296\n");
    let _ = check("huge_obj_4", Fmt::Obj, b"v 1e999 nan inf\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    refused("huge_seg", Fmt::Seg, b"0\n1\n99999999999999999999999999\n");
    refused("huge_session", Fmt::Session, b"{\"format\":\"harmseg-session\",\"version\":99999999999999999999}");
    let deep = format!("{{\"format\":\"harmseg-session\",\"version\":1,\"labels\":{}{}}}", "[".repeat(100_000), "]".repeat(100_000));
    refused("deep_session", Fmt::Session, deep.as_bytes());
}

// ---------------------------------------------------------------------------------------------
// Regressions: what the properties above found, each as a plain test
// ---------------------------------------------------------------------------------------------

fn parse_error_containing(test: &str, fmt: Fmt, bytes: &[u8], needle: &str) {
    let t0 = Instant::now();
    match check(test, fmt, bytes) {
        Err(HarmsegError::Parse { message, .. }) => assert!(message.contains(needle), "{test}: '{message}' lacks '{needle}'"),
        other => panic!("{test}: expected a parse error about '{needle}', got {other:?}"),
    }
    assert!(t0.elapsed() < Duration::from_secs(5), "{test}: took {:?}", t0.elapsed());
}

/// The `gltf` crate's validation indexed the POSITION accessor without a check (a panic at
/// gltf-json mesh.rs:151).
#[test]
fn regression_gltf_position_accessor_out_of_range() {
    let doc = small_gltf("3", "3", "44", "").replace(r#""POSITION":0"#, r#""POSITION":7"#);
    parse_error_containing("reg_gltf_position_index", Fmt::Gltf, doc.as_bytes(), "uses accessor 7");
    let doc = small_gltf("3", "3", "44", "").replace(r#""indices":1"#, r#""indices":4294967295"#);
    parse_error_containing("reg_gltf_indices_index", Fmt::Gltf, doc.as_bytes(), "uses accessor 4294967295");
}

/// A buffer view's stride below the element's size made the crate's iterator assert (a panic at
/// gltf accessor/util.rs:266).
#[test]
fn regression_gltf_stride_below_element() {
    let doc = small_gltf("3", "3", "44", r#","byteStride":4"#);
    parse_error_containing("reg_gltf_stride", Fmt::Gltf, doc.as_bytes(), "stride of 4 bytes");
}

/// Accessor types the crate's readers do not expect: float indices (its `unreachable!()`),
/// integer positions.
#[test]
fn regression_gltf_accessor_types() {
    let float_indices = small_gltf("3", "3", "44", "").replace(r#""componentType":5123"#, r#""componentType":5126"#);
    parse_error_containing("reg_gltf_float_indices", Fmt::Gltf, float_indices.as_bytes(), "indices");
    let int_positions = small_gltf("3", "3", "44", "").replacen(r#""componentType":5126"#, r#""componentType":5121"#, 1);
    parse_error_containing("reg_gltf_int_positions", Fmt::Gltf, int_positions.as_bytes(), "POSITION");
}

/// A node graph where each node has the next one twice as its child: 2^40 paths.
#[test]
fn regression_gltf_node_dag() {
    let mut nodes: Vec<String> = (0..40).map(|k| format!(r#"{{"children":[{},{}]}}"#, k + 1, k + 1)).collect();
    nodes.push(r#"{"mesh":0}"#.to_string());
    let dag = small_gltf("3", "3", "44", "").replace(r#""nodes":[{"mesh":0}]"#, &format!(r#""nodes":[{}]"#, nodes.join(",")));
    parse_error_containing("reg_gltf_dag", Fmt::Gltf, dag.as_bytes(), "not a tree");
    // The same without a mesh at the bottom: nothing but the walk itself to stop.
    let bare = dag.replace(r#"{"mesh":0}]"#, r#"{}]"#);
    parse_error_containing("reg_gltf_dag_bare", Fmt::Gltf, bare.as_bytes(), "not a tree");
}

/// 2000 nodes instancing one 10000-vertex mesh: 20M vertices from a 190 kB file, refused before
/// anything is allocated for them.
#[test]
fn regression_gltf_instancing_bomb() {
    use base64::Engine as _;
    let nv = 10_000;
    let mut bin = Vec::new();
    for k in 0..nv {
        for c in [k as f32, (k % 7) as f32, 0.0] {
            bin.extend_from_slice(&c.to_le_bytes());
        }
    }
    let b64 = base64::engine::general_purpose::STANDARD.encode(&bin);
    let children: Vec<String> = (1..=2000).map(|k| k.to_string()).collect();
    let mut nodes = vec![format!(r#"{{"children":[{}]}}"#, children.join(","))];
    nodes.extend((0..2000).map(|_| r#"{"mesh":0}"#.to_string()));
    let doc = format!(
        r#"{{"asset":{{"version":"2.0"}},"scenes":[{{"nodes":[0]}}],"nodes":[{}],"meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}}}}]}}],"buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{b64}"}}],"bufferViews":[{{"buffer":0,"byteLength":{}}}],"accessors":[{{"bufferView":0,"componentType":5126,"count":{nv},"type":"VEC3","min":[0,0,0],"max":[{},6,0]}}]}}"#,
        nodes.join(","),
        bin.len(),
        bin.len(),
        nv - 1
    );
    parse_error_containing("reg_gltf_instancing", Fmt::Gltf, doc.as_bytes(), "instance more than");
    // 20 instances of it read (200k vertices, far more than the file's size in bytes / 12).
    let few = doc.replace(&format!(r#""children":[{}]"#, children.join(",")), &format!(r#""children":[{}]"#, children[..20].join(",")));
    let v = harmseg_read("reg_gltf_instancing_20", &few);
    assert_eq!(v, 20 * nv);
}

/// Reads a glTF document outside the watches (its size is legitimately a multiple of the file).
fn harmseg_read(test: &str, doc: &str) -> usize {
    let path = case_path(test, Fmt::Gltf);
    std::fs::write(&path, doc).unwrap();
    read_mesh(&path).expect("reads").0.len()
}

/// A GLB header whose length is below the header's own 12 bytes (an underflow in the crate).
#[test]
fn regression_glb_length_below_header() {
    let mut b = b"glTF".to_vec();
    b.extend_from_slice(&2u32.to_le_bytes());
    b.extend_from_slice(&5u32.to_le_bytes());
    b.extend_from_slice(&[0u8; 32]);
    parse_error_containing("reg_glb_length", Fmt::Glb, &b, "less than the header");
}

/// A session file that is not UTF-8 was an I/O error ("stream did not contain valid UTF-8").
#[test]
fn regression_session_not_utf8() {
    parse_error_containing("reg_session_utf8", Fmt::Session, b"{\"format\":\xff}", "not JSON");
}
