"""Episode recording: trajectories of a batched simulation, saved as ``*.traj.npz``.

:class:`TrajectoryRecorder` samples every copy of a :class:`~envs.physics.LauncherSim`
through its named quantities (one row for all copies per :meth:`~TrajectoryRecorder.sample`,
no loop over copies) and cuts the rows into per-copy episodes at
:meth:`~TrajectoryRecorder.start`. :func:`save_trajectory` / :func:`load_trajectory` write and
read one episode in the documented format of ``docs/replay.md`` (format
``maglaunch.trajectory`` version 1). The tasks carry an optional ``recorder`` attribute;
``evaluation.evaluate --record`` and ``evaluation.reproduce_paper --record`` use it. It is
the one recording: the papers' CSV histories and the evaluation's plots read it too.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from envs.files import atomic_write
from envs.physics import LauncherSim
from envs.physics import quantities as qty
from envs.physics.dynamics import Aux, Inputs, derivative

FORMAT = "maglaunch.trajectory"
VERSION = 1
SUFFIX = ".traj.npz"

#: per-sample arrays: name -> (columns, dtype); the order is the row layout while recording
CHANNELS: dict[str, tuple[int, str]] = {
    "t": (1, "float64"),
    "cart_pos_f": (3, "float32"), "cart_quat": (4, "float32"),
    "cart_vel_f": (3, "float32"), "cart_omega_s": (3, "float32"),
    "uav_pos_f": (3, "float32"), "uav_quat": (4, "float32"),
    "uav_vel_f": (3, "float32"), "uav_omega_b": (3, "float32"),
    "phase": (1, "int8"),
    "reaction_force_f": (3, "float32"),
    "box_gaps_m": (4, "float32"),
    "uav_height_m": (1, "float32"), "uav_altitude_m": (1, "float32"),
    "uav_distance_m": (1, "float32"),
    "uav_speed_mps": (1, "float32"), "uav_airspeed_mps": (1, "float32"),
    "uav_pitch_rad": (1, "float32"), "alpha_rad": (1, "float32"),
    "cart_speed_mps": (1, "float32"), "cart_pitch_rad": (1, "float32"),
    "cart_gap_m": (1, "float32"),
    "motor_force_N": (1, "float32"),
}
_STATE_CHANNELS = ("cart_pos_f", "cart_quat", "cart_vel_f", "cart_omega_s",
                   "uav_pos_f", "uav_quat", "uav_vel_f", "uav_omega_b")


_ENDS = np.cumsum([w for w, _ in CHANNELS.values()]).tolist()
_ROWS = {name: slice(e - w, e) for (name, (w, _)), e in zip(CHANNELS.items(), _ENDS, strict=True)}
_STATE_ROWS = slice(_ROWS[_STATE_CHANNELS[0]].start, _ROWS[_STATE_CHANNELS[-1]].stop)
_WIDTH = _ENDS[-1]


class TrajectoryFormatError(ValueError):
    """A file that is not a valid trajectory of this format and version."""


@dataclass
class Trajectory:
    """One recorded episode: per-sample arrays (``docs/replay.md``) and JSON metadata."""

    arrays: dict[str, np.ndarray]
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        missing = [k for k in (*CHANNELS, "action") if k not in self.arrays]
        if missing:
            raise TrajectoryFormatError(f"trajectory arrays {missing} are missing; a trajectory "
                                        f"holds {[*CHANNELS, 'action']}")
        n = len(self.arrays["t"])
        bad = {k: v.shape for k, v in self.arrays.items() if len(v) != n}
        if bad:
            raise TrajectoryFormatError(f"trajectory arrays {bad} do not have {n} samples "
                                        f"like 't'")

    def __len__(self) -> int:
        return len(self.arrays["t"])

    def __getitem__(self, name: str) -> np.ndarray:
        return self.arrays[name]

    def head(self, n: int) -> Trajectory:
        """The first ``n`` samples (e.g. up to the step at which the episode ended)."""
        return Trajectory({k: v[:n] for k, v in self.arrays.items()}, dict(self.meta))

    def at(self, t_s: float) -> dict[str, Any]:
        """The sample at or just before time ``t_s`` (what the viewer shows then)."""
        i = int(np.clip(np.searchsorted(self.arrays["t"], t_s, side="right") - 1, 0,
                        len(self) - 1))
        return {k: v[i] for k, v in self.arrays.items()}


def reaction_force_f(sim: LauncherSim, wind_f: Any = None, aux: Aux | None = None,
                     scratch: np.ndarray | None = None) -> np.ndarray:
    """The capture element's force on the UAV now, ``(3, N)`` in ``f`` (0 unless captured).

    One evaluation of the right-hand side at the current state (``aux``/``scratch``: reused
    buffers, optional).
    """
    aux = Aux() if aux is None else aux
    aux.reaction_f = None
    out = np.empty_like(sim.state) if scratch is None else scratch
    derivative(sim.t, sim.state, sim.model, Inputs(np.zeros(sim.n), wind_f), sim.modes, out,
               aux)
    if aux.reaction_f is None:
        return np.zeros((3, sim.n))
    return np.stack([np.broadcast_to(c, (sim.n,)) for c in aux.reaction_f])


def frame_sample(sim: LauncherSim, i: int, reaction_f: np.ndarray | None = None
                 ) -> dict[str, Any]:
    """Copy ``i``'s pose now, under the trajectory channel names (``FrameRenderer.render``)."""
    y = sim.state[:, i]
    return {"cart_pos_f": y[0:3].copy(), "cart_quat": y[3:7].copy(),
            "uav_pos_f": y[13:16].copy(), "uav_quat": y[16:20].copy(),
            "phase": int(sim.phase[i]),
            "reaction_force_f": np.zeros(3) if reaction_f is None else reaction_f[:, i].copy()}


