"""agents.sac.DelayedActorSAC: SB3's SAC at the defaults, a frozen then slower actor else."""

from __future__ import annotations

import gymnasium
import pytest
import torch
from stable_baselines3 import SAC

from agents.sac import DelayedActorSAC

KW = {"learning_starts": 50, "batch_size": 32, "seed": 3, "device": "cpu",
      "policy_kwargs": {"net_arch": [16, 16]}}


def _train(cls, steps=150, **kw):
    torch.set_num_threads(1)
    model = cls("MlpPolicy", gymnasium.make("Pendulum-v1"), **KW, **kw)
    model.learn(steps)
    return model


def _params(module):
    return [p.detach().clone() for p in module.parameters()]


def test_defaults_are_sb3_sac_update_for_update():
    a, b = _train(SAC), _train(DelayedActorSAC)
    for p, q in zip(_params(a.policy), _params(b.policy), strict=True):
        assert torch.equal(p, q)


def test_actor_frozen_during_warmup_then_slower():
    fresh = DelayedActorSAC("MlpPolicy", gymnasium.make("Pendulum-v1"), **KW)
    actor0, critic0 = _params(fresh.actor), _params(fresh.critic)
    frozen = _train(DelayedActorSAC, actor_warmup_steps=10_000)
    assert all(torch.equal(p, q) for p, q in zip(actor0, _params(frozen.actor), strict=True))
    assert not all(torch.equal(p, q) for p, q in zip(critic0, _params(frozen.critic),
                                                         strict=True))
    slow = _train(DelayedActorSAC, actor_lr_factor=0.25, learning_rate=1e-3)
    assert slow.actor.optimizer.param_groups[0]["lr"] == pytest.approx(2.5e-4)
    assert slow.critic.optimizer.param_groups[0]["lr"] == pytest.approx(1e-3)
    assert not all(torch.equal(p, q) for p, q in zip(actor0, _params(slow.actor), strict=True))


@pytest.mark.parametrize("kw, match", [({"actor_warmup_steps": -1}, "actor_warmup_steps = -1"),
                                       ({"actor_warmup_steps": 1.5}, "actor_warmup_steps = 1.5"),
                                       ({"actor_lr_factor": 11.0}, "actor_lr_factor = 11.0")])
def test_bad_settings_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        DelayedActorSAC("MlpPolicy", gymnasium.make("Pendulum-v1"), **KW, **kw)
