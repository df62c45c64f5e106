"""harmseg's operators: strokes, marks, accept / discard, candidate rows, and where parts go.

Every operator works on the active mesh object and reports a refusal with the library's message
(``harmseg_rs.HarmsegError``) or the extension's (:class:`document.HarmsegBlenderError`); a
refused operator changes nothing on the mesh. Scripts use the same operators::

    bpy.ops.harmseg.stroke(vertices="1916 1949")            # propose the cut of a stroke
    bpy.ops.harmseg.stroke(vertices="120 88", extend=True)  # another stroke for the same cut
    bpy.ops.harmseg.stroke(points="0 0 1; 0 0 -1")          # points on the surface (object space)
    bpy.ops.harmseg.mark(vertices="4001", side="INSIDE")    # a side mark
    bpy.ops.harmseg.accept()

``vertices`` is a string of ids ("A B C", "A, B, C" or "(A, B, C)"): Blender's operator
properties hold arrays of a fixed length only (at most 32), and a stroke has any number of ids.
"""

from __future__ import annotations

import os
from typing import Optional

import numpy as np

import bpy
import bmesh
import harmseg_rs as hs
from bpy_extras.io_utils import ExportHelper, ImportHelper

from . import document as docmod
from .document import HarmsegBlenderError
from .props import params

Refusal = (HarmsegBlenderError, hs.HarmsegError)


def _doc(context, wait: bool = True) -> docmod.Document:
    return docmod.document(context.active_object, params(context.scene.harmseg), wait)


def _marks(text: str) -> list[list[int]]:
    """Marks from a scripting property: one mark per ``;``-separated group of ids."""
    return [m for m in (docmod.parse_ids(g) for g in text.split(";")) if m]


class _Op:
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.active_object is not None

    def execute(self, context):
        try:
            return self.run(context)
        except Refusal as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}


class HARMSEG_OT_stroke(_Op, bpy.types.Operator):
    """Propose the cut of a stroke across a boundary (vertex ids or points on the surface)"""

    bl_idname = "harmseg.stroke"
    bl_label = "harmseg: Stroke"

    vertices: bpy.props.StringProperty(name="Vertices", description="The stroke's vertex ids, e.g. \"1916 1949\"")
    points: bpy.props.StringProperty(name="Points", description="The stroke as points on the surface in object space, \"x y z; x y z\"")
    extend: bpy.props.BoolProperty(name="Extend", description="Add the stroke to the proposed cut", default=False)
    inside: bpy.props.StringProperty(name="Inside", description="Inside marks: ids, one mark per ';' group")
    outside: bpy.props.StringProperty(name="Outside", description="Outside marks: ids, one mark per ';' group")
    wait: bpy.props.BoolProperty(name="Wait", description="Wait for the proposal (scripts); else it arrives in the background", default=True, options={"SKIP_SAVE"})

    def run(self, context):
        obj = context.active_object
        docmod.check_object(obj)
        if self.vertices and self.points:
            raise HarmsegBlenderError("harmseg: give the stroke as vertices or as points, not both")
        ids = docmod.parse_ids(self.vertices) if self.vertices else docmod.snap_points(obj, docmod.parse_points(self.points))
        if len(ids) < 2:
            raise HarmsegBlenderError(f"harmseg: a stroke needs two vertices or more, got {ids}")
        doc = _doc(context)
        before = doc.pending()
        if self.extend:
            doc.strokes = doc.strokes + [ids]
        else:
            doc.strokes, doc.inside, doc.outside = [ids], [], []
        if self.inside:
            doc.inside = doc.inside + _marks(self.inside)
        if self.outside:
            doc.outside = doc.outside + _marks(self.outside)
        doc.row = None
        _propose(doc, before, self.wait)
        self.report({"INFO"}, _summary(doc))
        return {"FINISHED"}


def _propose(doc: docmod.Document, before: dict, wait: bool) -> None:
    """Proposes the pending input; on a refusal the pending input before is restored."""
    try:
        doc.request(wait)
    except Refusal:
        doc._set_pending(before)
        raise
    me = doc.mesh_data()
    if me is not None:
        doc.store_pending(me)


