"""Exception types of specgeo.

Every error a user can provoke with bad input is one of these, with a message that names
the file, the line or the element at fault.  They subclass ``ValueError`` (or
``RuntimeError`` for solver failures) so generic handlers keep working.
"""

from __future__ import annotations


class SpecgeoError(Exception):
    """Base class of every specgeo exception."""


class MeshError(SpecgeoError, ValueError):
    """An invalid mesh: non-finite coordinates, face indices out of range, repeated indices."""


class MeshFormatError(MeshError):
    """A mesh file that cannot be read; the message names the file and, where known, the line.

    Parameters
    ----------
    path : str or Path
        The file (kept as ``self.path``, a string).
    problem : str
        What is wrong (``self.problem``).
    line : int, optional
        The line at fault, for text formats (``self.line``).
    """

    def __init__(self, path, problem: str, line: int | None = None):
        self.path = str(path)
        self.problem = problem
        self.line = line
        where = f"{self.path}, line {line}" if line is not None else self.path
        super().__init__(f"{where}: {problem}")


class CompressedFormatError(MeshFormatError):
    """A compressed-geometry file (or byte string) that cannot be decoded: bad magic,
    checksum, a count that the file size or the format's limits cannot hold."""


class OutputError(SpecgeoError, ValueError):
    """An output that must not or cannot be written: it is one of the inputs, a folder, or
    its folder is not writable (checked before the computation)."""


class IndexFormatError(SpecgeoError, ValueError):
    """A retrieval index folder whose ``index.json`` is missing, malformed or points
    outside the index."""


class InputError(SpecgeoError, ValueError):
    """An invalid argument or option value (out of range, inconsistent with the input)."""


class IndexRangeError(InputError, IndexError):
    """An index outside its range (a vertex, a landmark, a map entry, an eigenfunction): an
    :class:`InputError` that is also an ``IndexError``, as numpy's ``AxisError`` is both."""


class MetricError(SpecgeoError, ValueError):
    """An error metric that is not finite: the computation failed on degenerate input."""


class OperatorError(SpecgeoError, ValueError):
    """An operator that cannot be built (e.g. Dirichlet condition on a closed mesh)."""


class SourceError(SpecgeoError, ValueError):
    """A source point where every function vanishes (unreferenced, degenerate-only or
    Dirichlet-constrained vertex)."""


class HeatTimeError(SpecgeoError, ValueError):
    """A heat time outside the range the mesh's spectrum allows (the heat step under- or
    overflows); the message names the usable range."""


class SpectrumError(SpecgeoError, ValueError):
    """Eigenvalues that a method cannot use: too few, not ascending, zero modes missing."""


class PartialShapeError(SpecgeoError, ValueError):
    """A part that cannot be matched into a full shape (e.g. larger than the full shape)."""


class ConvergenceError(SpecgeoError, RuntimeError):
    """An eigensolver or iterative method did not converge within its budget."""


class CacheError(SpecgeoError, RuntimeError):
    """A cache entry that cannot be written."""


class MissingDependencyError(SpecgeoError, ImportError):
    """An optional dependency that a feature needs is not installed; the message names the
    extra to install (``pip install 'specgeo[EXTRA]'``)."""


class SpecgeoWarning(UserWarning):
    """A documented repair or approximation that the user should know about."""