class TrajectoryRecorder:
    """Records every copy of ``sim`` at each :meth:`sample`; episodes are cut at :meth:`start`.

    Parameters
    ----------
    sim
        the simulation to sample (read only).
    action_names
        names of the action's components (``()``: no action column).
    meta
        metadata every episode carries (``label``, ``policy``, ``scene``, ...); per-copy
        additions come with :meth:`start`.
    keep
        keep finished episodes in :attr:`finished` (False: only the current ones).
    """

    def __init__(self, sim: LauncherSim, action_names: tuple[str, ...] | list[str] = (),
                 meta: dict[str, Any] | None = None, keep: bool = True):
        self.sim = sim
        self.action_names = tuple(action_names)
        self.meta = dict(meta or {})
        self.keep = keep
        n = sim.n
        self._rows: list[np.ndarray] = []
        self._offset = 0  # index of self._rows[0] in the full row history
        self._first: list[np.ndarray | None] = [None] * n
        self._start = np.zeros(n, dtype=np.int64)  # first row after the episode's first sample
        self._open = np.zeros(n, dtype=bool)  # copies with an episode being recorded
        self._copy_meta: list[dict[str, Any]] = [{} for _ in range(n)]
        self.finished: list[Trajectory] = []
        self._aux = Aux()
        self._dy = np.empty_like(sim.state)

    # ---- recording ----------------------------------------------------------------------
    def _row(self, motor_force_N: Any, actions: Any, wind_f: Any) -> np.ndarray:
        sim, y, m = self.sim, self.sim.state, self.sim.model
        n, k = sim.n, len(self.action_names)
        row = np.empty((_WIDTH + k, n))
        row[_ROWS["t"]] = sim.t
        row[_STATE_ROWS] = y  # the state channels follow the state's own row layout
        row[_ROWS["phase"]] = sim.phase
        row[_ROWS["reaction_force_f"]] = reaction_force_f(sim, wind_f, self._aux, self._dy)
        gaps = qty.support_gaps_m(y, m)
        row[_ROWS["box_gaps_m"]] = gaps
        ref = qty.uav_reference_f(y, m)
        row[_ROWS["uav_altitude_m"]] = -ref[2]
        row[_ROWS["uav_height_m"]] = -ref[2] - sim.params.mount_height_m
        row[_ROWS["uav_distance_m"]] = ref[0]  # made relative to the first sample per episode
        row[_ROWS["uav_speed_mps"]] = qty.uav_speed_mps(y)
        row[_ROWS["uav_airspeed_mps"]] = qty.airspeed_mps(y, m, wind_f)
        row[_ROWS["uav_pitch_rad"]] = qty.uav_euler_rad(y)[1]
        row[_ROWS["alpha_rad"]] = qty.angle_of_attack_rad(y, m, wind_f)
        row[_ROWS["cart_speed_mps"]] = y[7]
        row[_ROWS["cart_pitch_rad"]] = qty.cart_euler_rad(y)[1]
        row[_ROWS["cart_gap_m"]] = gaps.mean(axis=0)
        row[_ROWS["motor_force_N"]] = np.nan if motor_force_N is None else motor_force_N
        if k:
            row[_WIDTH:] = np.nan if actions is None else np.asarray(actions, float).reshape(n, k).T
        return row

    def _index(self, idx: Any) -> np.ndarray:
        idx = np.arange(self.sim.n) if idx is None else np.atleast_1d(np.asarray(idx))
        return np.flatnonzero(idx) if idx.dtype == bool else idx.astype(int)

    def finish(self, idx: Any = None) -> None:
        """End the current episodes of copies ``idx`` (to :attr:`finished` when ``keep``).

        Call it before the simulation resets those copies, so that the episode's events
        (touchdown, peak force) are still there; :meth:`start` finishes what is left open.
        """
        for i in self._index(idx):
            i = int(i)
            if self._first[i] is not None:
                if self.keep:
                    self.finished.append(self.episode(i))
                self._first[i] = None
                self._open[i] = False

    def start(self, idx: Any = None, meta: list[dict[str, Any]] | None = None,
              wind_f: Any = None) -> None:
        """Copies ``idx`` (default all) begin a new episode at the current state.

        ``meta``: one dict per copy of ``idx`` added to that episode's metadata.
        """
        idx = self._index(idx)
        if meta is not None and len(meta) != len(idx):
            raise ValueError(f"meta has {len(meta)} entries for {len(idx)} copies")
        self.finish(idx)
        row = self._row(None, None, wind_f)
        end = self._offset + len(self._rows)
        for j, i in enumerate(idx):
            i = int(i)
            self._first[i] = row[:, i].copy()
            self._start[i] = end
            self._open[i] = True
            self._copy_meta[i] = dict(meta[j]) if meta is not None else {}
        self._trim()

    def sample(self, motor_force_N: Any = None, actions: Any = None, wind_f: Any = None) -> None:
        """One row for every copy: the state now, the motor force and action that led here."""
        self._rows.append(self._row(motor_force_N, actions, wind_f))

    def _trim(self) -> None:
        live = self._start[self._open]
        keep_from = int(live.min()) if live.size else self._offset + len(self._rows)
        drop = keep_from - self._offset
        if drop > 0:
            del self._rows[:drop]
            self._offset += drop

    # ---- reading ------------------------------------------------------------------------
    def episode(self, i: int, exact: bool = False) -> Trajectory:
        """Copy ``i``'s current episode up to the last sample.

        ``exact``: the float channels as computed (float64, e.g. for a CSV history), not
        rounded to the file's float32; :func:`save_trajectory` rounds them on writing.
        """
        if not 0 <= i < self.sim.n:
            raise IndexError(f"copy {i} is not in a batch of {self.sim.n}")
        first = self._first[i]
        if first is None:
            raise ValueError(f"copy {i} has no episode: call start() first")
        lo = int(self._start[i] - self._offset)
        data = np.stack([first, *(r[:, i] for r in self._rows[lo:])], axis=1)  # (C, T)
        arrays: dict[str, np.ndarray] = {}
        real = np.float64 if exact else np.float32
        for name, (w, dtype) in CHANNELS.items():
            block = data[_ROWS[name]]
            arrays[name] = (block[0] if w == 1 else block.T).astype(
                real if dtype == "float32" else dtype)
        arrays["t"] = data[0] - data[0, 0]
        arrays["uav_distance_m"] = (data[_ROWS["uav_distance_m"]][0]
                                    - data[_ROWS["uav_distance_m"]][0, 0]).astype(real)
        arrays["action"] = data[_WIDTH:].T.astype(real).reshape(data.shape[1], -1)
        ev = self.sim.events
        meta = {**self.meta, **self._copy_meta[i],
                "action_names": list(self.action_names),
                "sample_period_s": float(np.median(np.diff(arrays["t"]))) if len(arrays["t"]) > 1
                else None,
                "params": self.sim.params.name}
        meta.setdefault("events", _events(ev, i, data[0, 0]))
        return Trajectory(arrays, meta)

    def episodes(self) -> list[Trajectory]:
        """Every copy's current episode (copy order)."""
        return [self.episode(i) for i in range(self.sim.n) if self._first[i] is not None]


