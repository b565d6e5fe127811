"""The browser replay viewer (evaluation/replay.py): page building and the page in Chromium.

The browser tests need the ``playwright`` package and Chromium at ``/usr/bin/chromium``;
without them they are skipped, unless ``MAGLAUNCH_REQUIRE_BROWSER=1`` (CI), where a missing
browser fails them.
"""

from __future__ import annotations

import io
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from envs.physics import LauncherSim, Phase, load_params, rest_state, uav_flight_state
from envs.physics.frames import quat_to_matrix
from envs.physics.prediction import predict_touchdown
from envs.recording import TrajectoryRecorder, load_trajectory, save_trajectory
from envs.scene import scene_description, scene_parts
from evaluation import replay
from evaluation.paper_cases import LANDING

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = "/usr/bin/chromium"
CHROMIUM_ARGS = ["--no-sandbox", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]
REQUIRE_BROWSER = os.environ.get("MAGLAUNCH_REQUIRE_BROWSER") == "1"
DEG = 180 / math.pi
#: panel element id -> (channel, scale, decimals printed); the reaction force is a norm
PANEL = {
    "val-sample_time": ("t", 1.0, 3),
    "val-phase": ("phase", 1.0, 0),
    "val-uav_height_m": ("uav_height_m", 1.0, 3),
    "val-uav_speed_mps": ("uav_speed_mps", 1.0, 3),
    "val-uav_pitch_deg": ("uav_pitch_rad", DEG, 2),
    "val-alpha_deg": ("alpha_rad", DEG, 2),
    "val-cart_gap_mm": ("cart_gap_m", 1000.0, 2),
    "val-cart_pitch_deg": ("cart_pitch_rad", DEG, 3),
    "val-cart_speed_mps": ("cart_speed_mps", 1.0, 3),
    "val-reaction_N": ("reaction_force_f", None, 1),
}
SAMPLE_S = 0.02
DURATION_S = 2.0


# ---- episodes: a short real simulation ---------------------------------------------------
@pytest.fixture(scope="module")
def traj_files(tmp_path_factory) -> list[Path]:
    """Two 2 s landings at 50 Hz (P2's approach from 2 m): the cart waits beneath the
    touchdown point (captured after about 1 s) or 0.5 m too far ahead (a miss)."""
    params = load_params("gabriel", {"uav.thrust_N": LANDING["thrust_N"],
                                     "aero.drag_coefficient_0": LANDING["drag_coefficient_0"]},
                         warn=False)
    sim = LauncherSim(params, 2)
    uav = uav_flight_state(np.full(2, 2.0), 21.0, LANDING["flight_path_rad"],
                           LANDING["pitch_rad"], 0.0)
    pred = predict_touchdown(sim.model, uav)
    uav[0] -= pred.x_m + np.array([0.0, 0.5])
    y = rest_state(sim.model, 0.0, loaded=False)
    y[13:] = uav
    sim.set_state(y, Phase.FREE)
    rec = TrajectoryRecorder(sim, meta={"source": "simulation",
                                        "scene": scene_description(params, 250.0)})
    rec.start(meta=[{"label": "cart beneath touchdown"}, {"label": "cart 0.5 m ahead"}])
    substeps = round(SAMPLE_S / params.numerics.dt_s)
    for _ in range(round(DURATION_S / SAMPLE_S)):
        brake = np.where(sim.phase == Phase.CAPTURED,
                         -60.0 * np.clip(sim.state[7] / 0.5, -1.0, 1.0), 0.0)
        sim.step(brake, substeps=substeps)
        rec.sample(brake)
    out = tmp_path_factory.mktemp("traj")
    return [save_trajectory(out / f"landing_{k}.traj.npz", tr)
            for k, tr in enumerate(rec.episodes())]


