"""Latency of the Blender extension on a large mesh (docs/BENCHMARKS.md, "Blender").

    .venv-blender/bin/python blender/bench_latency.py [LEVELS] [STROKES]

PSB 161 through Blender's simple subdivision (LEVELS, default 2: 331,776 quads, 663,552
triangles), with the extension installed from target/blender's zip as the tests do. Prints, in
ms: making the document (arrays out of Blender, harmseg's mesh and Segmenter), the background
prepare, and per stroke the time the operator holds Blender's main thread, the time from stroke
release to the shown preview (background proposal plus painting it), and accept.
"""

from __future__ import annotations

import os
import pathlib
import sys
import tempfile
import time

os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="harmseg-bench-")

import bpy  # noqa: E402

REPO = pathlib.Path(__file__).resolve().parents[1]


def main() -> None:
    levels = int(sys.argv[1]) if len(sys.argv) > 1 else 2
    n_strokes = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    z = sorted((REPO / "target" / "blender").glob("harmseg_blender-*.zip"))[0]
    bpy.ops.extensions.package_install_files(filepath=str(z), repo="user_default", enable_on_install=True)
    ext = sys.modules["bl_ext.user_default.harmseg_blender"]
    import harmseg_rs as hs
    import numpy as np

    psb = pathlib.Path(os.environ.get("HARMSEG_PSB") or REPO / ".." / "shared" / "data" / "psb")
    m = hs.Mesh.load(psb / "off" / "161.off")
    me = bpy.data.meshes.new("m161")
    me.from_pydata(m.vertices.tolist(), [], m.faces.tolist())
    obj = bpy.data.objects.new("m161", me)
    bpy.context.scene.collection.objects.link(obj)
    mod = obj.modifiers.new("sub", "SUBSURF")
    mod.subdivision_type, mod.levels = "SIMPLE", levels
    big_me = bpy.data.meshes.new_from_object(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()))
    big = bpy.data.objects.new("big", big_me)
    bpy.context.scene.collection.objects.link(big)
    bpy.context.view_layer.objects.active = big
    big_me.calc_loop_triangles()
    print(f"mesh: {len(big_me.vertices)} vertices, {len(big_me.polygons)} polygons, {len(big_me.loop_triangles)} triangles")

    t = time.perf_counter()
    doc = ext.document.document(big, ext.props.params(bpy.context.scene.harmseg))
    print(f"document: {1000 * (time.perf_counter() - t):.0f} ms")
    t = time.perf_counter()
    doc.prepare_in_background()
    doc.wait()
    print(f"prepare (background): {1000 * (time.perf_counter() - t):.0f} ms")

    human = hs.read_seg(psb / "seg" / "161" / "161_0.seg")
    strokes = [s for _, _, s in hs.simulate_strokes(m, human)][:n_strokes]
    for i, s in enumerate(strokes):
        t = time.perf_counter()
        bpy.ops.harmseg.stroke(vertices=" ".join(map(str, s)), wait=False)
        held = time.perf_counter() - t
        doc.wait()  # what the timer would do: apply the result, paint the preview
        shown = time.perf_counter() - t
        t = time.perf_counter()
        bpy.ops.harmseg.accept()
        acc = time.perf_counter() - t
        t = time.perf_counter()
        doc.wait()  # the new parts' background prepare, while the user looks at the cut
        prep = time.perf_counter() - t
        print(f"stroke {i}: main thread held {1000 * held:.0f} ms, release to preview {1000 * shown:.0f} ms (library {1000 * doc.seconds:.0f} ms), accept {1000 * acc:.0f} ms, then the background prepare {1000 * prep:.0f} ms")
    t = time.perf_counter()
    doc.paint()
    print(f"paint alone: {1000 * (time.perf_counter() - t):.0f} ms")


if __name__ == "__main__":
    main()
