"""Triangle meshes of shapes through OpenCascade's mesher, as trimesh objects (the ``mesh`` extra).

``to_trimesh(shape, tolerance)`` runs ``BRepMesh_IncrementalMesh`` with an
absolute linear deflection ``tolerance`` (model units) and an angular
deflection of 0.5 rad, gathers every face's triangulation (respecting face
orientation and location), and merges the vertices that faces share along
their edges, so a closed solid gives a watertight mesh.  :func:`export_mesh`
writes STL, PLY or GLB atomically.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepMesh import BRepMesh_IncrementalMesh
from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location

from rbcad._files import atomic_write, writable_target
from rbcad._validate import finite_float, positive_float
from rbcad.errors import OpenCascadeError, RbcadError, ShapeError
from rbcad.occ._compat import topods_face
from rbcad.occ.shapes import unwrap

__all__ = ["to_trimesh", "export_mesh", "mesh_target", "MESH_SUFFIXES"]

#: The mesh formats :func:`export_mesh` writes, by suffix (any case).
MESH_SUFFIXES = (".stl", ".ply", ".glb")


def _trimesh() -> Any:
    try:
        import trimesh  # lazy: an optional extra (rbcad[mesh])
    except ImportError as exc:  # pragma: no cover - only without the extra
        raise RbcadError("rbcad.occ.mesh needs trimesh: pip install 'rbcad[mesh]'") from exc
    return trimesh


def to_trimesh(shape: Any, tolerance: float, *, angular_tolerance: float = 0.5) -> Any:
    """A ``trimesh.Trimesh`` of ``shape`` with chordal deviation at most about ``tolerance``."""

    trimesh = _trimesh()
    tol = positive_float("tolerance", tolerance)
    solid = unwrap(shape)
    mesher = BRepMesh_IncrementalMesh(solid, tol, False, finite_float("angular_tolerance", angular_tolerance), True)
    mesher.Perform()
    if not mesher.IsDone():
        raise OpenCascadeError("BRepMesh_IncrementalMesh failed")
    triangulation_of = BRep_Tool.Triangulation_s
    vertices: list[np.ndarray] = []
    faces: list[np.ndarray] = []
    offset = 0
    explorer = TopExp_Explorer(solid, TopAbs_FACE)
    while explorer.More():
        face = topods_face(explorer.Current())
        location = TopLoc_Location()
        triangulation = triangulation_of(face, location)
        if triangulation is None:
            raise OpenCascadeError("a face has no triangulation after meshing")
        transform = location.Transformation()
        nodes = np.array([triangulation.Node(i).Transformed(transform).Coord() for i in range(1, triangulation.NbNodes() + 1)])
        triangles = np.array([triangulation.Triangle(i).Get() for i in range(1, triangulation.NbTriangles() + 1)]) - 1
        if face.Orientation() == TopAbs_REVERSED:
            triangles = triangles[:, ::-1]
        vertices.append(nodes)
        faces.append(triangles + offset)
        offset += nodes.shape[0]
        explorer.Next()
    if not faces:
        raise ShapeError("the shape has no faces to mesh")
    mesh = trimesh.Trimesh(np.concatenate(vertices), np.concatenate(faces), process=False)
    mesh.merge_vertices()
    # Degenerate edges (the poles of a sphere patch, the centre of a NURBS disc) collapse
    # to one vertex: drop the triangles that now repeat a vertex (not thin slivers, which
    # the mesh needs to stay closed).
    f = mesh.faces
    mesh.update_faces((f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2]))
    mesh.remove_unreferenced_vertices()
    return mesh


def mesh_target(path: str | os.PathLike[str]) -> Path:
    """``path`` when a mesh can be written there (``.stl``, ``.ply`` or ``.glb``, in a folder that exists), else an rbcad error."""
    if Path(path).suffix.lower() not in MESH_SUFFIXES:
        raise ShapeError(f"path must end in .stl, .ply or .glb, got {Path(path).name!r}")
    return writable_target(path)


def export_mesh(mesh: Any, path: str | os.PathLike[str]) -> Path:
    """Write ``mesh`` as STL, PLY or GLB (by the suffix), atomically."""
    target = mesh_target(path)
    return atomic_write(target, mesh.export(file_type=target.suffix.lower().lstrip(".")))
