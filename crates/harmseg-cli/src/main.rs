//! `harmseg`: the command line over the harmseg library.
//!
//!     harmseg segment MESH --stroke A B [--inside ID[,ID...]] [--outside ID[,ID...]] [--stroke C D ...]
//!                  [--refine N | --exact | --snap | --as-cut] [--strict] [--no-weld] -o OUTDIR
//!     harmseg info MESH [--strict] [--no-weld]
//!     harmseg replay SESSION.json -o OUTDIR
//!     harmseg eval --psb DIR [--ids 1,2,161] [--variant default,paper] [--protocol one-stroke|corrective|corrective-marks] [--jobs N] -o OUT
//!
//! Side marks (issue 19): each `--inside` / `--outside` belongs to the cut of the `--stroke`
//! before it; one flag is one mark (`--inside 12` a click, `--inside 12,13,14` a painted stroke
//! of file vertex ids), several flags several marks. The faces around an inside mark go to the new
//! part (the stroke's start side), those around an outside mark stay in the rest; a cut with marks
//! takes the snapping cut (`--snap`, with `--snap-lambda`, `--band`, `--reach`, `--crease`,
//! `--wall`; the defaults otherwise). `session.json` records each cut's marks.
//!
//! The boundary mode is the library's default, the snapping cut, except under `--preset paper`
//! (the paper's isoline); `--as-cut`, `--refine`, `--exact` and `--snap` choose one.
//!
//! Errors go to stderr with a non-zero exit code.

use clap::{Args, Parser, Subcommand};
use harmseg::export::{label_colors, write_colored_ply, write_parts};
use harmseg::session::Session;
use harmseg::{
    Boundary, CutInput, Formulation, HarmsegError, LoadOptions, Mesh, Params, Segmentation, Segmenter, SnapParams, WeightKind,
};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;

#[derive(Parser)]
#[command(name = "harmseg", version, about = "Segment triangle meshes from cross-boundary strokes")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Cut a mesh with one or more strokes (each stroke cuts the part that holds it) and write the
    /// labels, the parts and a session file.
    Segment(SegmentArgs),
    /// Print a mesh's counts, components, boundary and bounding box.
    Info {
        /// OBJ, OFF, PLY, STL, glTF or GLB file.
        mesh: PathBuf,
        #[command(flatten)]
        load: LoadArgs,
    },
    /// Score the method on the Princeton Segmentation Benchmark with the simulated user
    /// (docs/EVALUATION.md): CSV and Markdown tables in OUT.
    Eval(EvalArgs),
    /// Re-run a saved session and write its outputs again.
    Replay {
        /// A session.json written by `harmseg segment`.
        session: PathBuf,
        /// Output folder.
        #[arg(short, long)]
        output: PathBuf,
        /// Format of the part meshes.
        #[arg(long, default_value = "obj", value_parser = ["obj", "ply", "off"])]
        format: String,
        /// Replay on this copy of the session's mesh (same vertices and triangles, in the same
        /// order) instead of the session's mesh file; its hash is not checked.
        #[arg(long)]
        mesh: Option<PathBuf>,
        /// Refuse a replay whose labels differ from the session's at all (by default a few
        /// differing triangles, up to 1%, open with a warning that counts them).
        #[arg(long)]
        strict: bool,
    },
}

/// How a file becomes a mesh (see the library's `repair` module).
#[derive(Args, Clone, Copy)]
struct LoadArgs {
    /// Refuse a mesh with defects (unreferenced vertices, degenerate or duplicate faces,
    /// non-manifold edges or vertices) instead of repairing it.
    #[arg(long)]
    strict: bool,
    /// Keep vertices at the same position apart (the file's topology as it is).
    #[arg(long)]
    no_weld: bool,
}

impl LoadArgs {
    fn options(&self) -> LoadOptions {
        LoadOptions { strict: self.strict, weld: !self.no_weld }
    }
}

