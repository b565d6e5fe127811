"""Browser replay viewer: recorded episodes (``*.traj.npz``) as one self-contained HTML page.

``python -m evaluation.replay FILE... --out viewer.html [--title TITLE]``

Each FILE is one episode; several are shown side by side. The page (``docs/replay.md``,
"The viewer") works from disk: it inlines the vendored three.js bundle
(``evaluation/viewer/vendor/three-bundle.min.js``), ``evaluation/viewer/app.js`` and the
episodes.

Embedded data (``<script type="application/json" id="maglaunch-data">``, format
``maglaunch.viewer`` version 1)::

    {"format": "maglaunch.viewer", "version": 1, "title": ...,
     "episodes": [{"label": ..., "file": NAME or null, "n": T, "meta": {...},
                   "channels": {NAME: {"dtype": "float32", "shape": [T, 3],
                                       "data": BASE64}}}]}

Every channel of :data:`CHANNELS` is the base64 of the file's array as a little-endian
``dtype`` array (row-major), so the page holds the file's values bit for bit;
:func:`read_page_data` decodes a page back (used by the tests).
"""

from __future__ import annotations

import argparse
import base64
import html
import json
import re
import sys
import zipfile
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from envs.physics import load_params
from envs.recording import Trajectory, TrajectoryFormatError, json_default, load_trajectory
from envs.scene import drawn_parts, scene_description
from evaluation.io import atomic_write

VIEWER_DIR = Path(__file__).resolve().parent / "viewer"
TEMPLATE = VIEWER_DIR / "template.html"
APP_JS = VIEWER_DIR / "app.js"
BUNDLE = VIEWER_DIR / "vendor" / "three-bundle.min.js"
DATA_FORMAT = "maglaunch.viewer"
DATA_VERSION = 1

#: channels the page embeds: name -> (little-endian dtype, columns; 0 for a 1-D channel)
CHANNELS: dict[str, tuple[str, int]] = {
    "t": ("float64", 0),
    "cart_pos_f": ("float32", 3), "cart_quat": ("float32", 4),
    "uav_pos_f": ("float32", 3), "uav_quat": ("float32", 4),
    "uav_vel_f": ("float32", 3),
    "phase": ("int8", 0),
    "reaction_force_f": ("float32", 3),
    "uav_height_m": ("float32", 0), "uav_speed_mps": ("float32", 0),
    "uav_pitch_rad": ("float32", 0), "alpha_rad": ("float32", 0),
    "cart_gap_m": ("float32", 0), "cart_pitch_rad": ("float32", 0),
    "cart_speed_mps": ("float32", 0),
}
_SCENE_KEYS = ("cart", "uav", "track")
_DATA_RE = re.compile(r'<script type="application/json" id="maglaunch-data">(.*?)</script>',
                      re.DOTALL)


class ReplayInputError(ValueError):
    """An input that cannot be shown: a missing or invalid trajectory (the path is named)."""


# ---- input ------------------------------------------------------------------------------
def load_episode(path: str | Path) -> Trajectory:
    """Read one ``*.traj.npz`` file; any problem raises :class:`ReplayInputError` naming it."""
    path = Path(path)
    if not path.exists():
        raise ReplayInputError(f"{path}: no such file")
    if not path.is_file():
        raise ReplayInputError(f"{path}: not a file (a trajectory is a *.traj.npz file)")
    if not zipfile.is_zipfile(path):
        raise ReplayInputError(f"{path}: not a trajectory file (not an .npz archive; "
                               f"see docs/replay.md)")
    try:
        traj = load_trajectory(path)
    except (TrajectoryFormatError, ValueError, OSError, EOFError, KeyError,
            zipfile.BadZipFile) as e:
        msg = str(e)
        raise ReplayInputError(msg if str(path) in msg else
                               f"{path}: not a trajectory file ({msg})") from e
    _check(traj, str(path))
    return traj


def _check(traj: Trajectory, name: str) -> None:
    """Shapes, times and scene the viewer relies on; raises :class:`ReplayInputError`."""
    n = len(traj)
    if n == 0:
        raise ReplayInputError(f"{name}: the trajectory has no samples")
    for ch, (_, cols) in CHANNELS.items():
        want = (n,) if cols == 0 else (n, cols)
        if ch not in traj.arrays:
            raise ReplayInputError(f"{name}: array {ch!r} is missing")
        if traj[ch].shape != want:
            raise ReplayInputError(f"{name}: array {ch!r} has shape {traj[ch].shape}, "
                                   f"expected {want}")
    t = np.asarray(traj["t"], dtype=float)
    if not np.all(np.isfinite(t)) or np.any(np.diff(t) < 0):
        raise ReplayInputError(f"{name}: the times 't' are not finite and non-decreasing")
    _scene(traj, name)


def _scene(traj: Trajectory, name: str) -> dict[str, Any]:
    """The episode's scene: ``meta["scene"]`` (else from ``meta["params"]``), all its parts."""
    scene = traj.meta.get("scene")
    if scene is None and traj.meta.get("params"):
        try:
            scene = scene_description(load_params(traj.meta["params"], warn=False))
        except Exception as e:  # an unknown parameter set: say which and why
            raise ReplayInputError(f"{name}: no meta['scene'], and the parameter set "
                                   f"{traj.meta['params']!r} gives none ({e})") from e
    if not isinstance(scene, dict) or any(k not in scene for k in _SCENE_KEYS):
        raise ReplayInputError(f"{name}: meta['scene'] is missing or incomplete (needs "
                               f"{list(_SCENE_KEYS)}; see envs.scene.scene_description)")
    return {**scene, "parts": drawn_parts(scene)}  # older files: from the scene's dimensions


