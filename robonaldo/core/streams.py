"""Per-world random streams: every draw of a world (its reset samplers, domain randomization, pushes, observation
noise) comes from its own counter-based stream, splitmix64 of (seed, world, the world's draw count, element), so
one world's reset or NaN never changes another world's draws, and a world's draws do not depend on how many worlds
there are. Batched torch integer ops on the env's device; no Python loop over worlds.

``GeneratorStream`` gives the same three draws (``rand``, ``randint``, ``choice``) from a plain
``torch.Generator``, for the motion library used on its own.
"""

from __future__ import annotations

import contextlib
import math
from typing import Iterator, Optional

import torch
from torch import Tensor

_GOLDEN = 0x9E3779B97F4A7C15 - 2**64   # splitmix64's constants, as signed int64
_MIX1 = 0xBF58476D1CE4E5B9 - 2**64
_MIX2 = 0x94D049BB133111EB - 2**64


def _shr(z: Tensor, s: int) -> Tensor:
    """Logical right shift of int64 (torch's ``>>`` is arithmetic)."""
    return (z >> s) & ((1 << (64 - s)) - 1)


def _mix(z: Tensor) -> Tensor:
    """splitmix64's finalizer (a bijection of 64-bit words; int64 products wrap)."""
    z = (z ^ _shr(z, 30)) * _MIX1
    z = (z ^ _shr(z, 27)) * _MIX2
    return z ^ _shr(z, 31)


def _choice(probs: Tensor, u: Tensor) -> Tensor:
    """Indices drawn from unnormalized ``probs`` by inverse CDF of uniforms ``u``."""
    cdf = probs.cumsum(0)
    return torch.searchsorted(cdf, u * cdf[-1], right=True).clamp(max=probs.numel() - 1)


class WorldStreams:
    """The random streams of ``num_envs`` worlds. A draw of shape [n, ...] is for the worlds of the innermost
    ``worlds(ids)`` (n = len(ids)), else for all worlds; ``where`` (a bool mask over those) says which of them
    consume it (the others' values are unused and their streams do not advance)."""

    def __init__(self, num_envs: int, seed: int, device: torch.device | str):
        self.num_envs, self.device = num_envs, torch.device(device)
        self.all_ids = torch.arange(num_envs, device=self.device)
        self.counter = torch.zeros(num_envs, dtype=torch.long, device=self.device)
        self._active: list[Tensor] = []
        self._offsets: dict[int, Tensor] = {}
        self.reseed(seed)

    def reseed(self, seed: int) -> None:
        """Restart every world's stream from ``seed`` (evaluation batches: the same episodes on any run)."""
        self.seed = int(seed)
        key = _mix(torch.tensor(self.seed, dtype=torch.long, device=self.device) + _GOLDEN)
        self._base = _mix(key + (self.all_ids + 1) * _GOLDEN)
        self.counter.zero_()

    @contextlib.contextmanager
    def worlds(self, ids: Tensor) -> Iterator[None]:
        self._active.append(ids)
        try:
            yield
        finally:
            self._active.pop()

    def rand(self, shape, where: Optional[Tensor] = None) -> Tensor:
        """U[0, 1) float32 of ``shape`` (shape[0]: the drawing worlds)."""
        shape = tuple(shape)
        ids = self._active[-1] if self._active else None   # None: every world (the per-step draws), no gather
        n = self.num_envs if ids is None else ids.numel()
        if shape[0] != n:
            raise ValueError(f"a draw of shape {shape} for {n} worlds: its first axis must be the worlds")
        base, counter = (self._base, self.counter) if ids is None else (self._base[ids], self.counter[ids])
        state = _mix(base + (counter + 1) * _MIX1)
        u = _shr(_mix(state[:, None] + self._elements(math.prod(shape[1:]))[None]), 40).to(torch.float32) * 2.0**-24
        step = 1 if where is None else where.long()
        if ids is None:
            self.counter += step
        else:
            self.counter[ids] += step
        return u.view(shape)

    def _elements(self, k: int) -> Tensor:
        """The per-element offsets of a draw of ``k`` values per world (made once per k)."""
        if k not in self._offsets:
            self._offsets[k] = torch.arange(1, k + 1, dtype=torch.long, device=self.device) * _GOLDEN
        return self._offsets[k]

    def randint(self, low: int, high: int, shape, where: Optional[Tensor] = None) -> Tensor:
        """Integers uniform in [low, high)."""
        return (low + (self.rand(shape, where) * (high - low)).long()).clamp(max=high - 1)

    def choice(self, probs: Tensor, n: int, where: Optional[Tensor] = None) -> Tensor:
        """n indices drawn with replacement from unnormalized ``probs`` (as torch.multinomial)."""
        return _choice(probs, self.rand((n,), where))


class GeneratorStream:
    """``rand``, ``randint`` and ``choice`` from one ``torch.Generator`` (``where`` is ignored)."""

    def __init__(self, generator: Optional[torch.Generator] = None, device: torch.device | str = "cpu"):
        self.generator, self.device = generator, device

    def rand(self, shape, where: Optional[Tensor] = None) -> Tensor:
        return torch.rand(tuple(shape), generator=self.generator, device=self.device)

    def randint(self, low: int, high: int, shape, where: Optional[Tensor] = None) -> Tensor:
        return torch.randint(low, high, tuple(shape), generator=self.generator, device=self.device)

    def choice(self, probs: Tensor, n: int, where: Optional[Tensor] = None) -> Tensor:
        return torch.multinomial(probs, n, replacement=True, generator=self.generator)


def as_stream(source, device: torch.device | str = "cpu"):
    """A ``WorldStreams``/``GeneratorStream`` as it is; a ``torch.Generator`` (or None) wrapped."""
    return source if hasattr(source, "randint") else GeneratorStream(source, device)
