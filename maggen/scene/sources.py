"""Magnetic source kinds of a scene: small frozen dataclasses, SI units, world frame.

Every source has a ``position`` (m, world frame) and an ``orientation`` (rotation vector, rad,
local -> world, as in magpylib); shape parameters and polarisations are given in the source's
*local* frame exactly as magpylib takes them. Units: m, T (polarisation J = µ0·M), A·m²
(dipole moments), A (currents). Fields produced from them are reported in µT by the engine.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..rotations import exp_so3

MU0 = 4e-7 * np.pi  # magpylib 6 uses this exact value of µ0 (T·m/A)

Vec3 = tuple[float, float, float]
_ZERO: Vec3 = (0.0, 0.0, 0.0)


def _rotation(rotvec) -> "object":
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(exp_so3(np.asarray(rotvec, dtype=np.float64)))


def rotation_of(rotvec) -> np.ndarray:
    """(3, 3) rotation matrix of one rotation vector (rad): :func:`maggen.rotations.exp_so3` in
    scalar arithmetic (a numpy call per matrix cost ~20 µs, more than the rest of a source's
    set-up); equal to it to round-off."""
    x, y, z = (float(c) for c in rotvec)
    th2 = x * x + y * y + z * z
    if th2 == 0.0:
        return np.eye(3)
    if th2 < 1e-8:  # |v| < 1e-4 rad: Taylor series, as exp_so3
        a, b = 1.0 - th2 / 6.0, 0.5 - th2 / 24.0
    else:
        th = math.sqrt(th2)
        a, b = math.sin(th) / th, (1.0 - math.cos(th)) / th2
    # R = I + a K + b K², K = skew(v), K² = v vᵀ − |v|² I
    return np.array([
        [1.0 + b * (x * x - th2), b * x * y - a * z, b * x * z + a * y],
        [b * x * y + a * z, 1.0 + b * (y * y - th2), b * y * z - a * x],
        [b * x * z - a * y, b * y * z + a * x, 1.0 + b * (z * z - th2)],
    ])


@dataclass(frozen=True)
class _Placed:
    position: Vec3 = _ZERO
    orientation: Vec3 = _ZERO
    name: str = ""

    def rotation_matrix(self) -> np.ndarray:
        """(3, 3) local -> world rotation."""
        return rotation_of(self.orientation)


@dataclass(frozen=True)
class Cuboid(_Placed):
    """Uniformly magnetised box (permanent magnet; also a crude steel block).

    ``dimension`` (a, b, c) m along local x, y, z; ``polarization`` J (3,) T, local frame.
    """

    kind: ClassVar[str] = "cuboid"
    dimension: Vec3 = (0.05, 0.05, 0.05)
    polarization: Vec3 = (0.0, 0.0, 1.3)

    def volume(self) -> float:
        return float(np.prod(self.dimension))

    def shape_tensor(self) -> np.ndarray:
        """Traceless second moment of the body per unit volume, local frame, m²:
        ``∫(3 x xᵀ − |x|² I) dV / V``."""
        a2 = np.asarray(self.dimension, dtype=np.float64) ** 2 / 12.0
        return np.diag(3.0 * a2 - a2.sum())

    def extent(self) -> float:
        """Radius (m) of the smallest centred sphere enclosing the body."""
        a, b, c = self.dimension
        return 0.5 * math.sqrt(a * a + b * b + c * c)

    def local_moment(self) -> np.ndarray:
        return np.asarray(self.polarization, dtype=np.float64) * self.volume() / MU0

    def to_magpylib(self):
        import magpylib as magpy

        return magpy.magnet.Cuboid(dimension=self.dimension, polarization=self.polarization,
                                   position=self.position, orientation=_rotation(self.orientation))


@dataclass(frozen=True)
class Cylinder(_Placed):
    """Uniformly magnetised cylinder, axis along local z: ``diameter``, ``height`` m;
    ``polarization`` J (3,) T, local frame (axial, diametral or both)."""

    kind: ClassVar[str] = "cylinder"
    diameter: float = 0.05
    height: float = 0.05
    polarization: Vec3 = (0.0, 0.0, 1.3)

    def volume(self) -> float:
        return float(np.pi * self.diameter ** 2 / 4.0 * self.height)

    def shape_tensor(self) -> np.ndarray:
        r2, h2 = (self.diameter / 2.0) ** 2, self.height ** 2
        m2 = np.array([r2 / 4.0, r2 / 4.0, h2 / 12.0])
        return np.diag(3.0 * m2 - m2.sum())

    def extent(self) -> float:
        return 0.5 * math.hypot(self.diameter, self.height)

    def local_moment(self) -> np.ndarray:
        return np.asarray(self.polarization, dtype=np.float64) * self.volume() / MU0

    def to_magpylib(self):
        import magpylib as magpy

        return magpy.magnet.Cylinder(dimension=(self.diameter, self.height), polarization=self.polarization,
                                     position=self.position, orientation=_rotation(self.orientation))


@dataclass(frozen=True)
class Sphere(_Placed):
    """Uniformly magnetised sphere: ``diameter`` m, ``polarization`` J (3,) T, local frame.
    Outside it its field is exactly that of a point dipole."""

    kind: ClassVar[str] = "sphere"
    diameter: float = 0.05
    polarization: Vec3 = (0.0, 0.0, 1.3)

    def volume(self) -> float:
        return float(np.pi * self.diameter ** 3 / 6.0)

    def shape_tensor(self) -> np.ndarray:
        return np.zeros((3, 3))

    def extent(self) -> float:
        return 0.5 * float(self.diameter)

    def local_moment(self) -> np.ndarray:
        return np.asarray(self.polarization, dtype=np.float64) * self.volume() / MU0

    def to_magpylib(self):
        import magpylib as magpy

        return magpy.magnet.Sphere(diameter=self.diameter, polarization=self.polarization,
                                   position=self.position, orientation=_rotation(self.orientation))


@dataclass(frozen=True)
class Dipole(_Placed):
    """Point dipole standing in for a ferrous object (cabinet, loudspeaker, appliance):
    ``moment`` (3,) A·m², local frame."""

    kind: ClassVar[str] = "dipole"
    moment: Vec3 = (0.0, 0.0, 10.0)

    def local_moment(self) -> np.ndarray:
        return np.asarray(self.moment, dtype=np.float64)

    def to_magpylib(self):
        import magpylib as magpy

        return magpy.misc.Dipole(moment=self.moment, position=self.position,
                                 orientation=_rotation(self.orientation))


@dataclass(frozen=True)
class DipoleArray:
    """Many point dipoles in one record — the building's own steel (rebar, floor beams).

    ``positions`` (N, 3) m and ``moments`` (N, 3) A·m², both world frame.
    """

    kind: ClassVar[str] = "dipole_array"
    positions: tuple[Vec3, ...] = ()
    moments: tuple[Vec3, ...] = ()
    name: str = ""

    @classmethod
    def from_arrays(cls, positions: np.ndarray, moments: np.ndarray, name: str = "") -> "DipoleArray":
        """From (N, 3) float arrays (m, A·m², world frame); :meth:`arrays` then returns copies of
        them without converting the tuples back."""
        P = np.array(positions, dtype=np.float64).reshape(-1, 3)
        M = np.array(moments, dtype=np.float64).reshape(-1, 3)
        out = cls(positions=tuple(map(tuple, P.tolist())), moments=tuple(map(tuple, M.tolist())), name=name)
        P.flags.writeable = M.flags.writeable = False
        object.__setattr__(out, "_arrays", (P, M))
        return out

    def __getstate__(self):
        # the arrays cache is rebuilt on demand, not pickled (it would come back writeable)
        return {k: v for k, v in self.__dict__.items() if k != "_arrays"}

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(positions (N, 3) m, moments (N, 3) A·m²)`` float64, world frame, read-only; built
        once per object (the engine and the scene writer both need them; converting a floor
        grid's tuples costs ~30 µs). Not part of equality or of the scene file."""
        c = self.__dict__.get("_arrays")
        if c is None:
            P = np.asarray(self.positions, dtype=np.float64).reshape(-1, 3)
            M = np.asarray(self.moments, dtype=np.float64).reshape(-1, 3)
            P.flags.writeable = M.flags.writeable = False
            c = (P, M)
            object.__setattr__(self, "_arrays", c)
        return c

    def to_magpylib(self):
        import magpylib as magpy

        return [magpy.misc.Dipole(moment=m, position=p) for p, m in zip(self.positions, self.moments)]


