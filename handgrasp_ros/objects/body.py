"""The graspable object: collision geometry, visual mesh, mass, centre of mass and pose.

Frames and units
----------------
* Every mesh of a :class:`GraspObject` (``collision_parts`` and ``visual``) is expressed in
  the **object frame**, in metres.
* ``pose`` is ``T_palm_object``: a 4x4 homogeneous matrix mapping object-frame points to the
  hand's ``palm`` frame (``p_palm = T @ [p_object, 1]``).
* ``mass`` is in kilograms, ``centroid`` (the centre of mass) in metres, object frame.

Mass properties (one rule for every constructor, see :meth:`GraspObject.from_parts`)
------------------------------------------------------------------------------------
* Every collision part watertight: volume = sum of the part volumes, centre of mass =
  volume-weighted mean of the part centres of mass (uniform density), mass = explicit mass or
  density x volume.
* Some part open (a scan, a surface): an explicit mass is required; the centre of mass is the
  centroid of the convex hull of all collision vertices and :attr:`GraspObject.volume` is that
  hull's volume (an estimate, never used for the mass).
* Analytic primitives (``kind`` box, sphere, cylinder or capsule with their ``params``, see
  :func:`primitive_volume`): the closed-form volume (centre of mass at the object origin),
  not the tessellation's (an icosphere's is 0.22 % short).

Characteristic length (used to scale torques in the grasp quality)
-----------------------------------------------------------------
:attr:`GraspObject.characteristic_length` is the **bounding-sphere radius about the centre of
mass**: the largest distance from ``centroid`` to any collision vertex (GraspIt's
``maxRadius`` convention). It does not depend on how finely a surface is tessellated.
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import trimesh

from handgrasp_ros.exceptions import ObjectError

#: Default density of a solid object, kg/m^3 (water; roughly a 3D-printed or wooden part).
DEFAULT_DENSITY = 1000.0

#: Tolerance on the rotation block of a pose (orthonormality and det = +1).
_ROTATION_TOL = 1e-6


def check_pose(pose: object, what: str = "pose") -> np.ndarray:
    """Return ``pose`` as a float (4, 4) homogeneous matrix, or raise :class:`ObjectError`.

    The rotation block must be orthonormal with determinant +1 and the last row ``[0 0 0 1]``.
    ``None`` gives the identity.
    """
    if pose is None:
        return np.eye(4)
    try:
        T = np.array(pose, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ObjectError(f"{what}: not a numeric 4x4 matrix ({exc})") from None
    if T.shape != (4, 4):
        raise ObjectError(f"{what}: must be a 4x4 homogeneous matrix, got shape {T.shape}")
    if not np.all(np.isfinite(T)):
        raise ObjectError(f"{what}: contains NaN or inf")
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=_ROTATION_TOL):
        raise ObjectError(f"{what}: last row must be [0 0 0 1], got {T[3].tolist()}")
    R = T[:3, :3]
    if not np.allclose(R.T @ R, np.eye(3), atol=_ROTATION_TOL) or np.linalg.det(R) < 0:
        raise ObjectError(f"{what}: rotation block is not a proper rotation (orthonormal, det +1)")
    return T


def check_positive(value: object, what: str) -> float:
    """Return ``value`` as a finite float > 0, or raise :class:`ObjectError` naming ``what``."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ObjectError(f"{what} must be a number, got {type(value).__name__} {value!r}")
    v = float(value)
    if not math.isfinite(v) or v <= 0.0:
        raise ObjectError(f"{what} must be finite and > 0, got {v!r}")
    return v


def _stacked_vertices(parts: Sequence[trimesh.Trimesh]) -> np.ndarray:
    return np.vstack([np.asarray(p.vertices, dtype=float) for p in parts])


def _is_flat(points: np.ndarray) -> bool:
    """True when the points span less than three dimensions (zero volume)."""
    if len(points) < 4:
        return True
    centred = points - points.mean(axis=0)
    s = np.linalg.svd(centred, compute_uv=False)
    return bool(s[0] <= 0.0 or s[-1] <= 1e-9 * s[0])


