"""Checkpointed state, declared by the objects that hold it.

Every object whose attributes a run needs in order to continue exactly (the simulator and
its phases, events and actuators; the random streams, the wind, the telemetry link, the
autopilot; the task) is a :class:`Stateful` and names them in code:

- ``STATE``: its own attributes that stepping changes and a reset does not rebuild from the
  settings: arrays (kept by value), Python scalars, or dicts of arrays (``name.key``);
- ``PARTS``: attributes that are themselves :class:`Stateful` (``None`` where a world
  lacks one, e.g. Landing-v0's autopilot);
- ``TRANSIENT``: attributes that stepping changes but that are not state: scratch buffers,
  caches, the last step's outputs. Everything else must not change after construction;
- ``FLEXIBLE``: prefixes of state names whose set may differ between two owners built
  alike (the simulator's per-copy parameters: those set so far).

``tests/envs/physics/test_stateful.py`` holds every owner to this: it steps a task, saves, steps
on, restores, and fails on any attribute anywhere below the task that differs from what
it was at the save and is not ``TRANSIENT``. Checkpoints (``training.state``) store
:meth:`Stateful.state_dict` and nothing else of the environments.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np


class Stateful:
    """An owner of checkpointed state; see the module docstring."""

    STATE: ClassVar[tuple[str, ...]] = ()
    PARTS: ClassVar[tuple[str, ...]] = ()
    TRANSIENT: ClassVar[tuple[str, ...]] = ()

    def _parts(self) -> dict[str, Stateful]:
        return {p: part for p in self.PARTS if (part := getattr(self, p)) is not None}

    def state_dict(self) -> dict[str, np.ndarray]:
        """Copies of the declared state by dotted name (a part's names under its own)."""
        out: dict[str, np.ndarray] = {}
        for name in self.STATE:
            value = getattr(self, name)
            if isinstance(value, dict):
                out.update({f"{name}.{k}": np.array(v) for k, v in value.items()})
            else:
                out[name] = np.array(value)
        for p, part in self._parts().items():
            out.update({f"{p}.{k}": v for k, v in part.state_dict().items()})
        return out

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        """Restore :meth:`state_dict` of an owner built with the same settings.

        A name missing or extra, or a shape that differs, is refused before anything
        changes, naming it.
        """
        own, loose = self.state_dict(), self._flexible()
        fixed = {k for k in state.keys() | own.keys() if not k.startswith(loose)}
        if fixed - set(state) or fixed - set(own):
            missing, extra = sorted(fixed - set(state)), sorted(fixed - set(own))
            raise ValueError(f"{type(self).__name__} state is not allowed: missing {missing}, "
                             f"unknown {extra}")
        for name, value in state.items():
            if name in own and np.shape(value) != own[name].shape:
                raise ValueError(f"{type(self).__name__} state {name} of shape "
                                 f"{np.shape(value)} is not allowed: it is {own[name].shape}")
        self._load(state)

    def _flexible(self) -> tuple[str, ...]:
        """Prefixes of names whose set may differ between owners (``FLEXIBLE``, parts')."""
        out = tuple(getattr(self, "FLEXIBLE", ()))
        for p, part in self._parts().items():
            out += tuple(f"{p}.{f}" for f in part._flexible())
        return out

    def _load(self, state: dict[str, np.ndarray]) -> None:
        for name in self.STATE:
            current = getattr(self, name)
            if isinstance(current, dict):
                for k, v in current.items():
                    v[...] = state[f"{name}.{k}"]
            elif isinstance(current, np.ndarray):
                current[...] = state[name]
            else:
                setattr(self, name, type(current)(np.asarray(state[name]).item()))
        for p, part in self._parts().items():
            part._load({k[len(p) + 1:]: v for k, v in state.items() if k.startswith(p + ".")})
        self.restored()

    def restored(self) -> None:
        """Recompute what follows from the state after :meth:`load_state_dict` (a hook)."""


def declared(obj: Any) -> set[str]:
    """Every attribute name ``obj``'s class declares (state, parts and transient)."""
    cls = type(obj)
    return set(getattr(cls, "STATE", ())) | set(getattr(cls, "PARTS", ())) | set(
        getattr(cls, "TRANSIENT", ()))
