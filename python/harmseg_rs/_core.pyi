"""Type stubs of the native module harmseg_rs._core."""

from os import PathLike
from typing import Any, Literal, Mapping, Optional, Sequence, Union

import numpy as np
import numpy.typing as npt

_Path = Union[str, PathLike[str]]
_Stroke = Union[Sequence[int], npt.NDArray[np.integer]]
_Kind = Literal["uniform", "cotangent", "concavity"]
_Formulation = Literal["least_squares", "dirichlet"]
_Boundary = Literal["as_cut", "optimize", "exact", "snap"]
_Protocol = Literal["one-stroke", "corrective", "corrective-marks"]
#: One side mark: a vertex id (a click) or a sequence of ids (a painted stroke).
_Mark = Union[int, np.integer, Sequence[Union[int, np.integer]], npt.NDArray[np.integer]]
#: A cut's side marks: None, a list of marks, or one bare id (one click).
_Marks = Union[None, int, np.integer, Sequence[_Mark], npt.NDArray[np.integer]]

__version__: str

class HarmsegError(ValueError):
    """Raised for every bad input; the message names the problem."""

class Cancelled(HarmsegError):
    """Work stopped because its :class:`Cancel` token was set; nothing it would have changed changed."""

class Cancel:
    """A cancellation token for :meth:`Segmenter.propose` and :meth:`Segmenter.prepare`: ``cancel()``
    from any thread stops the work at its next check with :class:`Cancelled`. A client running the
    Segmenter on a worker thread (Blender, a notebook) drops superseded work with it."""

    def __init__(self) -> None: ...
    def cancel(self) -> None: ...
    @property
    def cancelled(self) -> bool: ...

class Mesh:
    """A triangle mesh read from a file or arrays, repaired on load unless ``strict``.

    ``vertices`` and ``faces`` are the file's own (a k-gon gives k-2 triangles in fan order); every
    label array has one label per file triangle and every stroke names file vertex ids. The method
    runs on ``repaired`` (welded, degenerate and duplicate triangles set aside, non-manifold edges
    and vertices split, orientation made consistent); ``repairs`` counts what changed. A clean
    *file* of 100,000 vertices or more is also renumbered along space on load (vertices in Z-curve
    order, faces by their lowest vertex), so that neighbours lie close in memory; a mesh from
    arrays keeps the caller's order when nothing needs repair.
    """

    def __init__(self, vertices: npt.ArrayLike, faces: npt.ArrayLike, *, strict: bool = False, weld: bool = True) -> None: ...
    @staticmethod
    def load(path: _Path, *, strict: bool = False, weld: bool = True) -> Mesh:
        """Read an OBJ, OFF, PLY, STL, glTF or GLB file (``strict`` refuses defects, ``weld=False``
        keeps vertices at the same position apart)."""
    def save(self, path: _Path) -> None:
        """Write the file's vertices and triangles as OBJ, OFF or PLY (by extension), atomically."""
    @property
    def vertices(self) -> npt.NDArray[np.float64]:
        """(n, 3) float64: the file's vertices."""
    @property
    def faces(self) -> npt.NDArray[np.int64]:
        """(m, 3) int64: the file's triangles."""
    @property
    def n_vertices(self) -> int: ...
    @property
    def n_faces(self) -> int: ...
    @property
    def n_components(self) -> int: ...
    @property
    def n_boundary_edges(self) -> int: ...
    @staticmethod
    def from_trimesh(tm: Any, *, strict: bool = False, weld: bool = True) -> Mesh:
        """A mesh from a ``trimesh.Trimesh`` (its vertices and faces)."""
    def to_trimesh(self, labels: Optional[npt.ArrayLike] = None) -> Any:
        """The file's vertices and triangles as an unprocessed ``trimesh.Trimesh``, with ``labels``
        as the face attribute ``label``. Needs ``pip install 'harmseg_rs[trimesh]'``."""
    @property
    def repairs(self) -> dict[str, int]:
        """Counts: welded_vertices, unreferenced_vertices, degenerate_faces, duplicate_faces,
        non_manifold_edges, non_manifold_vertices, flipped_faces, non_orientable_components,
        components."""
    @property
    def repaired(self) -> Mesh:
        """The repaired mesh (what the method runs on, renumbered along space for a large file) as a
        mesh of its own."""
    @property
    def file_to_repaired_vertex(self) -> npt.NDArray[np.int64]:
        """(n,) the repaired vertex of each file vertex (-1 when dropped; the first copy when split)."""
    @property
    def file_to_repaired_face(self) -> npt.NDArray[np.int64]:
        """(m,) the repaired face of each file triangle (-1 when set aside)."""
    @property
    def repaired_to_file_vertex(self) -> npt.NDArray[np.int64]: ...
    @property
    def repaired_to_file_face(self) -> npt.NDArray[np.int64]: ...

