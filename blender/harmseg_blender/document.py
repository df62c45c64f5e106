"""harmseg's state for one Blender mesh, over the library's :class:`harmseg_rs.Segmenter`.

The extension is a thin client: every geometric decision (stroke paths, fields, cuts, sessions)
is the library's. This module only moves arrays between Blender and harmseg_rs:

- **Triangles.** harmseg cuts triangles. A Blender mesh goes to it as its ``loop_triangles``
  (Blender's own triangulation of quads and n-gons), vertex ids unchanged, so a stroke's vertex
  ids are Blender's and the library's labels are one per loop triangle.
- **The n-gon rule.** A polygon takes the label that covers the largest share of its area among
  its triangles (ties: the smaller label). A triangle mesh's polygons take their triangle's label.
- **Where the document lives.** On the mesh datablock, so that Blender's undo restores it and it
  is saved in the .blend file: the integer face attribute ``harmseg_part`` (the accepted parts,
  one per polygon), the string property ``harmseg_session`` (the library's session JSON,
  docs/SESSION.md: each accepted cut's strokes, marks, parameters and row, the part names) and
  ``harmseg_pending`` (the strokes and marks of the proposal being drawn). After an undo or redo
  (:func:`resync_all`, run by the ``undo_post`` / ``redo_post`` handlers) the Segmenter is
  brought back in step with what Blender restored: by its own undo / redo where that reaches the
  restored cuts, else by replaying the stored session.
- **Background work.** Every Segmenter call runs on one worker thread (the library releases the
  GIL), so the UI never waits on a solve. A newer proposal cancels the running one through a
  :class:`harmseg_rs.Cancel` token, and a result that is no longer the latest is dropped.
"""

from __future__ import annotations

import json
import re
import threading
import zlib
from concurrent.futures import Future, ThreadPoolExecutor
from typing import Any, Callable, Optional, Sequence

import numpy as np

import bpy
import harmseg_rs as hs

PART_ATTR = "harmseg_part"
PREVIEW_ATTR = "harmseg_preview"
SESSION_PROP = "harmseg_session"
PENDING_PROP = "harmseg_pending"
NAMES_PROP = "harmseg_part_names"


class HarmsegBlenderError(Exception):
    """A refused operation; the message is shown in Blender's error report."""


# --------------------------------------------------------------------------------------------
# Checks and arrays


def check_object(obj: Any) -> bpy.types.Mesh:
    """The mesh of ``obj`` if harmseg can cut it, else :class:`HarmsegBlenderError` saying why.

    Modifiers: harmseg cuts the mesh data, which is what the face attribute, face sets, vertex
    groups and materials address. An object with a modifier shown in the viewport is refused
    (the cut would not be the surface the user draws on): apply or hide the modifiers first."""
    if obj is None:
        raise HarmsegBlenderError("harmseg: no active object; select a mesh object")
    if obj.type != "MESH":
        raise HarmsegBlenderError(f"harmseg cuts mesh objects: {obj.name!r} is a {obj.type.lower()} object")
    if obj.mode != "OBJECT":
        raise HarmsegBlenderError(f"harmseg works in Object Mode: {obj.name!r} is in {obj.mode.replace('_', ' ').title()} Mode")
    shown = [m.name for m in obj.modifiers if m.show_viewport]
    if shown:
        raise HarmsegBlenderError(
            f"harmseg cuts the mesh data, and {obj.name!r} has modifiers that change it in the viewport "
            f"({', '.join(shown)}): apply them or hide them in the viewport first"
        )
    me = obj.data
    if len(me.polygons) == 0:
        raise HarmsegBlenderError(f"harmseg: the mesh {me.name!r} has no faces")
    return me


def positions(me: bpy.types.Mesh) -> np.ndarray:
    """(n, 3) float32 vertex positions, through the attribute (Blender's fast path)."""
    co = np.empty(len(me.vertices) * 3, np.float32)
    attr = me.attributes.get("position")
    if attr is not None:
        attr.data.foreach_get("vector", co)
    else:
        me.vertices.foreach_get("co", co)
    return co.reshape(-1, 3)


def corner_vertices(me: bpy.types.Mesh) -> np.ndarray:
    """The vertex of each corner (loop), through the attribute where Blender has one."""
    lv = np.empty(len(me.loops), np.int32)
    attr = me.attributes.get(".corner_vert")
    if attr is not None:
        attr.data.foreach_get("value", lv)
    else:
        me.loops.foreach_get("vertex_index", lv)
    return lv