#: Object kinds whose ``params`` define the exact solid (the mesh only approximates it).
PRIMITIVE_KINDS = ("box", "sphere", "cylinder", "capsule")


def primitive_volume(kind: str, params: dict) -> float | None:
    """The closed-form volume (m^3) of a primitive ``kind`` with dimensions ``params`` (m):
    box ``x y z``, sphere ``4/3 pi r^3``, cylinder ``pi r^2 l``, capsule ``pi r^2 l + 4/3 pi r^3``
    (``l``: the cylindrical part); None for any other kind or incomplete ``params``."""
    try:
        if kind == "box":
            x, y, z = (float(v) for v in params["size"])
            return x * y * z
        r = float(params["radius"])
        if kind == "sphere":
            return 4.0 / 3.0 * math.pi * r**3
        if kind == "cylinder":
            return math.pi * r * r * float(params["length"])
        if kind == "capsule":
            return math.pi * r * r * float(params["length"]) + 4.0 / 3.0 * math.pi * r**3
    except (KeyError, TypeError, ValueError):
        return None
    return None


def primitive_radius(kind: str, params: dict) -> float | None:
    """The bounding-sphere radius (m) about the centre of a primitive (see
    :func:`primitive_volume`): half the box diagonal, ``r``, ``hypot(r, l / 2)``, ``l / 2 + r``."""
    try:
        if kind == "box":
            return 0.5 * math.sqrt(sum(float(v) ** 2 for v in params["size"]))
        r = float(params["radius"])
        if kind == "sphere":
            return r
        if kind == "cylinder":
            return math.hypot(r, 0.5 * float(params["length"]))
        if kind == "capsule":
            return 0.5 * float(params["length"]) + r
    except (KeyError, TypeError, ValueError):
        return None
    return None


def mass_given(mass: object) -> bool:
    """False for ``None`` or a numeric 0 (both mean "mass = density x volume"), else True."""
    if mass is None:
        return False
    if isinstance(mass, (int, float, np.integer, np.floating)) and not isinstance(mass, bool):
        return float(mass) != 0.0
    return True


def mesh_digest(vertices: np.ndarray, triangles: np.ndarray) -> str:
    """A hash (16 hex digits) of a mesh's vertices (float64) and triangles (int64): the identity of
    a ``/grasp/object`` mesh, by which a follower matches the owner's republished mesh; the key of
    a mesh's convex decomposition in the dynamic check."""
    h = hashlib.sha256(np.ascontiguousarray(vertices, dtype=np.float64).tobytes())
    h.update(np.ascontiguousarray(triangles, dtype=np.int64).tobytes())
    return h.hexdigest()[:16]


