"""One shape of a retrieval index: :func:`compute_record` (read, repair, eigenbasis, area,
volume — the work a Dask worker does), the :class:`Record` it becomes, and its shape file
(mesh and :meth:`~specgeo.spectrum.Basis.to_arrays` arrays, checksum verified)."""

from __future__ import annotations

import json
import os
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import IndexFormatError, InputError, MeshError, SpecgeoError, SpecgeoWarning
from ..mesh import read_mesh, repair
from ..mesh.core import Mesh
from ..operators import cotan_laplacian
from ..spectrum import eigenbasis
from ..spectrum.basis import Basis
from .index_files import _UNREADABLE, RECORD_FORMAT, _read_checked, _write_checked
from .shapedna import enclosed_volume

BASIS_DEFAULTS = dict(k=100, mass="fem")


def compute_record(data: bytes, suffix: str, k: int, mass: str) -> dict:
    """The stored part of one shape, from the bytes of its mesh file: the repaired mesh,
    its first ``k + c − 1`` cotangent/``mass`` eigenpairs (c connected components, so at
    least ``k − 1`` non-zero modes), area and enclosed volume (NaN if open).
    Bad input returns ``{"error": message}`` (no retry helps it)."""

    tmp = tempfile.mkdtemp()
    path = Path(tmp) / f"mesh{suffix}"
    try:
        path.write_bytes(data)
        mesh = read_mesh(path)
        if not isinstance(mesh, Mesh):
            raise InputError(f"a retrieval index takes triangle meshes, got {type(mesh).__name__}")
        fixed = repair(mesh)
        mesh = fixed.mesh
        if mesh.n_vertices < 4:
            raise MeshError(f"{mesh.n_vertices} vertices left after repair")
        k_zero = int(k) + mesh.n_components - 1   # one zero mode per component
        basis = eigenbasis(cotan_laplacian(mesh, mass=mass), min(k_zero, mesh.n_vertices - 1))
    except (SpecgeoError, ValueError, OSError) as exc:
        return {"error": f"{type(exc).__name__}: {exc}".replace(str(path), "<mesh>")}
    finally:
        path.unlink(missing_ok=True)
        os.rmdir(tmp)
    try:
        volume = enclosed_volume(mesh)
    except ValueError:
        volume = float("nan")
    return dict(vertices=mesh.vertices, faces=mesh.faces, **basis.to_arrays(),
                n_zero=int(basis.info["n_zero"]), area=mesh.area, volume=volume,
                repair_log=fixed.log, seconds=float(basis.info["seconds"]))


@dataclass
class Record:
    """One stored shape: its (repaired) ``mesh``, ``basis`` and ``meta`` (provenance,
    area, volume, repair log)."""

    name: str
    mesh: Mesh
    basis: Basis
    meta: dict

    @classmethod
    def from_result(cls, name: str, res: dict, meta: dict) -> Record:
        basis = Basis.from_arrays(res, {"n_zero": int(res["n_zero"])})
        return cls(name, Mesh(res["vertices"], res["faces"]), basis, meta)


def _meta(name, sha, basis_params, res) -> dict:
    return dict(format=RECORD_FORMAT, source=name, sha256=sha, basis=basis_params,
                area=float(res["area"]), volume=float(res["volume"]),
                n_zero=int(res["n_zero"]), repair_log=list(res["repair_log"]),
                seconds=res["seconds"])


#: the arrays of a shape file: the mesh and :meth:`Basis.to_arrays`
_RECORD_ARRAYS = ("vertices", "faces", "eigenvalues", "eigenvectors", "mass_data",
                  "mass_indices", "mass_indptr")


def _save_record(path: Path, res: dict, meta: dict) -> None:
    _write_checked(path, meta=np.array(json.dumps(meta)),  # volume NaN: Python JSON
                   **{k: res[k] for k in _RECORD_ARRAYS})


def _load_record(path: Path) -> tuple[dict, dict]:
    """``(arrays, meta)`` of a shape file, checksum verified (:class:`IndexFormatError`)."""
    arrays = _read_checked(path, "shape file")
    try:
        meta = json.loads(str(arrays.pop("meta")))
        missing = [k for k in _RECORD_ARRAYS if k not in arrays]
    except _UNREADABLE as exc:
        raise IndexFormatError(f"{path}: unreadable shape file ({exc})") from None
    if meta.get("format") != RECORD_FORMAT or missing:
        raise IndexFormatError(f"{path}: not a shape file of this version")
    return arrays, meta


def _reusable(path: Path, sha: str, basis_params: dict) -> bool:
    """Whether the shape file at ``path`` is complete, intact and up to date (a damaged
    one is reported with a warning, to be recomputed)."""
    if not path.is_file():
        return False
    try:
        _, meta = _load_record(path)
    except IndexFormatError as exc:
        warnings.warn(f"{exc}; recomputing it", SpecgeoWarning, stacklevel=3)
        return False
    return meta["sha256"] == sha and meta["basis"] == basis_params
