"""The Blender extension, headless: its operators against harmseg_rs's Segmenter on the same
strokes, undo, where parts go, sessions with the CLI, the n-gon rule and bad input."""

from __future__ import annotations

import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np
import pytest

from conftest import EXT, REPO

if EXT is not None:  # else every test's `ext` fixture skips (fails under CI) with the reason
    import bpy
    import harmseg_rs as hs

STROKE = [1916, 1949]  # PSB 161: across the neck


def mesh_object(name: str, V, faces) -> bpy.types.Object:
    me = bpy.data.meshes.new(name)
    me.from_pydata(np.asarray(V).tolist(), [], [list(map(int, f)) for f in faces])
    me.update()
    obj = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(obj)
    bpy.context.view_layer.objects.active = obj
    return obj


def load_161(psb) -> tuple[bpy.types.Object, hs.Mesh]:
    m = hs.Mesh.load(psb / "off" / "161.off")
    return mesh_object("m161", m.vertices, m.faces), m


def part_attr(obj) -> np.ndarray:
    me = obj.data
    a = np.empty(len(me.polygons), np.int32)
    me.attributes["harmseg_part"].data.foreach_get("value", a)
    return a.astype(np.int64)


def mesh_state(obj) -> tuple:
    """Everything an operator could change on a mesh: geometry, attributes, ID properties."""
    me = obj.data
    co = np.empty(len(me.vertices) * 3, np.float32)
    me.vertices.foreach_get("co", co)
    attrs = {}
    for a in me.attributes:
        if a.data_type in {"INT", "FLOAT", "BOOLEAN", "INT8"} and len(a.data):
            v = np.empty(len(a.data), np.float64)
            a.data.foreach_get("value", v)
            attrs[a.name] = v.tobytes()
        else:
            attrs[a.name] = a.data_type
    return (co.tobytes(), len(me.polygons), attrs, {k: str(me[k]) for k in me.keys()}, len(me.materials), len(obj.vertex_groups))


def doc_of(ext, obj):
    return ext.document._documents[obj.data.session_uid]


# --------------------------------------------------------------------------------------------


def test_the_extension_installs_from_its_zip_and_registers_the_scripting_names(ext):
    for name in ("stroke", "mark", "accept", "discard", "pick_row", "to_face_sets", "to_vertex_groups", "to_materials", "separate", "export_seg", "save_session", "open_session", "draw"):
        assert hasattr(bpy.ops.harmseg, name), name
        getattr(bpy.ops.harmseg, name).get_rna_type()  # raises if not registered
    assert ext._after_undo in bpy.app.handlers.undo_post and ext._after_undo in bpy.app.handlers.redo_post
    for name in ("HARMSEG_PT_main", "HARMSEG_PT_candidates", "HARMSEG_PT_parameters", "HARMSEG_PT_parts"):
        panel = getattr(bpy.types, name)  # registered
        assert (panel.bl_space_type, panel.bl_region_type, panel.bl_category) == ("VIEW_3D", "UI", "harmseg"), name
    assert bpy.context.preferences.addons.get("bl_ext.user_default.harmseg_blender") is not None


def test_the_source_package_imports_as_harmseg_blender_with_register_and_unregister(ext):
    import addon_utils

    addon_utils.disable("bl_ext.user_default.harmseg_blender")
    try:
        with pytest.raises(KeyError):
            bpy.ops.harmseg.stroke.get_rna_type()
        sys.path.insert(0, str(REPO / "blender"))
        import harmseg_blender

        harmseg_blender.register()
        bpy.ops.harmseg.stroke.get_rna_type()
        assert harmseg_blender._after_undo in bpy.app.handlers.undo_post
        harmseg_blender.unregister()
        with pytest.raises(KeyError):
            bpy.ops.harmseg.stroke.get_rna_type()
        assert harmseg_blender._after_undo not in bpy.app.handlers.undo_post
    finally:
        sys.path.remove(str(REPO / "blender"))
        addon_utils.enable("bl_ext.user_default.harmseg_blender", default_set=True)
    bpy.ops.harmseg.stroke.get_rna_type()