def _summary(doc: docmod.Document) -> str:
    if doc.busy:
        return "harmseg: proposing..."
    if doc.proposal is None:
        return "harmseg: no proposal"
    seg = doc.proposal
    t = f" in {doc.seconds * 1000:.0f} ms" if doc.seconds is not None else ""
    return f"harmseg: proposed a cut into {seg.n_parts} parts (candidate {seg.chosen}){t}; Enter accepts, Esc discards"


class HARMSEG_OT_mark(_Op, bpy.types.Operator):
    """Mark vertices as inside (the new part) or outside (the rest) of the proposed cut"""

    bl_idname = "harmseg.mark"
    bl_label = "harmseg: Side mark"

    vertices: bpy.props.StringProperty(name="Vertices", description="The mark's vertex ids (one: a click)")
    side: bpy.props.EnumProperty(name="Side", items=[("INSIDE", "Inside", "The new part"), ("OUTSIDE", "Outside", "The rest")], default="INSIDE")
    wait: bpy.props.BoolProperty(name="Wait", default=True, options={"SKIP_SAVE"})

    def run(self, context):
        ids = docmod.parse_ids(self.vertices)
        if not ids:
            raise HarmsegBlenderError("harmseg: a mark needs a vertex id")
        doc = _doc(context)
        if not doc.strokes:
            raise HarmsegBlenderError("harmseg: marks refine a proposed cut: draw a stroke first")
        before = doc.pending()
        if self.side == "INSIDE":
            doc.inside = doc.inside + [ids]
        else:
            doc.outside = doc.outside + [ids]
        _propose(doc, before, self.wait)
        self.report({"INFO"}, _summary(doc))
        return {"FINISHED"}


class HARMSEG_OT_accept(_Op, bpy.types.Operator):
    """Accept the proposed cut: its part goes to the face attribute harmseg_part"""

    bl_idname = "harmseg.accept"
    bl_label = "harmseg: Accept cut"

    def run(self, context):
        n = _doc(context).accept()
        self.report({"INFO"}, f"harmseg: {n} parts")
        return {"FINISHED"}


class HARMSEG_OT_discard(_Op, bpy.types.Operator):
    """Discard the proposed cut"""

    bl_idname = "harmseg.discard"
    bl_label = "harmseg: Discard proposal"

    def run(self, context):
        _doc(context).discard()
        return {"FINISHED"}


class HARMSEG_OT_pick_row(_Op, bpy.types.Operator):
    """Take this candidate isoline as the cut"""

    bl_idname = "harmseg.pick_row"
    bl_label = "harmseg: Pick candidate"

    row: bpy.props.IntProperty(name="Row", description="The candidate (-1: the score's choice)", default=-1, min=-1)
    wait: bpy.props.BoolProperty(name="Wait", default=True, options={"SKIP_SAVE"})

    def run(self, context):
        doc = _doc(context)
        if not doc.strokes:
            raise HarmsegBlenderError("harmseg: no proposed cut to pick a candidate of")
        before = doc.pending()
        doc.row = None if self.row < 0 else self.row
        _propose(doc, before, self.wait)
        return {"FINISHED"}


class HARMSEG_OT_rename_part(_Op, bpy.types.Operator):
    """Name a part (kept in the session and the part names)"""

    bl_idname = "harmseg.rename_part"
    bl_label = "harmseg: Rename part"

    label: bpy.props.IntProperty(name="Part", min=0)
    name: bpy.props.StringProperty(name="Name")

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def run(self, context):
        doc = _doc(context)
        doc.call(lambda: (doc._segmenter().set_part(self.label, self.name), doc.publish()))
        doc.store()
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------
# Where the parts go


