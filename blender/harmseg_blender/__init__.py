"""harmseg in Blender: cut the active mesh into parts from strokes drawn across the boundaries.

A thin client of ``harmseg_rs`` (the library does every geometric step): draw in the 3D
viewport's sidebar tab "harmseg", or script the same operators (``bpy.ops.harmseg.stroke``,
``accept``, ``discard``, ...; see :mod:`.operators`). Parts go to the integer face attribute
``harmseg_part`` and, on request, to face sets, vertex groups, material slots or objects.
docs/BLENDER.md is the user's guide.
"""

from __future__ import annotations

import bpy
from bpy.app.handlers import persistent

from . import document, operators, props, ui

_classes = (props.HarmsegSettings, *operators.classes, *ui.classes)


@persistent
def _after_undo(*_args) -> None:
    """Blender's undo or redo restored the mesh: the Segmenter follows it."""
    document.resync_all()


@persistent
def _after_load(*_args) -> None:
    """A .blend file was opened: documents are made afresh from what its meshes store."""
    document.shutdown()


def register() -> None:
    for c in _classes:
        bpy.utils.register_class(c)
    bpy.types.Scene.harmseg = bpy.props.PointerProperty(type=props.HarmsegSettings)
    bpy.app.handlers.undo_post.append(_after_undo)
    bpy.app.handlers.redo_post.append(_after_undo)
    bpy.app.handlers.load_post.append(_after_load)


def unregister() -> None:
    for h, f in ((bpy.app.handlers.undo_post, _after_undo), (bpy.app.handlers.redo_post, _after_undo), (bpy.app.handlers.load_post, _after_load)):
        if f in h:
            h.remove(f)
    document.shutdown()
    del bpy.types.Scene.harmseg
    for c in reversed(_classes):
        bpy.utils.unregister_class(c)
