"""Offscreen frames of the launcher: the pictures behind Gymnasium's ``render_mode="rgb_array"``.

:class:`FrameRenderer` draws one instant of one copy from the geometry of
:func:`envs.scene.scene_description` (the same description the replay viewer uses): the
parts of track, cart and UAV (the scene's ``"parts"``, the list the viewer draws: bed,
rails, distance posts with their labels, the usable track's ends, cart, UAV) on a ground
plane at ``ground_depth_m`` and, while the UAV is captured, an arrow for the reaction force
acting on it.

The sample is a mapping with the trajectory channel names of ``docs/replay.md`` for ONE
instant: ``cart_pos_f`` (3,), ``cart_quat`` (4,), ``uav_pos_f`` (3,), ``uav_quat`` (4,),
``phase`` (int: 0 attached, 1 free flight, 2 captured, 3 crashed) and ``reaction_force_f``
(3,) [N]; an optional ``t`` [s] is shown in the caption. Frames: ``f`` with x along the
track, y to the right, z down, the rails' top surface at ``z = 0``; body geometry is
relative to each body's centre of mass and the quaternions ``(w, x, y, z)`` rotate body
vectors into ``f``.

How it draws: our own pinhole projection of shaded, back-face-culled quadrilaterals, cut
into tiles and sorted far to near (painter's algorithm) into ONE reused
:class:`~matplotlib.collections.PolyCollection` on a 2D axes of one reused
:class:`~matplotlib.figure.Figure` with a :class:`~matplotlib.backends.backend_agg.FigureCanvasAgg`,
read back through ``buffer_rgba()``; text is blitted from glyph masks rendered once. We
chose this over mplot3d because we place a true perspective camera where we want it
(beside or above the cart, at a distance that keeps cart and UAV in view), clip the ground
plane at the near plane, control the drawing order, and pay for one collection per frame
instead of mplot3d's per-artist 3D machinery; the scene (boxes, clipped where the parts of
a body overlap) is simple enough for depth sorting by tile. About 10 ms per 640x400 frame
on one core of the development machine (about 30 ms at 1280x800). The output is
deterministic: the same sample gives the same array.

Cameras (:data:`CAMERAS`): ``"side"`` looks from the right of the track, slightly from
above; ``"top"`` looks straight down with the track running left to right (the track's
left, ``-y``, at the top of the image). Both chase cart and UAV unless ``target_f`` fixes
them (:class:`FrameRenderer`'s parameters). Bodies too small to see get a ring marker.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties
from matplotlib.patches import Polygon
from matplotlib.transforms import IdentityTransform

from envs.physics.frames import quat_to_matrix
from envs.scene import drawn_parts

#: camera names accepted by :class:`FrameRenderer`
CAMERAS = ("side", "top")
#: sample keys :meth:`FrameRenderer.render` needs
SAMPLE_KEYS = ("cart_pos_f", "cart_quat", "uav_pos_f", "uav_quat", "phase",
               "reaction_force_f")
PHASE_NAMES = {0: "attached", 1: "free flight", 2: "captured", 3: "crashed"}

#: RGB colours (0-1) of sky, ground, arrows and text (the parts carry their own)
COLOURS = {
    "sky": (0.80, 0.88, 0.96), "ground": (0.56, 0.66, 0.50), "force": (0.85, 0.05, 0.45),
    "marker": (0.85, 0.05, 0.45), "text": (0.10, 0.10, 0.12),
}

#: unit vector towards the light in f: from above (z down), a little behind and to the right
_LIGHT = np.array([-0.30, 0.45, -0.84]) / np.linalg.norm([-0.30, 0.45, -0.84])
_NEAR_M = 0.05
_ELEVATION_RAD = np.deg2rad(10.0)  # side camera: looking down at this angle
_MARGIN_M = 0.9  # free space around cart and UAV when framing
_MIN_BODY_PX = 10.0  # smaller bodies get a ring marker


def _box(lo: Sequence[float], hi: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    """The six outward faces of the axis-aligned box ``lo``-``hi``: quads (6, 4, 3), normals."""
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    quads = np.array([
        [[x1, y0, z0], [x1, y1, z0], [x1, y1, z1], [x1, y0, z1]],  # +x
        [[x0, y0, z0], [x0, y0, z1], [x0, y1, z1], [x0, y1, z0]],  # -x
        [[x0, y1, z0], [x0, y1, z1], [x1, y1, z1], [x1, y1, z0]],  # +y
        [[x0, y0, z0], [x1, y0, z0], [x1, y0, z1], [x0, y0, z1]],  # -y
        [[x0, y0, z1], [x1, y0, z1], [x1, y1, z1], [x0, y1, z1]],  # +z (bottom)
        [[x0, y0, z0], [x0, y1, z0], [x1, y1, z0], [x1, y0, z0]],  # -z (top)
    ], dtype=float)
    normals = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]],
                       dtype=float)
    return quads, normals


def _tiles(quad: np.ndarray, tile: float) -> np.ndarray:
    """A planar quad cut into a grid of quads with edges no longer than about ``tile``."""
    a, b, _, d = quad
    nu = max(1, int(np.ceil(np.linalg.norm(b - a) / tile - 1e-9)))
    nv = max(1, int(np.ceil(np.linalg.norm(d - a) / tile - 1e-9)))
    u = np.linspace(0.0, 1.0, nu + 1)
    v = np.linspace(0.0, 1.0, nv + 1)
    grid = quad[0] + u[:, None, None] * (b - a) + v[None, :, None] * (d - a)  # (nu+1, nv+1, 3)
    return np.stack([grid[:-1, :-1], grid[1:, :-1], grid[1:, 1:], grid[:-1, 1:]],
                    axis=2).reshape(-1, 4, 3)


class _Mesh:
    """Quads with outward normals, base colours and draw layers, built box by box.

    Faces are cut into tiles no longer than ``tile`` so that sorting by the tiles' depth
    draws touching boxes (a box on a plate, a wing on a fuselage) in the right order; boxes
    longer than ``segment`` along x (the rails) into segments for the same reason.
    """

    def __init__(self, tile: float = np.inf, segment: float = np.inf) -> None:
        self.tile, self.segment = tile, segment
        self._q: list[np.ndarray] = []
        self._n: list[np.ndarray] = []
        self._c: list[np.ndarray] = []
        self._layer: list[np.ndarray] = []

    def box(self, lo: Sequence[float], hi: Sequence[float], colour: Sequence[float],
            layer: int = 2) -> None:
        n = max(1, int(np.ceil((hi[0] - lo[0]) / self.segment - 1e-9)))  # segments along x
        edges = np.linspace(lo[0], hi[0], n + 1)
        for k in range(n):  # the x faces at the box's ends only
            q, normals = _box((edges[k], lo[1], lo[2]), (edges[k + 1], hi[1], hi[2]))
            for i in (f for f in range(6) if not (f == 0 and k < n - 1 or f == 1 and k > 0)):
                t = _tiles(q[i], self.tile) if np.isfinite(self.tile) else q[i][None]
                self._q.append(t)
                self._n.append(np.tile(normals[i], (len(t), 1)))
                self._c.append(np.tile(np.asarray(colour, float), (len(t), 1)))
                self._layer.append(np.full(len(t), layer))

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        if not self._q:
            return np.zeros((0, 4, 3)), np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0, int)
        return (np.concatenate(self._q), np.concatenate(self._n), np.concatenate(self._c),
                np.concatenate(self._layer))


def _vec(sample: Mapping[str, Any], key: str, n: int) -> np.ndarray:
    v = np.asarray(sample[key], dtype=float).reshape(-1)
    if v.shape != (n,):
        raise ValueError(f"sample[{key!r}] has shape {np.shape(sample[key])}; expected ({n},)")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"sample[{key!r}] = {v.tolist()} is not finite")
    return v


def _rotation(q: np.ndarray, key: str) -> np.ndarray:
    norm = float(np.linalg.norm(q))
    if not norm > 0:
        raise ValueError(f"sample[{key!r}] = {q.tolist()} is not a rotation (zero quaternion)")
    return np.array(quat_to_matrix(tuple(float(c) for c in q / norm))).reshape(3, 3)


def _outside(lo: np.ndarray, hi: np.ndarray, plo: np.ndarray, phi: np.ndarray
             ) -> list[tuple[np.ndarray, np.ndarray]]:
    """Disjoint boxes covering the box ``lo``-``hi`` less its overlap with ``plo``-``phi``."""
    if np.any(hi <= plo) or np.any(lo >= phi):  # apart (or touching): the whole box
        return [(lo, hi)]
    parts, lo, hi, axes = [], lo.copy(), hi.copy(), np.arange(3)
    for axis in (2, 1, 0):  # peel slabs off along z, then y, then x
        if lo[axis] < plo[axis]:
            parts.append((lo.copy(), np.where(axes == axis, plo, hi)))
            lo[axis] = plo[axis]
        if hi[axis] > phi[axis]:
            parts.append((np.where(axes == axis, phi, lo), hi.copy()))
            hi[axis] = phi[axis]
    return [(a, b) for a, b in parts if np.all(b - a > 1e-9)]


class FrameRenderer:
    """RGB frames of one copy of the launcher (see the module docstring).

    Parameters
    ----------
    scene
        :func:`envs.scene.scene_description` of the parameter set and track.
    width, height
        frame size in pixels.
    camera
        one of :data:`CAMERAS`.
    fov_deg
        vertical field of view of the camera.
    distance_m
        the camera's distance from what it looks at (the least distance when chasing);
        default 3.2 m (side) and 4.5 m (top).
    target_f
        a fixed point in ``f`` to look at: the camera does not move. ``None`` (default):
        chase cart and UAV.
    max_frame_m
        when chasing, a UAV farther than this from the cart is not kept in the frame.
    show_force
        draw the reaction force on the UAV while captured (``force_scale_m_per_N``: arrow
        length per newton).
    show_caption
        a line of text at the top: time (if the sample has ``t``), phase, cart position,
        UAV altitude, reaction force.
    """

    def __init__(self, scene: Mapping[str, Any], width: int = 640, height: int = 400,
                 camera: str = "side", *, fov_deg: float = 38.0,
                 distance_m: float | None = None,
                 target_f: Sequence[float] | None = None, max_frame_m: float = 150.0,
                 show_force: bool = True, force_scale_m_per_N: float = 1.0e-3,
                 show_caption: bool = True):
        if camera not in CAMERAS:
            raise ValueError(f"camera = {camera!r} is not allowed: must be one of "
                             f"{', '.join(repr(c) for c in CAMERAS)}")
        for name, v in (("width", width), ("height", height)):
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or not 16 <= v <= 8192:
                raise ValueError(f"{name} = {v!r} is not allowed: must be an integer number "
                                 f"of pixels in 16-8192")
        if not 5.0 <= fov_deg <= 120.0:
            raise ValueError(f"fov_deg = {fov_deg!r} is not allowed: must be in 5-120")
        if distance_m is not None and not distance_m > 0:
            raise ValueError(f"distance_m = {distance_m!r} is not allowed: must be > 0")
        if not max_frame_m > 0:
            raise ValueError(f"max_frame_m = {max_frame_m!r} is not allowed: must be > 0")
        missing = [k for k in ("cart", "uav", "track") if k not in scene]
        if missing:
            raise ValueError(f"scene has no {missing}: give envs.scene.scene_description(...)")
        self.scene = scene
        self.width, self.height = int(width), int(height)
        self.camera = camera
        self.fov_rad = float(np.deg2rad(fov_deg))
        self.distance_m = float(distance_m if distance_m is not None
                                else (3.2 if camera == "side" else 4.5))
        self.target_f = None if target_f is None else np.asarray(target_f, float).reshape(3)
        self.max_frame_m = float(max_frame_m)
        self.show_force = bool(show_force)
        self.force_scale = float(force_scale_m_per_N)
        self.show_caption = bool(show_caption)
        self._focal = 0.5 * self.height / np.tan(0.5 * self.fov_rad)
        self._tan_h = 0.5 * self.width / self._focal
        self._tan_v = 0.5 * self.height / self._focal
        self._build_geometry()
        self._build_figure()

    # ---- geometry ---------------------------------------------------------------------
    def _build_geometry(self) -> None:
        cart, uav, track = self.scene["cart"], self.scene["uav"], self.scene["track"]
        # the scene's parts: cart (s) and UAV (b) from their centres of mass, in tiles; the
        # track (f) in segments along x, what reaches below the rails' foot (bed, posts) drawn
        # first; each part where it is not inside an earlier part of its body (a box, plate)
        meshes = {"cart": _Mesh(tile=0.07), "uav": _Mesh(tile=0.09),
                  "track": _Mesh(segment=max(1.0, float(track["length_m"]) / 400.0))}
        drawn: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {b: [] for b in meshes}
        for p in (parts := drawn_parts(self.scene)):
            if p["shape"] != "box":
                raise ValueError(f"scene part {p['name']!r}: shape {p['shape']!r} is not 'box'")
            solid = np.asarray(p["min_m"], float), np.asarray(p["max_m"], float)
            pieces = [solid]
            for lo, hi in drawn[p["body"]]:
                pieces = [q for a, b in pieces for q in _outside(a, b, lo, hi)]
            drawn[p["body"]].append(solid)
            for lo, hi in pieces:
                meshes[p["body"]].box(lo, hi, p["colour"], layer=1 if p["body"] == "track"
                                      and hi[2] > track["rail_height_m"] + 1e-9 else 2)
        self._cart, self._uav, self._track = (meshes[b].arrays() for b in ("cart", "uav", "track"))
        self._cart_radius = float(0.5 * np.hypot(cart["length_m"], cart["width_m"]))
        self._uav_radius = float(0.5 * max(uav["span_m"], uav["fuselage_length_m"]))
        self._contact_b = np.asarray(uav["contact_b"], float)
        self._ground_z = max(track.get("ground_depth_m", 0.0), track["rail_height_m"] + 0.02)
        tagged = [p for p in parts if p.get("label")]  # distance posts: text above their top
        self._tags = [p["label"] for p in tagged]
        box = np.array([[p["min_m"], p["max_m"]] for p in tagged], float).reshape(-1, 2, 3)
        self._tag_top, self._tag_foot = (np.c_[box.mean(1)[:, :2], box[:, k, 2]] for k in (0, 1))

    # ---- figure -----------------------------------------------------------------------
    def _build_figure(self) -> None:
        dpi = 100.0
        self._fig = Figure(figsize=(self.width / dpi, self.height / dpi), dpi=dpi,
                           facecolor=COLOURS["sky"])
        self._canvas = FigureCanvasAgg(self._fig)
        got = self._canvas.get_width_height()
        if got != (self.width, self.height):  # float inches that round down: nudge them
            self._fig.set_size_inches((self.width + 0.5) / dpi, (self.height + 0.5) / dpi)
            got = self._canvas.get_width_height()
        if got != (self.width, self.height):
            raise RuntimeError(f"the Agg canvas is {got} pixels, not "
                               f"{(self.width, self.height)}")
        ax = self._fig.add_axes((0.0, 0.0, 1.0, 1.0))
        ax.set_axis_off()
        ax.set_xlim(0.0, self.width)
        ax.set_ylim(self.height, 0.0)
        ax.set_facecolor(COLOURS["sky"])
        self._ground = Polygon(np.zeros((3, 2)), closed=True, facecolor=COLOURS["ground"],
                               edgecolor="none", zorder=0)
        ax.add_patch(self._ground)
        self._polys = PolyCollection(np.zeros((0, 5, 2)), linewidths=0.6, antialiaseds=True,
                                     zorder=1)
        ax.add_collection(self._polys)
        (self._markers,) = ax.plot([], [], "o", ms=14, mfc="none", mew=1.6,
                                   color=COLOURS["marker"], zorder=3)
        (self._arrow,) = ax.plot([], [], "-", lw=2.4, color=COLOURS["force"], zorder=4,
                                 solid_capstyle="butt")
        self._head = PolyCollection(np.zeros((0, 3, 2)), facecolors=[COLOURS["force"]],
                                    linewidths=0, zorder=4)
        ax.add_collection(self._head)
        self._glyphs = _glyph_atlas(8.0)
        self._labels: list[tuple[str, float, float, str, tuple[float, float, float]]] = []

    # ---- camera -----------------------------------------------------------------------
    def _camera(self, cart: np.ndarray, uav: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Camera position and rows (right, up, forward) for this instant.

        The view direction is fixed per camera; a chasing camera looks at the midpoint of
        cart and UAV from the least distance (not below ``distance_m``) at which both, with
        a margin, lie inside 90 % of the field of view.
        """
        fwd = (np.array([0.0, -np.cos(_ELEVATION_RAD), np.sin(_ELEVATION_RAD)])
               if self.camera == "side" else np.array([0.0, 0.0, 1.0]))  # top: straight down
        right = np.array([1.0, 0.0, 0.0])  # side: = fwd x up(-z); +x to the right in both
        up = np.cross(right, fwd)
        rows = np.stack([right, up, fwd])
        d = self.distance_m
        if self.target_f is not None:
            target = self.target_f
        else:
            sep = uav - cart
            n = float(np.linalg.norm(sep))
            if n > self.max_frame_m:
                sep = sep * (self.max_frame_m / n)
            target = cart + 0.5 * sep
            rel = np.stack([cart, cart + sep]) - target
            xc, yc, zc = (rel @ rows.T).T
            need = np.maximum((np.abs(xc) + _MARGIN_M) / (0.9 * self._tan_h),
                              (np.abs(yc) + _MARGIN_M) / (0.9 * self._tan_v)) - zc
            d = max(d, float(need.max()), float(1.0 - zc.min()))
        pos = target - d * fwd
        if self.camera == "side":
            pos[2] = min(pos[2], self._ground_z - 0.3)
        return pos, rows

    def _project(self, pc: np.ndarray) -> np.ndarray:
        """Camera-space points (..., 3) with positive depth to pixel (u, v)."""
        z = pc[..., 2]
        u = 0.5 * self.width + self._focal * pc[..., 0] / z
        v = 0.5 * self.height - self._focal * pc[..., 1] / z
        return np.stack([u, v], axis=-1)

    # ---- frame ------------------------------------------------------------------------
    def render(self, sample: Mapping[str, Any]) -> np.ndarray:
        """The frame of ``sample`` (keys :data:`SAMPLE_KEYS`): ``(height, width, 3)`` uint8."""
        missing = [k for k in SAMPLE_KEYS if k not in sample]
        if missing:
            raise KeyError(f"sample has no {missing}; a sample holds {list(SAMPLE_KEYS)}")
        cart_p = _vec(sample, "cart_pos_f", 3)
        uav_p = _vec(sample, "uav_pos_f", 3)
        r_cart = _rotation(_vec(sample, "cart_quat", 4), "cart_quat")
        r_uav = _rotation(_vec(sample, "uav_quat", 4), "uav_quat")
        force = _vec(sample, "reaction_force_f", 3)
        phase = int(np.asarray(sample["phase"]).reshape(-1)[0])
        cam, rows = self._camera(cart_p, uav_p)
        self._labels = []

        # the ground: a large square around the camera, clipped at the near plane
        g, gz = 4000.0, self._ground_z
        ground = np.array([[cam[0] - g, cam[1] - g, gz], [cam[0] + g, cam[1] - g, gz],
                           [cam[0] + g, cam[1] + g, gz], [cam[0] - g, cam[1] + g, gz]])
        gc = _clip_near((ground - cam) @ rows.T)
        self._ground.set_xy(self._project(gc) if len(gc) >= 3 else np.zeros((3, 2)))

        # every face in f: track, cart, UAV; culled, shaded, clipped, sorted far to near
        bodies = ((self._track, np.eye(3), 0.0), (self._cart, r_cart, cart_p),
                  (self._uav, r_uav, uav_p))
        quads = np.concatenate([m[0] @ r.T + p for m, r, p in bodies])
        normals = np.concatenate([m[1] @ r.T for m, r, _ in bodies])
        base, layer = (np.concatenate([m[k] for m, _, _ in bodies]) for k in (2, 3))
        centre = quads.mean(axis=1)
        keep = np.einsum("ij,ij->i", normals, centre - cam) < 0.0  # faces towards the camera
        quads, normals, base, layer = quads[keep], normals[keep], base[keep], layer[keep]
        shade = 0.62 + 0.38 * np.clip(normals @ _LIGHT, 0.0, 1.0)
        colours = np.clip(base * shade[:, None], 0.0, 1.0)
        pc = (quads - cam) @ rows.T  # camera space (N, 4, 3)
        depth = pc[..., 2]
        front = depth.min(axis=1) >= _NEAR_M
        uv = self._project(np.where(front[:, None, None], pc, 1.0))  # dummy where clipped
        inside = front & ~((uv[..., 0] < 0).all(1) | (uv[..., 0] > self.width).all(1)
                           | (uv[..., 1] < 0).all(1) | (uv[..., 1] > self.height).all(1))
        verts = [np.concatenate([uv[inside], uv[inside][:, -1:]], axis=1)]  # 5 vertices
        idx = [np.flatnonzero(inside)]
        for i in np.flatnonzero(~front & (depth.max(axis=1) >= _NEAR_M)):  # cut by near plane
            clipped = _clip_near(pc[i])
            if len(clipped) >= 3:
                p = self._project(clipped)
                verts.append(np.concatenate([p, np.repeat(p[-1:], 5 - len(p), axis=0)])[None])
                idx.append(np.array([i]))
        verts_all = np.concatenate(verts)
        idx_all = np.concatenate(idx)
        order = np.lexsort((-depth[idx_all].mean(axis=1), layer[idx_all]))
        face = colours[idx_all[order]]
        self._polys.set_verts(verts_all[order])
        self._polys.set_facecolor(face)
        self._polys.set_edgecolor(face)

        self._draw_tags(cam, rows)
        self._draw_markers(cam, rows, cart_p, uav_p)
        self._draw_force(cam, rows, uav_p, r_uav, force, phase)
        if self.show_caption:
            t = sample.get("t")
            head = "" if t is None else f"t {float(np.asarray(t).reshape(-1)[0]):6.2f} s  "
            self._labels.append((
                f"{head}{PHASE_NAMES.get(phase, f'phase {phase}'):<11}  "
                f"cart x {cart_p[0]:7.2f} m  UAV alt {-uav_p[2]:6.2f} m  "
                f"|F| {np.linalg.norm(force):6.0f} N", 6.0, 4.0, "left", COLOURS["text"]))
        self._canvas.draw()
        img = np.array(np.asarray(self._canvas.buffer_rgba())[:, :, :3], dtype=np.uint8)
        for text, x, y, anchor, colour in self._labels:
            _blit_text(img, text, x, y, anchor, colour, self._glyphs)
        return img

    def _points(self, cam: np.ndarray, rows: np.ndarray, p: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray]:
        pc = (np.atleast_2d(p) - cam) @ rows.T
        ok = pc[:, 2] >= _NEAR_M
        return self._project(np.where(ok[:, None], pc, 1.0)), ok

    def _draw_tags(self, cam: np.ndarray, rows: np.ndarray) -> None:
        """The labels of the parts (the posts' distances) that are large enough to read."""
        if not self._tags:
            return
        uv_t, ok_t = self._points(cam, rows, self._tag_top)
        uv_f, ok_f = self._points(cam, rows, self._tag_foot)
        size = np.hypot(*(uv_t - uv_f).T)
        show = (ok_t & ok_f & (size > 12.0) & (uv_t[:, 0] > 0) & (uv_t[:, 0] < self.width)
                & (uv_t[:, 1] > 12) & (uv_t[:, 1] < self.height))
        for i in np.flatnonzero(show)[:24]:
            self._labels.append((self._tags[i], uv_t[i, 0], uv_t[i, 1] - 13.0, "center",
                                 COLOURS["text"]))

    def _draw_markers(self, cam: np.ndarray, rows: np.ndarray, cart: np.ndarray,
                      uav: np.ndarray) -> None:
        """Ring markers with names around bodies too small to see."""
        pts = np.stack([cart, uav])
        uv, ok = self._points(cam, rows, pts)
        depth = (pts - cam) @ rows[2]
        xs, ys = [], []
        for i, (name, radius) in enumerate((("cart", self._cart_radius),
                                            ("UAV", self._uav_radius))):
            small = ok[i] and self._focal * radius / depth[i] < _MIN_BODY_PX
            if small and 0 <= uv[i, 0] <= self.width and 0 <= uv[i, 1] <= self.height:
                xs.append(uv[i, 0])
                ys.append(uv[i, 1])
                left = uv[i, 0] > self.width - 50  # near the right edge: name on the left
                self._labels.append((name, uv[i, 0] + (-9.0 if left else 9.0),
                                     uv[i, 1] - 22.0, "right" if left else "left",
                                     COLOURS["marker"]))
        self._markers.set_data(xs, ys)

    def _draw_force(self, cam: np.ndarray, rows: np.ndarray, uav: np.ndarray,
                    r_uav: np.ndarray, force: np.ndarray, phase: int) -> None:
        """The reaction force on the UAV as an arrow from its contact point (captured only)."""
        self._arrow.set_data([], [])
        self._head.set_verts(np.zeros((0, 3, 2)))
        if not (self.show_force and phase == 2 and np.linalg.norm(force) > 0):
            return
        a = uav + r_uav @ self._contact_b
        uv, ok = self._points(cam, rows, np.stack([a, a + self.force_scale * force]))
        d = uv[1] - uv[0]
        n = float(np.hypot(*d))
        if not ok.all() or n < 1.0:
            return
        e = d / n
        size = min(10.0, 0.5 * n)
        base = uv[1] - size * e
        side = np.array([-e[1], e[0]]) * 0.5 * size
        self._arrow.set_data([uv[0, 0], base[0]], [uv[0, 1], base[1]])
        self._head.set_verts(np.stack([uv[1], base + side, base - side])[None])

    def close(self) -> None:
        """Release the figure's artists (the renderer cannot draw afterwards)."""
        self._fig.clear()