def _parts(context) -> tuple[docmod.Document, np.ndarray, list[str]]:
    doc = _doc(context)
    if doc.view.n_parts < 2:
        raise HarmsegBlenderError("harmseg: the mesh is one part: accept a cut first")
    return doc, doc.polygon_parts(), list(doc.view.part_names)


class HARMSEG_OT_to_face_sets(_Op, bpy.types.Operator):
    """Make each part a sculpt face set (face set id = part + 1)"""

    bl_idname = "harmseg.to_face_sets"
    bl_label = "harmseg: Parts to face sets"

    def run(self, context):
        _doc_, labels, _ = _parts(context)
        me = context.active_object.data
        docmod.set_face_ints(me, ".sculpt_face_set", labels + 1)
        me.update()
        self.report({"INFO"}, f"harmseg: {labels.max() + 1} face sets")
        return {"FINISHED"}


class HARMSEG_OT_to_vertex_groups(_Op, bpy.types.Operator):
    """Make each part a vertex group named after it (a vertex on a boundary is in both parts' groups)"""

    bl_idname = "harmseg.to_vertex_groups"
    bl_label = "harmseg: Parts to vertex groups"

    def run(self, context):
        _doc_, labels, names = _parts(context)
        obj = context.active_object
        me = obj.data
        lv = docmod.corner_vertices(me)
        loop_part = labels[_doc_.loop_poly]
        for k, name in enumerate(names):
            group = obj.vertex_groups.get(name) or obj.vertex_groups.new(name=name)
            group.remove(list(range(len(me.vertices))))
            group.add(np.unique(lv[loop_part == k]).tolist(), 1.0, "REPLACE")
        self.report({"INFO"}, f"harmseg: {len(names)} vertex groups")
        return {"FINISHED"}


class HARMSEG_OT_to_materials(_Op, bpy.types.Operator):
    """Give each part a material slot of its own, coloured as in the preview"""

    bl_idname = "harmseg.to_materials"
    bl_label = "harmseg: Parts to material slots"

    def run(self, context):
        doc, labels, names = _parts(context)
        obj = context.active_object
        me = obj.data
        colours = docmod.srgb_to_linear(doc.colours(len(names)))
        me.materials.clear()
        for k, name in enumerate(names):
            mname = f"harmseg {obj.name} {name}"
            mat = bpy.data.materials.get(mname) or bpy.data.materials.new(mname)
            rgb = [float(c) for c in colours[k]]
            mat.diffuse_color = (*rgb, 1.0)
            if getattr(mat, "node_tree", None) is None and hasattr(mat, "use_nodes"):
                mat.use_nodes = True
            bsdf = mat.node_tree.nodes.get("Principled BSDF") if mat.node_tree else None
            if bsdf is not None:
                bsdf.inputs["Base Color"].default_value = (*rgb, 1.0)
            me.materials.append(mat)
        docmod.set_face_ints(me, "material_index", labels)
        me.update()
        self.report({"INFO"}, f"harmseg: {len(names)} material slots")
        return {"FINISHED"}


class HARMSEG_OT_separate(_Op, bpy.types.Operator):
    """Separate the parts into objects of their own (the original object is kept, hidden)"""

    bl_idname = "harmseg.separate"
    bl_label = "harmseg: Separate parts"

    def run(self, context):
        _doc_, labels, names = _parts(context)
        obj = context.active_object
        made = []
        for k, name in enumerate(names):
            me = obj.data.copy()
            me.name = f"{obj.data.name}.{name}"
            for key in (docmod.SESSION_PROP, docmod.PENDING_PROP, docmod.NAMES_PROP):
                me.pop(key, None)
            bm = bmesh.new()
            bm.from_mesh(me)
            bm.faces.ensure_lookup_table()
            drop = [f for f in bm.faces if labels[f.index] != k]
            bmesh.ops.delete(bm, geom=drop, context="FACES")
            bm.to_mesh(me)
            bm.free()
            part = obj.copy()
            part.data = me
            part.name = f"{obj.name}.{name}"
            for coll in obj.users_collection:
                coll.objects.link(part)
            made.append(part)
        obj.hide_set(True)
        for o in context.view_layer.objects:
            o.select_set(False)
        for o in made:
            o.select_set(True)
        context.view_layer.objects.active = made[0]
        self.report({"INFO"}, f"harmseg: {len(made)} objects; {obj.name!r} is hidden")
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------
# Files