def test_harmseg_part_equals_the_segmenters_labels_for_the_same_strokes(clean, psb):
    obj, m = load_161(psb)
    human = hs.read_seg(psb / "seg" / "161" / "161_0.seg")
    strokes = [s for _, _, s in hs.simulate_strokes(m, human)][:3]
    ref = hs.Segmenter(m)
    # A first cut of one stroke, a second of two strokes (extend) with an inside mark.
    assert bpy.ops.harmseg.stroke(vertices=" ".join(map(str, strokes[0]))) == {"FINISHED"}
    assert bpy.ops.harmseg.accept() == {"FINISHED"}
    ref.accept(ref.propose([strokes[0]]))
    np.testing.assert_array_equal(part_attr(obj), ref.labels)
    assert len(obj.data.polygons) == len(ref.labels)  # a triangle mesh: one polygon per triangle
    bpy.ops.harmseg.stroke(vertices=str(tuple(strokes[1])))
    bpy.ops.harmseg.stroke(vertices=",".join(map(str, strokes[2])), extend=True)
    seg = ref.propose([strokes[1], strokes[2]])
    inside = int(np.flatnonzero(seg.labels == seg.n_parts - 1)[0])
    v_in = int(m.faces[inside][0])
    bpy.ops.harmseg.mark(vertices=str(v_in), side="INSIDE")
    ref.accept(ref.propose([strokes[1], strokes[2]], inside=[v_in]))
    bpy.ops.harmseg.accept()
    np.testing.assert_array_equal(part_attr(obj), ref.labels)
    assert len(np.unique(part_attr(obj))) == ref.n_parts >= 3
    assert list(obj.data["harmseg_part_names"]) == ref.part_names


def test_a_stroke_of_points_on_the_surface_snaps_to_the_vertices_under_them(clean, psb):
    obj, m = load_161(psb)
    pts = "; ".join(" ".join(f"{x:.9g}" for x in m.vertices[v]) for v in STROKE)
    bpy.ops.harmseg.stroke(points=pts)
    doc = doc_of(clean, obj)
    assert doc.strokes == [STROKE]
    ref = hs.Segmenter(m)
    np.testing.assert_array_equal(doc.proposal.labels, ref.propose([STROKE]).labels)


def test_candidate_rows_preview_and_accept_the_picked_row(clean, psb):
    obj, m = load_161(psb)
    bpy.ops.harmseg.stroke(vertices="1916 1949")
    doc = doc_of(clean, obj)
    row = (doc.proposal.chosen + 2) % len(doc.proposal.values)
    bpy.ops.harmseg.pick_row(row=row)
    ref = hs.Segmenter(m)
    want = ref.choose_row(ref.propose([STROKE]), row)
    np.testing.assert_array_equal(doc.proposal.labels, want.labels)
    bpy.ops.harmseg.accept()
    ref.accept(want)
    np.testing.assert_array_equal(part_attr(obj), ref.labels)
    assert doc.view.cut_rows == [row]


def test_parameters_of_the_panel_reach_the_segmenter(clean, psb):
    obj, m = load_161(psb)
    s = bpy.context.scene.harmseg
    s.preset, s.boundary = "paper", "PRESET"
    try:
        bpy.ops.harmseg.stroke(vertices="1916 1949")
        ref = hs.Segmenter(m, preset="paper")
        doc = doc_of(clean, obj)
        assert doc.view.boundary == "as_cut"
        np.testing.assert_array_equal(doc.proposal.labels, ref.propose([STROKE]).labels)
    finally:
        s.preset = "default"


def snapshot(obj) -> dict:
    """What Blender's undo restores of a mesh: its face attribute and ID properties."""
    me = obj.data
    return {"part": part_attr(obj) if "harmseg_part" in me.attributes else None, "props": {k: me[k] for k in me.keys() if k.startswith("harmseg")}}


