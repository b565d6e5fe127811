"""envs.render: offscreen frames for render_mode="rgb_array"."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from envs.physics import Phase, load_params
from envs.render import CAMERAS, PHASE_NAMES, SAMPLE_KEYS, FrameRenderer
from envs.scene import DISPLAY, PART_COLOURS, drawn_parts, scene_description, scene_parts

SCENE = scene_description(load_params("gabriel", warn=False), 250.0, usable=(5.0, 200.0))
X0 = 20.0


def sample(cart_x=X0, uav_dx=0.0, uav_dz=0.0, uav_dy=0.0, phase=0, force=(0.0, 0.0, 0.0)):
    return {"cart_pos_f": np.array([cart_x, 0.0, -0.019], np.float32),
            "cart_quat": np.array([1.0, 0.0, 0.0, 0.0], np.float32),
            "uav_pos_f": np.array([cart_x + uav_dx, uav_dy, -0.12 + uav_dz], np.float32),
            "uav_quat": np.array([1.0, 0.0, 0.0, 0.0], np.float32),
            "phase": np.int8(phase),
            "reaction_force_f": np.array(force, np.float32)}


def orange(img):
    """UAV pixels: its orange wing and tail (a hue used nowhere else)."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r > 140) & (g > 40) & (g < 175) & (b < 60) & (r - b > 110)


def blue(img):
    """Cart pixels: its dark blue cryostat boxes."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (b > 90) & (b > 1.6 * r) & (b > 1.3 * g)


def magenta(img):
    """The reaction-force arrow and the small-body markers."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (r > 150) & (g < 70) & (b > 70) & (b < 170)


def centroid(mask):
    rows, cols = np.nonzero(mask)
    assert rows.size > 20, "too few pixels of that colour"
    return cols.mean(), rows.mean()


@pytest.fixture(scope="module")
def side():
    return FrameRenderer(SCENE, camera="side", target_f=(X0, 0.0, -0.05))


def test_shape_dtype_and_not_blank(side):
    assert set(SAMPLE_KEYS) == {"cart_pos_f", "cart_quat", "uav_pos_f", "uav_quat", "phase",
                                "reaction_force_f"}
    for cam in CAMERAS:
        img = FrameRenderer(SCENE, camera=cam).render(sample())
        assert img.shape == (400, 640, 3) and img.dtype == np.uint8
        assert len(np.unique(img.reshape(-1, 3), axis=0)) > 100, cam
        assert orange(img).sum() > 300 and blue(img).sum() > 30, cam
    odd = FrameRenderer(SCENE, width=321, height=203).render(sample())
    assert odd.shape == (203, 321, 3)


def test_deterministic(side):
    a = side.render(sample())
    side.render(sample(cart_x=X0 + 1.0, uav_dz=-2.0, phase=2, force=(0, 0, -500)))
    b = side.render(sample())
    c = FrameRenderer(SCENE, camera="side", target_f=(X0, 0.0, -0.05)).render(sample())
    assert a.flags.writeable and a is not b
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, c)


def test_fixed_camera_looks_at_its_target(side):
    u, v = centroid(blue(side.render(sample())))  # the cart's boxes around the target
    assert abs(u - 320) < 25 and abs(v - 200) < 40


def test_uav_moves_right_and_up_in_the_side_view(side):
    u0, v0 = centroid(orange(side.render(sample())))
    u1, v1 = centroid(orange(side.render(sample(uav_dx=0.4))))
    focal = 200.0 / np.tan(np.deg2rad(19.0))
    assert u1 - u0 == pytest.approx(focal * 0.4 / 3.2, rel=0.25)  # +x is to the right
    assert abs(v1 - v0) < 3
    _, v2 = centroid(orange(side.render(sample(uav_dz=-0.3))))  # z down: -z is up
    assert v0 - v2 > 20
    cart0 = centroid(blue(side.render(sample(uav_dz=-0.8))))  # UAV clear of the boxes
    cart1 = centroid(blue(side.render(sample(uav_dx=0.4, uav_dz=-0.8))))
    np.testing.assert_allclose(cart0, cart1, atol=0.5)  # the cart stays