@dataclass(eq=False)
class GraspObject:
    """A rigid object to be grasped.

    Attributes
    ----------
    name: a label (file stem, shape name, YCB folder name).
    collision_parts: meshes in the object frame (m) used for contacts; each a convex part of a
        decomposition or a general mesh. Treat them as read-only.
    visual: mesh in the object frame (m) for display, may differ from the collision geometry;
        ``None`` when the collision parts are what should be drawn (see :attr:`display_mesh`).
    mass: kg, > 0.
    centroid: centre of mass, (3,) in the object frame, m.
    pose: ``T_palm_object``, 4x4 (palm <- object).
    kind: "box", "sphere", "cylinder", "capsule", "polyhedron", "mesh" or "ycb".
    params: the defining dimensions of a primitive, m, object frame (e.g. ``{"radius": 0.03}``
        for a sphere, ``{"radius": r, "length": l}`` for a cylinder or capsule along z,
        ``{"size": [x, y, z]}`` for a box): the contact queries use the exact solid (coal's
        primitives) instead of the tessellated parts, and mass, volume, centroid and
        characteristic length are the closed forms; empty for meshes.

    Build objects with the constructors of :mod:`handgrasp_ros.objects` (or
    :meth:`from_parts`), which compute mass and centroid; the bare constructor only checks
    shapes and values.
    """

    name: str
    collision_parts: list[trimesh.Trimesh]
    visual: trimesh.Trimesh | None
    mass: float
    centroid: np.ndarray
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    kind: str = "mesh"
    params: dict[str, float | list[float]] = field(default_factory=dict)
    _palm_cache_key: bytes | None = field(default=None, init=False, repr=False)
    _palm_cache: list[trimesh.Trimesh] | None = field(default=None, init=False, repr=False)

    def __post_init__(self) -> None:
        if not self.collision_parts:
            raise ObjectError(f"object {self.name!r}: no collision parts")
        self.mass = check_positive(self.mass, f"object {self.name!r}: mass (kg)")
        c = np.asarray(self.centroid, dtype=float)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ObjectError(f"object {self.name!r}: centroid must be 3 finite numbers, got {c!r}")
        self.centroid = c
        self.pose = check_pose(self.pose, f"object {self.name!r}: pose")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_parts(
        cls,
        name: str,
        collision_parts: Sequence[trimesh.Trimesh],
        *,
        mass: float | None = None,
        density: float = DEFAULT_DENSITY,
        visual: trimesh.Trimesh | None = None,
        pose: np.ndarray | None = None,
        kind: str = "mesh",
        source: str | None = None,
        params: dict | None = None,
    ) -> GraspObject:
        """Build an object from collision parts (object frame, m), computing mass and centroid.

        ``mass`` (kg) wins when given; ``None`` or 0 means density (kg/m^3) x volume, which is
        allowed only when every part is watertight. ``source`` names the file or field the parts
        came from, for error messages. Raises :class:`ObjectError` on empty, non-finite or flat
        (zero-volume) geometry and on an open mesh without a mass.
        """
        where = source or f"object {name!r}"
        parts = list(collision_parts)
        if not parts:
            raise ObjectError(f"{where}: no collision parts")
        for i, p in enumerate(parts):
            label = f"{where}: part {i}" if len(parts) > 1 else where
            if len(p.faces) == 0 or len(p.vertices) == 0:
                raise ObjectError(f"{label}: has no triangles")
            if not np.all(np.isfinite(p.vertices)):
                raise ObjectError(f"{label}: vertices contain NaN or inf")
        points = _stacked_vertices(parts)
        if _is_flat(points):
            raise ObjectError(f"{where}: zero volume (all vertices lie in a plane, line or point)")

        watertight = [bool(p.is_watertight) for p in parts]
        exact = primitive_volume(kind, params or {}) if len(parts) == 1 else None
        if exact is not None:  # a primitive: closed-form volume, centred on the object origin
            centroid = np.zeros(3)
            total_volume = exact
        elif all(watertight):
            volumes = []
            for i, p in enumerate(parts):
                v = float(p.volume)
                if v < 0.0:  # inside-out winding: flip so the volume and normals are right
                    p.invert()
                    v = -v
                size = float(np.max(p.extents)) if len(p.vertices) else 0.0
                if v <= 1e-9 * size**3:
                    label = f"{where}: part {i}" if len(parts) > 1 else where
                    raise ObjectError(f"{label}: zero volume (a closed but flat surface)")
                volumes.append(v)
            vol = np.array(volumes)
            centres = np.array([p.center_mass for p in parts])
            centroid = (vol[:, None] * centres).sum(axis=0) / vol.sum()
            total_volume = float(vol.sum())
        else:
            n_open = watertight.count(False)
            centroid = None
            total_volume = None

        if mass_given(mass):
            m = check_positive(mass, f"{where}: mass (kg)")
        else:
            if total_volume is None:
                raise ObjectError(
                    f"{where}: {n_open} of {len(parts)} collision part(s) not watertight, so the "
                    "volume is unknown: a mass (kg) is required"
                )
            rho = check_positive(density, f"{where}: density (kg/m^3)")
            m = rho * total_volume
        if centroid is None:
            centroid = trimesh.convex.convex_hull(points).center_mass

        return cls(
            name=name,
            collision_parts=parts,
            visual=visual,
            mass=m,
            centroid=np.asarray(centroid, dtype=float),
            pose=check_pose(pose, f"{where}: pose"),
            kind=kind,
            params=dict(params or {}),
        )

    def with_pose(self, pose: np.ndarray) -> GraspObject:
        """A new object with the same geometry and mass at ``pose`` (T_palm_object, 4x4).

        Meshes are shared with ``self`` (read-only by convention), not copied.
        """
        moved = dataclasses.replace(self, pose=check_pose(pose, f"object {self.name!r}: pose"))
        for cached in ("volume", "characteristic_length"):  # pose-independent
            if cached in self.__dict__:
                moved.__dict__[cached] = self.__dict__[cached]
        return moved

    # ------------------------------------------------------------------ geometry
    @property
    def all_watertight(self) -> bool:
        """True when every collision part is a closed surface."""
        return all(bool(p.is_watertight) for p in self.collision_parts)

    @cached_property
    def volume(self) -> float:
        """Volume, m^3: the closed form of a primitive (:func:`primitive_volume`), else the sum
        of the part volumes when every part is watertight, otherwise the volume of the convex
        hull of all collision vertices (an estimate)."""
        exact = primitive_volume(self.kind, self.params) if len(self.collision_parts) == 1 else None
        if exact is not None:
            return exact
        if self.all_watertight:
            return float(sum(abs(float(p.volume)) for p in self.collision_parts))
        hull = trimesh.convex.convex_hull(_stacked_vertices(self.collision_parts))
        return float(hull.volume)

    @cached_property
    def characteristic_length(self) -> float:
        """Bounding-sphere radius about the centre of mass, m: the largest distance from
        ``centroid`` to any collision vertex (GraspIt's ``maxRadius``). Use it to turn torques
        into forces in grasp quality (``tau / characteristic_length``). For a primitive (see
        :func:`primitive_volume`) the closed form of the same radius."""
        exact = primitive_radius(self.kind, self.params) if len(self.collision_parts) == 1 else None
        if exact is not None:
            return exact
        d = np.linalg.norm(_stacked_vertices(self.collision_parts) - self.centroid, axis=1)
        return float(d.max())

    @property
    def centroid_palm(self) -> np.ndarray:
        """Centre of mass in the palm frame, (3,), m."""
        return self.pose[:3, :3] @ self.centroid + self.pose[:3, 3]

    def parts_in_palm(self) -> list[trimesh.Trimesh]:
        """Collision parts transformed to the palm frame (copies; m).

        Cached per pose: repeated calls with an unchanged ``pose`` return the same list, so
        treat it as read-only.
        """
        key = self.pose.tobytes()
        if self._palm_cache is None or self._palm_cache_key != key:
            moved = []
            for p in self.collision_parts:
                q = p.copy()
                q.apply_transform(self.pose)
                moved.append(q)
            self._palm_cache = moved
            self._palm_cache_key = key
        return self._palm_cache

    @property
    def display_mesh(self) -> trimesh.Trimesh:
        """Mesh to draw, object frame: ``visual`` if present, else the collision parts joined."""
        if self.visual is not None:
            return self.visual
        if len(self.collision_parts) == 1:
            return self.collision_parts[0]
        return trimesh.util.concatenate(self.collision_parts)

    def digest(self) -> str:
        """The object's identity: a hash (16 hex digits) of everything an analysis reads from it
        (name, kind, primitive parameters, mass, centre of mass, pose and every collision part's
        vertices and triangles, as float64 / int64 bytes). Two processes that build the object
        from the same description get the same digest; any change of geometry, mass or pose
        gives another."""
        h = hashlib.sha256()
        h.update(repr((self.name, self.kind, sorted((k, repr(v)) for k, v in self.params.items()))).encode())
        for a in (np.float64(self.mass), self.centroid, self.pose):
            h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
        for part in self.collision_parts:
            h.update(np.ascontiguousarray(part.vertices, dtype=np.float64).tobytes())
            h.update(np.ascontiguousarray(part.faces, dtype=np.int64).tobytes())
        return h.hexdigest()[:16]

    def __repr__(self) -> str:
        return (
            f"GraspObject(name={self.name!r}, kind={self.kind!r}, parts={len(self.collision_parts)}, "
            f"mass={self.mass:.6g} kg, centroid_palm={np.round(self.centroid_palm, 6).tolist()})"
        )