def restore(obj, snap: dict) -> None:
    """Puts a snapshot back the way Blender's undo would (ed.undo cannot run in background mode)."""
    me = obj.data
    for k in [k for k in me.keys() if k.startswith("harmseg")]:
        del me[k]
    for k, v in snap["props"].items():
        me[k] = v
    if snap["part"] is not None:
        me.attributes["harmseg_part"].data.foreach_set("value", snap["part"].astype(np.int32))


def test_undo_and_redo_keep_the_segmenter_in_step_with_the_mesh(clean, psb):
    obj, m = load_161(psb)
    ext = clean
    human = hs.read_seg(psb / "seg" / "161" / "161_0.seg")
    strokes = [s for _, _, s in hs.simulate_strokes(m, human)][:3]
    s0 = snapshot(obj)
    bpy.ops.harmseg.stroke(vertices=" ".join(map(str, strokes[0])))
    s_stroke = snapshot(obj)
    bpy.ops.harmseg.accept()
    s1 = snapshot(obj)
    doc = doc_of(ext, obj)
    labels1 = doc.view.labels.copy()
    bpy.ops.harmseg.stroke(vertices=" ".join(map(str, strokes[1])))
    bpy.ops.harmseg.accept()
    s2 = snapshot(obj)
    labels2 = doc.view.labels.copy()
    seg_obj = doc.segmenter

    # Undo the second accept and its stroke: the Segmenter's own undo, no replay.
    restore(obj, s1)
    ext._after_undo()
    doc.wait()
    assert doc.segmenter is seg_obj and doc.view.n_parts == 2 and doc.proposal is None
    np.testing.assert_array_equal(doc.view.labels, labels1)
    # Redo: the Segmenter's redo.
    restore(obj, s2)
    ext._after_undo()
    assert doc.segmenter is seg_obj and doc.view.n_parts == 3
    np.testing.assert_array_equal(doc.view.labels, labels2)
    # Undo to the proposed first stroke: no cut, the proposal shown again.
    restore(obj, s_stroke)
    ext._after_undo()
    doc.wait()
    assert doc.view.n_parts == 1 and doc.strokes == [strokes[0]] and doc.proposal is not None
    # A different cut after the undo, then a restore of the lost branch: replayed from its session.
    bpy.ops.harmseg.stroke(vertices=" ".join(map(str, strokes[2])))
    bpy.ops.harmseg.accept()
    restore(obj, s2)
    ext._after_undo()
    assert doc.view.cuts == [[strokes[0]], [strokes[1]]]
    np.testing.assert_array_equal(doc.view.labels, labels2)
    # Back to before anything: one part again.
    restore(obj, s0)
    ext._after_undo()
    doc.wait()
    assert doc.view.n_parts == 1 and not doc.view.cuts and doc.proposal is None
    # The accepted labels Blender restored and the Segmenter's agree at every step above.
    restore(obj, s2)
    ext._after_undo()
    np.testing.assert_array_equal(part_attr(obj), doc.view.labels)


def two_cuts(psb):
    obj, m = load_161(psb)
    human = hs.read_seg(psb / "seg" / "161" / "161_0.seg")
    for _, _, s in hs.simulate_strokes(m, human)[:2]:
        bpy.ops.harmseg.stroke(vertices=" ".join(map(str, s)))
        bpy.ops.harmseg.accept()
    return obj, m, part_attr(obj)