def _mesh_path(path: str) -> str:
    return os.path.splitext(path)[0] + ".off"


class HARMSEG_OT_export_seg(_Op, ExportHelper, bpy.types.Operator):
    """Write the parts as a .seg file (one label per triangle of the exported .off mesh beside it)"""

    bl_idname = "harmseg.export_seg"
    bl_label = "harmseg: Export labels (.seg)"
    bl_options = {"REGISTER"}
    filename_ext = ".seg"
    filter_glob: bpy.props.StringProperty(default="*.seg", options={"HIDDEN"})

    def run(self, context):
        doc = _doc(context)
        hs.write_seg(self.filepath, doc.view.labels)
        doc.mesh.save(_mesh_path(self.filepath))
        self.report({"INFO"}, f"harmseg: wrote {self.filepath} and {_mesh_path(self.filepath)}")
        return {"FINISHED"}


class HARMSEG_OT_save_session(_Op, ExportHelper, bpy.types.Operator):
    """Save the cuts as a harmseg session (with the triangulated mesh as .off beside it), for the viewer and `harmseg replay`"""

    bl_idname = "harmseg.save_session"
    bl_label = "harmseg: Save session"
    bl_options = {"REGISTER"}
    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})

    def run(self, context):
        doc = _doc(context)
        mesh_path = _mesh_path(self.filepath)
        doc.mesh.save(mesh_path)
        doc.call(lambda: doc.segmenter.save_session(self.filepath, mesh_path=mesh_path))
        self.report({"INFO"}, f"harmseg: wrote {self.filepath} and {mesh_path}")
        return {"FINISHED"}


class HARMSEG_OT_open_session(_Op, ImportHelper, bpy.types.Operator):
    """Replay a harmseg session (from the viewer, the CLI or Python) on this mesh"""

    bl_idname = "harmseg.open_session"
    bl_label = "harmseg: Open session"
    filename_ext = ".json"
    filter_glob: bpy.props.StringProperty(default="*.json", options={"HIDDEN"})

    def run(self, context):
        doc = _doc(context)

        def load() -> None:
            seg = hs.Segmenter.load_session(self.filepath, mesh=doc.mesh)
            seg.configure(**doc.params)
            doc.segmenter = seg
            doc.publish()

        doc.discard()
        doc.call(load)
        doc.store()
        doc.paint()
        self.report({"INFO"}, f"harmseg: {len(doc.view.cuts)} cuts, {doc.view.n_parts} parts")
        return {"FINISHED"}


# --------------------------------------------------------------------------------------------
# Drawing in the viewport