def topology_key(me: bpy.types.Mesh) -> tuple:
    """Changes when the mesh's vertices, positions or corners change (an edit since the cuts)."""
    return (len(me.vertices), len(me.polygons), len(me.loops), zlib.crc32(positions(me).tobytes()), zlib.crc32(corner_vertices(me).tobytes()))


def triangulation(me: bpy.types.Mesh) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(vertices (n,3) float64, triangles (t,3), the polygon of each triangle, each triangle's area)."""
    co = positions(me)
    me.calc_loop_triangles()
    t = len(me.loop_triangles)
    tris = np.empty(t * 3, np.int32)
    me.loop_triangles.foreach_get("vertices", tris)
    poly = np.empty(t, np.int32)
    me.loop_triangles.foreach_get("polygon_index", poly)
    area = np.empty(t, np.float32)
    me.loop_triangles.foreach_get("area", area)
    return co.astype(np.float64), tris.reshape(-1, 3).astype(np.int64), poly.astype(np.int64), area.astype(np.float64)


def polygon_labels(tri_labels: np.ndarray, tri_poly: np.ndarray, tri_area: np.ndarray, n_polys: int) -> np.ndarray:
    """The n-gon rule: each polygon takes the label of the largest share of its area among its
    triangles (ties: the smaller label)."""
    tri_labels = np.asarray(tri_labels, np.int64)
    out = np.zeros(n_polys, np.int64)
    if len(tri_labels) == 0:
        return out
    if len(tri_poly) == n_polys:
        out[tri_poly] = tri_labels
        return out
    # Polygons whose triangles agree (all but those along a cut) take that label directly.
    if np.all(tri_poly[1:] >= tri_poly[:-1]):
        starts = np.flatnonzero(np.r_[True, tri_poly[1:] != tri_poly[:-1]])
        lo, hi = np.minimum.reduceat(tri_labels, starts), np.maximum.reduceat(tri_labels, starts)
        out[tri_poly[starts]] = lo
        split = np.isin(tri_poly, tri_poly[starts[lo != hi]])
    else:
        split = np.ones(len(tri_poly), bool)
    if not split.any():
        return out
    lab_s, poly_s, area_s = tri_labels[split], tri_poly[split], tri_area[split]
    k = int(lab_s.max()) + 1
    uniq, inv = np.unique(poly_s * k + lab_s, return_inverse=True)
    area = np.bincount(inv, weights=area_s)
    poly, lab = uniq // k, uniq % k
    order = np.lexsort((lab, -area, poly))
    p = poly[order]
    first = order[np.r_[True, p[1:] != p[:-1]]]
    out[poly[first]] = lab[first]
    return out


def parse_ids(text: str) -> list[int]:
    """Vertex ids from a scripting property: integers separated by spaces, commas or brackets."""
    if re.search(r"[^\d\s,;()\[\]-]", text):
        raise HarmsegBlenderError(f"harmseg: {text!r} is not a list of vertex ids (integers separated by spaces or commas)")
    return [int(x) for x in re.findall(r"-?\d+", text)]


def parse_points(text: str) -> list[tuple[float, float, float]]:
    """3D points from a scripting property: ``x y z`` triples separated by ``;``."""
    pts = []
    for i, chunk in enumerate(c for c in text.split(";") if c.strip()):
        vals = chunk.replace(",", " ").replace("(", " ").replace(")", " ").split()
        try:
            xyz = tuple(float(v) for v in vals)
        except ValueError:
            xyz = ()
        if len(xyz) != 3:
            raise HarmsegBlenderError(f"harmseg: point {i} ({chunk.strip()!r}) is not three numbers x y z")
        pts.append(xyz)
    return pts


def snap_points(obj: bpy.types.Object, points: Sequence[Sequence[float]], tolerance: float = 0.01) -> list[int]:
    """The vertex nearest to each point (object coordinates) among the corners of the polygon
    closest to it; a point farther from the surface than ``tolerance`` x the bounding box's
    diagonal is a stroke off the surface and refused."""
    me = obj.data
    co = positions(me)
    diag = float(np.linalg.norm(co.max(0) - co.min(0))) or 1.0
    ids: list[int] = []
    for i, p in enumerate(points):
        ok, loc, _normal, face = obj.closest_point_on_mesh(p)
        dist = (loc - type(loc)(p)).length if ok else float("inf")
        if not ok or dist > tolerance * diag:
            raise HarmsegBlenderError(
                f"harmseg: stroke point {i} {tuple(round(float(x), 4) for x in p)} is off the surface of {obj.name!r} "
                f"({dist:.3g} away; at most {tolerance * diag:.3g})"
            )
        verts = list(me.polygons[face].vertices)
        d = np.linalg.norm(co[verts] - np.array(loc), axis=1)
        v = verts[int(np.argmin(d))]
        if not ids or ids[-1] != v:
            ids.append(v)
    return ids


# --------------------------------------------------------------------------------------------
# The worker


_executor: Optional[ThreadPoolExecutor] = None
_finished: list[tuple["Document", int, Future]] = []
_finished_lock = threading.Lock()
_timer_on = False
on_result: Optional[Callable[["Document"], None]] = None  # set by the UI: redraw after a result


def _worker() -> ThreadPoolExecutor:
    global _executor
    if _executor is None:
        _executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="harmseg")
    return _executor


