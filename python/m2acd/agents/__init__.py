"""The off-policy agents: DDPG, TD3, DARC and the paper's M2ACD, over one shared core.

``ALGORITHMS`` maps an algorithm name to its agent class and config dataclass;
:func:`make_config` builds a config from a preset name (``"default"`` = the tuned defaults of
the dataclass, ``"paper"`` = the paper's Table 1) and field overrides; :func:`make_agent` builds
the agent.
"""

from __future__ import annotations

import dataclasses

from m2acd.agents.core import Agent, AgentConfig
from m2acd.agents.darc import DARC, DARCConfig
from m2acd.agents.ddpg import DDPG, DDPGConfig
from m2acd.agents.m2acd import M2ACD, M2ACDConfig
from m2acd.agents.td3 import TD3, TD3Config

#: name → (agent class, config dataclass)
ALGORITHMS: dict[str, tuple[type[Agent], type[AgentConfig]]] = {
    "ddpg": (DDPG, DDPGConfig),
    "td3": (TD3, TD3Config),
    "darc": (DARC, DARCConfig),
    "m2acd": (M2ACD, M2ACDConfig),
}

#: Table 1 of the paper, as shared-field values (applied to every algorithm by the ``paper`` preset).
PAPER_TABLE1 = M2ACDConfig.paper()

PRESETS = ("default", "paper")


def make_config(algo: str, preset: str = "default", **overrides) -> AgentConfig:
    """The config of ``algo`` for ``preset`` with ``overrides`` (field name → value) applied.

    The ``paper`` preset sets Table 1's values (buffer 1000, batch 16, learning rate 1e-2,
    network update rate 100 with τ = 1, exploration rate 1e-2, epsilon decay 10; and, as the
    paper has neither, learning_starts 16 and action_l2 0) on the fields the algorithm has.
    Raises ``ValueError`` for an unknown algorithm, preset or field.
    """
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {sorted(ALGORITHMS)}")
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; choose one of {list(PRESETS)}")
    cls = ALGORITHMS[algo][1]
    values: dict = {}
    if preset == "paper":
        names = {f.name for f in dataclasses.fields(cls)}
        table = {f.name: getattr(PAPER_TABLE1, f.name) for f in dataclasses.fields(M2ACDConfig)}
        defaults = M2ACDConfig()
        values = {k: v for k, v in table.items() if k in names and v != getattr(defaults, k)}
    values.update(overrides)
    return cls.from_dict({**cls().to_dict(), **values})


def make_agent(algo: str, obs_dim: int, act_dim: int, config: AgentConfig, seed: int) -> Agent:
    """An untrained ``algo`` agent for ``obs_dim``/``act_dim`` with ``config``, seeded by ``seed``."""
    if algo not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {algo!r}; choose one of {sorted(ALGORITHMS)}")
    agent_cls, cfg_cls = ALGORITHMS[algo]
    if not isinstance(config, cfg_cls):
        raise ValueError(f"{algo} needs a {cfg_cls.__name__}, got {type(config).__name__}")
    return agent_cls(obs_dim, act_dim, config, seed)


__all__ = [
    "ALGORITHMS",
    "DARC",
    "DDPG",
    "M2ACD",
    "PRESETS",
    "TD3",
    "Agent",
    "AgentConfig",
    "DARCConfig",
    "DDPGConfig",
    "M2ACDConfig",
    "TD3Config",
    "make_agent",
    "make_config",
]
