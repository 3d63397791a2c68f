"""Per-world random streams (robonaldo/core/streams.py): uniform, independent of the other worlds, reproducible."""

import pytest
import torch

from robonaldo.core.streams import GeneratorStream, WorldStreams, as_stream


def test_draws_are_uniform_in_0_1_and_reproducible():
    a, b = WorldStreams(64, 3, "cpu"), WorldStreams(64, 3, "cpu")
    u = torch.cat([a.rand((64, 50)) for _ in range(10)])
    assert torch.equal(u, torch.cat([b.rand((64, 50)) for _ in range(10)]))
    assert 0.0 <= u.min() and u.max() < 1.0
    assert abs(u.mean().item() - 0.5) < 0.01 and abs(u.var().item() - 1 / 12) < 0.003
    hist = torch.histc(u, bins=10, min=0.0, max=1.0) / u.numel()
    assert (hist - 0.1).abs().max() < 0.01
    assert not torch.equal(WorldStreams(64, 4, "cpu").rand((64, 50)), WorldStreams(64, 3, "cpu").rand((64, 50)))


def test_a_worlds_stream_advances_only_with_its_own_draws():
    ref, other = WorldStreams(8, 0, "cpu"), WorldStreams(8, 0, "cpu")
    with other.worlds(torch.tensor([2, 5])):   # a reset of worlds 2 and 5 only
        other.rand((2, 7))
    a, b = ref.rand((8, 3)), other.rand((8, 3))
    keep = torch.tensor([0, 1, 3, 4, 6, 7])
    assert torch.equal(a[keep], b[keep]) and not torch.equal(a[2], b[2])
    due = torch.tensor([True, False] * 4)      # a masked draw advances the due worlds only
    ref.rand((8, 1), where=due)
    assert torch.equal(ref.counter, torch.tensor([2, 1] * 4))
    ref.reseed(0)
    assert int(ref.counter.sum()) == 0


def test_integer_and_weighted_draws():
    s = WorldStreams(20_000, 1, "cpu")
    k = s.randint(-3, 4, (20_000,))
    assert k.min() == -3 and k.max() == 3 and abs((k == 0).float().mean().item() - 1 / 7) < 0.01
    p = torch.tensor([0.0, 1.0, 3.0])
    c = s.choice(p, 20_000)
    assert (c != 0).all() and abs((c == 2).float().mean().item() - 0.75) < 0.01
    with pytest.raises(ValueError, match="first axis must be the worlds"):
        s.rand((5, 2))


def test_a_generator_is_wrapped():
    g = GeneratorStream(torch.Generator().manual_seed(0))
    assert as_stream(g) is g and isinstance(as_stream(None), GeneratorStream)
    assert as_stream(torch.Generator().manual_seed(0)).rand((4,)).shape == (4,)
