"""optimal.polish: Newton on the continuous-time optimality conditions, and its divergence stop."""

import sys
from pathlib import Path

import numpy as np

import relorb.impulsive.optimal.polish as polish
from relorb.impulsive import plan_reconfiguration

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from test_auto import _random_reconfiguration  # noqa: E402  (the seeded generator of the auto tests)


def _case_13():
    rng = np.random.default_rng(99)
    for j in range(14):
        r = _random_reconfiguration(rng, bool(j % 2))
    return r  # eccentric (e = 0.14), all rows: auto's first polish start is outside Newton's basin


def test_newton_stops_when_it_diverges_and_auto_still_certifies(monkeypatch):
    starts = []
    real = polish._newton

    def recording(response, rows, b, lam, tau, c, **kw):
        out = real(response, rows, b, lam, tau, c, **kw)
        starts.append(((response, rows, b, lam, tau, c), out[3]))
        return out

    monkeypatch.setattr(polish, "_newton", recording)
    plan = plan_reconfiguration(_case_13(), scheme="auto")
    assert plan.success and plan.info["scheme_used"] == "optimal"
    (args, converged), *rest = starts
    assert not converged and any(ok for _, ok in rest)  # the first start fails, another one is certified

    # the failing start: its scaled residual jumps from 0.17 to ~2e3 at the first step, so Newton stops
    # after 2 evaluations of B instead of wandering for all MAX_NEWTON iterations
    response = args[0]
    calls = []
    matrix = response.matrix

    def counting(t):
        calls.append(1)
        return matrix(t)

    object.__setattr__(response, "matrix", counting)
    try:
        assert not real(*args)[3]
        n_stopped = len(calls)
        calls.clear()
        monkeypatch.setattr(polish, "DIVERGENCE_FACTOR", np.inf)
        assert not real(*args)[3]
        n_full = len(calls)
    finally:
        object.__delattr__(response, "matrix")
    assert n_stopped <= 3 and n_full == polish.MAX_NEWTON + 1