def test_cart_moves_with_a_fixed_camera(side):
    u0, _ = centroid(blue(side.render(sample())))
    u1, _ = centroid(blue(side.render(sample(cart_x=X0 + 0.3))))
    u2, _ = centroid(blue(side.render(sample(cart_x=X0 - 0.3))))
    assert u1 - u0 > 25 and u0 - u2 > 25


def test_chase_camera_follows_the_cart():
    r = FrameRenderer(SCENE, camera="side")
    a = r.render(sample())
    b = r.render(sample(cart_x=X0 + 3.0))
    np.testing.assert_allclose(centroid(blue(a)), centroid(blue(b)), atol=1.5)
    np.testing.assert_allclose(centroid(orange(a)), centroid(orange(b)), atol=1.5)
    assert not np.array_equal(a, b)  # the track and its posts moved past
    # the UAV ahead of the cart is to the right of it, both in view
    c = r.render(sample(uav_dx=6.0, uav_dz=-2.0))
    assert centroid(orange(c))[0] > centroid(blue(c))[0] + 50


def test_top_view_axes():
    r = FrameRenderer(SCENE, camera="top", target_f=(X0, 0.0, 0.0), distance_m=4.0)
    u0, v0 = centroid(orange(r.render(sample())))
    u1, v1 = centroid(orange(r.render(sample(uav_dx=0.3))))
    u2, v2 = centroid(orange(r.render(sample(uav_dy=0.3))))
    assert u1 - u0 > 20 and abs(v1 - v0) < 3  # along the track: to the right
    assert v2 - v0 > 20 and abs(u2 - u0) < 3  # right of the track (+y): down, seen from above


def test_force_arrow_only_while_captured(side):
    f = (-600.0, 0.0, -400.0)
    assert magenta(side.render(sample(phase=2, force=f))).sum() > 40
    assert magenta(side.render(sample(phase=1, force=f))).sum() == 0
    assert magenta(side.render(sample(phase=2))).sum() == 0
    off = FrameRenderer(SCENE, camera="side", target_f=(X0, 0.0, -0.05), show_force=False)
    assert magenta(off.render(sample(phase=2, force=f))).sum() == 0


def test_far_bodies_get_markers():
    r = FrameRenderer(SCENE, camera="side")
    img = r.render(sample(uav_dx=-120.0, uav_dz=-20.0))
    ring = magenta(img)
    assert ring.sum() > 40
    cols = np.nonzero(ring)[1]
    assert cols.min() < 100 and cols.max() > 540  # one ring at the UAV (left), one at the cart


def test_bad_arguments():
    with pytest.raises(ValueError) as e:
        FrameRenderer(SCENE, camera="orbit")
    assert "'orbit'" in str(e.value) and "'side'" in str(e.value) and "'top'" in str(e.value)
    with pytest.raises(ValueError, match="width"):
        FrameRenderer(SCENE, width=0)
    with pytest.raises(ValueError, match="scene"):
        FrameRenderer({"cart": {}})
    r = FrameRenderer(SCENE, width=64, height=48)
    s = sample()
    del s["uav_quat"]
    with pytest.raises(KeyError, match="uav_quat"):
        r.render(s)
    with pytest.raises(ValueError, match="cart_pos_f"):
        r.render({**sample(), "cart_pos_f": np.zeros(2)})
    with pytest.raises(ValueError, match="zero quaternion"):
        r.render({**sample(), "uav_quat": np.zeros(4)})
    with pytest.raises(ValueError, match="not finite"):
        r.render({**sample(), "uav_pos_f": np.array([np.nan, 0.0, 0.0])})


def _bounds(part):
    return np.array(part["min_m"]), np.array(part["max_m"])