class Isoline:
    """One component of a level set of a field."""

    @property
    def value(self) -> float: ...
    @property
    def points(self) -> npt.NDArray[np.float64]: ...
    @property
    def closed(self) -> bool: ...
    @property
    def length(self) -> float: ...
    @property
    def component(self) -> int: ...
    @property
    def faces(self) -> list[int]: ...

class Refinement:
    """A cut's boundary after optimization or the exact split (METHOD.md 8)."""

    @property
    def mesh(self) -> Mesh: ...
    @property
    def labels(self) -> npt.NDArray[np.int64]: ...
    @property
    def field(self) -> npt.NDArray[np.float64]: ...
    @property
    def parent_face(self) -> npt.NDArray[np.int64]: ...
    @property
    def original_labels(self) -> npt.NDArray[np.int64]: ...

class Segmentation:
    """A cut: labels, the field and the candidate isolines' table (the paper's Table 1)."""

    @property
    def labels(self) -> npt.NDArray[np.int64]: ...
    @property
    def is_preview(self) -> bool:
        """True for ``Segmenter.preview``'s cuts from a coarse proxy (``accept`` refuses them)."""
    @property
    def chosen(self) -> int:
        """The candidate that makes the cut: the score's choice, or the row picked with
        ``Segmenter.choose_row``."""
    @property
    def best(self) -> int:
        """The candidate the score chose (METHOD.md 6-7)."""
    @property
    def picked(self) -> Optional[int]: ...
    def candidate_segments(self) -> list[npt.NDArray[np.float64]]:
        """Each candidate's level set as line segments: one (k, 2, 3) array per row."""
    @property
    def values(self) -> npt.NDArray[np.float64]: ...
    @property
    def radii(self) -> npt.NDArray[np.float64]: ...
    @property
    def centreness(self) -> npt.NDArray[np.float64]: ...
    @property
    def concavity(self) -> npt.NDArray[np.float64]: ...
    @property
    def score(self) -> npt.NDArray[np.float64]: ...
    @property
    def field(self) -> npt.NDArray[np.float64]: ...
    @property
    def tau(self) -> float: ...
    @property
    def cut(self) -> list[Isoline]: ...
    @property
    def n_parts(self) -> int: ...
    @property
    def strokes(self) -> list[list[int]]: ...
    @property
    def inside(self) -> list[list[int]]:
        """This cut's ``inside`` marks (file vertex ids, one list per mark): their faces are on the
        new part (label ``n_parts - 1``)."""
    @property
    def outside(self) -> list[list[int]]:
        """This cut's ``outside`` marks (file vertex ids, one list per mark): their faces stay in
        the rest of the part."""
    @property
    def refinement(self) -> Optional[Refinement]: ...
    def optimize_boundary(self, levels: int = 1, eta: float = 0.5, lam: float = 1.0) -> Refinement:
        """Density enhancement and the minimum-cut boundary (METHOD.md 8.1-8.2)."""
    def split_exact(self) -> Refinement:
        """Split the triangles along the chosen isoline (METHOD.md 8.3)."""

