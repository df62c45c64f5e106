"""The sidebar tab "harmseg" of the 3D viewport: drawing, the candidates' table, parameters,
parts and files."""

from __future__ import annotations

import bpy

from . import document as docmod


def _current(context):
    """The active object's document if it has one (the panel never makes one: drawing does)."""
    obj = context.active_object
    if obj is None or obj.type != "MESH":
        return None
    return docmod._documents.get(obj.data.session_uid)


class _Tab:
    """Where every harmseg panel sits: the 3D viewport's sidebar, tab "harmseg"."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "harmseg"


class HARMSEG_PT_main(_Tab, bpy.types.Panel):
    bl_label = "harmseg"

    def draw(self, context):
        layout = self.layout
        obj = context.active_object
        if obj is None or obj.type != "MESH":
            layout.label(text="Select a mesh object", icon="INFO")
            return
        layout.operator("harmseg.draw", icon="GREASEPENCIL")
        doc = _current(context)
        if doc is None:
            return
        if doc.warning:
            layout.label(text=doc.warning, icon="ERROR")
        if doc.error:
            layout.label(text=doc.error, icon="ERROR")
        box = layout.box()
        if not doc.ready and not doc.error:
            box.label(text="Loading the mesh into harmseg...", icon="SORTTIME")
        elif doc.busy:
            box.label(text="Proposing...", icon="SORTTIME")
        elif doc.proposal is not None:
            seg = doc.proposal
            t = f", {doc.seconds * 1000:.0f} ms" if doc.seconds is not None else ""
            box.label(text=f"Preview: {seg.n_parts} parts{t}", icon="HIDE_OFF")
            row = box.row()
            row.operator("harmseg.accept", icon="CHECKMARK")
            row.operator("harmseg.discard", icon="X")
        else:
            box.label(text=f"{doc.view.n_parts} parts, {len(doc.view.cuts)} cuts")


class HARMSEG_PT_candidates(_Tab, bpy.types.Panel):
    bl_label = "Candidates"
    bl_parent_id = "HARMSEG_PT_main"

    @classmethod
    def poll(cls, context):
        doc = _current(context)
        return doc is not None and doc.proposal is not None

    def draw(self, context):
        seg = _current(context).proposal
        col = self.layout.column(align=True)
        head = col.row()
        for t in ("row", "value", "centre", "concave", "score"):
            head.label(text=t)
        for i, (v, c, k, s) in enumerate(zip(seg.values, seg.centreness, seg.concavity, seg.score)):
            r = col.row()
            r.alert = i == seg.chosen
            op = r.operator("harmseg.pick_row", text=f"{i}" + (" *" if i == seg.best else ""), depress=i == seg.chosen)
            op.row = i
            op.wait = False
            for x in (v, c, k, s):
                r.label(text=f"{x:.3f}")
        op = col.operator("harmseg.pick_row", text="The score's choice")
        op.row = -1
        op.wait = False


class HARMSEG_PT_parameters(_Tab, bpy.types.Panel):
    bl_label = "Parameters"
    bl_parent_id = "HARMSEG_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        s = context.scene.harmseg
        col = self.layout.column()
        for name in ("preset", "boundary", "kind", "n_isolines", "marks_in_field"):
            col.prop(s, name)


class HARMSEG_PT_parts(_Tab, bpy.types.Panel):
    bl_label = "Parts"
    bl_parent_id = "HARMSEG_PT_main"

    @classmethod
    def poll(cls, context):
        return _current(context) is not None

    def draw(self, context):
        doc = _current(context)
        layout = self.layout
        for k, name in enumerate(doc.view.part_names):
            op = layout.operator("harmseg.rename_part", text=f"{k}: {name}")
            op.label, op.name = k, name
        col = layout.column(align=True)
        col.operator("harmseg.to_face_sets")
        col.operator("harmseg.to_vertex_groups")
        col.operator("harmseg.to_materials")
        col.operator("harmseg.separate")
        col = layout.column(align=True)
        col.operator("harmseg.export_seg")
        col.operator("harmseg.save_session")
        col.operator("harmseg.open_session")


classes = (HARMSEG_PT_main, HARMSEG_PT_candidates, HARMSEG_PT_parameters, HARMSEG_PT_parts)
