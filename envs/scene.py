"""The launcher's drawable geometry: one description for the replay viewer and ``rgb_array``.

:func:`scene_description` turns a parameter set (and the track the task uses) into a plain
JSON-able dict in metres, in the frames of ``docs/replay.md``: the cart in its ``s`` frame
relative to its **centre of mass**, the UAV in its ``b`` frame relative to its centre of
mass, the rails in the track frame ``f`` (x along the track, y right, z down; the rails'
top surface is ``z = 0``). The browser viewer (``evaluation/replay.py``) and the
environments' ``render_mode="rgb_array"`` (``envs/render.py``) both draw from it.

Values the physics does not carry (box size, rail size, fuselage length, tail) are display
sizes, marked as such in :data:`DISPLAY` (the rails from P2's hardware description).

``"parts"`` (:func:`scene_parts`) is the one list of the parts of cart, UAV and track that
both renderers draw as they are (the format and the choice of each part: ``docs/replay.md``).
"""

from __future__ import annotations

from typing import Any

from envs.physics.params import LauncherParams

#: sizes only drawn, not simulated [m]
DISPLAY = {
    "box_size_m": (0.09, 0.07, 0.045),  # YBCO cryostat boxes: along, across, up
    "rail_width_m": 0.051,  # NdFeB rails 10 x 51 mm (P2 section 2.1)
    "rail_height_m": 0.010,
    "fuselage_length_factor": 2.6,  # fuselage length over the mean chord
    "post_spacing_m": 10.0,
    "bed_width_m": 0.4,  # the track's base, 400 mm (P2), from the rails down to the ground
}

#: RGB colours (0-1) of the parts; the wing's and the tail's orange is used nowhere else
PART_COLOURS = {
    "plate": (0.80, 0.84, 0.90), "box": (0.16, 0.34, 0.70), "platform": (0.40, 0.42, 0.46),
    "fuselage": (0.96, 0.96, 0.94), "wing": (0.98, 0.55, 0.05), "tail": (0.90, 0.40, 0.05),
    "bed": (0.56, 0.55, 0.52), "rail": (0.42, 0.44, 0.50), "post": (0.95, 0.95, 0.95),
    "usable": (0.85, 0.15, 0.15),
}


def scene_description(params: LauncherParams, track_length_m: float = 250.0,
                      usable: tuple[float, float] | None = None, start_x_m: float = 0.0
                      ) -> dict[str, Any]:
    """Geometry of cart, UAV and track for drawing (see the module docstring).

    The rails run from ``start_x_m`` to ``start_x_m + track_length_m`` along ``f``'s x;
    ``usable``: start and end of the usable track along ``f``'s x (drawn as markers).
    Distance posts stand every ``post_spacing_m`` from the track's beginning and show the
    distance along the track.
    """
    if not track_length_m > 0:
        raise ValueError(f"track_length_m = {track_length_m!r} is not allowed: must be > 0")
    cart, uav = params.cart, params.uav
    com_s = tuple(float(c) for c in cart.com_offset_m)
    com_b = tuple(float(c) for c in uav.com_offset_m)

    def rel(p: Any, o: tuple[float, ...]) -> list[float]:
        return [float(p[i]) - o[i] for i in range(3)]

    rails_y = sorted({float(b[1]) for b in cart.box_positions_m})
    fuselage = DISPLAY["fuselage_length_factor"] * float(uav.chord_m)
    scene: dict[str, Any] = {
        "cart": {
            "length_m": float(cart.length_m), "width_m": float(cart.width_m),
            "height_m": float(cart.height_m),
            "centre_s": rel((0.0, 0.0, 0.0), com_s),  # geometric centre O_s from the CoM
            "boxes_s": [rel(b, com_s) for b in cart.box_positions_m],  # bottom-face centres
            "box_size_m": list(DISPLAY["box_size_m"]),
            "platform_z_s": -float(params.reaction.platform_height_m) - com_s[2],
        },
        "uav": {
            "span_m": float(uav.span_m), "chord_m": float(uav.chord_m),
            "fuselage_length_m": fuselage,
            "reference_b": rel((0.0, 0.0, 0.0), com_b),  # 25 % MAC point from the CoM
            "contact_b": rel(uav.contact_point_m, com_b),
        },
        "track": {
            "length_m": float(track_length_m), "start_x_m": float(start_x_m),
            "rails_y_m": rails_y,
            "rail_width_m": DISPLAY["rail_width_m"], "rail_height_m": DISPLAY["rail_height_m"],
            "usable_m": None if usable is None else [float(usable[0]), float(usable[1])],
            "post_spacing_m": DISPLAY["post_spacing_m"],
            # the ground plane (simulated: a UAV touching it has crashed), below the rails
            "ground_depth_m": float(params.environment.ground_depth_m),
            "bed_width_m": DISPLAY["bed_width_m"],
        },
        "display_only": sorted(DISPLAY),
    }
    scene["parts"] = scene_parts(scene)
    return scene