class Segmenter:
    """Successive cuts on one mesh, each on the part that holds the stroke; factorizations cached."""

    def __init__(
        self,
        mesh: Mesh,
        n_isolines: Optional[int] = None,
        formulation: Optional[_Formulation] = None,
        weight: float = 1000.0,
        kind: Optional[_Kind] = None,
        sigma: float = 0.5,
        t: Optional[float] = None,
        score_sigma: Optional[float] = None,
        boundary: Optional[_Boundary] = None,
        levels: int = 1,
        eta: float = 0.5,
        lam: float = 1.0,
        exclude_ends: Optional[bool] = None,
        preset: Literal["default", "paper"] = "default",
        end_fraction: Optional[float] = None,
        marks_in_field: Optional[bool] = None,
        snap_lambda: Optional[float] = None,
        band: Optional[float] = None,
        reach: Optional[float] = None,
        crease: Optional[float] = None,
        wall: Optional[float] = None,
    ) -> None:
        """``preset="default"``: the best measured configuration (cotangent weights,
        ``exclude_ends``, ``end_fraction=0.1``: path constraints near the ends, docs/EVALUATION.md);
        ``"paper"``: the paper's exact one (concavity weights, 15 isolines, ``end_fraction=0``).
        Arguments given override the preset.

        ``boundary``: None for the preset's (``"snap"`` under ``"default"``, the measured best;
        ``"as_cut"`` under ``"paper"``), ``"as_cut"`` (the isoline), ``"optimize"`` (METHOD.md 8.1-8.2 with
        ``levels``, ``eta``, ``lam``), ``"exact"`` (METHOD.md 8.3) or ``"snap"`` (the snapping
        minimum cut of ``harmseg::cut::snap``, beyond the paper, with ``snap_lambda`` (weight of the
        concavity capacities), ``band`` (the field's doubt in candidate spacings), ``reach`` (a
        contradicting mark's reach over its depth), ``crease`` (how much cheaper a concave edge
        is to cut) and ``wall`` (how much longer a step across a concave edge is for the
        reach); None takes ``SnapParams::default()``: 2, 3, 3, 1, 4). A proposal with side marks
        always takes the snapping cut (with the defaults under a mode other than ``"snap"``).
        ``marks_in_field``: side marks also constrain the field (inside to 1, outside to 0;
        None: the preset's, False)."""
    def configure(
        self,
        n_isolines: Optional[int] = None,
        formulation: Optional[_Formulation] = None,
        weight: float = 1000.0,
        kind: Optional[_Kind] = None,
        sigma: float = 0.5,
        t: Optional[float] = None,
        score_sigma: Optional[float] = None,
        boundary: Optional[_Boundary] = None,
        levels: int = 1,
        eta: float = 0.5,
        lam: float = 1.0,
        exclude_ends: Optional[bool] = None,
        preset: Literal["default", "paper"] = "default",
        end_fraction: Optional[float] = None,
        marks_in_field: Optional[bool] = None,
        snap_lambda: Optional[float] = None,
        band: Optional[float] = None,
        reach: Optional[float] = None,
        crease: Optional[float] = None,
        wall: Optional[float] = None,
    ) -> None:
        """The parameters and boundary mode of the next cuts, with the constructor's arguments and
        defaults; accepted cuts, undo and cached factorizations stay."""
    @property
    def cuts(self) -> list[list[list[int]]]: ...
    @property
    def cut_rows(self) -> list[Optional[int]]:
        """The candidate row picked for each accepted cut (None: the score's choice)."""
    @property
    def cut_marks(self) -> list[tuple[list[list[int]], list[list[int]]]]:
        """The side marks of each accepted cut, in order: ``(inside, outside)``, each a list of
        marks of file vertex ids (both empty for a cut without marks); sessions keep them."""
    @property
    def boundary(self) -> _Boundary:
        """The boundary mode of the next cut."""
    @property
    def part_names(self) -> list[str]: ...
    @property
    def part_colors(self) -> list[Optional[tuple[int, int, int]]]: ...
    def set_part(self, label: int, name: str, color: Optional[tuple[int, int, int]] = None) -> None:
        """Names (and colours) part ``label``; sessions keep it."""
    def save_session(self, path: _Path, mesh_path: Optional[_Path] = None) -> None:
        """Session version 2 (docs/SESSION.md), the mesh path relative to the session file;
        ``mesh_path=None`` for a mesh made from arrays (replay with ``load_session(path, mesh=)``)."""
    def session_json(self, mesh_path: Optional[_Path] = None) -> str:
        """The session as JSON text (what ``save_session`` writes, the mesh path absolute), for a
        client that keeps it in memory rather than in a file."""
    @staticmethod
    def from_session_json(text: str, mesh: Optional[Mesh] = None, *, strict: bool = False) -> Segmenter:
        """Replays a session from its JSON text, as ``load_session`` does from a file."""
    @staticmethod
    def load_session(path: _Path, mesh: Optional[Mesh] = None, *, strict: bool = False) -> Segmenter:
        """Replays a session of any version, from the CLI, Python or the viewer (onto ``mesh`` if
        given). A replay whose labels differ from the session's in a few triangles (a tie broken
        differently, up to 1%) opens with a ``UserWarning`` that counts them; ``strict=True``
        refuses any difference."""
    def choose_row(self, seg: Segmentation, row: Optional[int]) -> Segmentation:
        """The cut candidate ``row`` makes (None: the score's choice), with this Segmenter's
        boundary mode; ``accept`` records the row."""
    def add_stroke(self, stroke: _Stroke) -> Segmentation: ...
    def add_strokes(self, strokes: Sequence[_Stroke]) -> Segmentation: ...
    def propose(
        self, strokes: Sequence[_Stroke], inside: _Marks = None, outside: _Marks = None, *, cancel: Optional[Cancel] = None
    ) -> Segmentation:
        """The cut ``strokes`` (and side marks) would make on the part holding the first stroke,
        not applied (``accept`` applies it). ``inside`` / ``outside``: marks, each one file vertex
        id (a click) or a list of ids (a painted stroke), whose faces go to the new part / stay
        in the rest; a cut with marks takes the snapping cut. A bad mark (an id out of range or
        negative, a vertex both inside and outside, a mark off the cut's part, an empty mark)
        raises ``HarmsegError`` naming it (``inside mark 0``, ...), and nothing accepted changes."""
    def preview(
        self, strokes: Sequence[_Stroke], inside: _Marks = None, outside: _Marks = None, *, cancel: Optional[Cancel] = None
    ) -> Segmentation:
        """A quick look at the cut ``propose`` would make, with the same arguments: the field is
        solved on the part's coarse proxy and prolonged to the part, where the candidates and the
        cut are computed (parts of at least ``preview_sizes[0]`` vertices; a smaller part, or
        strokes whose exact field is already known, get the exact proposal). ``is_preview`` says
        which it is; ``accept`` refuses a preview."""
    @property
    def preview_sizes(self) -> tuple[int, int]:
        """``(from_vertices, proxy_vertices)``: parts of at least ``from_vertices`` vertices
        preview on a proxy of about ``proxy_vertices`` vertices."""
    @preview_sizes.setter
    def preview_sizes(self, sizes: tuple[int, int]) -> None: ...
    def accept(self, seg: Segmentation) -> None: ...
    def prepare(self, parts: Optional[Sequence[int]] = None, *, cancel: Optional[Cancel] = None) -> None:
        """Weights, assembly and factorization of every piece of ``parts`` (all when None) ahead of
        the first stroke, which is then a low-rank update."""
    def rescore(
        self,
        seg: Segmentation,
        n_isolines: Optional[int] = None,
        t: Optional[float] = None,
        score_sigma: Optional[float] = None,
        exclude_ends: Optional[bool] = None,
    ) -> Segmentation:
        """Re-score a proposal for parameters that do not change the field, without solving."""
    @property
    def cache_bytes(self) -> int: ...
    @property
    def cache_budget(self) -> int:
        """The cache's byte budget (default: a quarter of the machine's memory); settable."""
    @cache_budget.setter
    def cache_budget(self, bytes: int) -> None: ...
    @property
    def solve_method(self) -> Literal["auto", "update", "fresh", "onering"]: ...
    @solve_method.setter
    def solve_method(self, method: Literal["auto", "update", "fresh", "onering"]) -> None: ...
    @property
    def one_ring_from(self) -> int:
        """Parts of at least this many vertices take "onering" under "auto" (where it applies)."""
    @one_ring_from.setter
    def one_ring_from(self, n_vertices: int) -> None: ...
    @property
    def last_route(self) -> Optional[Literal["update", "onering", "fresh"]]:
        """The route the last proposal's field took (None before any)."""
    def reproduce(
        self, human: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.int64], list[tuple[int, int, list[int]]], int, int]:
        """Play the simulated user of docs/EVALUATION.md: (labels, strokes, failed, skipped)."""
    def reset(self) -> None:
        """Back to one part with no history; cached factorizations are kept."""
    def undo(self) -> bool: ...
    def redo(self) -> bool: ...
    @property
    def mesh(self) -> Mesh:
        """The mesh this Segmenter cuts (its ids are the Segmenter's)."""
    @property
    def labels(self) -> npt.NDArray[np.int64]: ...
    @property
    def n_parts(self) -> int: ...
    def interact(
        self, *, timeout: Optional[float] = None, args: Sequence[str] = (), env: Optional[Mapping[str, Optional[str]]] = None
    ) -> Segmenter:
        """Opens the native viewer on this Segmenter (added by ``harmseg_rs``): ``hs.view(self)``."""

