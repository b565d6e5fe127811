"""evaluation.figures: figures of recorded trajectories and their command line."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from envs.physics import load_params
from envs.recording import CHANNELS, Trajectory, TrajectoryFormatError, save_trajectory
from envs.scene import drawn_parts, scene_description
from evaluation import figures

SCENE = scene_description(load_params("gabriel", warn=False), 250.0)
PNG = b"\x89PNG\r\n\x1a\n"


def make_traj(label: str | None, n: int = 150, dt: float = 0.01, touchdown: float | None = 0.8,
              liftoff: float | None = None, seed: int = 0) -> Trajectory:
    """A synthetic episode with every channel of the format (distinct values per seed)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * dt
    arrays: dict[str, np.ndarray] = {}
    for name, (w, dtype) in CHANNELS.items():
        shape = (n,) if w == 1 else (n, w)
        arrays[name] = rng.normal(size=shape).astype(dtype)
    arrays["t"] = t
    arrays["phase"] = np.where(t >= (touchdown or np.inf), 2, 1).astype(np.int8)
    quat = np.zeros((n, 4), np.float32)
    quat[:, 0] = 1.0
    arrays["cart_quat"] = quat.copy()
    arrays["uav_quat"] = quat.copy()
    arrays["cart_pos_f"][:, 0] = (2.0 * t).astype(np.float32)
    arrays["cart_pos_f"][:, 2] = -0.019
    arrays["uav_pos_f"][:, 0] = (20.0 * (t - 0.8) + 0.05 * seed).astype(np.float32)
    arrays["uav_altitude_m"] = (-arrays["uav_pos_f"][:, 2]).astype(np.float32)
    arrays["uav_airspeed_mps"] = np.linspace(0.0, 20.0, n).astype(np.float32)
    arrays["box_gaps_m"] = (0.006 + 1e-3 * rng.normal(size=(n, 4))).astype(np.float32)
    arrays["action"] = np.zeros((n, 0), np.float32)
    meta = {"scene": SCENE, "params": "gabriel",
            "events": {"liftoff_time_s": liftoff, "touchdown_time_s": touchdown,
                       "miss_time_s": None, "peak_reaction_force_N": 1234.0}}
    if label is not None:
        meta["label"] = label
    return Trajectory(arrays, meta)


def data_lines(ax):
    return [ln for ln in ax.lines if not ln.get_label().startswith("_")]


@pytest.fixture
def files(tmp_path):
    paths = []
    for i, label in enumerate(("policy A", "policy B")):
        paths.append(save_trajectory(tmp_path / f"ep{i}.traj.npz",
                                     make_traj(label, seed=i, touchdown=0.8 + 0.1 * i)))
    return paths