#: ``meta.events``: the simulator's event times (from the episode's start) and peaks
EVENTS = ("liftoff_time_s", "touchdown_time_s", "miss_time_s", "latch_time_s", "unlatch_time_s",
          "crash_time_s", "box_contact_time_s", "peak_reaction_force_N", "peak_box_force_N")


def _events(ev: Any, i: int, t0: float) -> dict[str, float | None]:
    out: dict[str, float | None] = {}
    for name in EVENTS:
        arr = getattr(ev, name, None)
        shift = t0 if name.endswith("_time_s") else 0.0
        out[name] = None if arr is None or not np.isfinite(arr[i]) else float(arr[i] - shift)
    return out


# ---- files ------------------------------------------------------------------------------
def save_trajectory(path: str | Path, traj: Trajectory) -> Path:
    """Write ``traj`` to ``path`` (``*.traj.npz``), atomically; returns the path.

    Every array is written in the format's dtype (an ``exact`` episode's float64 rounded).
    """
    path = Path(path)
    if not path.name.endswith(SUFFIX):
        raise ValueError(f"trajectory path {str(path)!r} is not allowed: the name must end "
                         f"with {SUFFIX!r}")
    meta = {"format": FORMAT, "version": VERSION, **traj.meta}
    text = np.array(json.dumps(meta, allow_nan=False, default=json_default))
    arrays = {k: v.astype(CHANNELS[k][1] if k in CHANNELS else np.float32, order="A",
                          copy=False) for k, v in traj.arrays.items()}
    return atomic_write(path, lambda fh: np.savez_compressed(fh, meta=text, **arrays), "wb")