#[derive(Args)]
struct EvalArgs {
    /// The benchmark folder (off/<id>.off, seg/<id>/<id>_<k>.seg); default $HARMSEG_PSB.
    #[arg(long)]
    psb: Option<PathBuf>,
    /// Comma-separated model ids (default: every model in the folder).
    #[arg(long, value_delimiter = ',')]
    ids: Vec<usize>,
    /// Comma-separated variants: default, paper, cotangent, ... or BASE:key=value:... (see
    /// `harmseg::eval::variant`).
    #[arg(long, value_delimiter = ',', default_value = "default")]
    variant: Vec<String>,
    /// The simulated user: one stroke per segment, the corrective user (up to 5 strokes until
    /// IoU 0.9), or the corrective user with marks (the first stroke, then one click per
    /// correction, up to 5 inputs).
    #[arg(long, default_value = "one-stroke", value_parser = ["one-stroke", "corrective", "corrective-marks"])]
    protocol: String,
    /// Models evaluated in parallel.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// At most N human segmentations per model (0: all).
    #[arg(long, default_value_t = 0)]
    max_segs: usize,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Output folder (results.csv, models.csv, categories.csv, summary.md).
    #[arg(short, long)]
    output: PathBuf,
}

#[derive(Args)]
struct SegmentArgs {
    /// OBJ, OFF, PLY, STL, glTF or GLB file.
    mesh: PathBuf,
    #[command(flatten)]
    load: LoadArgs,
    /// A stroke: its start and end (and optional points between), each a vertex id or an `x,y,z`
    /// point snapped to the nearest vertex. The start side is cut off. Repeat for more cuts.
    /// A point may be negative (`--stroke -0.3,1.2,0 5`).
    #[arg(long = "stroke", num_args = 2.., value_name = "POINT", required = true, action = clap::ArgAction::Append)]
    strokes: Vec<String>,
    /// The `--stroke` values grouped by occurrence (filled from the matches, not a flag).
    #[arg(skip)]
    groups: Vec<Vec<String>>,
    /// An inside mark for the cut of the `--stroke` before it: file vertex ids, comma-separated
    /// (one id: a click; several: a painted stroke). Its faces go to the new part (the stroke's
    /// start side). Repeat for more marks.
    #[arg(long = "inside", value_name = "ID[,ID...]", action = clap::ArgAction::Append)]
    inside: Vec<String>,
    /// An outside mark for the cut of the `--stroke` before it (as `--inside`): its faces stay
    /// in the rest of the part.
    #[arg(long = "outside", value_name = "ID[,ID...]", action = clap::ArgAction::Append)]
    outside: Vec<String>,
    /// Each `--inside` / `--outside` value with the stroke before it, 0-based; `None` when no
    /// `--stroke` comes before it (filled from the matches, not a flag).
    #[arg(skip)]
    inside_at: Vec<Option<usize>>,
    #[arg(skip)]
    outside_at: Vec<Option<usize>>,
    /// Output folder (created if missing).
    #[arg(short, long)]
    output: PathBuf,
    /// Optimize each cut's boundary: density enhancement with N levels, then the minimum cut.
    /// Labels are carried back to the original faces; with one stroke the refined mesh and its
    /// parts are written to OUTDIR/refined too.
    #[arg(long, value_name = "N", conflicts_with_all = ["exact", "snap"])]
    refine: Option<usize>,
    /// Split the triangles along the chosen isoline so the part boundary is the isoline (written
    /// to OUTDIR/refined with one stroke; labels carried back to the original faces).
    #[arg(long, conflicts_with = "snap")]
    exact: bool,
    /// The snapping cut (beyond the paper, issue 19; the default mode except under `--preset
    /// paper`): a minimum cut on the face graph from the field, the concavity and the side marks,
    /// so the boundary may leave the isoline for a nearby crease. Cuts with marks take it anyway
    /// (with the default parameters).
    #[arg(long)]
    snap: bool,
    /// The cut as the isoline gives it (METHOD.md 7; the paper preset's mode).
    #[arg(long, conflicts_with_all = ["snap", "exact", "refine"])]
    as_cut: bool,
    /// Weight of the snapping cut's edge capacities against its data term (with --snap; default
    /// the library's, 2).
    #[arg(long, requires = "snap")]
    snap_lambda: Option<f64>,
    /// Half-width of the field's doubt, in candidate spacings (with --snap; default 3).
    #[arg(long, requires = "snap")]
    band: Option<f64>,
    /// A contradicting mark's reach, over its depth (with --snap; default 3).
    #[arg(long, requires = "snap")]
    reach: Option<f64>,
    /// How much cheaper a concave edge is to cut (with --snap; default 1).
    #[arg(long, requires = "snap")]
    crease: Option<f64>,
    /// How much longer a step across a concave edge is for a mark's reach (with --snap;
    /// default 4).
    #[arg(long, requires = "snap")]
    wall: Option<f64>,
    /// Side marks also constrain the field (inside vertices to 1, outside to 0).
    #[arg(long)]
    marks_in_field: bool,
    /// Starting configuration: `default` (the best measured, docs/EVALUATION.md) or `paper`
    /// (the paper's exact configuration); the flags below override it.
    #[arg(long, default_value = "default", value_parser = ["default", "paper"])]
    preset: String,
    /// Edge weights (default: the preset's).
    #[arg(long, value_parser = harmseg::WeightKind::NAMES)]
    kind: Option<String>,
    /// Sigma of the concavity weights (default 0.5); applies to the preset's weights when they
    /// are the concavity weights, else needs `--kind concavity`.
    #[arg(long)]
    sigma: Option<f64>,
    /// Field formulation (default: the preset's).
    #[arg(long, value_parser = harmseg::Formulation::NAMES)]
    formulation: Option<String>,
    /// Constraint weight W of the least-squares field (default 1000); applies to the preset's
    /// formulation when it is least squares, else needs `--formulation least_squares`.
    #[arg(long)]
    weight: Option<f64>,
    /// Number of candidate isolines (default: the preset's).
    #[arg(long)]
    isolines: Option<usize>,
    /// Fraction of each stroke's path constrained next to each end (default: the preset's,
    /// 0.1; the paper's 0).
    #[arg(long)]
    end_fraction: Option<f64>,
    /// Centre t of the centre-ness term (METHOD.md 6; default: N'/2 over the N' candidates).
    #[arg(long)]
    t: Option<f64>,
    /// Sigma of the score's concavity kernel (METHOD.md 6; default 2).
    #[arg(long)]
    score_sigma: Option<f64>,
    /// Never choose the first or last candidate (`--exclude-ends`, or `--exclude-ends=false`;
    /// default: the preset's, true for `default`, false for `paper`).
    #[arg(long, num_args = 0..=1, default_missing_value = "true")]
    exclude_ends: Option<bool>,
    /// eta of the boundary energy (with --refine).
    #[arg(long, default_value_t = 0.5)]
    eta: f64,
    /// lambda of the boundary energy (with --refine).
    #[arg(long, default_value_t = 1.0)]
    lambda: f64,
    /// Format of the part meshes.
    #[arg(long, default_value = "obj", value_parser = ["obj", "ply", "off"])]
    format: String,
}