def _clip_near(poly: np.ndarray) -> np.ndarray:
    """Sutherland-Hodgman clip of one camera-space polygon to depth >= the near plane."""
    out = []
    n = len(poly)
    for i in range(n):
        a, b = poly[i], poly[(i + 1) % n]
        ina, inb = a[2] >= _NEAR_M, b[2] >= _NEAR_M
        if ina:
            out.append(a)
        if ina != inb:
            s = (_NEAR_M - a[2]) / (b[2] - a[2])
            out.append(a + s * (b - a))
    return np.array(out) if out else np.zeros((0, 3))


_FIRST_CHAR, _LAST_CHAR = 32, 126  # printable ASCII


@functools.lru_cache(maxsize=4)
def _glyph_atlas(size_pt: float) -> tuple[np.ndarray, float, int]:
    """Coverage masks of the printable ASCII characters in DejaVu Sans Mono at ``size_pt``.

    Returns ``(masks, advance, ascent)``: masks (n, cell height, cell width) in 0-1, each
    glyph drawn on its baseline ``ascent`` rows below the top of its cell; ``advance`` is the
    monospace step in pixels. Text is blitted from these masks, which is several times faster
    than drawing Text artists every frame and gives the same pixels every time.
    """
    dpi = 100.0
    em = size_pt * dpi / 72.0
    cw, ascent, descent = int(np.ceil(0.75 * em)) + 2, int(np.ceil(1.0 * em)) + 1, \
        int(np.ceil(0.3 * em)) + 1
    ch = ascent + descent
    chars = [chr(c) for c in range(_FIRST_CHAR, _LAST_CHAR + 1)]
    cols = 16
    nrows = -(-len(chars) // cols)
    fig = Figure(figsize=(cols * cw / dpi, nrows * ch / dpi), dpi=dpi)
    fig.patch.set_alpha(0.0)
    canvas = FigureCanvasAgg(fig)
    w_px, h_px = canvas.get_width_height()
    prop = FontProperties(family="DejaVu Sans Mono", size=size_pt)
    for k, c in enumerate(chars):
        r, col = divmod(k, cols)
        fig.text(col * cw + 1, h_px - (r * ch + ascent), c, fontproperties=prop,
                 transform=IdentityTransform(), ha="left", va="baseline", color="black")
    canvas.draw()
    alpha = np.asarray(canvas.buffer_rgba())[:, :, 3].astype(np.float32) / 255.0
    masks = np.zeros((len(chars), ch, cw), np.float32)
    for k in range(len(chars)):
        r, col = divmod(k, cols)
        cell = alpha[r * ch:(r + 1) * ch, col * cw:(col + 1) * cw]
        masks[k, :cell.shape[0], :cell.shape[1]] = cell
    advance = canvas.get_renderer().get_text_width_height_descent("M" * 20, prop, False)[0]
    return masks, advance / 20.0, ascent


def _blit_text(img: np.ndarray, text: str, x: float, y: float, anchor: str,
               colour: tuple[float, float, float],
               glyphs: tuple[np.ndarray, float, int]) -> None:
    """Write ``text`` into ``img`` (uint8, in place) with its cells' top at row ``y``.

    ``anchor``: where ``x`` is: ``"left"`` edge, ``"center"`` or ``"right"`` edge.
    """
    masks, advance, _ = glyphs
    ch, cw = masks.shape[1:]
    h, w = img.shape[:2]
    if anchor == "center":
        x -= 0.5 * advance * len(text)
    elif anchor == "right":
        x -= advance * len(text)
    rgb = np.asarray(colour, np.float32) * 255.0
    y0 = int(round(y))
    for i, c in enumerate(text):
        k = ord(c) - _FIRST_CHAR
        if c == " " or not 0 <= k < len(masks):
            continue
        x0 = int(round(x + i * advance))
        r0, r1, c0, c1 = max(y0, 0), min(y0 + ch, h), max(x0, 0), min(x0 + cw, w)
        if r0 >= r1 or c0 >= c1:
            continue
        a = masks[k, r0 - y0:r1 - y0, c0 - x0:c1 - x0, None]
        region = img[r0:r1, c0:c1].astype(np.float32)
        img[r0:r1, c0:c1] = np.rint(region + a * (rgb - region)).astype(np.uint8)
