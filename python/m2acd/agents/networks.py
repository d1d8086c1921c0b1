"""Small multilayer perceptrons for actors and critics, in the exported layer layout.

Every network is a plain :class:`torch.nn.Sequential` of ``nn.Linear`` layers, each followed by
its activation module, so parameter names are ``<net>.<index>.weight`` / ``.bias`` and a layer is
``y = act(W·x + b)`` with ``W`` of shape ``[out, in]`` (PyTorch layout). That is exactly what
:mod:`m2acd.export` writes and what the Rust planner evaluates.

* An actor ``μ(s)`` maps the normalized observation to an action in ``[-1, 1]^m`` (ReLU hidden
  layers, ``tanh`` output).
* A critic ``Q(s, a)`` maps ``concat(normalized obs, action)`` to one scalar (ReLU hidden layers,
  identity output).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import nn

#: The activation names of the export format, by module type.
ACTIVATION_NAMES: dict[type, str] = {nn.ReLU: "relu", nn.Tanh: "tanh", nn.Identity: "identity"}


def mlp(in_dim: int, hidden_sizes: Sequence[int], out_dim: int, output: str) -> nn.Sequential:
    """An MLP ``in_dim → hidden… → out_dim`` with ReLU hidden layers.

    ``output`` is the last layer's activation: ``"tanh"`` (actors) or ``"identity"`` (critics).
    Weights use PyTorch's default ``nn.Linear`` initialisation (uniform ±1/√fan_in), drawn from
    the global torch RNG; callers seed it (see :func:`m2acd.agents.core.seeded`).
    """
    if in_dim <= 0 or out_dim <= 0 or any(h <= 0 for h in hidden_sizes):
        raise ValueError(f"layer sizes must be positive, got {in_dim}, {list(hidden_sizes)}, {out_dim}")
    last = {"tanh": nn.Tanh, "identity": nn.Identity}.get(output)
    if last is None:
        raise ValueError(f"output activation must be 'tanh' or 'identity', got {output!r}")
    layers: list[nn.Module] = []
    sizes = [in_dim, *hidden_sizes]
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [nn.Linear(a, b), nn.ReLU()]
    layers += [nn.Linear(sizes[-1], out_dim), last()]
    return nn.Sequential(*layers)


def actor(obs_dim: int, act_dim: int, hidden_sizes: Sequence[int]) -> nn.Sequential:
    """A deterministic policy ``μ(s) ∈ [-1, 1]^act_dim`` (tanh output)."""
    return mlp(obs_dim, hidden_sizes, act_dim, "tanh")


def critic(obs_dim: int, act_dim: int, hidden_sizes: Sequence[int]) -> nn.Sequential:
    """An action-value network ``Q(s, a)``; its input is ``concat(s, a)`` (see :func:`q_value`)."""
    return mlp(obs_dim + act_dim, hidden_sizes, 1, "identity")


def q_value(net: nn.Module, obs: torch.Tensor, act: torch.Tensor) -> torch.Tensor:
    """``Q(s, a)`` as a ``[batch]`` tensor: the critic applied to ``concat(obs, act)``."""
    return net(torch.cat([obs, act], dim=-1)).squeeze(-1)


def layer_spec(name: str, net: nn.Sequential) -> list[dict[str, str]]:
    """The export description of ``net``: one ``{"weight", "bias", "activation"}`` per Linear."""
    spec: list[dict[str, str]] = []
    modules = list(net)
    for i, m in enumerate(modules):
        if isinstance(m, nn.Linear):
            act = modules[i + 1] if i + 1 < len(modules) else nn.Identity()
            act_name = ACTIVATION_NAMES.get(type(act))
            if act_name is None:
                raise ValueError(f"{name}: layer {i} is followed by unsupported {type(act).__name__}")
            spec.append({"weight": f"{name}.{i}.weight", "bias": f"{name}.{i}.bias", "activation": act_name})
    return spec