class HARMSEG_OT_draw(bpy.types.Operator):
    """Draw strokes across boundaries on the active mesh: drag to stroke (Shift: add to the cut),
    Ctrl-click an inside mark, Alt-click an outside mark, Enter accepts, Esc discards, right-click ends"""

    bl_idname = "harmseg.draw"
    bl_label = "harmseg: Draw strokes"
    bl_options = {"REGISTER"}

    _path: list
    _points: list
    _extend: bool

    @classmethod
    def poll(cls, context):
        return context.area is not None and context.area.type == "VIEW_3D" and context.active_object is not None

    def invoke(self, context, event):
        try:
            doc = _doc(context, wait=False)
        except Refusal as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        doc.prepare_in_background()
        shading = context.space_data.shading
        shading.type = "SOLID"
        shading.color_type = "ATTRIBUTE"
        doc.paint()
        docmod.on_result = _redraw
        self._path, self._points, self._drawing, self._extend = [], [], False, False
        self._accept_when_ready = False
        self._timer = context.window_manager.event_timer_add(0.05, window=context.window)
        self._handle = bpy.types.SpaceView3D.draw_handler_add(_draw_path, (self,), "WINDOW", "POST_VIEW")
        context.window_manager.modal_handler_add(self)
        self._status(context, doc)
        return {"RUNNING_MODAL"}

    def _status(self, context, doc: Optional[docmod.Document] = None) -> None:
        msg = "harmseg: drag across a boundary (Shift: add a stroke) | Ctrl-click inside, Alt-click outside | Enter accept | Esc discard | right-click end"
        if doc is not None:
            if doc.busy:
                msg = "harmseg: proposing... | " + msg
            elif doc.error:
                msg = f"harmseg: {doc.error} | " + msg
        context.area.header_text_set(msg)

    @staticmethod
    def _in_view(context, event) -> bool:
        """Whether the mouse is over the 3D view itself, not the sidebar, toolbar or headers
        (which may overlap it)."""

        def inside(r) -> bool:
            return r.x <= event.mouse_x < r.x + r.width and r.y <= event.mouse_y < r.y + r.height

        regions = context.area.regions
        if any(r.type in {"UI", "TOOLS", "HEADER", "TOOL_HEADER", "ASSET_SHELF"} and r.width > 1 and inside(r) for r in regions):
            return False
        return any(r.type == "WINDOW" and inside(r) for r in regions)

    def _hit(self, context, event) -> Optional[int]:
        from bpy_extras import view3d_utils

        obj = context.active_object
        # The viewport's main region (drawing may start from the sidebar's button, whose region
        # is not the one under the mouse).
        region = next((r for r in context.area.regions if r.type == "WINDOW"), None)
        rv3d = context.space_data.region_3d
        if region is None or rv3d is None:
            return None
        xy = (event.mouse_x - region.x, event.mouse_y - region.y)
        if not (0 <= xy[0] < region.width and 0 <= xy[1] < region.height):
            return None
        origin = view3d_utils.region_2d_to_origin_3d(region, rv3d, xy)
        direction = view3d_utils.region_2d_to_vector_3d(region, rv3d, xy)
        inv = obj.matrix_world.inverted()
        o = inv @ origin
        d = (inv.to_3x3() @ direction).normalized()
        ok, loc, _n, face = obj.ray_cast(o, d)
        if not ok:
            return None
        me = obj.data
        verts = list(me.polygons[face].vertices)
        best = min(verts, key=lambda v: (me.vertices[v].co - loc).length)
        self._points.append(obj.matrix_world @ loc)
        return best

    def modal(self, context, event):
        context.area.tag_redraw()
        if event.type == "MOUSEMOVE" and self._drawing:
            v = self._hit(context, event)
            if v is not None and (not self._path or self._path[-1] != v):
                self._path.append(v)
            return {"RUNNING_MODAL"}
        if event.type == "MOUSEMOVE":
            return {"PASS_THROUGH"}
        try:
            doc = _doc(context, wait=False)
        except Refusal as e:
            self.report({"ERROR"}, str(e))
            return self._end(context)
        if event.type == "LEFTMOUSE" and event.value == "PRESS":
            if not self._in_view(context, event):
                return {"PASS_THROUGH"}  # the sidebar's buttons (rows, accept) keep working
            self._drawing, self._path, self._points = True, [], []
            self._extend, self._ctrl, self._alt = event.shift, event.ctrl, event.alt
            v = self._hit(context, event)
            if v is not None:
                self._path.append(v)
            return {"RUNNING_MODAL"}
        if event.type == "LEFTMOUSE" and event.value == "RELEASE" and self._drawing:
            self._drawing = False
            path, self._points = self._path, []
            try:
                if self._ctrl or self._alt:
                    if not path:
                        raise HarmsegBlenderError("harmseg: the mark is off the surface")
                    if not doc.strokes:
                        raise HarmsegBlenderError("harmseg: marks refine a proposed cut: draw a stroke first")
                    before = doc.pending()
                    (doc.inside if self._ctrl else doc.outside).append([path[-1]])
                    _propose(doc, before, wait=False)
                elif len(path) >= 2:
                    before = doc.pending()
                    if self._extend and doc.strokes:
                        doc.strokes = doc.strokes + [path]
                    else:
                        doc.strokes, doc.inside, doc.outside = [path], [], []
                    doc.row = None
                    _propose(doc, before, wait=False)
                else:
                    raise HarmsegBlenderError("harmseg: the stroke did not cross the surface: drag from one part into the other")
                _undo_push("harmseg stroke")
            except Refusal as e:
                self.report({"ERROR"}, str(e))
            self._status(context, doc)
            return {"RUNNING_MODAL"}
        if event.type in {"RET", "NUMPAD_ENTER"} and event.value == "PRESS":
            self._accept_when_ready = True
        if self._accept_when_ready:
            if doc.busy:
                context.area.header_text_set("harmseg: waiting for the cut to accept it... (Esc discards)")
                return {"RUNNING_MODAL"} if event.type in {"RET", "NUMPAD_ENTER", "TIMER"} else self._after_wait(context, event)
            self._accept_when_ready = False
            try:
                n = doc.accept()
                self.report({"INFO"}, f"harmseg: {n} parts")
                _undo_push("harmseg accept")
            except Refusal as e:
                self.report({"ERROR"}, str(e))
            self._status(context, doc)
            return {"RUNNING_MODAL"}
        if event.type == "ESC" and event.value == "PRESS":
            if doc.strokes:
                doc.discard()
                _undo_push("harmseg discard")
                self._status(context, doc)
                return {"RUNNING_MODAL"}
            return self._end(context)
        if event.type == "RIGHTMOUSE" and event.value == "PRESS":
            return self._end(context)
        if event.type == "TIMER":
            self._status(context, doc)
        return {"PASS_THROUGH"}

    def _after_wait(self, context, event):
        """While an accept waits for its cut: Esc cancels the accept, other input passes."""
        if event.type == "ESC" and event.value == "PRESS":
            self._accept_when_ready = False
        return {"PASS_THROUGH"}

    def _end(self, context):
        context.window_manager.event_timer_remove(self._timer)
        bpy.types.SpaceView3D.draw_handler_remove(self._handle, "WINDOW")
        if context.area is not None:
            context.area.header_text_set(None)
        return {"FINISHED"}


