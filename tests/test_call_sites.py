"""Call sites that look a kernel's function up once per key (:mod:`tailload.native.calls`).

A :class:`~tailload.native.calls.CallSite` trusts its caller's key to determine the types
of the arguments (:func:`tailload.native.ahead.describe`): an export built ahead of time
reads its arguments as the types it was built for. Here every call site is called with
times made every way a user can make them (lists, other dtypes, read-only, strided,
unaligned, byte-swapped, a single sample) and with every kind of case, and on every call
the arguments' own description must be the one first seen under that key.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest

from tailload import Body, Segment, Tail, WaypointTrajectory
from tailload.model import loading
from tailload.native import ahead
from tailload.native.calls import CallSite
from tailload.sweeps.metrics import case_metrics, prepare_case, prepared_metrics
from test_sweep_kernel import random_case


@pytest.fixture
def described(monkeypatch):
    """Every call of every call site checked: the key's first description is the call's."""
    seen: dict[tuple[int, object], str] = {}
    sites: set[int] = set()
    original = CallSite.__call__

    def checked(self, kernel, key, *args):
        description = ahead.describe_arguments(args)
        assert description is not None, key
        first = seen.setdefault((id(self), key), description)
        assert first == description, (key, first, description)
        sites.add(id(self))
        return original(self, kernel, key, *args)

    monkeypatch.setattr(CallSite, "__call__", checked)
    return sites


def _times(duration: float) -> list[object]:
    """The same few times made every way a caller can make them."""
    base = np.linspace(0.0, duration, 7)
    read_only = base.copy()
    read_only.setflags(write=False)
    raw = np.zeros(8 * 7 + 1, dtype=np.uint8)
    unaligned = np.frombuffer(raw.data, dtype=np.float64, count=7, offset=1)
    unaligned = unaligned.copy() if unaligned.flags.aligned else unaligned
    wide = np.zeros(14)
    wide[::2] = base
    return [
        base,
        base.tolist(),
        base.astype(np.float32),
        base.astype(">f8"),
        read_only,
        wide[::2],
        np.asfortranarray(base),
        unaligned,
        base[2:3],
        base[:1].reshape(()),
        np.array([0.1]),
    ]


def _tails() -> list[Tail]:
    return [
        Tail.uniform(length=0.5, mass=2.25),
        Tail(
            segments=(Segment(length=0.2, mass=1.2), Segment(length=0.3, mass=0.6)),
            bodies=(Body(s=0.5, mass=0.2),),
        ),
    ]


def test_base_loading_call_site_keys_determine_the_types(described):
    for tail in _tails():
        n = len(tail.segments)
        traj = WaypointTrajectory.from_beta(
            durations=[0.4, 0.6], beta=[[0.0, 3.0, -2.0]] * n, gamma=[[0.5, 0.0, 1.0]] * n
        )
        for t in _times(traj.duration):
            ref = loading.base_loading(tail, traj, np.array(t, dtype=float, ndmin=1))
            got = loading.base_loading(tail, traj, t)
            np.testing.assert_array_equal(got.total.force, ref.total.force)
            np.testing.assert_array_equal(got.inertia.moment, ref.inertia.moment)
            loading.internal_loading(tail, traj, t, s=[0.0, 0.1, tail.length])
    assert len(described) >= (1 if loading._kernel_module().compiled() else 0)


def test_sweep_call_sites_keys_determine_the_types(described):
    """Cases as built (read-only waypoints) and as a worker receives them (unpickled)."""
    rng = np.random.default_rng(7)
    for k in range(12):
        case = random_case(rng, 1 + k % 3, "paper" if k % 2 else "strong")
        received = pickle.loads(pickle.dumps(case))
        flags = {c.trajectory.waypoints.flags.writeable for c in (case, received)}
        assert flags == {False, True}
        metrics = case_metrics(case, series=bool(k % 2))
        prepared = prepare_case(received)
        again = prepared_metrics(prepared, series=bool(k % 2))
        np.testing.assert_array_equal(metrics.values, again.values)
    if loading._kernel_module().compiled():
        assert len(described) == 3  # the joints' layout, their loading loop and the metrics


def test_a_call_site_looks_up_once_per_key_and_kernel(monkeypatch):
    looked_up: list[str] = []

    def kernel(tag):
        def f(x):
            return (tag, x)

        return f

    site = CallSite()
    a, b = kernel("a"), kernel("b")
    real = ahead.resolve

    def counting(k, args):
        looked_up.append(k(None)[0])
        return real(k, args)

    with monkeypatch.context() as m:
        m.setattr(ahead, "resolve", counting)
        assert site(a, 1, "x") == ("a", "x")
        assert site(a, 1, "y") == ("a", "y")
        assert site(b, 1, "z") == ("b", "z")  # another kernel under the same key
        assert site(b, 2, "w") == ("b", "w")
    assert looked_up == ["a", "b", "b"]
    for key in range(CallSite.MAX_KEYS + 5):  # forgotten beyond the bound, still right
        assert site(a, ("k", key), key) == ("a", key)
    assert len(site._by_key) <= CallSite.MAX_KEYS