def json_default(v: Any) -> Any:
    """``json.dumps`` hook for the metadata: NumPy scalars and arrays as Python values."""
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    raise TypeError(f"metadata value {v!r} of type {type(v).__name__} is not JSON")


def load_trajectory(path: str | Path) -> Trajectory:
    """Read a ``*.traj.npz`` file; raises :class:`TrajectoryFormatError` if it is not one."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"trajectory file {str(path)!r} does not exist")
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (ValueError, OSError) as e:
        raise TrajectoryFormatError(f"{path}: not a trajectory file ({e})") from e
    if "meta" not in arrays:
        raise TrajectoryFormatError(f"{path}: no 'meta' entry; not a {FORMAT} file")
    try:
        meta = json.loads(str(arrays.pop("meta")))
    except json.JSONDecodeError as e:
        raise TrajectoryFormatError(f"{path}: its 'meta' entry is not valid JSON ({e})") from None
    if not isinstance(meta, dict):
        raise TrajectoryFormatError(f"{path}: its 'meta' entry is a JSON "
                                    f"{type(meta).__name__}, not an object")
    if meta.get("format") != FORMAT or meta.get("version") != VERSION:
        raise TrajectoryFormatError(
            f"{path}: format {meta.get('format')!r} version {meta.get('version')!r} is not "
            f"supported; expected {FORMAT!r} version {VERSION}")
    return Trajectory(arrays, meta)