def _undo_push(message: str) -> None:
    """One undo step for what the drawing operator just did (where Blender has an undo stack)."""
    if bpy.ops.ed.undo_push.poll():
        bpy.ops.ed.undo_push(message=message)


_shader = None


def _draw_path(op: HARMSEG_OT_draw) -> None:
    """The stroke being drawn, as a line (its shader made lazily: background mode has none)."""
    global _shader
    if len(op._points) < 2:
        return
    import gpu
    from gpu_extras.batch import batch_for_shader

    if _shader is None:
        _shader = gpu.shader.from_builtin("UNIFORM_COLOR")
    batch = batch_for_shader(_shader, "LINE_STRIP", {"pos": [tuple(p) for p in op._points]})
    gpu.state.line_width_set(3.0)
    gpu.state.depth_test_set("NONE")
    _shader.uniform_float("color", (1.0, 0.9, 0.1, 1.0))
    batch.draw(_shader)


def _redraw(_doc_: docmod.Document) -> None:
    for window in bpy.context.window_manager.windows:
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                area.tag_redraw()


classes = (
    HARMSEG_OT_stroke,
    HARMSEG_OT_mark,
    HARMSEG_OT_accept,
    HARMSEG_OT_discard,
    HARMSEG_OT_pick_row,
    HARMSEG_OT_rename_part,
    HARMSEG_OT_to_face_sets,
    HARMSEG_OT_to_vertex_groups,
    HARMSEG_OT_to_materials,
    HARMSEG_OT_separate,
    HARMSEG_OT_export_seg,
    HARMSEG_OT_save_session,
    HARMSEG_OT_open_session,
    HARMSEG_OT_draw,
)