@dataclass(frozen=True)
class LineCurrent(_Placed):
    """Polyline of straight conductors (a cable, a bus bar): ``vertices`` (K ≥ 2, 3) m in the
    local frame, ``current`` A flowing from the first vertex to the last."""

    kind: ClassVar[str] = "line_current"
    vertices: tuple[Vec3, ...] = ((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    current: float = 1.0

    def world_vertices(self) -> np.ndarray:
        """(K, 3) m, world frame."""
        v = np.asarray(self.vertices, dtype=np.float64)
        if not any(self.orientation):  # cables of sampled scenes: already in the world frame
            return v + np.asarray(self.position, dtype=np.float64)
        return v @ self.rotation_matrix().T + np.asarray(self.position, dtype=np.float64)

    def to_magpylib(self):
        import magpylib as magpy

        return magpy.current.Polyline(vertices=self.vertices, current=self.current, position=self.position,
                                      orientation=_rotation(self.orientation))


@dataclass(frozen=True)
class CurrentLoop(_Placed):
    """Circular current loop in the local x–y plane (transformer, motor winding):
    ``diameter`` m, ``current`` A (right-handed about local +z)."""

    kind: ClassVar[str] = "current_loop"
    diameter: float = 0.1
    current: float = 1.0

    def shape_tensor(self) -> np.ndarray:
        # Equivalent to a uniformly magnetised thin disc of the same radius.
        r2 = (self.diameter / 2.0) ** 2
        return np.diag([r2 / 4.0, r2 / 4.0, -r2 / 2.0])

    def extent(self) -> float:
        return 0.5 * float(self.diameter)

    def local_moment(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.current * np.pi * (self.diameter / 2.0) ** 2])

    def to_magpylib(self):
        import magpylib as magpy

        return magpy.current.Circle(diameter=self.diameter, current=self.current, position=self.position,
                                    orientation=_rotation(self.orientation))


SOURCE_KINDS: dict[str, type] = {
    c.kind: c for c in (Cuboid, Cylinder, Sphere, Dipole, DipoleArray, LineCurrent, CurrentLoop)
}
#: Sources with a finite body whose far field the engine expands in multipoles.
FINITE_KINDS = (Cuboid, Cylinder, Sphere, CurrentLoop)

Source = Cuboid | Cylinder | Sphere | Dipole | DipoleArray | LineCurrent | CurrentLoop


def world_moment(src) -> np.ndarray:
    """(3,) A·m², world frame: the dipole moment of a placed source."""
    return src.rotation_matrix() @ src.local_moment()
