"""Episode recording (envs.recording): what the trajectory file holds, and its round trip."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from envs.landing import LandingTask, LandingVecEnv
from envs.physics import quantities as qty
from envs.recording import (
    CHANNELS,
    FORMAT,
    Trajectory,
    TrajectoryFormatError,
    load_trajectory,
    save_trajectory,
)
from envs.takeoff import ACTION_NAMES, TakeoffTask

SMALL = {"scenario_pool": {"size": 48}, "time_limit_s": 1.0}


def _rollout(steps: int = 12):
    task = LandingTask(3, "standard", SMALL)
    rec = task.record({"policy": "test"})
    task.reset(np.arange(3), [5, 6, 7], {"scenario_index": np.array([0, 1, 2])})
    rng = np.random.default_rng(0)
    states, actions, forces = [task.sim.state.copy()], [], []
    for _ in range(steps):
        a = rng.uniform(-1, 1, (3, 1))
        task.step(a)
        states.append(task.sim.state.copy())
        actions.append(a[:, 0])
        forces.append(task.last_force.copy())
    return task, rec, np.array(states), np.array(actions), np.array(forces)


def test_recorded_episode_is_the_simulated_one():
    task, rec, states, actions, forces = _rollout()
    for i in range(3):
        tr = rec.episode(i)
        assert len(tr) == len(states) == 13
        np.testing.assert_allclose(tr["t"], np.arange(13) * task.dt, atol=1e-12)
        np.testing.assert_array_equal(tr["uav_pos_f"], states[:, 13:16, i].astype(np.float32))
        np.testing.assert_array_equal(tr["cart_quat"], states[:, 3:7, i].astype(np.float32))
        np.testing.assert_array_equal(tr["cart_vel_f"][:, 0], tr["cart_speed_mps"])
        assert np.isnan(tr["action"][0, 0]) and np.isnan(tr["motor_force_N"][0])
        np.testing.assert_array_equal(tr["action"][1:, 0], actions[:, i].astype(np.float32))
        np.testing.assert_array_equal(tr["motor_force_N"][1:], forces[:, i].astype(np.float32))
        h = qty.uav_height_m(states[:, :, i].T, task.sim.model) - task.params.mount_height_m
        np.testing.assert_allclose(tr["uav_height_m"], h, rtol=1e-6)
        assert tr["uav_distance_m"][0] == 0.0 and tr["phase"][0] == 1
        assert tr.meta["scenario"] == task.scenarios.names[i] and tr.meta["seed"] == 5 + i
        assert tr.meta["policy"] == "test" and tr.meta["action_names"] == ["speed_command"]
        assert tr.meta["scene"]["track"]["length_m"] == task.cfg.track.length_m
    sample = rec.episode(1).at(4.5 * task.dt)  # the sample at or before the time
    np.testing.assert_array_equal(sample["uav_pos_f"], states[4, 13:16, 1].astype(np.float32))


def test_save_and_load_are_identical_and_plain(tmp_path):
    _, rec, *_ = _rollout(5)
    tr = rec.episode(2)
    path = save_trajectory(tmp_path / "a" / "ep.traj.npz", tr)
    back = load_trajectory(path)
    assert set(back.arrays) == set(tr.arrays) == {*CHANNELS, "action"}
    for k, v in tr.arrays.items():
        assert back.arrays[k].dtype == v.dtype
        np.testing.assert_array_equal(back.arrays[k], v)
    assert back.meta == json.loads(json.dumps({"format": FORMAT, "version": 1, **tr.meta}))
    with np.load(path, allow_pickle=False) as z:  # readable without maglaunch, no pickles
        assert json.loads(str(z["meta"]))["format"] == FORMAT
    assert sorted(p.name for p in path.parent.iterdir()) == ["ep.traj.npz"]  # no temp file


def test_bad_files_are_refused(tmp_path):
    _, rec, *_ = _rollout(2)
    tr = rec.episode(0)
    with pytest.raises(ValueError, match=r"must end with '\.traj\.npz'"):
        save_trajectory(tmp_path / "ep.npz", tr)
    with pytest.raises(FileNotFoundError, match="nothere.traj.npz"):
        load_trajectory(tmp_path / "nothere.traj.npz")
    junk = tmp_path / "junk.traj.npz"
    junk.write_text("not a zip")
    with pytest.raises(TrajectoryFormatError, match="junk.traj.npz"):
        load_trajectory(junk)
    other = tmp_path / "other.traj.npz"
    np.savez(other, t=np.zeros(3), meta=np.array(json.dumps({"format": FORMAT, "version": 9})))
    with pytest.raises(TrajectoryFormatError, match="version 9 is not supported"):
        load_trajectory(other)
    np.savez(other, t=np.zeros(3), meta=np.array("{not json"))
    with pytest.raises(TrajectoryFormatError, match="'meta' entry is not valid JSON"):
        load_trajectory(other)
    np.savez(other, t=np.zeros(3), meta=np.array("[1]"))
    with pytest.raises(TrajectoryFormatError, match="'meta' entry is a JSON list"):
        load_trajectory(other)
    np.savez(other, t=np.zeros(3), meta=np.array([{"x": 1}], dtype=object))
    with pytest.raises(TrajectoryFormatError, match="other.traj.npz"):
        load_trajectory(other)  # pickled objects are not loaded
    with pytest.raises(TrajectoryFormatError, match=r"\['uav_pos_f'\]"):
        Trajectory({k: v for k, v in tr.arrays.items() if k != "uav_pos_f"})
    with zipfile.ZipFile(tmp_path / "p.traj.npz", "w") as z:
        z.writestr("t.npy", b"")
    with pytest.raises(TrajectoryFormatError):
        load_trajectory(tmp_path / "p.traj.npz")


def test_vector_env_autoreset_cuts_one_trajectory_per_episode():
    env = LandingVecEnv(4, "standard", {**SMALL, "time_limit_s": 0.3})
    rec = env.task.record()
    env.reset(seed=11)
    lengths = np.zeros(4, dtype=int)
    ended: list[int] = []
    for _ in range(40):
        _, _, term, trunc, _ = env.step(np.zeros((4, 1), dtype=np.float32))
        lengths += 1
        for i in np.flatnonzero(term | trunc):
            ended.append(int(lengths[i]))
            lengths[i] = 0
    assert len(ended) >= 8 and len(rec.finished) == len(ended)
    for tr, n in zip(rec.finished, ended, strict=True):
        assert len(tr) == n + 1  # the first state and one sample per step
        assert tr["t"][-1] == pytest.approx(n * env.task.dt)


def test_takeoff_records_the_whole_simulated_takeoff():
    task = TakeoffTask(3, "paper")
    rec = task.record()
    task.reset(np.arange(3), [0, 1, 2], None)
    task.step(np.zeros((3, 3)))
    lo = task.last["liftoff_time_s"]
    for i in range(3):
        tr = rec.episode(i)
        assert tr.meta["action_names"] == list(ACTION_NAMES)
        settings = task.actions_to_settings(np.zeros((3, 3)))
        np.testing.assert_allclose(tr["action"][1:], np.tile(
            [settings[a][i] for a in ACTION_NAMES], (len(tr) - 1, 1)), rtol=1e-6)
        assert tr["phase"][0] == 0 and tr["phase"][-1] == 1
        assert tr.meta["events"]["liftoff_time_s"] == pytest.approx(lo[i])
        first_free = tr["t"][np.argmax(tr["phase"] == 1)]
        assert lo[i] <= first_free <= lo[i] + task.cfg.control_period_s + 1e-9


def test_saved_files_get_the_usual_permissions(tmp_path):
    import os

    _, rec, *_ = _rollout(1)
    path = save_trajectory(tmp_path / "ep.traj.npz", rec.episode(0))
    mask = os.umask(0)
    os.umask(mask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~mask  # not mkstemp's private 0o600


def test_an_exact_episode_is_the_sampled_one_and_saves_as_the_rounded_one(tmp_path):
    _, rec, states, *_ = _rollout(8)
    exact, rounded = rec.episode(1, exact=True), rec.episode(1)
    assert exact["uav_pos_f"].dtype == np.float64 and exact["phase"].dtype == np.int8
    np.testing.assert_array_equal(exact["uav_pos_f"], states[:, 13:16, 1])  # not rounded
    np.testing.assert_array_equal(exact["cart_speed_mps"], states[:, 7, 1])
    for k, v in rounded.arrays.items():
        assert exact[k].shape == v.shape
        np.testing.assert_array_equal(exact[k].astype(v.dtype), v, err_msg=k)
    for n in (len(exact), 5):  # whole and cut episodes: the same file, byte for byte
        a = save_trajectory(tmp_path / f"exact{n}.traj.npz", exact.head(n))
        b = save_trajectory(tmp_path / f"rounded{n}.traj.npz", rounded.head(n))
        assert a.read_bytes() == b.read_bytes()
        assert load_trajectory(a)["uav_pos_f"].dtype == np.float32


def test_an_evaluation_history_is_its_recorded_episodes(tmp_path):
    """agents.rollout's history is read from the trajectories it saves (one recorder)."""
    from agents.rollout import run_landing, slug

    rows, hist = run_landing("intercept", "fast-low", 3, 10, {"scenario_pool": {"size": 48}},
                             history=True, record=tmp_path)
    steps = hist["t"].shape[0]
    assert hist["t"].shape == hist["cart_x"].shape == hist["force"].shape == (steps, 3)
    for j, row in enumerate(rows):
        tr = load_trajectory(tmp_path / f"{slug(row['scenario'])}_{10 + j}.traj.npz")
        n = len(tr) - 1  # steps of the episode; the history holds the copy after it
        assert n <= steps and tr["t"][-1] == pytest.approx(row["episode_length_s"], abs=1e-9)
        np.testing.assert_allclose(hist["t"][:n, j], tr["t"][1:], atol=1e-9)
        np.testing.assert_array_equal(hist["cart_x"][:n, j].astype(np.float32),
                                      tr["cart_pos_f"][1:, 0])
        np.testing.assert_array_equal(hist["cart_speed"][:n, j].astype(np.float32),
                                      tr["cart_speed_mps"][1:])
        np.testing.assert_array_equal((-hist["uav_height"][:n, j]).astype(np.float32),
                                      tr["uav_pos_f"][1:, 2])
        moved = hist["uav_x"][:n, j] - hist["uav_x"][0, j]
        np.testing.assert_allclose(moved, tr["uav_distance_m"][1:] - tr["uav_distance_m"][1],
                                   atol=1e-4)
        assert hist["force"][:, j].max() == pytest.approx(row["peak_reaction_force_N"],
                                                          rel=1e-12)
        assert row["peak_reaction_force_N"] > 100.0  # a capture, with its force peak