def vertex_normals(mesh: Mesh) -> npt.NDArray[np.float64]:
    """METHOD.md 1's normals, one row per file vertex like ``mesh.vertices``: a vertex the repair
    welded shares its twin's normal, one it dropped gets zeros."""
def edge_weights_csr(
    mesh: Mesh, kind: _Kind = "concavity", sigma: float = 0.5
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], npt.NDArray[np.int64], int]: ...
def laplacian_csr(
    mesh: Mesh, kind: _Kind = "concavity", sigma: float = 0.5
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.int64], npt.NDArray[np.int64], int]: ...
def stroke_path(mesh: Mesh, stroke: _Stroke) -> npt.NDArray[np.int64]: ...
def harmonic_field(
    mesh: Mesh,
    strokes: Sequence[_Stroke],
    formulation: Optional[_Formulation] = None,
    weight: float = 1000.0,
    kind: Optional[_Kind] = None,
    sigma: float = 0.5,
    preset: Literal["default", "paper"] = "default",
    end_fraction: Optional[float] = None,
) -> npt.NDArray[np.float64]:
    """The harmonic field of the strokes (METHOD.md 4) with the defaults of :func:`segment` and
    :class:`Segmenter`: ``harmonic_field(mesh, s)`` is ``segment(mesh, s).field``. ``preset``
    "default" (cotangent weights, least squares, the path near each end constrained,
    ``end_fraction=0.1``) or "paper" (concavity weights, the ends only); arguments given
    override it."""