def test_cli_writes_every_documented_file(files, tmp_path):
    out = tmp_path / "figs"
    res = subprocess.run([sys.executable, "-m", "evaluation.figures", *map(str, files),
                          "--out", str(out), "--prefix", "p_", "--dpi", "40"],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    expected = sorted(f"p_{name}" for name in figures.FIGURES)
    assert sorted(p.name for p in out.iterdir()) == expected  # and no temporary files left
    for name in expected:
        data = (out / name).read_bytes()
        assert data[:8] == PNG and len(data) > 5_000, name
        width = int.from_bytes(data[16:20], "big")  # IHDR: the figure's inches at 40 dpi
        assert 300 <= width <= 400, (name, width)
    assert sorted(res.stdout.split()) == sorted(str(out / n) for n in expected)
    assert set(figures.FIGURES) == {"trajectory.png", "heights.png", "speeds.png",
                                    "pitch_aoa.png", "reaction_force.png", "gaps.png"}
    for name in figures.FIGURES:  # documented in the module docstring
        assert f"``{name}``" in figures.__doc__


def test_cli_only_and_bad_inputs(files, tmp_path, capsys):
    out = tmp_path / "one"
    assert figures.main([str(files[0]), "--out", str(out), "--only", "gaps.png"]) == 0
    assert [p.name for p in out.iterdir()] == ["gaps.png"]
    missing = tmp_path / "nowhere" / "gone.traj.npz"
    with pytest.raises(SystemExit) as e:
        figures.main([str(files[0]), str(missing), "--out", str(out)])
    assert e.value.code == 2
    assert str(missing) in capsys.readouterr().err
    bad = tmp_path / "bad.traj.npz"
    bad.write_bytes(b"PK\x03\x04 this is no zip archive")
    with pytest.raises(SystemExit):
        figures.main([str(bad), "--out", str(out)])
    err = capsys.readouterr().err
    assert str(bad) in err and "not valid" in err
    with pytest.raises(SystemExit):
        figures.main([str(files[0]), "--out", str(files[0])])  # a file, not a folder
    assert "not a folder" in capsys.readouterr().err


def test_read_errors_name_the_path(tmp_path):
    missing = tmp_path / "missing.traj.npz"
    with pytest.raises(FileNotFoundError, match="missing.traj.npz"):
        figures.read_trajectory(missing)
    text = tmp_path / "text.traj.npz"
    text.write_text("hello")
    with pytest.raises(TrajectoryFormatError) as e:
        figures.read_trajectory(text)
    assert str(text) in str(e.value)
    np.savez(tmp_path / "other.npz", a=np.zeros(3))
    other = tmp_path / "other.traj.npz"
    (tmp_path / "other.npz").rename(other)
    with pytest.raises(TrajectoryFormatError) as e:
        figures.heights_figure(other)
    assert str(other) in str(e.value)
    with pytest.raises(TypeError, match="trajectory 1 is a int"):
        figures.heights_figure([3])
    with pytest.raises(ValueError, match="no trajectories"):
        figures.speeds_figure([])


def test_one_line_per_trajectory_per_axes_with_labels():
    trajs = [make_traj(f"policy {k}", seed=k) for k in range(3)]
    labels = ["policy 0", "policy 1", "policy 2"]
    for fn in (figures.heights_figure, figures.speeds_figure, figures.pitch_aoa_figure,
               figures.reaction_force_figure, figures.gaps_figure):
        fig = fn(trajs)
        assert len(fig.axes) in (2, 3, 4), fn.__name__
        for ax in fig.axes:
            assert [ln.get_label() for ln in data_lines(ax)] == labels, (fn.__name__, ax)
            colours = {ln.get_color() for ln in data_lines(ax)}
            assert len(colours) == 3
        legend = fig.axes[0].get_legend()
        assert [t.get_text() for t in legend.get_texts()][:3] == labels
    fig = figures.trajectory_figure(trajs)
    side, top, close = fig.axes
    assert [ln.get_label() for ln in data_lines(side)] == labels
    assert [ln.get_label() for ln in data_lines(top)] == labels
    assert [ln.get_label().split(" (")[0] for ln in data_lines(close)] == labels
    assert top.get_ylim()[0] > top.get_ylim()[1]  # y (right) drawn downwards, seen from above


def test_labels_fallbacks_and_duplicates(tmp_path):
    p = save_trajectory(tmp_path / "run7.traj.npz", make_traj(None))
    items = figures.load_trajectories([make_traj("same"), make_traj("same"), p,
                                       make_traj(None)])
    assert [label for _, label in items] == ["same", "same #2", "run7", "trajectory 4"]
    fig = figures.speeds_figure(p)  # a single path, not a list
    assert [ln.get_label() for ln in data_lines(fig.axes[0])] == ["run7"]


def test_plotted_data_equal_the_files_arrays(files):
    from envs.recording import load_trajectory

    trajs = [load_trajectory(f) for f in files]
    fig = figures.heights_figure(files)
    for traj, ln in zip(trajs, data_lines(fig.axes[0]), strict=True):
        np.testing.assert_array_equal(ln.get_xdata(), traj["t"])
        np.testing.assert_array_equal(ln.get_ydata(), traj["uav_height_m"].astype(float))
    for traj, ln in zip(trajs, data_lines(fig.axes[1]), strict=True):
        np.testing.assert_allclose(ln.get_ydata(), 1e3 * traj["cart_gap_m"].astype(float),
                                   rtol=1e-12)
    fig = figures.speeds_figure(files)
    for traj, ln in zip(trajs, data_lines(fig.axes[1]), strict=True):
        np.testing.assert_array_equal(ln.get_ydata(), traj["cart_speed_mps"].astype(float))
    fig = figures.gaps_figure(files)
    for ax in fig.axes:
        j = figures.BOX_NAMES.index(ax.get_title().removesuffix(" box"))
        for traj, ln in zip(trajs, data_lines(ax), strict=True):
            np.testing.assert_allclose(ln.get_ydata(), 1e3 * traj["box_gaps_m"][:, j].astype(float),
                                       rtol=1e-12)
    titles = sorted(ax.get_title() for ax in fig.axes)
    assert titles == sorted(f"{b} box" for b in figures.BOX_NAMES)
    fig = figures.pitch_aoa_figure(files)
    for traj, ln in zip(trajs, data_lines(fig.axes[1]), strict=True):
        slow = traj["uav_airspeed_mps"] < figures.ALPHA_MIN_AIRSPEED_MPS
        assert slow.any() and np.isnan(ln.get_ydata()[slow]).all()
        np.testing.assert_array_equal(ln.get_ydata()[~slow], traj["alpha_rad"][~slow])
    fig = figures.trajectory_figure(files)
    for traj, ln in zip(trajs, data_lines(fig.axes[0]), strict=True):
        np.testing.assert_array_equal(ln.get_xdata(), traj["uav_pos_f"][:, 0].astype(float))
        np.testing.assert_array_equal(ln.get_ydata(), traj["uav_altitude_m"])
    for traj, ln in zip(trajs, data_lines(fig.axes[1]), strict=True):
        np.testing.assert_array_equal(ln.get_ydata(), traj["uav_pos_f"][:, 1])


def test_reaction_force_window_and_events(files):
    from envs.recording import load_trajectory

    trajs = [load_trajectory(f) for f in files]
    fig = figures.reaction_force_figure(files, window_s=(-0.05, 0.3))
    mag, fx, fy, fz = fig.axes
    for traj, ln in zip(trajs, data_lines(mag), strict=True):
        td = traj.meta["events"]["touchdown_time_s"]
        x = traj["t"] - td
        keep = (x >= -0.05) & (x <= 0.3)
        np.testing.assert_allclose(ln.get_xdata(), x[keep])
        np.testing.assert_allclose(ln.get_ydata(),
                                   np.linalg.norm(traj["reaction_force_f"][keep], axis=1),
                                   rtol=1e-6)
    for ax, comp in ((fx, 0), (fy, 1), (fz, 2)):
        for traj, ln in zip(trajs, data_lines(ax), strict=True):
            x = traj["t"] - traj.meta["events"]["touchdown_time_s"]
            keep = (x >= -0.05) & (x <= 0.3)
            np.testing.assert_array_equal(ln.get_ydata(), traj["reaction_force_f"][keep, comp])
    assert mag.get_xlabel() == ""  # shared x: the label is on the bottom row
    assert fz.get_xlabel() == "time from touchdown [s]"
    assert any("1234 N" in t.get_text() for t in mag.texts)
    # no touchdown: the whole episode against t
    fig = figures.reaction_force_figure(make_traj("take-off", touchdown=None, liftoff=0.5))
    ln = data_lines(fig.axes[0])[0]
    assert len(ln.get_xdata()) == 150 and fig.axes[3].get_xlabel() == "t [s]"
    with pytest.raises(ValueError, match="window_s"):
        figures.reaction_force_figure(files, window_s=(0.2, 0.1))
    # event lines in each trajectory's colour at its touchdown / lift-off time
    fig = figures.heights_figure([make_traj("a", touchdown=0.7), make_traj("b", touchdown=None,
                                                                            liftoff=0.4)])
    ev = [ln for ln in fig.axes[0].lines if ln.get_label() == "_event"]
    assert sorted(float(ln.get_xdata()[0]) for ln in ev) == [0.4, 0.7]
    assert [ln.get_linestyle() for ln in sorted(ev, key=lambda e: e.get_xdata()[0])] == \
        ["-.", ":"]


def test_save_is_atomic_and_format_from_suffix(tmp_path):
    traj = make_traj("x")
    fig = figures.heights_figure(traj, tmp_path / "sub" / "h.png")
    assert fig.axes and (tmp_path / "sub" / "h.png").read_bytes()[:8] == PNG
    figures.gaps_figure(traj, tmp_path / "sub" / "g.pdf")
    assert (tmp_path / "sub" / "g.pdf").read_bytes()[:5] == b"%PDF-"
    assert sorted(p.name for p in (tmp_path / "sub").iterdir()) == ["g.pdf", "h.png"]
    written = figures.all_figures([traj], tmp_path / "all", prefix="x_",
                                  names=["speeds.png"])
    assert written == [tmp_path / "all" / "x_speeds.png"] and written[0].is_file()
    with pytest.raises(ValueError, match="nope.png"):
        figures.all_figures([traj], tmp_path, names=["nope.png"])


def test_closeup_draws_cart_boxes_at_the_event(tmp_path):
    traj = make_traj("a", touchdown=0.8)
    fig = figures.trajectory_figure(traj)
    close = fig.axes[2]
    i = int(np.searchsorted(traj["t"], 0.8))
    x_cart = float(traj["cart_pos_f"][i, 0])
    # every part of cart and UAV in the renderers' list, and the rails
    names = [p["name"] for p in drawn_parts(SCENE) if p["body"] != "track"]
    drawn = [p.get_gid() for p in close.patches]
    assert sorted(drawn) == sorted([*names, "rail 1", "rail 2"])
    boxes = {p.get_gid(): p for p in close.patches if p.get_gid().startswith("box ")}
    box_x = [float(np.mean(boxes[f"box {k + 1}"].get_xy()[:-1, 0])) for k in range(4)]
    # cart level: each box at its x about the cart's centre of mass, 9 cm long
    np.testing.assert_allclose(box_x, [b[0] for b in SCENE["cart"]["boxes_s"]], atol=1e-6)
    assert np.ptp(boxes["box 1"].get_xy()[:, 0]) == pytest.approx(SCENE["cart"]["box_size_m"][0])
    assert x_cart == pytest.approx(1.6, abs=0.02)