fn main() -> ExitCode {
    // A negative point (`-0.3,1.2,0`, `-1`) is no flag: no flag starts with '-' and a digit or
    // '.', so such arguments get a leading space that clap does not read as a dash (the point
    // parser trims it).
    let args = std::env::args_os().map(|a| match a.to_str() {
        Some(s) if s.len() > 1 && s.starts_with('-') && s[1..].starts_with(|c: char| c.is_ascii_digit() || c == '.') => {
            std::ffi::OsString::from(format!(" {s}"))
        }
        _ => a,
    });
    let matches = <Cli as clap::CommandFactory>::command().get_matches_from(args);
    let cli = match <Cli as clap::FromArgMatches>::from_arg_matches(&matches) {
        Ok(c) => c,
        Err(e) => e.exit(),
    };
    let r = match cli.command {
        Command::Segment(mut a) => {
            // clap keeps each --stroke occurrence's values together: one stroke per occurrence.
            let sub = matches.subcommand_matches("segment");
            a.groups = sub
                .and_then(|m| m.get_occurrences::<String>("strokes"))
                .map(|occ| occ.map(|o| o.cloned().collect()).collect())
                .unwrap_or_default();
            // Each mark goes with the last --stroke before it on the command line.
            if let Some(m) = sub {
                let starts = stroke_starts(m, &a.groups);
                a.inside_at = mark_strokes(m, "inside", &starts);
                a.outside_at = mark_strokes(m, "outside", &starts);
            }
            segment(a)
        }
        Command::Info { mesh, load } => info(&mesh, &load.options()),
        Command::Eval(a) => eval(a),
        Command::Replay { session, output, format, mesh, strict } => replay(&session, &output, &format, mesh.as_deref(), strict),
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("harmseg: error: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The command-line index of each `--stroke` occurrence's first value.
fn stroke_starts(m: &clap::ArgMatches, groups: &[Vec<String>]) -> Vec<usize> {
    let idx: Vec<usize> = m.indices_of("strokes").map(|i| i.collect()).unwrap_or_default();
    let mut starts = Vec::with_capacity(groups.len());
    let mut k = 0;
    for g in groups {
        if let Some(&i) = idx.get(k) {
            starts.push(i);
        }
        k += g.len();
    }
    starts
}

/// For each value of the mark flag `name`, the stroke occurrence before it (`None`: before any).
fn mark_strokes(m: &clap::ArgMatches, name: &str, starts: &[usize]) -> Vec<Option<usize>> {
    m.indices_of(name)
        .map(|idx| idx.map(|i| starts.iter().rposition(|&s| s < i)).collect())
        .unwrap_or_default()
}

/// The marks of stroke `i` from the values of `--inside` (or `--outside`): each value one mark of
/// comma-separated file vertex ids.
fn marks_of(i: usize, values: &[String], at: &[Option<usize>], inside: bool) -> harmseg::Result<Vec<Vec<usize>>> {
    let flag = if inside { "inside" } else { "outside" };
    if let Some(v) = values.iter().zip(at).find(|(_, a)| a.is_none()).map(|(v, _)| v) {
        return Err(HarmsegError::InvalidMark(format!(
            "--{flag} {v} comes before any --stroke (a mark belongs to the cut of the --stroke before it)"
        )));
    }
    values
        .iter()
        .zip(at)
        .filter(|(_, a)| **a == Some(i))
        .enumerate()
        .map(|(k, (v, _))| {
            v.split(',')
                .map(|t| {
                    t.trim().parse::<usize>().map_err(|_| {
                        HarmsegError::InvalidMark(format!(
                            "stroke {}: {flag} mark {k} (--{flag} {}): '{}' is not a vertex id (a mark is ID[,ID...], vertex ids of the file)",
                            i + 1,
                            v.trim(),
                            t.trim()
                        ))
                    })
                })
                .collect()
        })
        .collect()
}

/// A vertex id of the file, or `x,y,z` snapped to the nearest vertex; the mesh's vertex id.
fn resolve_point(mesh: &Mesh, s: &str) -> harmseg::Result<usize> {
    let s = s.trim();
    if let Ok(v) = s.parse::<usize>() {
        return mesh.vertex_from_file(v);
    }
    let c: Vec<f64> = s.split(',').map(|t| t.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| {
        HarmsegError::InvalidStroke(format!("'{s}' is neither a vertex id nor an x,y,z point"))
    })?;
    if c.len() != 3 || c.iter().any(|x| !x.is_finite()) {
        return Err(HarmsegError::InvalidStroke(format!("'{s}' is not an x,y,z point of three finite numbers")));
    }
    Ok(mesh.nearest_vertex([c[0], c[1], c[2]]))
}

fn print_table(seg: &Segmentation) {
    println!("  line      value     radius  centre-ness   concavity       score");
    for i in 0..seg.values.len() {
        println!(
            "{} {:4}  {:9.4}  {:9.5}  {:11.6}  {:10.6}  {:10.6}",
            if i == seg.chosen { '*' } else { ' ' },
            i + 1,
            seg.values[i],
            seg.radii[i],
            seg.centreness[i],
            seg.concavity[i],
            seg.score[i]
        );
    }
}

fn write_outputs(mesh: &Mesh, labels: &[usize], dir: &Path, format: &str) -> harmseg::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).map_err(|e| HarmsegError::Io { path: dir.to_path_buf(), source: e })?;
    harmseg::io::write_seg(&dir.join("labels.seg"), &harmseg::export::file_labels(mesh, labels)?)?;
    write_colored_ply(mesh, labels, &dir.join("colored.ply"))?;
    write_parts(mesh, labels, dir, format)
}

fn print_parts(labels: &[usize]) {
    let k = labels.iter().max().map_or(0, |m| m + 1);
    let pal = label_colors(k);
    println!("{k} parts:");
    for p in 0..k {
        let n = labels.iter().filter(|&&l| l == p).count();
        println!("  part {p}: {n} faces (colour #{:02x}{:02x}{:02x})", pal[p][0], pal[p][1], pal[p][2]);
    }
}

fn segment(a: SegmentArgs) -> harmseg::Result<()> {
    let mesh = Arc::new(Mesh::load_with(&a.mesh, &a.load.options())?);
    let strokes = a
        .groups
        .iter()
        .map(|s| s.iter().map(|p| resolve_point(&mesh, p)).collect::<harmseg::Result<Vec<_>>>())
        .collect::<harmseg::Result<Vec<_>>>()?;
    let mut params = if a.preset == "paper" { Params::paper() } else { Params::default() };
    if let Some(n) = a.isolines {
        params.n_isolines = n;
    }
    if let Some(f) = a.end_fraction {
        params.end_fraction = f;
    }
    if let Some(t) = a.t {
        params.t = Some(t);
    }
    if let Some(sigma) = a.score_sigma {
        params.score_sigma = sigma;
    }
    if let Some(e) = a.exclude_ends {
        params.exclude_ends = e;
    }
    // --sigma and --weight refine the weights and the field (the preset's, or those of --kind and
    // --formulation); a value that would not apply is refused, never ignored.
    if let Some(k) = &a.kind {
        params.kind = WeightKind::parse(k, a.sigma.unwrap_or(0.5))?;
    }
    if let Some(sigma) = a.sigma {
        match params.kind {
            WeightKind::Concavity { .. } => params.kind = WeightKind::parse("concavity", sigma)?,
            other => {
                return Err(HarmsegError::InvalidParameter(format!(
                    "--sigma sets the concavity weights' sigma, but the weights are {} (--preset {} or --kind): add --kind concavity",
                    other.name(),
                    a.preset
                )))
            }
        }
    }
    if let Some(f) = &a.formulation {
        params.formulation = Formulation::parse(f, a.weight.unwrap_or(1000.0))?;
    }
    if let Some(weight) = a.weight {
        match params.formulation {
            Formulation::LeastSquares { .. } => params.formulation = Formulation::parse("least_squares", weight)?,
            Formulation::Dirichlet => {
                return Err(HarmsegError::InvalidParameter(format!(
                    "--weight sets the least-squares constraint weight, but the field is dirichlet (--preset {} or --formulation): \
                     add --formulation least_squares",
                    a.preset
                )))
            }
        }
    }
    params.marks_in_field = a.marks_in_field;
    // Each cut's marks, in the mesh's ids (errors name the mark and its stroke).
    let marks = (0..strokes.len())
        .map(|i| {
            let file = CutInput::default()
                .with_marks(marks_of(i, &a.inside, &a.inside_at, true)?, marks_of(i, &a.outside, &a.outside_at, false)?);
            file.from_file(&mesh).map_err(|e| at_stroke(i, e))
        })
        .collect::<harmseg::Result<Vec<_>>>()?;
    let mut s = Segmenter::new(mesh.clone(), params)?;
    if a.as_cut || a.preset == "paper" {
        s.boundary = Boundary::AsCut;
    }
    if let Some(levels) = a.refine {
        s.boundary = Boundary::Optimize { levels, eta: a.eta, lambda: a.lambda };
    }
    if a.exact {
        s.boundary = Boundary::Exact;
    }
    if a.snap {
        let d = SnapParams::default();
        s.boundary = Boundary::Snap(SnapParams {
            lambda: a.snap_lambda.unwrap_or(d.lambda),
            band: a.band.unwrap_or(d.band),
            reach: a.reach.unwrap_or(d.reach),
            crease: a.crease.unwrap_or(d.crease),
            wall: a.wall.unwrap_or(d.wall),
        });
    }
    println!("{}: {} vertices, {} faces", a.mesh.display(), mesh.n_file_vertices(), mesh.n_file_faces());
    if mesh.repairs().changed() {
        println!("repaired: {}", mesh.repairs());
    }
    let mut last = None;
    for (i, (st, mk)) in strokes.iter().zip(marks).enumerate() {
        let input = CutInput::new(vec![st.clone()]).with_marks(mk.inside, mk.outside);
        let seg = s.propose(&input).map_err(|e| at_stroke(i, e))?;
        s.accept(&seg)?;
        let (p, q) = (mesh.vertex_to_file(st[0]), mesh.vertex_to_file(st[st.len() - 1]));
        let with = match (input.inside.len(), input.outside.len()) {
            (0, 0) => String::new(),
            (ni, no) => format!(", {ni} inside and {no} outside mark{}", if ni + no == 1 { "" } else { "s" }),
        };
        println!(
            "\nstroke {} ({p} -> {q}{with}): isoline {} of {} chosen, u = {}",
            i + 1,
            seg.chosen + 1,
            seg.values.len(),
            seg.values[seg.chosen]
        );
        print_table(&seg);
        last = Some(seg);
    }
    let files = write_outputs(&mesh, s.labels(), &a.output, &a.format)?;
    // With one cut, its refined mesh is the whole mesh: write it and its parts too.
    if let (1, Some(r)) = (strokes.len(), last.as_ref().and_then(|g| g.refinement.clone())) {
        let dir = a.output.join("refined");
        let n = write_outputs(&r.mesh, &r.labels, &dir, &a.format)?.len();
        println!("refined mesh: {} vertices, {} faces; wrote {} with its labels and {n} parts", r.mesh.n_vertices(), r.mesh.n_faces(), dir.display());
    }
    let mesh_path = std::fs::canonicalize(&a.mesh).map_err(|e| HarmsegError::Io { path: a.mesh.clone(), source: e })?;
    Session::from_segmenter(Some(&mesh_path), &s)?.save(&a.output.join("session.json"))?;
    println!();
    print_parts(&mesh.labels_to_file(s.labels()));
    println!("wrote {}: labels.seg, colored.ply, session.json and {} part files", a.output.display(), files.len());
    Ok(())
}

/// A mark's error with the stroke whose cut it belongs to.
fn at_stroke(i: usize, e: HarmsegError) -> HarmsegError {
    match e {
        HarmsegError::InvalidMark(m) if !m.starts_with("stroke ") => HarmsegError::InvalidMark(format!("stroke {}: {m}", i + 1)),
        e => e,
    }
}

fn info(path: &Path, opts: &LoadOptions) -> harmseg::Result<()> {
    let (v, f) = harmseg::io::read_mesh(path)?;
    println!("{}", path.display());
    println!("vertices: {}", v.len());
    println!("faces: {} (triangles)", f.len());
    // Report what the load makes of it (the repairs, or in strict mode the refusal).
    match Mesh::from_arrays(v, f, opts) {
        Ok(m) => {
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for p in m.vertices() {
                for k in 0..3 {
                    lo[k] = lo[k].min(p[k]);
                    hi[k] = hi[k].max(p[k]);
                }
            }
            let r = m.repairs();
            println!("repairs: {r}");
            for (name, n) in r.entries() {
                if name != "components" {
                    println!("  {}: {n}", name.replace('_', " "));
                }
            }
            println!("repaired mesh: {} vertices, {} faces", m.n_vertices(), m.n_faces());
            println!("edges: {}", m.edges().len());
            println!("components: {}", m.n_components());
            println!("boundary edges: {}", m.n_boundary_edges());
            println!("euler characteristic: {}", m.n_vertices() as i64 - m.edges().len() as i64 + m.n_faces() as i64);
            println!("bounding box: [{}, {}, {}] .. [{}, {}, {}]", lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]);
            println!("valid: yes");
            Ok(())
        }
        Err(e) => {
            println!("valid: no");
            Err(e)
        }
    }
}

