"""The fixed-epoch problem of [CD18] Eqs. 18-19 as a second-order cone program (clarabel).

With the candidate epochs fixed, the fuel-optimal impulsive problem

    minimise   sum_k |dv_k|
    subject to sum_k B(t_k) dv_k = b,      B(t) = Phi(t_f, t) Gamma(t)          (Eq. 19)

is convex; with the epigraph variables ``s_k >= |dv_k|`` it is an SOCP, solved here through
clarabel's own API. Its Lagrange multiplier ``lambda`` of the dynamics constraint is the
(discrete) primer-vector costate, ``p(t) = B(t)^T lambda`` (in clarabel's sign convention the
equality multiplier is ``z = -dual``, i.e. ``p = -B^T z``).

| quantity | unit                                       |
|----------|--------------------------------------------|
| B        | 1 / (m/s) (ROE per unit impulse)            |
| dv       | m/s, RTN of the chief                      |
| dual     | m/s (so that p = B^T dual is dimensionless) |
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import clarabel
import numpy as np
import scipy.sparse as sp

from ...errors import ConvergenceError, InvalidInputError, UnreachableTargetError
from ...result import fields_json

#: clarabel statuses we accept: ``AlmostSolved`` only after our own residual / gap / cone checks.
SOLVED = ("Solved", "AlmostSolved (verified)")


@dataclass(frozen=True)
class EpochSolution:
    """The fixed-epoch SOCP solution ([CD18] Eqs. 18-19 on given epochs).

    | field        | meaning                                                   | unit      |
    |--------------|-----------------------------------------------------------|-----------|
    | dv           | (K, 3) impulses, one per candidate epoch                   | m/s       |
    | cost         | sum_k |dv_k| (primal objective)                            | m/s       |
    | dual         | (m,) multiplier of the dynamics rows, p_k = B_k^T dual      | m/s       |
    | dual_cost    | dual^T b (the dual objective; <= cost, = at optimum)        | m/s       |
    | residual     | max |sum B_k dv_k - b| over the rows                       | -         |
    | status       | clarabel status string                                     | -         |
    | iterations   | interior-point iterations                                  | -         |
    | solve_time_s | clarabel's own solve time                                  | s         |
    """

    dv: np.ndarray
    cost: float
    dual: np.ndarray
    dual_cost: float
    residual: float
    status: str
    iterations: int
    solve_time_s: float

    @property
    def success(self) -> bool:
        """clarabel solved it (``AlmostSolved`` only after our residual / gap / cone checks)."""
        return self.status in SOLVED

    @property
    def message(self) -> str:
        return (
            f"{self.status}: cost {self.cost:.6g} m/s, dual {self.dual_cost:.6g} m/s, residual "
            f"{self.residual:.3g}, {self.iterations} iterations"
        )

    def to_json(self) -> dict:
        """The fields as JSON types (arrays as lists)."""
        return fields_json(self)


def _scaled(B, b):
    """Row- and magnitude-normalised copies of B (K, m, 3) and b (m,), and the scales."""
    bn = float(np.linalg.norm(b))
    row = np.max(np.abs(B), axis=(0, 2))  # (m,) largest entry of each row
    if np.any(row == 0.0):
        bad = np.flatnonzero(row == 0.0)
        if np.any(np.abs(b[bad]) > 0.0):
            raise UnreachableTargetError(
                f"ROE rows {bad.tolist()} cannot be changed by any impulse at the candidate epochs "
                "(B(t) is zero there) but the target asks for a change; widen the window, add epochs "
                "or drop those rows (rows='in-plane'/'out-of-plane')."
            )
        row = np.where(row == 0.0, 1.0, row)
    Bs = B / row[None, :, None]
    bs = b / row
    vs = float(np.linalg.norm(bs))
    return Bs, bs / vs, row, vs, bn


def solve_fixed_epochs(B, b, *, tol=1e-10, max_iter=200, formulation="primal") -> EpochSolution:
    """Minimum sum of impulse magnitudes that reaches ``b`` with impulses at fixed epochs (Eq. 18-19).

    Parameters
    ----------
    B : array (K, m, d)
        ``Phi(t_f, t_k) Gamma(t_k)`` restricted to the controlled ROE rows (and to d <= 3 impulse
        axes, e.g. d = 1 for tangential-only burns), 1/(m/s).
    b : array (m,)
        The target change of those ROE (dimensionless).
    tol : float
        clarabel feasibility and gap tolerances (on the normalised problem).
    formulation : {"primal", "dual"}
        "primal": variables (s_k, dv_k) with (s_k, dv_k) in SOC(4), K + 3K unknowns, m equality rows.
        "dual": the 6-variable dual  max b^T lam  s.t. |B_k^T lam| <= 1  (K SOC rows); the impulses are
        clarabel's cone multipliers. Same optimum; used in the benchmark.

    Returns an :class:`EpochSolution`. Raises :class:`UnreachableTargetError` if no impulses at these
    epochs reach ``b`` (primal infeasible), :class:`ConvergenceError` (with the partial solution)
    if clarabel stops without solving.
    """

    B = np.asarray(B, dtype=float)
    b = np.asarray(b, dtype=float)
    if B.ndim != 3 or not 1 <= B.shape[2] <= 3 or b.shape != (B.shape[1],):
        raise InvalidInputError(
            f"B must be (K, m, d) with d = 1..3 impulse axes and b (m,), got {B.shape} and {b.shape}"
        )
    if not (np.all(np.isfinite(B)) and np.all(np.isfinite(b))):
        raise InvalidInputError("B or b contains NaN or infinite values")
    K, m, d = B.shape
    if K == 0:
        raise UnreachableTargetError("no candidate epochs: the control window is empty")
    if not np.any(b):
        return EpochSolution(np.zeros((K, d)), 0.0, np.zeros(m), 0.0, 0.0, "Solved", 0, 0.0)
    Bs, bs, row, vs, _ = _scaled(B, b)

    settings = clarabel.DefaultSettings()
    settings.verbose = False
    settings.tol_feas = tol
    settings.tol_gap_abs = tol
    settings.tol_gap_rel = tol
    settings.max_iter = max_iter
    c = d + 1  # cone size

    if formulation == "primal":
        # x = [s_0, dv_0 (d), s_1, dv_1, ...]; rows: m equalities then K SOC(d+1) blocks s = x_block.
        n = c * K
        # column ck: -1 at row m + ck; column ck+j (j=1..d): Bs[k, :, j-1] at rows 0..m-1, -1 at m+ck+j
        data = np.empty((K, c + d * m))
        rows_ = np.empty((K, c + d * m), dtype=np.int64)
        data[:, 0] = -1.0
        rows_[:, 0] = m + c * np.arange(K)
        blk = np.concatenate([np.moveaxis(Bs, 2, 1), -np.ones((K, d, 1))], axis=2)  # (K, d, m+1)
        data[:, 1:] = blk.reshape(K, -1)
        r = np.concatenate(
            [
                np.broadcast_to(np.arange(m), (K, d, m)),
                (m + c * np.arange(K)[:, None] + np.arange(1, c)[None, :])[:, :, None],
            ],
            axis=2,
        )
        rows_[:, 1:] = r.reshape(K, -1)
        indptr = np.concatenate([[0], np.cumsum(np.tile([1] + [m + 1] * d, K))])
        A = sp.csc_matrix((data.ravel(), rows_.ravel(), indptr), shape=(m + c * K, n))
        q = np.zeros(n)
        q[0::c] = 1.0
        rhs = np.concatenate([bs, np.zeros(c * K)])
        cones = [clarabel.ZeroConeT(m)] + [clarabel.SecondOrderConeT(c)] * K
        P = sp.csc_matrix((n, n))
        sol = clarabel.DefaultSolver(P, q, A, rhs, cones, settings).solve()
        x = np.asarray(sol.x)
        z = np.asarray(sol.z)
        dv_s = x.reshape(K, c)[:, 1:]
        lam_s = -z[:m]
    elif formulation == "dual":
        # max bs^T lam  s.t. (1, Bs_k^T lam) in SOC(d+1):  min -bs^T lam, A = [0; -Bs_k^T], rhs = [1; 0]
        # A (c K, m) in CSC straight from Bs: column j holds -Bs[k, j, :] at rows c k + 1 .. c k + d (its
        # nonzeros only, as sp.csc_matrix of the dense matrix keeps them)
        vals = -np.moveaxis(Bs, 1, 0).reshape(m, K * d)  # (m, K d): column j, epochs in order
        rows_ = np.broadcast_to((c * np.arange(K)[:, None] + np.arange(1, c)).ravel(), (m, K * d))
        nz = vals != 0.0
        indptr = np.concatenate([[0], np.cumsum(np.count_nonzero(nz, axis=1))])
        A = sp.csc_matrix((vals[nz], rows_[nz], indptr), shape=(c * K, m))
        rhs = np.tile([1.0] + [0.0] * d, K)
        cones = [clarabel.SecondOrderConeT(c)] * K
        P = sp.csc_matrix((m, m))
        sol = clarabel.DefaultSolver(P, -bs, A, rhs, cones, settings).solve()
        lam_s = np.asarray(sol.x)
        z = np.asarray(sol.z).reshape(K, c)
        # stationarity: -bs + A^T z = 0  ->  sum_k Bs_k (-z_k[1:]) = bs, so dv_k = -z_k[1:]
        dv_s = -z[:, 1:]
    else:
        raise InvalidInputError(f"unknown formulation {formulation!r}; use 'primal' or 'dual'")

    status = str(sol.status)
    # undo the scaling: Bs = B / row, bs = b / (row vs)  ->  dv = dv_s * vs, lam = lam_s / row
    dv = dv_s * vs
    lam = lam_s / row  # p = Bs^T lam_s = B^T (lam_s / row)
    cost = float(np.sum(np.linalg.norm(dv, axis=1)))
    res = float(np.max(np.abs(np.einsum("kij,kj->i", B, dv) - b)))
    out = EpochSolution(
        dv=dv,
        cost=cost,
        dual=lam,
        dual_cost=float(lam @ b),
        residual=res,
        status=status,
        iterations=int(sol.iterations),
        solve_time_s=float(sol.solve_time),
    )
    if status in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
        raise UnreachableTargetError(
            f"no impulses at these {K} epochs reach the target (clarabel: {status}); the target change "
            "needs directions B(t) does not span: add epochs, lengthen the window, or restrict rows."
        )
    # clarabel's "AlmostSolved" (reduced tolerances) is accepted only when our own checks hold:
    # dynamics residual and primal-dual gap, with the multiplier inside the cone on these epochs
    if status == "AlmostSolved":
        pmax = float(np.max(np.linalg.norm(np.einsum("kij,i->kj", B, lam), axis=1)))
        if (
            res <= 1e-8 * float(np.max(np.abs(b)))
            and pmax <= 1 + 1e-6
            and abs(cost - out.dual_cost) <= 1e-6 * cost
        ):
            return replace(out, status="AlmostSolved (verified)")
    if status != "Solved":
        raise ConvergenceError(
            f"clarabel stopped with status {status} after {out.iterations} iterations (residual "
            f"{res:.3g}); try a coarser grid or a looser tol",
            result=out,
        )
    return out