def test_fixture_episodes_cover_the_phases(traj_files):
    hit, miss = (load_trajectory(p) for p in traj_files)
    assert len(hit) == len(miss) == round(DURATION_S / SAMPLE_S) + 1
    assert hit["phase"][0] == 1 and hit["phase"][-1] == 2  # free flight, then captured
    assert np.linalg.norm(hit["reaction_force_f"], axis=1).max() > 10.0
    assert 2 not in miss["phase"]


# ---- the page without a browser ------------------------------------------------------------
def test_missing_file_is_named(tmp_path, capsys):
    missing = tmp_path / "nowhere.traj.npz"
    out = tmp_path / "v.html"
    with pytest.raises(replay.ReplayInputError, match="nowhere.traj.npz"):
        replay.build_viewer([missing], out)
    assert replay.main([str(missing), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert str(missing) in err and "no such file" in err
    assert not out.exists()


def _bad_files(tmp_path: Path, good: Path) -> dict[str, Path]:
    empty = tmp_path / "empty.traj.npz"
    empty.write_bytes(b"")
    text = tmp_path / "text.traj.npz"
    text.write_text("t,x\n0,1\n")
    nometa = tmp_path / "nometa.traj.npz"
    np.savez(nometa, t=np.zeros(3))
    wrong = tmp_path / "wrong.traj.npz"
    np.savez(wrong, meta=np.array(json.dumps({"format": "other", "version": 1})))
    arrays = dict(np.load(good, allow_pickle=False))
    meta = json.loads(str(arrays.pop("meta")))
    noscene = tmp_path / "noscene.traj.npz"
    meta_ns = {k: v for k, v in meta.items() if k not in ("scene", "params")}
    np.savez(noscene, meta=np.array(json.dumps(meta_ns)), **arrays)
    badshape = tmp_path / "badshape.traj.npz"
    np.savez(badshape, meta=np.array(json.dumps(meta)),
             **{**arrays, "uav_quat": arrays["uav_quat"][:, :3]})
    trunc = tmp_path / "truncated.traj.npz"
    trunc.write_bytes(good.read_bytes()[:200])
    return {"empty": empty, "text": text, "nometa": nometa, "wrong": wrong,
            "noscene": noscene, "badshape": badshape, "truncated": trunc,
            "directory": tmp_path}


def test_invalid_files_are_named(tmp_path, traj_files):
    bad_dir = tmp_path / "in"
    bad_dir.mkdir()
    for what, path in _bad_files(bad_dir, traj_files[0]).items():
        with pytest.raises(replay.ReplayInputError) as e:
            replay.build_viewer([traj_files[0], path], tmp_path / "v.html")
        assert str(path) in str(e.value), (what, str(e.value))
    assert not (tmp_path / "v.html").exists()


def test_page_embeds_every_episode_exactly(tmp_path, traj_files):
    out = replay.build_viewer(traj_files, tmp_path / "sub" / "v.html", title="two landings")
    page = out.read_text(encoding="utf-8")
    data = replay.read_page_data(page)
    assert data["format"] == "maglaunch.viewer" and data["version"] == 1
    assert data["title"] == "two landings" and "<title>two landings</title>" in page
    assert len(data["episodes"]) == len(traj_files)
    for entry, path in zip(data["episodes"], traj_files, strict=True):
        tr = load_trajectory(path)
        assert entry["label"] == tr.meta["label"] and entry["file"] == path.name
        assert entry["meta"]["scene"] == tr.meta["scene"]
        arrays = replay.decode_episode(entry)
        assert set(arrays) == set(replay.CHANNELS)
        for name, a in arrays.items():
            assert a.dtype == tr[name].dtype and a.shape == tr[name].shape, name
            assert np.array_equal(a, tr[name], equal_nan=True), name
    # self-contained: three.js inlined, nothing loaded from elsewhere
    assert "Three.js Authors" in page and "OrbitControls" in page
    assert "<script src" not in page and "<link" not in page
    assert page.count("<script") == 3
    # written atomically: no temporary file left beside it
    assert sorted(p.name for p in out.parent.iterdir()) == ["v.html"]


def _with_scene(path: Path, out: Path, edit) -> Path:
    """A copy of the trajectory file ``path`` with ``edit(scene)`` applied to its scene."""
    arrays = dict(np.load(path, allow_pickle=False))
    meta = json.loads(str(arrays.pop("meta")))
    edit(meta["scene"])
    np.savez(out, meta=np.array(json.dumps(meta)), **arrays)
    return out


BEACON = {"name": "beacon", "body": "cart", "shape": "box", "min_m": [-0.15, -0.15, -0.65],
          "max_m": [0.15, 0.15, -0.35], "colour": [0.0, 0.8, 0.8], "episode_colour": False}


def test_page_carries_the_part_list(tmp_path, traj_files):
    # the page holds the scene's parts as recorded; a file recorded before the part list, or
    # before the track's parts, gets them from its scene's dimensions (all else as recorded)
    scene = load_trajectory(traj_files[0]).meta["scene"]
    assert scene["parts"] == scene_parts(scene) and len(scene["parts"]) == 43
    assert [p["body"] for p in scene["parts"]] == ["cart"] * 10 + ["uav"] * 4 + ["track"] * 29
    old = _with_scene(traj_files[0], tmp_path / "old.traj.npz", lambda s: s.pop("parts"))
    mid = _with_scene(traj_files[0], tmp_path / "mid.traj.npz",
                      lambda s: s.update(parts=s["parts"][:14]))
    more = _with_scene(traj_files[0], tmp_path / "more.traj.npz",
                       lambda s: s["parts"].append(BEACON))
    data = replay.read_page_data(replay.build_viewer([old, mid, more], tmp_path / "v.html"))
    got = [e["meta"]["scene"] for e in data["episodes"]]
    assert got[0] == got[1] == scene
    assert got[2] == {**scene, "parts": [*scene["parts"], BEACON]}


def test_labels_cannot_break_out_of_the_page(tmp_path, traj_files):
    tr = load_trajectory(traj_files[0])
    tr.meta["label"] = "</script><script>alert(1)</script> & <b>"
    out = replay.build_viewer([tr, tr], tmp_path / "v.html")
    page = out.read_text(encoding="utf-8")
    assert "<script>alert(1)" not in page
    labels = [e["label"] for e in replay.read_page_data(page)["episodes"]]
    assert labels == [tr.meta["label"], tr.meta["label"] + " (2)"]  # unique, intact


def test_size_is_compact(tmp_path, traj_files):
    out = replay.build_viewer(traj_files[:1], tmp_path / "v.html")
    data_bytes = len(json.dumps(replay.read_page_data(out)))
    n = len(load_trajectory(traj_files[0]))
    row = sum((8 if d == "float64" else 1 if d == "int8" else 4) * max(c, 1)
              for d, c in replay.CHANNELS.values())
    assert data_bytes < 1.4 * row * n + 20_000  # base64 of the arrays plus the metadata
    assert out.stat().st_size < replay.BUNDLE.stat().st_size + 200_000


def test_cli_writes_the_page(tmp_path, traj_files):
    out = tmp_path / "cli.html"
    r = subprocess.run([sys.executable, "-m", "evaluation.replay", *map(str, traj_files),
                        "--out", str(out), "--title", "CLI page"],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert str(out) in r.stdout and "2 episodes" in r.stdout
    assert [e["label"] for e in replay.read_page_data(out)["episodes"]] == [
        "cart beneath touchdown", "cart 0.5 m ahead"]
    r = subprocess.run([sys.executable, "-m", "evaluation.replay", str(tmp_path / "x.npz"),
                        "--out", str(out)], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and str(tmp_path / "x.npz") in r.stderr


# ---- the page in Chromium ----------------------------------------------------------------
def _unavailable(why: str) -> None:
    if REQUIRE_BROWSER:
        pytest.fail(f"MAGLAUNCH_REQUIRE_BROWSER=1 but {why}")
    pytest.skip(why)


@pytest.fixture(scope="module")
def browser():
    """Headless Chromium through playwright (skipped, or failed under CI, without them)."""
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _unavailable("the playwright package is not installed")
    if not Path(CHROMIUM).is_file():
        _unavailable(f"Chromium is not installed at {CHROMIUM}")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


class Viewer:
    """One page of the viewer with its console and page errors collected."""

    def __init__(self, browser, path: Path):
        self.page = browser.new_page(viewport={"width": 1100, "height": 700})
        self.errors: list[str] = []
        self.page.on("console", lambda m: self.errors.append(f"console: {m.text}")
                     if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(f"pageerror: {e}"))
        self.page.goto(path.resolve().as_uri())
        self.page.wait_for_function("window.maglaunchViewer !== undefined && "
                                    "window.maglaunchViewer.state().ready && "
                                    "window.maglaunchViewer.state().frames > 0 && "
                                    "window.maglaunchViewer.state().vr !== 'pending'",
                                    timeout=30_000)

    def state(self) -> dict:
        return self.page.evaluate("window.maglaunchViewer.state()")

    def scrub(self, t: float) -> None:
        """Move the scrub bar to ``t`` as a user would: set its value, fire 'input'."""
        self.page.eval_on_selector(
            "#scrub", "(el, v) => { el.value = v; "
            "el.dispatchEvent(new Event('input', {bubbles: true})); }", repr(float(t)))

    def panel(self) -> dict[str, str]:
        return self.page.evaluate(
            "ids => Object.fromEntries(ids.map(id => [id, "
            "document.getElementById(id).textContent]))", ["val-time", *PANEL])

    def canvas_png(self) -> np.ndarray:
        from PIL import Image  # Pillow: a dependency of matplotlib

        png = self.page.locator("canvas#view").screenshot()
        return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))

    def close(self) -> None:
        self.page.close()


def _assert_panel_matches(shown: dict[str, str], tr, t: float) -> None:
    """The panel's numbers are those of ``tr.at(t)`` to the printed number of decimals."""
    sample = tr.at(t)
    assert shown["val-time"] == f"{t:.3f}"
    for el, (ch, scale, dec) in PANEL.items():
        if scale is None:
            want = math.sqrt(sum(float(c) ** 2 for c in sample[ch]))
        else:
            want = float(sample[ch]) * scale
        got = float(shown[el])
        assert abs(got - want) <= 0.5 * 10.0 ** -dec + 1e-9, (el, t, shown[el], want)


def _assert_not_blank(img: np.ndarray) -> None:
    assert img.shape[0] > 100 and img.shape[1] > 100
    colours = np.unique(img.reshape(-1, 3), axis=0)
    assert len(colours) > 200, len(colours)
    assert img.std(axis=(0, 1)).mean() > 10.0


def test_viewer_plays_cameras_scrub_and_panel(browser, traj_files, tmp_path):
    path = traj_files[0]
    tr = load_trajectory(path)
    page_path = replay.build_viewer([path], tmp_path / "one.html")
    v = Viewer(browser, page_path)
    try:
        s = v.state()
        assert s["webgl2"] and s["episodes"] == 1 and s["t"] == 0 and not s["playing"]
        assert s["duration"] == pytest.approx(float(tr["t"][-1]))
        assert s["vr"] in ("unsupported", "unavailable")  # no WebXR headless: no button
        assert v.page.locator("#btn-vr").count() == 0
        _assert_not_blank(v.canvas_png())

        # play: the clock advances; pause: it stops
        v.page.click("#btn-play")
        v.page.wait_for_function("window.maglaunchViewer.state().t > 0.1", timeout=10_000)
        v.page.click("#btn-play")
        s1 = v.state()
        assert not s1["playing"] and s1["frames"] > s["frames"]
        v.page.wait_for_timeout(200)
        assert v.state()["t"] == s1["t"]
        v.page.select_option("#speed", "0.25")
        assert v.state()["speed"] == 0.25
        v.page.click("#btn-rewind")
        assert v.state()["t"] == 0 and v.panel()["val-time"] == "0.000"

        # every camera preset (buttons; the hook for one) gives its own view
        v.scrub(0.9)
        poses = {}
        cams = v.page.evaluate("window.maglaunchViewer.cameras")
        assert cams == ["start", "uav", "cart", "track", "nose", "orbit"]
        for cam in cams:
            if cam == "track":
                v.page.evaluate("window.maglaunchViewer.setCamera('track')")
            else:
                v.page.click(f"#cam-{cam}")
            s = v.state()
            assert s["camera"] == cam
            poses[cam] = (np.array(s["cameraPosition"]), np.array(s["cameraDirection"]))
        for i, a in enumerate(cams):
            for b in cams[i + 1:]:
                moved = np.linalg.norm(poses[a][0] - poses[b][0])
                turned = math.degrees(math.acos(np.clip(poses[a][1] @ poses[b][1], -1, 1)))
                assert moved > 0.1 or turned > 2.0, (a, b, moved, turned)
        # the presets follow the bodies: the chase camera moves with the UAV
        v.page.click("#cam-uav")
        v.scrub(0.2)
        p0 = np.array(v.state()["cameraPosition"])
        v.scrub(0.6)
        assert np.linalg.norm(np.array(v.state()["cameraPosition"]) - p0) > 3.0

        # scrubbing: the panel shows the sample at or just before the time
        v.page.click("#cam-cart")
        t_s = tr["t"]
        td = float(tr.meta["events"]["touchdown_time_s"])
        k = int(np.searchsorted(t_s, td))  # first sample after touchdown (captured)
        times = [0.0, float(t_s[10] + 0.75 * SAMPLE_S), float(t_s[k] + 0.5 * SAMPLE_S),
                 float(t_s[37]), float(t_s[-1])]
        for t in times:
            v.scrub(t)
            s = v.state()
            assert s["t"] == pytest.approx(t, abs=1e-12) and not s["playing"]
            assert s["index"] == int(np.searchsorted(t_s, t, side="right") - 1)
            _assert_panel_matches(v.panel(), tr, t)
            at = tr.at(t)
            assert s["reactionArrow"] == bool(at["phase"] == 2
                                              and np.any(at["reaction_force_f"] != 0))
        assert tr.at(times[2])["phase"] == 2 and float(v.panel()["val-phase"]) == 2
        _assert_not_blank(v.canvas_png())
        assert v.errors == []
    finally:
        v.close()


def test_two_episodes_from_the_cli_page(browser, traj_files, tmp_path):
    out = tmp_path / "two.html"
    r = subprocess.run([sys.executable, "-m", "evaluation.replay", *map(str, traj_files),
                        "--out", str(out)], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    v = Viewer(browser, out)
    try:
        s = v.state()
        assert s["episodes"] == 2 and s["episode"] == 0
        labels = v.page.eval_on_selector_all("#episode option", "os => os.map(o => o.text)")
        assert labels == ["cart beneath touchdown", "cart 0.5 m ahead"]
        miss = load_trajectory(traj_files[1])
        v.page.select_option("#episode", "1")
        t = 1.5
        v.scrub(t)
        s = v.state()
        assert s["episode"] == 1 and s["indices"][0] == s["indices"][1]
        _assert_panel_matches(v.panel(), miss, t)
        _assert_not_blank(v.canvas_png())
        assert v.errors == []
    finally:
        v.close()


def test_the_page_draws_the_scenes_part_list(browser, traj_files, tmp_path):
    # the viewer builds one mesh per part of meta.scene.parts, on its body (the track's too,
    # with the posts' labels); a part added to the list is drawn (the same list envs.render
    # draws: tests/envs/test_render.py); the nose camera stands above the fuselage's front
    more = _with_scene(traj_files[0], tmp_path / "more.traj.npz",
                       lambda s: s["parts"].append(BEACON))
    parts = load_trajectory(more).meta["scene"]["parts"]
    shots = []
    for path in (traj_files[0], more):
        v = Viewer(browser, replay.build_viewer([path], tmp_path / f"{path.stem}.html"))
        try:
            v.scrub(0.0)
            drawn, labels = v.state()["parts"], v.state()["labels"]
            shots.append(v.canvas_png())
            v.page.evaluate("window.maglaunchViewer.setCamera('nose')")
            nose = np.array(v.state()["cameraPosition"])
            assert v.errors == []
        finally:
            v.close()
    assert drawn == [{body: [p["name"] for p in parts if p["body"] == body]
                      for body in ("cart", "uav", "track")}]
    assert drawn[0]["cart"][-1] == "beacon" and drawn[0]["track"][:3] == ["bed", "rail 1", "rail 2"]
    assert labels == [[p["label"] for p in parts if p.get("label")]] and labels[0][:2] == ["0 m",
                                                                                          "10 m"]
    fus = next(p for p in parts if p["name"] == "fuselage")  # 0.12 m above its front face
    at = load_trajectory(more).at(0.0)
    eye = np.array(quat_to_matrix(tuple(float(c) for c in at["uav_quat"]))).reshape(3, 3) @ [
        fus["max_m"][0], 0.0, fus["min_m"][2] - 0.12] + at["uav_pos_f"]
    np.testing.assert_allclose(nose, [eye[0], -eye[2], eye[1]], atol=1e-5)  # f to three.js
    r, g, b = (shots[1][..., k].astype(int) - shots[0][..., k].astype(int) for k in range(3))
    assert ((r < -40) & (g >= -10) & (b > 0)).sum() > 200  # cyan where the beacon is


@pytest.mark.slow
def test_a_landing_v1_replay_shows_the_uav_resting_on_the_platform(browser, tmp_path):
    # intercept catches the nominal approach on the platform, latches and brakes to rest;
    # at the end the page shows the UAV level on the cart (its tilt read off the panel)
    from agents.policies import make_policy
    from envs.landing import LandingTask

    task = LandingTask(1, "nominal", version="v1")
    rec = task.record({"source": "evaluation", "policy": "intercept"})
    pol = make_policy("intercept", task, task.env_id)
    obs = task.reset(np.arange(1), [0], None)
    pol.reset(np.arange(1), task.reset_info(np.arange(1)))
    for _ in range(2000):
        a, _ = pol.predict(obs)
        obs, _, term, trunc, _ = task.step(a)
        if term[0] or trunc[0]:
            break
    assert term[0] and task.episode_metrics(np.arange(1))["success"][0]
    traj = rec.episode(0)
    path = save_trajectory(tmp_path / "v1.traj.npz", traj)
    assert traj.meta["events"]["latch_time_s"] is not None
    # from 0.2 s after the latch closed (the UAV has come down from its touchdown pitch)
    braking = float(traj.meta["events"]["latch_time_s"]) + 0.2
    page = replay.build_viewer([path], tmp_path / "v1.html")
    v = Viewer(browser, page)
    try:
        tilts = []
        for t in np.linspace(braking, float(traj["t"][-1]), 6):
            v.scrub(float(t))
            shown = v.panel() | v.page.evaluate(
                "ids => Object.fromEntries(ids.map(id => [id, "
                "document.getElementById(id).textContent]))", ["val-uav_tilt_deg",
                                                              "val-phase_name"])
            assert shown["val-phase_name"] == "captured"
            tilts.append(float(shown["val-uav_tilt_deg"]))
        assert max(tilts) < 5.0  # resting level on the platform all through the braking
        assert float(v.panel()["val-cart_speed_mps"]) < 0.2  # at rest at the end
        assert v.errors == []
    finally:
        v.close()