fn replay(session: &Path, out: &Path, format: &str, mesh: Option<&Path>, strict: bool) -> harmseg::Result<()> {
    use harmseg::session::ReplayCheck;
    let sess = Session::load(session)?;
    let on = mesh.map(|p| sess.load_mesh_from(p)).transpose()?;
    let check = if strict { ReplayCheck::Strict } else { ReplayCheck::Tolerant };
    let r = sess.replay_checked(on, check, &harmseg::Progress::none())?;
    if r.differing > 0 {
        eprintln!(
            "harmseg: warning: {} of {} triangles got another label than the session saved (a tie broken differently, \
             e.g. by another CPU or version); the replayed labels are written (--strict refuses)",
            r.differing, r.total
        );
    }
    let s = r.segmenter;
    // Saved again from the replayed Segmenter: the current schema, the mesh path relative to `out`.
    let mesh_path = mesh.map(Path::to_path_buf).or_else(|| sess.mesh_path());
    let again = Session::from_segmenter(mesh_path.as_deref(), &s)?;
    let files = write_outputs(s.mesh(), s.labels(), out, format)?;
    again.save(&out.join("session.json"))?;
    println!("replayed {} cuts of {}", sess.cuts.len(), session.display());
    print_parts(&s.mesh().labels_to_file(s.labels()));
    println!("wrote {}: labels.seg, colored.ply, session.json and {} part files", out.display(), files.len());
    Ok(())
}

fn eval(a: EvalArgs) -> harmseg::Result<()> {
    use harmseg::eval::{run, EvalOptions, Protocol};
    let psb = match a.psb.or_else(|| std::env::var_os("HARMSEG_PSB").map(PathBuf::from)) {
        Some(p) => p,
        None => return Err(HarmsegError::InvalidParameter("give the benchmark folder with --psb DIR (or set HARMSEG_PSB)".into())),
    };
    let opts = EvalOptions { variants: a.variant, protocol: Protocol::parse(&a.protocol)?, max_segs: a.max_segs };
    let ids = (!a.ids.is_empty()).then_some(a.ids.as_slice());
    let t0 = std::time::Instant::now();
    let rep = run(&psb, ids, &opts, a.jobs, !a.quiet, Some(&a.output))?;
    println!("{}", rep.summary_md);
    println!("wrote {}: results.csv, models.csv, categories.csv, summary.md ({:.0}s)", a.output.display(), t0.elapsed().as_secs_f64());
    Ok(())
}