def isolines(mesh: Mesh, u: npt.ArrayLike, values: Union[float, npt.ArrayLike]) -> list[Isoline]: ...
def score_isolines(
    radii: Sequence[float], t: Optional[float] = None, sigma: float = 2.0
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64], npt.NDArray[np.float64]]: ...
def segment(
    mesh: Mesh,
    strokes: Sequence[_Stroke],
    n_isolines: Optional[int] = None,
    formulation: Optional[_Formulation] = None,
    weight: float = 1000.0,
    kind: Optional[_Kind] = None,
    sigma: float = 0.5,
    t: Optional[float] = None,
    score_sigma: Optional[float] = None,
    exclude_ends: Optional[bool] = None,
    preset: Literal["default", "paper"] = "default",
    end_fraction: Optional[float] = None,
    inside: _Marks = None,
    outside: _Marks = None,
    marks_in_field: Optional[bool] = None,
    boundary: Optional[Literal["as_cut", "snap"]] = None,
) -> Segmentation:
    """One cut of the whole mesh: labels 1 on the strokes' start side, 0 on the other; the same
    as a Segmenter's first proposal with the same parameters. ``boundary``: ``None`` for the
    preset's (``"snap"``, the snapping cut with its default parameters, under ``"default"``;
    ``"as_cut"``, the isoline, under ``"paper"``). Side marks (``inside`` / ``outside`` as in
    ``Segmenter.propose``) always take the snapping cut."""
def read_seg(path: _Path) -> npt.NDArray[np.int64]: ...
def write_seg(path: _Path, labels: npt.ArrayLike) -> None: ...
def metrics_cut_discrepancy(mesh: Mesh, a: npt.ArrayLike, b: npt.ArrayLike) -> Optional[float]: ...
def metrics_hamming(mesh: Mesh, test: npt.ArrayLike, human: npt.ArrayLike) -> tuple[float, float, float]: ...
def metrics_rand_index_error(a: npt.ArrayLike, b: npt.ArrayLike) -> float: ...
def metrics_consistency_error(
    a: npt.ArrayLike, b: npt.ArrayLike, areas: Optional[npt.ArrayLike] = None
) -> tuple[float, float]: ...
def metrics_evaluate(mesh: Mesh, test: npt.ArrayLike, human: npt.ArrayLike) -> dict[str, Optional[float]]: ...
def simulate_strokes(mesh: Mesh, labels: npt.ArrayLike) -> list[tuple[int, int, list[int]]]:
    """Strokes a user would draw to reproduce a segmentation: (segment, neighbour, [start, end])."""