def shutdown() -> None:
    """Stops the worker (unregister); running work is cancelled, results dropped."""
    global _executor
    for doc in list(_documents.values()):
        doc.cancel_work()
    if _executor is not None:
        _executor.shutdown(wait=True, cancel_futures=True)
        _executor = None
    _documents.clear()
    with _finished_lock:
        _finished.clear()


def _poll() -> Optional[float]:
    """A bpy.app.timers callback: applies finished background work on the main thread."""
    global _timer_on
    with _finished_lock:
        done = [x for x in _finished if x[2].done()]
        for x in done:
            _finished.remove(x)
        pending = bool(_finished)
    for doc, gen, fut in done:
        doc._finish(gen, fut)
    if pending or any(d.busy for d in _documents.values()):
        return 0.03
    _timer_on = False
    return None


def _watch(doc: "Document", gen: int, fut: Future) -> None:
    global _timer_on
    with _finished_lock:
        _finished.append((doc, gen, fut))
    if not _timer_on:
        _timer_on = True
        bpy.app.timers.register(_poll, first_interval=0.03)


# --------------------------------------------------------------------------------------------
# The document


_documents: dict[int, "Document"] = {}


def find_mesh(uid: int) -> Optional[bpy.types.Mesh]:
    """The mesh whose ``session_uid`` (stable across renames and undo) is ``uid``."""
    for me in bpy.data.meshes:
        if me.session_uid == uid:
            return me
    return None


def document(obj: Any, params: Optional[dict] = None, wait: bool = True) -> "Document":
    """The document of ``obj``'s mesh, made (and its stored session replayed) on first use or
    after the mesh was edited. Making it writes nothing on the mesh. ``wait=False``: harmseg's
    mesh and Segmenter are built on the worker (the document is ``ready`` later; work asked of
    it meanwhile runs after)."""
    me = check_object(obj)
    doc = _documents.get(me.session_uid)
    if doc is not None and doc.key != topology_key(me):
        doc.cancel_work()
        me.pop(SESSION_PROP, None)
        me.pop(PENDING_PROP, None)
        doc = Document(me, params if params is not None else doc.params, wait)
        doc.warning = "the mesh was edited since its cuts: harmseg started again on the edited mesh"
        _documents[doc.uid] = doc
    if doc is None:
        doc = Document(me, params or {}, wait)
        _documents[doc.uid] = doc
    if params is not None and params != doc.params:
        doc.configure(params)
    return doc


class View:
    """What the UI shows of the Segmenter, published by the worker after each change, so the main
    thread never touches a Segmenter the worker may be using."""

    def __init__(self, s: Optional[hs.Segmenter], n_tris: int):
        self.labels = s.labels if s is not None else np.zeros(n_tris, np.int64)
        self.n_parts = s.n_parts if s is not None else 1
        self.part_names = list(s.part_names) if s is not None else ["part 0"]
        self.part_colors = list(s.part_colors) if s is not None else [None]
        self.cuts = s.cuts if s is not None else []
        self.cut_marks = s.cut_marks if s is not None else []
        self.cut_rows = s.cut_rows if s is not None else []
        self.boundary = s.boundary if s is not None else None