def part(name: str, body: str, colour: str, lo: Any, hi: Any, own: bool = False,
         label: str | None = None) -> dict[str, Any]:
    """One part (a box from corner ``lo`` to ``hi``; the format: ``docs/replay.md``)."""
    p = {"name": name, "body": body, "shape": "box", "min_m": [float(c) for c in lo],
         "max_m": [float(c) for c in hi], "colour": list(PART_COLOURS[colour]),
         "episode_colour": own}
    return p if label is None else {**p, "label": label}


def drawn_parts(scene: dict[str, Any]) -> list[dict[str, Any]]:
    """``scene["parts"]``; an older file's from its dimensions (all, or the track's)."""
    parts = scene.get("parts") or scene_parts(scene)
    return parts if any(p["body"] == "track" for p in parts) else [*parts, *track_parts(scene)]


def scene_parts(scene: dict[str, Any]) -> list[dict[str, Any]]:
    """The parts of cart, UAV and track from ``scene``'s dimensions (``docs/replay.md``)."""
    cart, uav = scene["cart"], scene["uav"]
    (cx, cy, cz), (bx, by, bz) = cart["centre_s"], cart["box_size_m"]
    hl, hw, hh = (0.5 * cart[k] for k in ("length_m", "width_m", "height_m"))
    pz, dl, dw = cart["platform_z_s"], 0.55 * hl, 0.45 * hw  # the deck's top, half sizes
    deck, top = pz + 0.006, cz - hh  # the deck's underside, the plate's top
    parts = [part("plate", "cart", "plate", (cx - hl, cy - hw, top), (cx + hl, cy + hw, cz + hh)),
             *(part(f"box {k + 1}", "cart", "box", (x - bx / 2, y - by / 2, z - bz),
                    (x + bx / 2, y + by / 2, z)) for k, (x, y, z) in enumerate(cart["boxes_s"])),
             part("platform", "cart", "platform", (cx - dl, cy - dw, pz), (cx + dl, cy + dw, deck))]
    posts = [(cx + 0.8 * sx * dl, cy + 0.8 * sy * dw) for sx in (1, -1) for sy in (1, -1)]
    if top - deck > 1e-4:  # posts from the plate's top up to the deck
        parts += [part(f"platform post {k + 1}", "cart", "platform", (x - 0.006, y - 0.006, deck),
                       (x + 0.006, y + 0.006, top)) for k, (x, y) in enumerate(posts)]
    span, chord, length = uav["span_m"], uav["chord_m"], uav["fuselage_length_m"]
    (rx, ry, rz), zc, fh = uav["reference_b"], uav["contact_b"][2], 0.09
    nose, tail = rx + 0.38 * length, rx - 0.62 * length
    wz, wt = rz - 0.018 * length, max(0.008, 0.05 * chord)  # the wing's centre and thickness
    return parts + [
        part("fuselage", "uav", "fuselage", (tail, -fh / 2, zc - fh), (nose, fh / 2, zc), True),
        part("wing", "uav", "wing", (rx - 0.75 * chord, ry - span / 2, wz - wt / 2),
             (rx + 0.25 * chord, ry + span / 2, wz + wt / 2)),
        part("tailplane", "uav", "tail", (tail, -0.19 * span, zc - 0.6 * fh - 0.012),
             (tail + 0.4 * chord, 0.19 * span, zc - 0.6 * fh)),
        part("fin", "uav", "tail", (tail, -0.006, zc - fh - 0.17),
             (tail + 0.36 * chord, 0.006, zc - fh), True), *track_parts(scene)]


def track_parts(scene: dict[str, Any]) -> list[dict[str, Any]]:
    """The track's parts in ``f`` from ``scene["track"]``: bed, rails, posts on the left."""
    tr = scene["track"]
    x0, x1 = float(tr.get("start_x_m", 0.0)), float(tr.get("start_x_m", 0.0)) + tr["length_m"]
    rw, rh, ys = tr["rail_width_m"], tr["rail_height_m"], tr["rails_y_m"]
    yc, half = 0.5 * (min(ys) + max(ys)), 0.5 * tr.get("bed_width_m", DISPLAY["bed_width_m"])
    ground = max(tr.get("ground_depth_m", rh), rh + 0.02)  # the bed's and the posts' foot
    parts = [part("bed", "track", "bed", (x0, yc - half, rh), (x1, yc + half, ground)),
             *(part(f"rail {k + 1}", "track", "rail", (x0, y - rw / 2, 0.0), (x1, y + rw / 2, rh))
               for k, y in enumerate(ys))]
    step, yp = tr["post_spacing_m"], yc - half - 0.12
    posts = {round(x0 + k * step, 6): f"{k * step:g} m"  # labelled with the distance along
             for k in range(int(tr["length_m"] / step + 1e-9) + 1)} if step > 0 else {}
    usable = dict(zip((round(x, 6) for x in tr.get("usable_m") or ()),
                      ("usable start", "usable end"), strict=False))
    return parts + [  # one post at a place; red where the usable track ends
        part(usable.get(x, f"post {posts.get(x)}"), "track", "usable" if x in usable else "post",
             (x - 0.02, yp - 0.02, rh - 0.35), (x + 0.02, yp + 0.02, ground), label=posts.get(x))
        for x in sorted({*posts, *usable})]