def test_parts_become_face_sets_vertex_groups_material_slots_and_objects(clean, psb):
    obj, m, labels = two_cuts(psb)
    me = obj.data
    n = labels.max() + 1
    assert n == 3
    bpy.ops.harmseg.to_face_sets()
    fs = np.empty(len(me.polygons), np.int32)
    me.attributes[".sculpt_face_set"].data.foreach_get("value", fs)
    np.testing.assert_array_equal(fs, labels + 1)

    bpy.ops.harmseg.to_vertex_groups()
    names = list(me["harmseg_part_names"])
    for k, name in enumerate(names):
        g = obj.vertex_groups[name]
        members = {v.index for v in me.vertices if any(e.group == g.index for e in v.groups)}
        want = {int(v) for f in np.flatnonzero(labels == k) for v in me.polygons[f].vertices}
        assert members == want, name

    bpy.ops.harmseg.to_materials()
    assert len(me.materials) == n
    mi = np.empty(len(me.polygons), np.int32)
    me.polygons.foreach_get("material_index", mi)
    np.testing.assert_array_equal(mi, labels)
    assert len({tuple(round(c, 3) for c in mat.diffuse_color) for mat in me.materials}) == n

    before = {o.name for o in bpy.data.objects}
    bpy.ops.harmseg.separate()
    made = [o for o in bpy.data.objects if o.name not in before]
    assert len(made) == n
    counts = sorted(len(o.data.polygons) for o in made)
    assert counts == sorted(np.bincount(labels).tolist())
    assert sum(counts) == len(me.polygons)
    assert obj.hide_get() and obj.name in bpy.data.objects  # the original is kept