def test_scene_parts_follow_the_physics_geometry():
    # the drawing docs/replay.md chose for each part, from the gabriel parameter set
    parts = {p["name"]: p for p in SCENE["parts"]}
    assert list(parts)[:14] == ["plate", "box 1", "box 2", "box 3", "box 4", "platform",
                                *(f"platform post {k}" for k in range(1, 5)),
                                "fuselage", "wing", "tailplane", "fin"]
    assert [p["body"] for p in SCENE["parts"]] == ["cart"] * 10 + ["uav"] * 4 + ["track"] * 30
    cart, uav = SCENE["cart"], SCENE["uav"]
    for k, b in enumerate(cart["boxes_s"]):  # up from the physics' bottom-face centres
        lo, hi = _bounds(parts[f"box {k + 1}"])
        np.testing.assert_allclose([*(0.5 * (lo + hi))[:2], hi[2]], b, atol=1e-12)
    lo, hi = _bounds(parts["platform"])  # a deck whose top is the platform plane
    assert lo[2] == pytest.approx(cart["platform_z_s"]) == pytest.approx(-0.06)
    np.testing.assert_allclose(hi - lo, [0.275, 0.1665, 0.006], atol=1e-12)
    post_lo, post_hi = _bounds(parts["platform post 1"])  # from the plate's top to the deck
    assert post_hi[2] == pytest.approx(-0.0125) and post_lo[2] == pytest.approx(hi[2])
    lo, hi = _bounds(parts["fuselage"])  # its bottom on the contact point
    assert hi[2] == pytest.approx(uav["contact_b"][2]) == pytest.approx(0.04)
    length = uav["fuselage_length_m"]
    assert (hi[0], lo[0]) == pytest.approx((0.38 * length, -0.62 * length))
    lo, hi = _bounds(parts["wing"])  # quarter chord at the reference point
    assert (lo[0], hi[0]) == pytest.approx((-0.75 * uav["chord_m"], 0.25 * uav["chord_m"]))
    assert hi[1] - lo[1] == pytest.approx(uav["span_m"])
    assert 0.5 * (lo[2] + hi[2]) == pytest.approx(-0.018 * length)
    # a scene without "parts" (an older file) gets the same list from its dimensions, one
    # recorded before the track's parts gets those
    old = {k: v for k, v in SCENE.items() if k != "parts"}
    assert scene_parts(old) == drawn_parts(old) == SCENE["parts"]
    assert drawn_parts({**SCENE, "parts": SCENE["parts"][:14]}) == SCENE["parts"]


def test_track_parts_follow_the_scenes_track():
    # bed, rails and posts (docs/replay.md, "The part list"): from the track's dimensions
    track = [p for p in SCENE["parts"] if p["body"] == "track"]
    tr, parts = SCENE["track"], {p["name"]: p for p in track}
    assert [p["name"] for p in track[:3]] == ["bed", "rail 1", "rail 2"]
    lo, hi = _bounds(parts["bed"])  # P2's 0.4 m base, from the rails' foot to the ground
    np.testing.assert_allclose([lo[1:], hi[1:]], [[-0.2, 0.01], [0.2, 0.3]], atol=1e-12)
    assert (lo[0], hi[0]) == (0.0, 250.0) and DISPLAY["bed_width_m"] == 0.4
    for k, y in enumerate(tr["rails_y_m"]):
        lo, hi = _bounds(parts[f"rail {k + 1}"])
        np.testing.assert_allclose([lo, hi], [[0.0, y - 0.0255, 0.0], [250.0, y + 0.0255, 0.01]])
    # a post every 10 m, left of the bed, 0.35 m above the rails' foot, standing on the ground;
    # the usable track's ends are red posts among them (one post where both fall together)
    posts = track[3:]
    assert [p["name"] for p in posts] == [
        "post 0 m", "usable start", *(f"post {10 * k} m" for k in range(1, 20)), "usable end",
        *(f"post {10 * k} m" for k in range(21, 26))]
    for p in posts:
        lo, hi = _bounds(p)
        x = 0.5 * (lo[0] + hi[0])  # labelled with the distance along the track (on the grid)
        assert p.get("label") == (f"{x:.0f} m" if abs(x - 10 * round(x / 10)) < 1e-9 else None)
        assert 0.5 * (lo[1] + hi[1]) == pytest.approx(-0.32)
        assert hi[0] - lo[0] == pytest.approx(0.04)
        assert (lo[2], hi[2]) == pytest.approx((0.01 - 0.35, 0.3))
        assert p["colour"] == list(PART_COLOURS["usable" if "usable" in p["name"] else "post"])
    assert _bounds(parts["usable end"])[0][0] == pytest.approx(199.98)
    takeoff = scene_description(load_params("gabriel", warn=False), 30.0, (0.0, 30.0))
    posts = [p for p in takeoff["parts"] if p["body"] == "track"][3:]
    assert [(p["name"], p.get("label"), round(p["min_m"][0] + 0.02, 9)) for p in posts] == [
        ("usable start", "0 m", 0.0), ("post 10 m", "10 m", 10.0), ("post 20 m", "20 m", 20.0),
        ("usable end", "30 m", 30.0)]


