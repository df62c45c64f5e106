"""The parameter panel's settings (per scene), turned into the library's ``Segmenter`` arguments."""

from __future__ import annotations

import bpy

PRESETS = [
    ("default", "Measured best", "The configuration measured best on the benchmark (docs/EVALUATION.md)"),
    ("paper", "Paper", "The paper's exact configuration (concavity weights, 15 isolines, the isoline as the cut)"),
]
BOUNDARIES = [
    ("PRESET", "Preset's", "The preset's boundary mode (snap for the measured best, the isoline for the paper)"),
    ("snap", "Snap", "A minimum cut that snaps the isoline to concave creases and honours side marks"),
    ("as_cut", "Isoline", "The chosen isoline itself (METHOD.md 7)"),
    ("optimize", "Optimize", "Density enhancement and a minimum cut (METHOD.md 8.1-8.2)"),
    ("exact", "Exact split", "Triangles split along the isoline (METHOD.md 8.3)"),
]
KINDS = [
    ("PRESET", "Preset's", "The preset's edge weights"),
    ("cotangent", "Cotangent", "Cotangent weights"),
    ("concavity", "Concavity", "Concavity-aware weights (METHOD.md 2)"),
    ("uniform", "Uniform", "Uniform weights"),
]


class HarmsegSettings(bpy.types.PropertyGroup):
    preset: bpy.props.EnumProperty(name="Preset", items=PRESETS, default="default")
    boundary: bpy.props.EnumProperty(name="Boundary", items=BOUNDARIES, default="PRESET")
    kind: bpy.props.EnumProperty(name="Weights", items=KINDS, default="PRESET")
    n_isolines: bpy.props.IntProperty(name="Isolines", description="Candidate isolines (0: the preset's)", default=0, min=0, max=200)
    marks_in_field: bpy.props.BoolProperty(name="Marks in field", description="Side marks also constrain the harmonic field", default=False)


def params(settings: HarmsegSettings) -> dict:
    """The keyword arguments of ``harmseg_rs.Segmenter`` / ``Segmenter.configure``."""
    p: dict = {"preset": settings.preset}
    if settings.boundary != "PRESET":
        p["boundary"] = settings.boundary
    if settings.kind != "PRESET":
        p["kind"] = settings.kind
    if settings.n_isolines > 0:
        p["n_isolines"] = settings.n_isolines
    if settings.marks_in_field:
        p["marks_in_field"] = True
    return p