def test_a_session_saved_in_blender_replays_in_the_cli_and_the_reverse(clean, psb, cli, tmp_path):
    obj, m, labels = two_cuts(psb)
    path = tmp_path / "blender" / "cuts.json"
    path.parent.mkdir()
    bpy.ops.harmseg.save_session(filepath=str(path))
    assert path.exists() and (tmp_path / "blender" / "cuts.off").exists()
    out = tmp_path / "replayed"
    r = subprocess.run([str(cli), "replay", str(path), "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    np.testing.assert_array_equal(hs.read_seg(out / "labels.seg"), labels)

    # The reverse: a cut made by the CLI on the PSB file opens in Blender on the same mesh.
    cli_out = tmp_path / "cli"
    r = subprocess.run([str(cli), "segment", str(psb / "off" / "161.off"), "--stroke", *map(str, STROKE), "-o", str(cli_out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    obj2, _ = load_161(psb)
    bpy.ops.harmseg.open_session(filepath=str(cli_out / "session.json"))
    np.testing.assert_array_equal(part_attr(obj2), hs.read_seg(cli_out / "labels.seg"))
    assert doc_of(clean, obj2).view.cuts == [[STROKE]]

    # .seg export: one label per triangle of the .off written beside it.
    seg_path = tmp_path / "parts.seg"
    bpy.ops.harmseg.export_seg(filepath=str(seg_path))
    np.testing.assert_array_equal(hs.read_seg(seg_path), part_attr(obj2))
    assert hs.Mesh.load(tmp_path / "parts.off").n_faces == len(part_attr(obj2))


def quad_tube(rings: int = 41, around: int = 24, neck: int = 20):
    """A tube of quads, narrow at ring ``neck``, closed by two n-gon caps (``around`` sides); its
    rings are tilted, so that a cut across the tube runs through quads, not along their edges."""
    V = []
    for r in range(rings):
        z = r / (rings - 1) * 4.0 - 2.0
        rad = 1.0 - 0.6 * np.exp(-(((r - neck) / 3.0) ** 2))
        for a in range(around):
            t = 2 * np.pi * (a + 0.5 * (r % 2)) / around
            tilt = 0.25 * np.cos(t) if 0 < r < rings - 1 else 0.0
            V.append((rad * np.cos(t), rad * np.sin(t), z + tilt))
    F = []
    for r in range(rings - 1):
        for a in range(around):
            b = (a + 1) % around
            F.append((r * around + a, r * around + b, (r + 1) * around + b, (r + 1) * around + a))
    F.append(tuple(reversed(range(around))))
    F.append(tuple((rings - 1) * around + a for a in range(around)))
    return np.array(V), F


def test_the_n_gon_rule_gives_a_split_polygon_the_label_of_most_of_its_area(clean):
    V, F = quad_tube()
    obj = mesh_object("tube", V, F)
    # The isoline as the cut: it runs through the quads (a snapping cut would follow their edges).
    bpy.context.scene.harmseg.boundary = "as_cut"
    try:
        bpy.ops.harmseg.stroke(vertices=f"{5 * 24} {36 * 24 + 3}")
        bpy.ops.harmseg.accept()
    finally:
        bpy.context.scene.harmseg.boundary = "PRESET"
    me = obj.data
    doc = doc_of(clean, obj)
    tri_labels = doc.view.labels
    me.calc_loop_triangles()
    assert len(tri_labels) == len(me.loop_triangles) > len(me.polygons)
    # Independent of the extension's numpy: per polygon, sum its triangles' areas by label.
    want = np.zeros(len(me.polygons), np.int64)
    split = 0
    per: dict[int, dict[int, float]] = {}
    for i, lt in enumerate(me.loop_triangles):
        per.setdefault(lt.polygon_index, {}).setdefault(int(tri_labels[i]), 0.0)
        per[lt.polygon_index][int(tri_labels[i])] += lt.area
    for p, areas in per.items():
        want[p] = min(areas, key=lambda k: (-areas[k], k))
        split += len(areas) > 1
    np.testing.assert_array_equal(part_attr(obj), want)
    assert split > 0, "the cut split no polygon: the rule was not exercised"
    assert len(np.unique(want)) == 2
    # The caps (24-gons) are whole parts of either side.
    assert part_attr(obj)[-1] != part_attr(obj)[-2]


@pytest.mark.parametrize(
    "make, call, message",
    [
        ("camera", lambda: bpy.ops.harmseg.stroke(vertices="0 1"), "cuts mesh objects"),
        ("empty_mesh", lambda: bpy.ops.harmseg.stroke(vertices="0 1"), "has no faces"),
        ("modifier", lambda: bpy.ops.harmseg.stroke(vertices="1916 1949"), "modifiers"),
        ("psb", lambda: bpy.ops.harmseg.stroke(points="100 100 100; 101 100 100"), "off the surface"),
        ("psb", lambda: bpy.ops.harmseg.stroke(vertices="1916 99999999"), "99999999"),
        ("psb", lambda: bpy.ops.harmseg.stroke(vertices="1916 1916"), "1916"),
        ("psb", lambda: bpy.ops.harmseg.stroke(vertices="1916 x"), "not a list of vertex ids"),
        ("psb", lambda: bpy.ops.harmseg.accept(), "nothing to accept"),
        ("psb", lambda: bpy.ops.harmseg.mark(vertices="12"), "draw a stroke first"),
        ("psb", lambda: bpy.ops.harmseg.separate(), "one part"),
    ],
)
def test_bad_input_is_refused_with_the_message_and_the_mesh_unchanged(clean, psb, make, call, message):
    if make == "camera":
        cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
        bpy.context.scene.collection.objects.link(cam)
        bpy.context.view_layer.objects.active = cam
        obj = None
    elif make == "empty_mesh":
        obj = mesh_object("empty", [(0, 0, 0), (1, 0, 0), (0, 1, 0)], [])
    else:
        obj, _ = load_161(psb)
        if make == "modifier":
            obj.modifiers.new("Subdivision", "SUBSURF")
    before = mesh_state(obj) if obj is not None else None
    with pytest.raises(RuntimeError, match=message):
        call()
    if obj is not None:
        assert mesh_state(obj) == before


def test_a_refused_stroke_keeps_the_proposal_before_it(clean, psb):
    obj, m = load_161(psb)
    bpy.ops.harmseg.stroke(vertices="1916 1949")
    doc = doc_of(clean, obj)
    labels = doc.proposal.labels.copy()
    state = mesh_state(obj)
    with pytest.raises(RuntimeError, match="99999999"):
        bpy.ops.harmseg.stroke(vertices="5 99999999", extend=True)
    assert doc.strokes == [STROKE]
    np.testing.assert_array_equal(doc.proposal.labels, labels)
    assert mesh_state(obj) == state


def subdivided_161(psb, levels: int) -> bpy.types.Object:
    """PSB 161 through Blender's simple subdivision (quads), applied: a large mesh."""
    obj, _ = load_161(psb)
    mod = obj.modifiers.new("sub", "SUBSURF")
    mod.subdivision_type, mod.levels = "SIMPLE", levels
    dg = bpy.context.evaluated_depsgraph_get()
    me = bpy.data.meshes.new_from_object(obj.evaluated_get(dg))
    obj.modifiers.remove(mod)
    big = bpy.data.objects.new("big", me)
    bpy.context.scene.collection.objects.link(big)
    bpy.context.view_layer.objects.active = big
    return big


def test_proposals_run_in_the_background_and_the_newest_wins(clean, psb):
    big = subdivided_161(psb, 1)
    me = big.data
    assert len(me.polygons) == 4 * 27648 // 4 * 3 or len(me.polygons) > 80000
    doc = clean.document.document(big, {})
    doc.call(lambda: doc.segmenter.prepare())
    # Two strokes in a row without waiting: the operator returns at once, the first is
    # superseded (cancelled or dropped) and the shown proposal is the second's.
    bpy.ops.harmseg.stroke(vertices="1916 1949", wait=False)
    assert doc.busy or doc.proposal is not None
    bpy.ops.harmseg.stroke(vertices="1949 1916", wait=False)
    doc.wait()
    assert not doc.busy and doc.proposal is not None
    assert doc.proposal.strokes == [[1949, 1916]]
    ref = hs.Segmenter(doc.mesh)
    np.testing.assert_array_equal(doc.proposal.labels, ref.propose([[1949, 1916]]).labels)
    # A cancelled proposal leaves nothing behind, and a Cancel token stops prepare too.
    token = hs.Cancel()
    token.cancel()
    with pytest.raises(hs.Cancelled):
        doc.call(lambda: doc.segmenter.propose([[1916, 1949]], cancel=token))
    assert doc.view.n_parts == 1


def test_a_picture_of_a_cut_renders_headless_with_cycles(clean, psb, tmp_path):
    obj, m = load_161(psb)
    human = hs.read_seg(psb / "seg" / "161" / "161_0.seg")
    for s in [STROKE] + [s for _, _, s in hs.simulate_strokes(m, human)[:2]]:
        bpy.ops.harmseg.stroke(vertices=" ".join(map(str, s)))
        bpy.ops.harmseg.accept()
    bpy.ops.harmseg.to_materials()
    scene = bpy.context.scene
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    scene.collection.objects.link(cam)
    scene.camera = cam
    co = np.array([v.co for v in obj.data.vertices])
    centre, size = (co.max(0) + co.min(0)) / 2, float(np.ptp(co, axis=0).max())
    # Seen along the axis of the smallest extent, from a little aside.
    thin = int(np.argmin(np.ptp(co, axis=0)))
    view = np.zeros(3)
    view[thin] = 1.0
    aside = np.zeros(3)
    aside[(thin + 1) % 3] = 0.35
    eye = centre + 2.0 * size * (view + aside)
    cam.location = tuple(eye)
    from mathutils import Vector

    cam.rotation_euler = (Vector(tuple(centre)) - Vector(tuple(eye))).to_track_quat("-Z", "Y").to_euler()
    light = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    light.rotation_euler = (np.radians(50), np.radians(10), np.radians(20))
    scene.collection.objects.link(light)
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 16
    scene.render.resolution_x, scene.render.resolution_y = 480, 480
    out = pathlib.Path(os.environ.get("HARMSEG_BLENDER_PICTURE") or tmp_path / "cut.png")
    scene.render.filepath = str(out)
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(str(out))
    px = np.array(img.pixels[:]).reshape(-1, 4)[:, :3]
    # Each part's material colour shows: pixels near each part's hue exist.
    for mat in obj.data.materials:
        c = np.array(mat.diffuse_color[:3]) ** (1 / 2.2)
        hue = c / c.sum()
        near = np.abs(px / np.maximum(px.sum(1, keepdims=True), 1e-6) - hue).max(1) < 0.04
        assert near.sum() > 50, mat.name


class _Area:
    def __init__(self):
        self.header = None

    def header_text_set(self, text):
        self.header = text

    def tag_redraw(self):
        pass


def test_the_drawing_operator_turns_mouse_input_into_strokes_marks_accept_and_discard(clean, psb):
    """The modal operator's input handling, with scripted events: the ray cast under the mouse
    (which needs a window) is replaced by the vertex each event lands on."""
    import types

    obj, m = load_161(psb)
    op = types.SimpleNamespace(_drawing=False, _path=[], _points=[], _extend=False, _ctrl=False, _alt=False, _accept_when_ready=False, reports=[])
    landing = iter([])
    op._hit = lambda context, event: next(landing)
    op._in_view = lambda context, event: True
    op.report = lambda kind, msg: op.reports.append((kind, msg))
    op._end = lambda context: {"FINISHED"}
    for name in ("_status", "_after_wait"):
        setattr(op, name, types.MethodType(getattr(clean.operators.HARMSEG_OT_draw, name), op))
    ctx = types.SimpleNamespace(active_object=obj, scene=bpy.context.scene, area=_Area())

    def ev(type_, value="NOTHING", shift=False, ctrl=False, alt=False):
        return types.SimpleNamespace(type=type_, value=value, shift=shift, ctrl=ctrl, alt=alt)

    modal = clean.operators.HARMSEG_OT_draw.modal

    def drag(vertices, **mods):
        nonlocal landing
        landing = iter(vertices)
        assert modal(op, ctx, ev("LEFTMOUSE", "PRESS", **mods)) == {"RUNNING_MODAL"}
        for _ in vertices[1:]:
            assert modal(op, ctx, ev("MOUSEMOVE")) == {"RUNNING_MODAL"}
        assert modal(op, ctx, ev("LEFTMOUSE", "RELEASE")) == {"RUNNING_MODAL"}

    # A drag over 1916 -> 1916 (repeated under the mouse) -> 1949 is the stroke [1916, 1949].
    drag([1916, 1916, 1949])
    doc = doc_of(clean, obj)
    doc.wait()
    assert doc.strokes == [STROKE] and doc.proposal is not None
    ref = hs.Segmenter(m)
    np.testing.assert_array_equal(doc.proposal.labels, ref.propose([STROKE]).labels)
    # Shift adds a stroke to the cut; Ctrl-click an inside mark, Alt-click an outside one.
    human = hs.read_seg(psb / "seg" / "161" / "161_0.seg")
    other = [s for _, _, s in hs.simulate_strokes(m, human)][1]
    drag(other, shift=True)
    assert doc.strokes == [STROKE, other]
    seg = ref.propose([STROKE, other])
    v_in = int(m.faces[np.flatnonzero(seg.labels == 1)[0]][0])
    v_out = int(m.faces[np.flatnonzero(seg.labels == 0)[0]][0])
    drag([v_in], ctrl=True)
    drag([v_out], alt=True)
    assert doc.inside == [[v_in]] and doc.outside == [[v_out]]
    doc.wait()
    want = ref.propose([STROKE, other], inside=[v_in], outside=[v_out])
    np.testing.assert_array_equal(doc.proposal.labels, want.labels)
    # A drag off the surface is refused with a message and changes nothing.
    drag([None, None])
    assert any("did not cross the surface" in msg for _, msg in op.reports)
    assert doc.strokes == [STROKE, other]
    # Enter accepts (after the proposal is done), Esc discards, a second Esc ends drawing.
    assert modal(op, ctx, ev("RET", "PRESS")) == {"RUNNING_MODAL"}
    assert doc.view.n_parts == 2 and not doc.strokes
    ref.accept(want)
    np.testing.assert_array_equal(part_attr(obj), ref.labels)
    drag([1916, 1949])
    assert doc.strokes
    assert modal(op, ctx, ev("ESC", "PRESS")) == {"RUNNING_MODAL"}
    assert not doc.strokes and doc.proposal is None and doc.view.n_parts == 2
    assert modal(op, ctx, ev("ESC", "PRESS")) == {"FINISHED"}
    # Other input passes through to Blender (navigation).
    assert modal(op, ctx, ev("MIDDLEMOUSE", "PRESS")) == {"PASS_THROUGH"}