def test_each_part_of_the_scene_is_drawn_on_its_body():
    # the meshes hold exactly the parts' colours, each part on its own body (the track: f)
    r = FrameRenderer(SCENE, width=64, height=48)
    meshes = {"cart": r._cart, "uav": r._uav, "track": r._track}
    for body, mesh in meshes.items():
        want = {tuple(p["colour"]) for p in SCENE["parts"] if p["body"] == body}
        assert {tuple(c) for c in mesh[2]} == want, body
    for k, part in enumerate(SCENE["parts"]):
        scene = copy.deepcopy(SCENE)
        scene["parts"][k]["colour"] = [0.0, 1.0, 0.0]
        r = FrameRenderer(scene, width=64, height=48)
        for body, mesh in {"cart": r._cart, "uav": r._uav, "track": r._track}.items():
            green = np.all(mesh[2] == [0.0, 1.0, 0.0], axis=1)
            assert green.any() == (body == part["body"]), (part["name"], body)
    # the labels drawn are the parts' labels, above each labelled part's top
    assert r._tags == [p["label"] for p in SCENE["parts"] if p.get("label")]
    tops = [[0.5 * (p["min_m"][0] + p["max_m"][0]), 0.5 * (p["min_m"][1] + p["max_m"][1]),
             p["min_m"][2]] for p in SCENE["parts"] if p.get("label")]
    np.testing.assert_allclose(r._tag_top, tops, atol=1e-12)


def cyan(img):
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return (g > 120) & (b > 120) & (r < 60)


def test_a_part_added_to_the_scene_is_drawn(side):
    assert cyan(side.render(sample())).sum() == 0
    scene = copy.deepcopy(SCENE)
    scene["parts"].append({"name": "beacon", "body": "uav", "shape": "box",
                           "min_m": [-0.05, -0.05, -0.35], "max_m": [0.05, 0.05, -0.25],
                           "colour": [0.0, 0.8, 0.8], "episode_colour": False})
    r = FrameRenderer(scene, camera="side", target_f=(X0, 0.0, -0.05))
    u0, v0 = centroid(cyan(r.render(sample())))
    u1, v1 = centroid(cyan(r.render(sample(uav_dx=0.4))))  # it moves with the UAV
    assert u1 - u0 > 20 and abs(v1 - v0) < 3
    assert v0 < centroid(orange(r.render(sample())))[1] - 10  # above the UAV (-z is up)
    scene["parts"][-1]["shape"] = "sphere"
    with pytest.raises(ValueError, match="'beacon': shape 'sphere' is not 'box'"):
        FrameRenderer(scene)


def test_the_track_drawn_is_the_scenes_track_list(side):
    # a track part added to the list is drawn where the list puts it (f: it stays when the
    # cart moves); without the posts in the list no post is drawn
    scene = copy.deepcopy(SCENE)
    scene["parts"].append({"name": "beacon", "body": "track", "shape": "box",
                           "min_m": [X0 - 0.5, -0.05, -0.4], "max_m": [X0 - 0.4, 0.05, -0.3],
                           "colour": [0.0, 0.8, 0.8], "episode_colour": False})
    r = FrameRenderer(scene, camera="side", target_f=(X0, 0.0, -0.05))
    np.testing.assert_allclose(centroid(cyan(r.render(sample()))),
                               centroid(cyan(r.render(sample(cart_x=X0 + 0.4)))), atol=0.5)
    white = side.render(sample(cart_x=X0 + 3.0))  # the post at 20 m, the cart out of view
    bare = copy.deepcopy(SCENE)
    bare["parts"] = [p for p in SCENE["parts"] if "post" not in p["name"] or p["body"] != "track"]
    img = FrameRenderer(bare, camera="side", target_f=(X0, 0.0, -0.05)).render(
        sample(cart_x=X0 + 3.0))
    gone = np.any(white != img, axis=2)
    assert (white[gone].min(axis=1) > 150).sum() > 100  # the post's white (and its label)


def test_every_phase_has_a_caption_name():
    assert PHASE_NAMES == {int(p): n for p, n in zip(Phase, ("attached", "free flight", "captured",
                                                             "crashed"), strict=True)}
