"""Geometry of the FPS dish and sliders, added to an :class:`mujoco.MjSpec`.

MuJoCo collides a mesh as its convex hull, so the concave spherical dish is built from convex
pieces, or represented otherwise. The builds offered:

- ``"tangent"`` (the engine's default): the exact sphere as its tangent plane at the slider, on
  a mocap body the engine moves before every step (:func:`add_tangent_dish`).
- ``"facets"``: the spherical cap is tessellated into equilateral triangles (in plan)
  whose vertices lie on the sphere; each triangle becomes one thin convex prism, extruded along
  its own outward normal (away from the slider), as one mesh geom.
- ``"hfield"``: the same cap sampled on a square grid as a MuJoCo height field (MuJoCo splits each
  cell into two triangular prisms itself).
- ``"sdf"``: MuJoCo's signed-distance bowl plugin (``mujoco.sdf.bowl``, a cut hollow sphere),
  collided by MuJoCo's SDF gradient descent (:func:`add_sdf_dish`).

Frame: z up, the dish's lowest surface point at ``(0, 0, -offset)`` and its centre of curvature at
``C0 = (0, 0, R_pivot)``, so that a slider whose pivot sits ``offset`` above its face has its
pivot on the sphere of radius ``R_pivot`` about C0 through the origin (docs/physics.md §1,
the paper's R0). The dish surface radius is ``R_pivot + offset``.

Pure geometry and MjSpec edits; no simulation here.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from fps_mj.core.structure import ParameterError

__all__ = [
    "cap_facets", "add_facet_dish", "add_hfield_dish", "add_sdf_dish", "add_tangent_dish",
    "lentil_vertices", "prism_vertices", "sdf_bowl_config", "tangent_pose",
]

#: MuJoCo's SDF bowl plugin (shipped in the mujoco wheel's ``plugin`` folder, which
#: ``import mujoco`` loads).
SDF_BOWL_PLUGIN = "mujoco.sdf.bowl"


def _check_positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}",
                             argument=name, value=value)


def _default(spec: mujoco.MjSpec, name: str | None):
    """The default class ``name`` (its values apply to elements created with it)."""
    if name is None:
        return spec.default
    cls = spec.find_default(name)
    if cls is None:
        raise ValueError(f"default_class {name!r} is not in the spec")
    return cls


def _sphere_z(x: np.ndarray, y: np.ndarray, *, radius: float, zc: float) -> np.ndarray:
    """Height of the lower half of the sphere of ``radius`` centred at (0, 0, zc) [m]."""
    return zc - np.sqrt(radius**2 - x**2 - y**2)


def cap_facets(*, radius: float, zc: float, plan_radius: float, facet_size: float) -> np.ndarray:
    """Triangular facets of the lower spherical cap, vertices on the sphere.

    The plan is covered by an equilateral triangle lattice of side ``facet_size`` placed so
    that the centroid of one triangle sits at the origin (the dish's lowest point): a slider at
    rest at the bottom then touches one facet only. Triangles whose three vertices lie within
    ``plan_radius`` are kept.

    Parameters
    ----------
    radius : float
        Sphere radius of the dish surface [m].
    zc : float
        Height of the centre of curvature [m].
    plan_radius : float
        Plan radius of the cap [m]; must be < radius.
    facet_size : float
        Side of the triangles in plan [m].

    Returns
    -------
    (nfacet x 3 x 3) array [m]
        Vertices of each facet, counter-clockwise seen from above (normal pointing up, towards
        the centre of curvature).
    """
    for name, v in (("radius", radius), ("plan_radius", plan_radius),
                    ("facet_size", facet_size)):
        _check_positive(name, v)
    if plan_radius >= radius:
        raise ParameterError(f"plan_radius must be < the dish radius ({radius!r} m), got "
                             f"{plan_radius!r}", argument="plan_radius", value=plan_radius)
    h = facet_size
    row = h * math.sqrt(3) / 2
    # lattice: vertex (i, j) at x = (i + j/2) h, y = j row; shift so an up-triangle's centroid
    # ((0,0), (h,0), (h/2,row)) -> centroid (h/2, row/3) lands at the origin.
    n = int(math.ceil(plan_radius / row)) + 2
    # every (j, i) lattice cell in row-major order, its up- and down-triangle in turn
    jj, ii = np.meshgrid(np.arange(-n, n + 1), np.arange(-2 * n, 2 * n + 1), indexing="ij")
    x0 = ((ii + jj / 2) * h - h / 2).ravel()
    y0 = (jj * row - row / 3).ravel()
    up = np.stack([np.stack([x0, y0], -1), np.stack([x0 + h, y0], -1),
                   np.stack([x0 + h / 2, y0 + row], -1)], axis=1)
    down = np.stack([np.stack([x0 + h, y0], -1), np.stack([x0 + 1.5 * h, y0 + row], -1),
                     np.stack([x0 + h / 2, y0 + row], -1)], axis=1)
    tris = np.stack([up, down], axis=1).reshape(-1, 3, 2)
    tris = tris[np.all(np.hypot(tris[..., 0], tris[..., 1]) <= plan_radius, axis=1)]
    z = _sphere_z(tris[..., 0], tris[..., 1], radius=radius, zc=zc)
    return np.concatenate([tris, z[..., None]], axis=-1)


def prism_vertices(facet: np.ndarray, *, thickness: float) -> np.ndarray:
    """The 6 vertices of the convex prism under one facet (3 x 3, CCW from above) [m].

    The facet is extruded by ``thickness`` along its outward normal (away from the slider), so
    the prism's top face is exactly the facet.
    """
    n = np.cross(facet[1] - facet[0], facet[2] - facet[0])
    n /= np.linalg.norm(n)  # upward (towards C0) for a CCW facet
    return np.vstack([facet, facet - thickness * n])


def add_facet_dish(spec: mujoco.MjSpec, *, radius: float, zc: float, plan_radius: float,
                   facet_size: float, thickness: float = 0.01,
                   default_class: str | None = None, name: str = "dish") -> int:
    """Add the faceted dish to ``spec.worldbody`` as one mesh geom per facet prism.

    Parameters
    ----------
    spec : mujoco.MjSpec
    radius, zc, plan_radius, facet_size : float
        See :func:`cap_facets` [m].
    thickness : float
        Prism thickness [m] (below the surface; only its convexity matters).
    default_class : str or None
        Default class given to the geoms (contact parameters live there).
    name : str
        Prefix of the mesh and geom names (``dish_0``, ``dish_1``, ...).

    Returns
    -------
    int
        Number of facets.
    """
    _check_positive("thickness", thickness)
    facets = cap_facets(radius=radius, zc=zc, plan_radius=plan_radius, facet_size=facet_size)
    body = spec.worldbody
    for k, facet in enumerate(facets):
        centre = facet.mean(axis=0)
        mesh = spec.add_mesh()
        mesh.name = f"{name}_{k}"
        # vertices relative to the facet centre; the geom is placed at the centre
        mesh.uservert = (prism_vertices(facet, thickness=thickness) - centre).ravel().tolist()
        geom = body.add_geom(default=_default(spec, default_class))
        geom.name = f"{name}_{k}"
        geom.type = mujoco.mjtGeom.mjGEOM_MESH
        geom.meshname = mesh.name
        geom.pos = centre
    return len(facets)


def add_hfield_dish(spec: mujoco.MjSpec, *, radius: float, zc: float, plan_radius: float,
                    facet_size: float, thickness: float = 0.01,
                    default_class: str | None = None, name: str = "dish") -> None:
    """Add the dish as one height-field geom sampled every ``facet_size`` on a square grid.

    The field covers the square of half-side ``plan_radius``; outside the circle of radius
    ``plan_radius`` the height is held at the rim value (a flat shelf). The parameters are
    those of :func:`add_facet_dish` [m].
    """
    for nm, v in (("radius", radius), ("plan_radius", plan_radius),
                  ("facet_size", facet_size), ("thickness", thickness)):
        _check_positive(nm, v)
    if plan_radius >= radius:
        raise ParameterError(f"plan_radius must be < the dish radius ({radius!r} m), got "
                             f"{plan_radius!r}", argument="plan_radius", value=plan_radius)
    n = 2 * int(math.ceil(plan_radius / facet_size)) + 1  # odd: a sample at the origin
    x = np.linspace(-plan_radius, plan_radius, n)
    X, Y = np.meshgrid(x, x)  # row index = y
    rho = np.minimum(np.hypot(X, Y), plan_radius)
    z = _sphere_z(rho, 0.0 * rho, radius=radius, zc=zc)
    z0 = float(z.min())
    top = float(z.max()) - z0
    hf = spec.add_hfield()
    hf.name = name
    hf.nrow = n
    hf.ncol = n
    # size = (x half-extent, y half-extent, elevation range, base depth)
    hf.size = [plan_radius, plan_radius, top, thickness]
    hf.userdata = ((z - z0) / top).ravel().tolist()
    geom = spec.worldbody.add_geom(default=_default(spec, default_class))
    geom.name = name
    geom.type = mujoco.mjtGeom.mjGEOM_HFIELD
    geom.hfieldname = name
    geom.pos = [0.0, 0.0, z0]


def sdf_bowl_config(*, radius: float, plan_radius: float, thickness: float) -> dict:
    """Attributes of ``mujoco.sdf.bowl`` for a dish surface of ``radius`` cut at ``plan_radius``.

    The plugin's SDF (``plugin/sdf/bowl.cc``, Inigo Quilez's cut hollow sphere) is, in the
    geom frame with the origin at the centre of the sphere, ``| |p| - r | - t`` below the cut
    plane ``z = h`` and the distance to the rim circle ``(sqrt(r^2 - h^2), h)`` above it: a
    shell of mid-surface radius ``r`` and half-thickness ``t``, kept below ``z = h``. Its
    inner (concave) surface, the one the slider touches, has radius ``r - t``; so ``r =
    radius + t``, and ``h = -sqrt(r^2 - plan_radius^2)`` puts the rim of the mid-surface at
    ``plan_radius``.

    Parameters
    ----------
    radius : float
        Radius of the dish surface (the shell's inner surface) [m].
    plan_radius : float
        Plan radius of the cut [m]; < radius.
    thickness : float
        Half-thickness ``t`` of the shell [m].

    Returns
    -------
    dict
        ``{"height": h, "radius": r, "thickness": t}`` [m], as the plugin's config strings.
    """
    for nm, v in (("radius", radius), ("plan_radius", plan_radius), ("thickness", thickness)):
        _check_positive(nm, v)
    if plan_radius >= radius:
        raise ParameterError(f"plan_radius must be < the dish radius ({radius!r} m), got "
                             f"{plan_radius!r}", argument="plan_radius", value=plan_radius)
    r = radius + thickness
    h = -math.sqrt(r * r - plan_radius * plan_radius)
    return {"height": repr(h), "radius": repr(r), "thickness": repr(thickness)}


def add_sdf_dish(spec: mujoco.MjSpec, *, radius: float, zc: float, plan_radius: float,
                 thickness: float = 0.05, default_class: str | None = None,
                 name: str = "dish") -> None:
    """Add the dish as MuJoCo's SDF bowl (plugin ``mujoco.sdf.bowl``), one SDF geom.

    The geom sits at the centre of curvature ``(0, 0, zc)`` with the plugin's attributes from
    :func:`sdf_bowl_config`; a mesh asset of the same plugin instance gives MuJoCo the
    geom's bounding box and its picture (marching cubes of the SDF). MuJoCo collides it
    with the slider by gradient descent on a combination of the two SDFs from
    ``opt.sdf_initpoints`` Halton points in the intersection of the two bounding boxes,
    ``opt.sdf_iterations`` steps each: every start that ends inside both bodies gives its
    own contact (at the mid-surface of the overlap), so a sphere on the bowl gets several
    contacts, each at about half the penetration (``docs/fidelity.md`` measures it).

    Parameters
    ----------
    spec : mujoco.MjSpec
    radius, zc, plan_radius : float
        See :func:`cap_facets` [m].
    thickness : float
        Half-thickness of the shell below the surface [m] (its bounding box, not the
        contact, depends on it).
    default_class : str or None
        Default class of the geom (contact parameters live there).
    name : str
        Name of the geom, the mesh and the plugin instance.
    """
    config = sdf_bowl_config(radius=radius, plan_radius=plan_radius, thickness=thickness)
    if SDF_BOWL_PLUGIN not in [p.plugin_name for p in spec.plugins]:
        spec.activate_plugin(SDF_BOWL_PLUGIN)
    plugin = spec.add_plugin(name=name, plugin_name=SDF_BOWL_PLUGIN, active=True)
    plugin.config = config
    mesh = spec.add_mesh()
    mesh.name = name
    geom = spec.worldbody.add_geom(default=_default(spec, default_class))
    geom.name = name
    geom.type = mujoco.mjtGeom.mjGEOM_SDF
    geom.meshname = name
    geom.pos = [0.0, 0.0, zc]
    for ref in (mesh.plugin, geom.plugin):
        ref.plugin_name = SDF_BOWL_PLUGIN
        ref.name = name
        ref.active = True


def tangent_pose(pivot: np.ndarray, *, radius: float, zc: float) -> tuple[np.ndarray, np.ndarray]:
    """Pose of the dish's tangent plane at the surface point nearest a pivot.

    The point is where the ray from the centre of curvature ``C0 = (0, 0, zc)`` through the
    pivot meets the sphere of ``radius``; the plane's normal (its local z) points back towards
    C0. A sphere slider of radius ``r_s`` whose centre is the pivot then has the signed distance
    ``radius - r_s - |pivot - C0|`` to the plane: exactly its distance to the sphere.

    Parameters
    ----------
    pivot : (3,) array
        Slider centre [m].
    radius : float
        Dish surface radius [m].
    zc : float
        Height of the centre of curvature [m].

    Returns
    -------
    pos : (3,) array
        Tangent point [m].
    quat : (4,) array
        Orientation (w, x, y, z) turning e_z into the inward normal [-].
    """
    w = np.asarray(pivot, dtype=float) - np.array([0.0, 0.0, zc])
    u = w / np.linalg.norm(w)
    pos = np.array([0.0, 0.0, zc]) + radius * u
    # rotation taking e_z to n = -u: axis e_z x n, half-angle form (1 + e_z.n, e_z x n)
    q = np.array([1.0 - u[2], u[1], -u[0], 0.0])
    return pos, q / np.linalg.norm(q)


def add_tangent_dish(spec: mujoco.MjSpec, *, radius: float, zc: float, plan_radius: float,
                     facet_size: float, default_class: str | None = None,
                     name: str = "dish") -> None:
    """Add the exact spherical dish as its tangent plane, carried by a mocap body.

    MuJoCo has no concave sphere primitive. Against a sphere slider, the sphere of ``radius``
    is represented exactly, at the slider, by its tangent plane at the point nearest the
    slider (:func:`tangent_pose`): the plane's normal is the sphere's normal there and the
    slider's distance to it is its distance to the sphere. The engine moves the mocap body
    ``name`` to that pose before every step (every collision). A mocap body has no degrees of
    freedom and zero velocity, so the contact's slip velocity is the slider's velocity
    relative to the ground, as for a fixed dish (the surface of a sphere turned about its
    centre is the same surface, at rest). A non-colliding mesh of the cap (group 1) shows the
    dish in viewers; the plane itself is in group 3 (hidden by default).

    Parameters
    ----------
    spec : mujoco.MjSpec
    radius, zc, plan_radius : float
        See :func:`cap_facets` [m].
    facet_size : float
        Triangle side of the visual cap mesh [m] (no effect on contact).
    default_class : str or None
        Default class of the plane geom (contact parameters live there).
    name : str
        Name of the mocap body and its plane geom; ``name + "_visual"`` for the mesh,
        ``name + "_sphere"`` for the numeric element holding ``(zc, radius)``.
    """
    facets = cap_facets(radius=radius, zc=zc, plan_radius=plan_radius, facet_size=facet_size)
    body = spec.worldbody.add_body()
    body.name = name
    body.mocap = True
    # the sphere the plane follows, for the code that moves it: (zc, radius) [m]
    spec.add_numeric(name=name + "_sphere", data=[zc, radius])
    pos, quat = tangent_pose(np.zeros(3), radius=radius, zc=zc)  # pivot at the bottom
    body.pos = pos
    body.quat = quat
    geom = body.add_geom(default=_default(spec, default_class))
    geom.name = name
    geom.type = mujoco.mjtGeom.mjGEOM_PLANE
    geom.size = [0.5 * plan_radius, 0.5 * plan_radius, 0.05 * plan_radius]  # drawing only
    geom.group = 3
    mesh = spec.add_mesh()
    mesh.name = name + "_visual"
    verts = facets.reshape(-1, 3)
    mesh.uservert = verts.ravel().tolist()
    mesh.userface = np.arange(verts.shape[0]).tolist()
    mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL  # an open surface
    vis = spec.worldbody.add_geom()
    vis.name = name + "_visual"
    vis.type = mujoco.mjtGeom.mjGEOM_MESH
    vis.meshname = mesh.name
    vis.contype = 0
    vis.conaffinity = 0
    vis.group = 1
    vis.rgba = [0.62, 0.64, 0.68, 0.6]


def lentil_vertices(*, face_radius: float, offset: float, plan_radius: float,
                    nring: int = 6, nseg: int = 24) -> np.ndarray:
    """Vertices of the articulated slider: a convex lens whose face matches the dish.

    In the slider frame the pivot is at the origin and the face is the sphere of radius
    ``face_radius`` centred at ``(0, 0, face_radius - offset)`` (the dish's centre of
    curvature when the slider is seated), cut at plan radius ``plan_radius``; a flat top at the
    pivot height closes it. The solid is convex.

    Parameters
    ----------
    face_radius : float
        Face radius = dish surface radius [m].
    offset : float
        Height of the pivot above the face's lowest point [m].
    plan_radius : float
        Plan radius of the lens [m].
    nring, nseg : int
        Rings and segments of the face tessellation.

    Returns
    -------
    (nvert x 3) array [m]
    """
    for nm, v in (("face_radius", face_radius), ("offset", offset),
                  ("plan_radius", plan_radius)):
        _check_positive(nm, v)
    zc = face_radius - offset
    verts = [(0.0, 0.0, -offset)]
    for i in range(1, nring + 1):
        r = plan_radius * i / nring
        z = zc - math.sqrt(face_radius**2 - r**2)
        for k in range(nseg):
            a = 2 * math.pi * k / nseg
            verts.append((r * math.cos(a), r * math.sin(a), z))
    for k in range(nseg):
        a = 2 * math.pi * k / nseg
        verts.append((plan_radius * math.cos(a), plan_radius * math.sin(a), 0.0))
    return np.array(verts)