class Document:
    """One mesh's Segmenter, triangulation and proposal."""

    def __init__(self, me: bpy.types.Mesh, params: dict, wait: bool = True):
        self.uid = me.session_uid
        self.key = topology_key(me)
        V, F, self.tri_poly, self.tri_area = triangulation(me)
        self.n_polys = len(me.polygons)
        totals = np.empty(self.n_polys, np.int32)
        me.polygons.foreach_get("loop_total", totals)
        self.loop_poly = np.repeat(np.arange(self.n_polys), totals)
        self.params = dict(params)
        self.warning: Optional[str] = None
        self.error: Optional[str] = None
        self.mesh: Optional[hs.Mesh] = None
        self.segmenter: Optional[hs.Segmenter] = None
        self.view = View(None, len(F))
        stored = me.get(SESSION_PROP)
        self.session_text: Optional[str] = stored
        self.strokes: list[list[int]] = []
        self.inside: list[list[int]] = []
        self.outside: list[list[int]] = []
        self.row: Optional[int] = None
        self.proposal: Optional[hs.Segmentation] = None
        self.generation = 0
        self.busy = False
        self.seconds: Optional[float] = None  # stroke release to the proposal, the last one
        self._cancel: Optional[hs.Cancel] = None
        self._prepare_cancel: Optional[hs.Cancel] = None
        pending = me.get(PENDING_PROP)
        if pending:
            self._set_pending(json.loads(pending))

        def build() -> None:
            try:
                self.mesh = hs.Mesh(V, F)
                seg = hs.Segmenter(self.mesh, **self.params)
                self.segmenter = self._replay(stored) if stored else seg
                self.publish()
            except hs.HarmsegError as e:
                self.error = str(e)
                raise

        fut = _worker().submit(build)
        if wait:
            fut.result()
        if pending:
            self.request(wait)

    @property
    def ready(self) -> bool:
        return self.segmenter is not None

    def _segmenter(self) -> hs.Segmenter:
        """On the worker: the Segmenter, or the reason the mesh could not be loaded."""
        if self.segmenter is None:
            raise hs.HarmsegError(self.error or "harmseg could not load the mesh")
        return self.segmenter

    def publish(self) -> None:
        """On the worker: the snapshot the UI reads."""
        self.view = View(self.segmenter, len(self.tri_poly))

    # -- the worker ---------------------------------------------------------------------------

    def call(self, fn: Callable[[], Any]) -> Any:
        """Runs ``fn`` on the worker and waits for it (scripts; the worker keeps the order)."""
        return _worker().submit(fn).result()

    def cancel_work(self) -> None:
        for token in (self._cancel, self._prepare_cancel):
            if token is not None:
                token.cancel()

    def prepare_in_background(self) -> None:
        """Factorizes every part ahead of its first stroke, on the worker; a stroke cancels it."""
        token = hs.Cancel()
        self._prepare_cancel = token

        def job() -> None:
            try:
                self._segmenter().prepare(cancel=token)
            except hs.HarmsegError:
                pass  # cancelled, or a mesh that did not load (reported elsewhere)

        _worker().submit(job)

    def configure(self, params: dict) -> None:
        self.params = dict(params)
        self.call(lambda: (self._segmenter().configure(**self.params), self.publish()))

    # -- the proposal -------------------------------------------------------------------------

    def pending(self) -> dict:
        return {"strokes": self.strokes, "inside": self.inside, "outside": self.outside, "row": self.row}

    def _set_pending(self, p: dict) -> None:
        self.strokes = [list(map(int, s)) for s in p.get("strokes", [])]
        self.inside = [list(map(int, s)) for s in p.get("inside", [])]
        self.outside = [list(map(int, s)) for s in p.get("outside", [])]
        self.row = p.get("row")

    def store_pending(self, me: bpy.types.Mesh) -> None:
        if self.strokes or self.inside or self.outside:
            me[PENDING_PROP] = json.dumps(self.pending())
        else:
            me.pop(PENDING_PROP, None)

    def request(self, wait: bool) -> None:
        """Proposes the cut of the pending strokes and marks: on the worker, the newest request
        cancelling older ones (and a running prepare). ``wait``: block until it is done
        (scripts) and raise its error."""
        import time

        self.generation += 1
        gen = self.generation
        self.cancel_work()
        self.error = None
        if not self.strokes:
            self.proposal = None
            self.busy = False
            self.paint()
            return
        token = hs.Cancel()
        self._cancel = token
        strokes, inside, outside, row = [list(s) for s in self.strokes], [list(s) for s in self.inside], [list(s) for s in self.outside], self.row
        start = time.perf_counter()

        def job() -> tuple[hs.Segmentation, float, np.ndarray]:
            s = self._segmenter()
            seg = s.propose(strokes, inside or None, outside or None, cancel=token)
            if row is not None:
                seg = s.choose_row(seg, row)
            return seg, time.perf_counter() - start, self.colour_corners(seg.labels)  # colours off the main thread

        self.busy = True
        fut = _worker().submit(job)
        if wait:
            try:
                seg, secs, rgba = fut.result()
            except Exception:
                self.busy = False
                raise
            self._apply(gen, seg, secs, rgba)
        else:
            _watch(self, gen, fut)

    def _finish(self, gen: int, fut: Future) -> None:
        try:
            seg, secs, rgba = fut.result()
        except hs.Cancelled:
            return
        except hs.HarmsegError as e:
            if gen == self.generation:
                self.busy = False
                self.error = str(e)
                if on_result:
                    on_result(self)
            return
        self._apply(gen, seg, secs, rgba)
        if on_result:
            on_result(self)

    def _apply(self, gen: int, seg: hs.Segmentation, secs: float, rgba: np.ndarray) -> None:
        if gen != self.generation:
            return  # a newer request superseded it
        self.busy = False
        self.proposal = seg
        self.seconds = secs
        self.paint(rgba)

    def wait(self) -> None:
        """Waits for the running proposal (accept takes the exact, finished one)."""
        _worker().submit(lambda: None).result()
        with _finished_lock:
            mine = [x for x in _finished if x[0] is self]
            for x in mine:
                _finished.remove(x)
        for doc, gen, fut in mine:
            doc._finish(gen, fut)

    # -- accept, discard, rows ----------------------------------------------------------------

    def accept(self) -> int:
        """Accepts the proposal; returns the new number of parts. The new parts are then
        factorized in the background, ahead of their first stroke."""
        self.wait()
        if self.error:
            raise HarmsegBlenderError(f"harmseg: the proposal failed: {self.error}")
        if self.proposal is None:
            raise HarmsegBlenderError("harmseg: nothing to accept: draw a stroke across a boundary first")
        seg = self.proposal
        self.call(lambda: (self._segmenter().accept(seg), self.publish()))
        # The preview already shows the accepted labels (the proposal's own): no repaint.
        self.discard(repaint=False)
        self.store()
        self.prepare_in_background()
        return self.view.n_parts

    def discard(self, repaint: bool = True) -> None:
        self.strokes, self.inside, self.outside, self.row = [], [], [], None
        self.generation += 1
        if self._cancel is not None:
            self._cancel.cancel()
        self.proposal = None
        self.busy = False
        self.error = None
        me = self.mesh_data()
        if me is not None:
            self.store_pending(me)
        if repaint:
            self.paint()

    def mesh_data(self) -> Optional[bpy.types.Mesh]:
        return find_mesh(self.uid)

    # -- what is stored on the mesh -----------------------------------------------------------

    def session_json(self) -> str:
        return self.call(lambda: self._segmenter().session_json())

    def store(self) -> None:
        """Writes the parts (face attribute, names) and the session onto the mesh."""
        me = self.mesh_data()
        if me is None:
            return
        self.session_text = self.session_json() if self.view.cuts else None
        if self.session_text is None:
            me.pop(SESSION_PROP, None)
        else:
            me[SESSION_PROP] = self.session_text
        self.write_parts(me)
        self.store_pending(me)

    def polygon_parts(self) -> np.ndarray:
        return polygon_labels(self.view.labels, self.tri_poly, self.tri_area, self.n_polys)

    def write_parts(self, me: bpy.types.Mesh) -> None:
        set_face_ints(me, PART_ATTR, self.polygon_parts())
        me[NAMES_PROP] = list(self.view.part_names)
        me.update()

    def colours(self, n: int) -> np.ndarray:
        """(n, 3) sRGB in [0, 1]: each part's colour, the palette's where it has none."""
        pal = np.array(hs.part_palette(n), np.float64).reshape(-1, 3) / 255.0
        for i, c in enumerate(self.view.part_colors[:n]):
            if c is not None:
                pal[i] = np.array(c) / 255.0
        return pal

    def colour_corners(self, tri_labels: np.ndarray) -> np.ndarray:
        """Each corner's linear RGBA for the labels of the triangles (the preview's colours)."""
        labels = polygon_labels(tri_labels, self.tri_poly, self.tri_area, self.n_polys)
        linear = srgb_to_linear(self.colours(int(labels.max()) + 1))
        rgba = np.ones((len(self.loop_poly), 4), np.float32)
        rgba[:, :3] = linear[labels[self.loop_poly]]
        return rgba

    def paint(self, rgba: Optional[np.ndarray] = None) -> None:
        """The preview: the parts, and the proposal's new part, as the colour attribute
        ``harmseg_preview`` (per corner, so solid shading's Attribute colour shows it);
        ``rgba``: the corners' colours if already made (on the worker)."""
        me = self.mesh_data()
        if me is None:
            return
        if rgba is None:
            rgba = self.colour_corners(self.proposal.labels if self.proposal is not None else self.view.labels)
        attr = ensure_attribute(me.color_attributes, PREVIEW_ATTR, "FLOAT_COLOR", "CORNER")
        attr.data.foreach_set("color", rgba.ravel())
        me.color_attributes.active_color = attr
        me.update()

    # -- undo ---------------------------------------------------------------------------------

    def _replay(self, stored: str) -> hs.Segmenter:
        seg = hs.Segmenter.from_session_json(stored, mesh=self.mesh)
        seg.configure(**self.params)
        return seg

    def _signature(self) -> list:
        s = self._segmenter()
        return [[c, [m[0], m[1]], r] for c, m, r in zip(s.cuts, s.cut_marks, s.cut_rows)]

    def resync(self, me: bpy.types.Mesh, wait: bool = False) -> None:
        """Brings the Segmenter in step with what Blender's undo or redo restored on the mesh."""
        stored = me.get(SESSION_PROP)
        if stored != self.session_text:
            cuts = json.loads(stored)["cuts"] if stored else []
            target = [[c["strokes"], [c.get("inside", []), c.get("outside", [])], c.get("row")] for c in cuts]

            def step() -> None:
                s = self._segmenter()
                while len(s.cuts) > len(target):
                    s.undo()
                while len(s.cuts) < len(target) and s.redo():
                    pass
                if self._signature() != target:
                    self.segmenter = self._replay(stored) if stored else hs.Segmenter(self.mesh, **self.params)
                self.publish()

            self.cancel_work()
            self.call(step)
            self.session_text = stored
        pending = json.loads(me[PENDING_PROP]) if me.get(PENDING_PROP) else {}
        if pending.get("strokes", []) != self.strokes or pending.get("inside", []) != self.inside or pending.get("outside", []) != self.outside or pending.get("row") != self.row:
            self._set_pending(pending)
            self.request(wait)
        else:
            self.paint()


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    c = np.asarray(c, np.float64)
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def ensure_attribute(attributes: Any, name: str, data_type: str, domain: str) -> Any:
    """The attribute `name` of `attributes` (a mesh's attributes or colour attributes), made, or
    remade if it has another type or domain."""
    attr = attributes.get(name)
    if attr is not None and (attr.domain != domain or attr.data_type != data_type):
        attributes.remove(attr)
        attr = None
    return attr if attr is not None else attributes.new(name, data_type, domain)


def set_face_ints(me: bpy.types.Mesh, name: str, values: np.ndarray) -> None:
    """An integer face attribute (made, or remade if it has another type), through the fast path."""
    attr = ensure_attribute(me.attributes, name, "INT", "FACE")
    attr.data.foreach_set("value", np.ascontiguousarray(values, np.int32))


def resync_all(wait: bool = False) -> None:
    """After Blender's undo or redo: every document back in step with its mesh."""
    for uid, doc in list(_documents.items()):
        me = doc.mesh_data()
        if me is None:
            doc.cancel_work()
            del _documents[uid]
            continue
        try:
            doc.resync(me, wait)
        except hs.HarmsegError as e:
            doc.error = str(e)