def eval_benchmark(
    psb: _Path,
    ids: Optional[Sequence[int]] = None,
    variants: Optional[Sequence[str]] = None,
    protocol: _Protocol = "one-stroke",
    jobs: int = 1,
    max_segs: int = 0,
    out: Optional[_Path] = None,
    progress: bool = True,
) -> tuple[list[str], dict[str, str]]:
    """The library's benchmark evaluation: (model results as JSON, the report's files)."""
def eval_model(
    psb: _Path, model: int, variants: Optional[Sequence[str]] = None,
    protocol: _Protocol = "one-stroke", max_segs: int = 0,
) -> str:
    """One model of the evaluation (one Dask task), as JSON."""
def eval_report(results: Sequence[str], protocol: _Protocol = "one-stroke",
                out: Optional[_Path] = None) -> dict[str, str]:
    """The report's files from model results (JSON)."""
def eval_variants() -> list[str]: ...
def write_parts(mesh: Mesh, labels: npt.ArrayLike, directory: _Path, ext: Literal["obj", "ply", "off"] = "obj") -> list[str]: ...
def write_colored_ply(mesh: Mesh, labels: npt.ArrayLike, path: _Path) -> None: ...
def boundary_min_cut(
    mesh: Mesh,
    field: Sequence[float],
    tau: float,
    band: Sequence[bool],
    start_side: Sequence[bool],
    eta: float = 0.5,
    lam: float = 1.0,
) -> tuple[list[int], list[float], list[float], list[tuple[int, int, float]], float, list[bool]]:
    """The METHOD.md 8.2 labelling problem on a band and its exact minimum."""
def refinement_band(mesh: Mesh, field: Sequence[float], tau: float) -> list[bool]: ...
def snap_graph(
    mesh: Mesh,
    field: Sequence[float],
    tau: float,
    half_width: float,
    strokes: Sequence[_Stroke],
    inside: _Marks = None,
    outside: _Marks = None,
    lam: Optional[float] = None,
    band: Optional[float] = None,
    reach: Optional[float] = None,
    crease: Optional[float] = None,
    wall: Optional[float] = None,
) -> tuple[
    list[int], list[float], list[float], list[tuple[int, int, float]], list[bool], list[int], float, list[bool]
]:
    """The snapping cut's labelling problem (``harmseg::cut::snap``) and its exact minimum, all in the
    ids of ``mesh.repaired`` (the file's when nothing was repaired and the mesh is not a large file
    renumbered along space): ``field`` one value per vertex, ``tau`` the level, ``half_width`` the
    field's doubt in field units (a Segmenter uses ``band / (n_isolines + 1)``), strokes and marks
    as vertex ids. Returns (free faces,
    cost_start, cost_end, pairs ``(k, l, weight)`` between free faces ``k < l``, the side of every
    face (True: start; free faces hold their field side), the seed faces (around a stroke start
    or an inside mark), the minimum energy of the free faces' graph, the start labels of the free
    faces at that minimum). ``lam``, ``reach``, ``crease``, ``wall``: ``SnapParams`` (None: its
    default: 1, 2, 1, 4); ``band`` is only checked here (> 0), ``half_width`` gives the doubt."""
def snap_cut(
    mesh: Mesh,
    field: Sequence[float],
    tau: float,
    half_width: float,
    strokes: Sequence[_Stroke],
    inside: _Marks = None,
    outside: _Marks = None,
    lam: Optional[float] = None,
    band: Optional[float] = None,
    reach: Optional[float] = None,
    crease: Optional[float] = None,
    wall: Optional[float] = None,
) -> npt.NDArray[np.bool_]:
    """The snapping cut (``harmseg::cut::snap``) in the ids of ``mesh.repaired``: the start side, one
    flag per face (the minimum of ``snap_graph``, kept where connected to a seed face)."""
def part_palette(n: int) -> list[tuple[int, int, int]]:
    """The colour of parts ``0..n`` as (r, g, b) bytes: the viewer's palette, which a part whose
    colour is None takes in every client."""
def run_viewer(args: Sequence[str]) -> int:
    """Runs the ``harmseg-viewer`` command line in this process (GIL released) until its window
    closes; returns the exit status. Once per process, on the main thread (winit): ``hs.view``
    runs it in a child process."""