# ---- page -------------------------------------------------------------------------------
def encode_episode(traj: Trajectory, label: str, file: str | None = None) -> dict[str, Any]:
    """One episode as the page embeds it (see the module docstring)."""
    name = file or label
    _check(traj, name)
    channels = {}
    for ch, (dtype, _) in CHANNELS.items():
        a = np.ascontiguousarray(traj[ch], dtype=np.dtype(dtype).newbyteorder("<"))
        channels[ch] = {"dtype": dtype, "shape": list(a.shape),
                        "data": base64.b64encode(a.tobytes()).decode("ascii")}
    meta = {**traj.meta, "label": label, "scene": _scene(traj, name)}
    return {"label": label, "file": file, "n": len(traj), "meta": meta, "channels": channels}


def decode_episode(entry: dict[str, Any]) -> dict[str, np.ndarray]:
    """The arrays of one embedded episode (inverse of :func:`encode_episode`)."""
    out = {}
    for ch, c in entry["channels"].items():
        raw = base64.b64decode(c["data"])
        out[ch] = np.frombuffer(raw, dtype=np.dtype(c["dtype"]).newbyteorder("<")).reshape(
            c["shape"])
    return out


def read_page_data(page: str | Path) -> dict[str, Any]:
    """The embedded data of a page written by :func:`build_viewer` (a path or the HTML)."""
    text = Path(page).read_text(encoding="utf-8") if isinstance(page, Path) else page
    m = _DATA_RE.search(text)
    if m is None:
        raise ValueError("no maglaunch-data script in the page")
    return json.loads(m.group(1))


def _script_safe(js: str) -> str:
    """JS text that cannot end its ``<script>`` element early (same meaning in JS)."""
    return re.sub(r"</(script)", r"<\\/\1", js, flags=re.IGNORECASE).replace("<!--", "<\\!--")


def _labels(trajs: Sequence[Trajectory], files: Sequence[str | None]) -> list[str]:
    """``meta["label"]`` (else the file name, else "episode k"), made unique."""
    out: list[str] = []
    for k, (tr, f) in enumerate(zip(trajs, files, strict=True)):
        base = str(tr.meta.get("label") or (Path(f).name.removesuffix(".traj.npz") if f
                                            else f"episode {k + 1}"))
        label, j = base, 2
        while label in out:
            label, j = f"{base} ({j})", j + 1
        out.append(label)
    return out


def page_html(trajectories: Sequence[Trajectory], title: str | None = None,
              files: Sequence[str | None] | None = None) -> str:
    """The viewer page for ``trajectories`` (``files``: their file names, for the page)."""
    if not trajectories:
        raise ReplayInputError("no episodes to show")
    files = list(files) if files is not None else [None] * len(trajectories)
    labels = _labels(trajectories, files)
    title = title or "maglaunch replay: " + ", ".join(labels)
    data = {"format": DATA_FORMAT, "version": DATA_VERSION, "title": title,
            "episodes": [encode_episode(tr, lab, f)
                         for tr, lab, f in zip(trajectories, labels, files, strict=True)]}
    try:
        blob = json.dumps(data, separators=(",", ":"), allow_nan=False, default=json_default)
    except ValueError as e:
        raise ReplayInputError(f"episode metadata is not JSON without NaN: {e}") from e
    blob = blob.replace("<", "\\u003c")  # '<' only occurs inside JSON strings: same value
    parts = {"TITLE": html.escape(title), "THREE": _script_safe(BUNDLE.read_text("utf-8")),
             "APP": _script_safe(APP_JS.read_text("utf-8")), "DATA": blob}
    # one pass over the template only: inserted text is never searched for markers
    return re.sub(r"@@(TITLE|THREE|APP|DATA)@@", lambda m: parts[m.group(1)],
                  TEMPLATE.read_text("utf-8"))


def build_viewer(trajectories: Iterable[Trajectory | str | Path], out: str | Path,
                 title: str | None = None) -> Path:
    """Write the viewer page of ``trajectories`` (objects or ``*.traj.npz`` paths) to ``out``.

    Written atomically (a temporary file in ``out``'s folder, then renamed); returns ``out``.
    Raises :class:`ReplayInputError` for a missing or invalid trajectory.
    """
    items = list(trajectories)
    trajs = [t if isinstance(t, Trajectory) else load_episode(t) for t in items]
    files = [None if isinstance(t, Trajectory) else Path(t).name for t in items]
    text = page_html(trajs, title, files)
    return atomic_write(out, lambda fh: fh.write(text))


# ---- command line -----------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    ap = argparse.ArgumentParser(prog="python -m evaluation.replay",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("files", nargs="+", metavar="FILE", type=Path,
                    help="recorded episodes (*.traj.npz); several are shown side by side")
    ap.add_argument("--out", type=Path, default=Path("viewer.html"),
                    help="the HTML page to write (default: viewer.html)")
    ap.add_argument("--title", default=None, help="page title (default: the labels)")
    args = ap.parse_args(argv)
    try:
        out = build_viewer(args.files, args.out, args.title)
    except ReplayInputError as e:
        print(f"{ap.prog}: error: {e}", file=sys.stderr)
        return 2
    size = out.stat().st_size
    print(f"wrote {out} ({size / 1e6:.2f} MB, {len(args.files)} episode"
          f"{'s' if len(args.files) != 1 else ''}); open it in a browser")
    return 0


if __name__ == "__main__":
    sys.exit(main())
