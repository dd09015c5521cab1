"""A weight-conditioned policy: one network for every workload weight, and its per-weight policies.

Trained with ``weight_range=(lo, hi)`` (:func:`regret_search_env.training.sb3.train`), every
training episode draws its workload weight ``lambda`` uniformly in ``[lo, hi]``, rewards its
robots ``found - lambda * services`` and shows the policy one more observation entry,
:data:`~regret_search_env.training.slots.WEIGHT_FIELD`, ``x = (lambda - lo) / (hi - lo)``.
The policy so trained reads 17 entries where the environment gives 16: its ``metadata.json``
records the extra entry in its observation layout and the range under ``conditioned``
(:func:`conditioned_metadata`), so :meth:`~regret_search_env.agents.learned.LearnedAgent.load`
refuses to play it in the environment (the layouts differ) instead of guessing a weight.

:func:`fold_weight` writes the policy of one weight: the first layer computes ``W obs + w x
+ b`` with ``w`` the weight entry's column, so with the entry fixed at ``x`` it is the layer
``W obs + (b + w x)`` on the environment's observation. The folded policy is an ordinary one
in the safe format (the environment's layout, the trade-off ``found - lambda * services`` of
that weight recorded as its ``workload_weight``, the conditioned policy's range and digest
under ``conditioned``), loaded and benchmarked as ``learned:PATH`` like any other. It acts
exactly as the conditioned network with that weight in its input, up to float32 rounding of
the folded bias.

Kept free of torch and Stable-Baselines3 (numpy and the policy format only).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from regret_search_env._validation import check_real, fail
from regret_search_env.agents.learned import (
    policy_digest,
    read_metadata,
    read_policy,
    write_policy,
)
from regret_search_env.training.slots import WEIGHT_FIELD, check_range, weight_input

__all__ = ["conditioned_metadata", "conditioned_range", "fold_weight"]


def conditioned_metadata(meta: dict[str, Any], weight_range: tuple[float, float]) -> None:
    """Record in ``meta`` (a policy's metadata) that it reads the weight entry, in place.

    The observation layout gets :data:`~regret_search_env.training.slots.WEIGHT_FIELD`
    appended (name, bounds, shape); ``conditioned`` holds the entry's name, index, range and
    formula; ``training_signal`` says the weight was drawn per episode.
    """
    lo, hi = check_range(weight_range)
    obs = meta["observation"]
    index = len(obs["fields"])
    obs["fields"] = [*obs["fields"], WEIGHT_FIELD[0]]
    obs["shape"] = [index + 1]
    obs["low"] = [*obs["low"], float(WEIGHT_FIELD[1])]
    obs["high"] = [*obs["high"], float(WEIGHT_FIELD[2])]
    meta["workload_weight"] = None
    meta["conditioned"] = {
        "field": WEIGHT_FIELD[0],
        "index": index,
        "range": [lo, hi],
        "input": "(lambda - lo) / (hi - lo)",
    }
    meta["training_signal"] = (
        f"found - lambda * services, lambda drawn per episode uniformly in [{lo:g}, {hi:g}]"
    )


def conditioned_range(path: str | Path) -> tuple[float, float]:
    """The weight range of the weight-conditioned policy at ``path`` (else a ``ValueError``)."""
    meta = read_metadata(path)
    spec = meta.get("conditioned")
    if not isinstance(spec, dict) or "range" not in spec or "folded_at" in spec:
        raise fail("path", str(path), "a weight-conditioned policy (trained with weight_range)")
    return check_range(spec["range"])


def fold_weight(
    path: str | Path, weight: float, out: str | Path, *, extrapolate: bool = False
) -> Path:
    """Write into ``out`` the policy of the conditioned policy at ``path`` for ``weight``.

    Args:
        path: A weight-conditioned policy (its directory: ``policy.npz``,
            ``metadata.json`` with ``conditioned``).
        weight: The workload weight ``lambda``, inside the training range (see
            ``extrapolate``).
        out: The directory of the folded policy (``policy.npz``, ``metadata.json``; others
            in it are left alone).
        extrapolate: Allow a weight outside the training range (the network never saw one).

    Returns:
        ``out``. Its metadata is the conditioned policy's with the environment's observation
        layout, ``workload_weight = weight``, that weight's ``training_signal`` and, under
        ``conditioned``, the range, ``folded_at`` and the source's ``policy_digest``.
    """
    meta = read_metadata(path)
    lo, hi = conditioned_range(path)
    spec = meta["conditioned"]
    low, high = (0.0, 1e6) if extrapolate else (lo, hi)
    weight = float(check_real("weight", weight, low=low, high=high))
    index = int(spec["index"])
    net = read_policy(path, meta)
    layers_spec = meta["network"]["layers"]
    if net.n_inputs != index + 1:
        raise fail(
            f"{path}: network.layers[0].inputs", net.n_inputs, f"{index + 1} (the weight entry)"
        )
    x = float(weight_input(weight, (lo, hi)))
    first_w, first_b = net.weights[0], net.biases[0]
    keep = [i for i in range(net.n_inputs) if i != index]
    layers = [(first_w[:, keep], first_b + first_w[:, index] * x, layers_spec[0]["activation"])]
    for i in range(1, len(net.weights)):
        layers.append((net.weights[i], net.biases[i], layers_spec[i]["activation"]))
    folded = {k: v for k, v in meta.items() if k not in ("format", "network")}
    obs = dict(meta["observation"])
    for key in ("fields", "low", "high"):
        obs[key] = [v for i, v in enumerate(obs[key]) if i != index]
    obs["shape"] = [index]
    folded["observation"] = obs
    folded["workload_weight"] = weight
    folded["training_signal"] = f"found - {weight:g} * services"
    folded["conditioned"] = {
        **spec,
        "folded_at": weight,
        "source_digest": policy_digest(path),
    }
    source = f"{meta['network'].get('source', 'a policy')}; workload weight {weight:g} folded in"
    return write_policy(out, layers, meta["network"]["output"], folded, source=source)
