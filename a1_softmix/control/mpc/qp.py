"""Centroidal convex MPC (Di Carlo et al. 2018), sparse QP solved with OSQP.

State x = (roll, pitch, yaw, p (3), ω (3), v (3)): 12 values, world axes, COM of the
whole robot. Input u = ground reaction forces of the 4 feet, world axes (12). Linear
model (small roll/pitch, ω×Iω dropped, inertia rotated by yaw only):

    d(rpy)/dt = Rz(yaw)ᵀ ω,   dp/dt = v,
    dω/dt = I_w⁻¹ Σ r_i × f_i,   dv/dt = Σ f_i / m + g,

with r_i the foot position relative to the COM at each horizon step (stance feet stay
where they are while the COM moves along the reference, which matters at 1.6 m/s).
Its continuous A has A² = 0, so the zero-order-hold discretisation is exact:
A_d = I + A dt, B_d = (I dt + A dt²/2) B, gravity c = (0, 0, -g dt²/2, ..., -g dt).

Sparse form over N steps, z = (x_1..x_N, u_0..u_{N-1}) (N·24 values):
    min ½ zᵀ P z + qᵀ z,  P = diag(L, ..., α, ...) (constant), q = (-L x_ref, 0)
    x_{k+1} - A_d x_k - B_k u_k = c     (equality rows; x_0 moves to the bound)
    friction pyramid |fx|, |fy| ≤ μ fz as four rows per foot and step, and
    fz ∈ [fz_min, fz_max] for stance feet, [0, 0] for swing feet (which forces the
    tangential forces to 0 as well).
The constraint matrix keeps one sparsity pattern; each solve writes only its data
(A_d, B_k) and the vectors q, l, u. The sparse form was measured 2.3× faster than the
condensed one (dense 120×120 P) because OSQP refactorises the KKT matrix whenever
the matrices change, and the sparse KKT factorises far more cheaply. Forces are solved
in units of mg/4 and the dynamics rows are scaled, so OSQP's own (per-update) Ruiz
equilibration can be switched off.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import osqp
import scipy.sparse as sp

NX = 12  # state size
NU = 12  # 4 feet × 3 force components


@dataclass(frozen=True)
class QPConfig:
    """Everything the QP needs that does not change between solves."""

    horizon: int  # steps N
    dt: float  # step length [s]
    mass: float  # [kg]
    inertia: np.ndarray  # (3, 3) body-frame inertia about the COM [kg m²]
    weights: np.ndarray  # (12,) state weights L (rpy, p, ω, v)
    force_weight: float  # α [1/N²]
    friction: float  # μ of the pyramid
    fz_min: float  # [N] normal force of a stance foot, lower bound
    fz_max: float  # [N] upper bound
    eps_abs: float = 1e-3
    eps_rel: float = 1e-3
    max_iter: int = 200
    scaling: int = 0  # OSQP Ruiz passes; redone at every matrix update, and the force
    # unit (below) already balances the problem, so none by default
    check_termination: int = 5  # OSQP checks convergence every this many iterations
    rho: float = 0.1  # OSQP initial ADMM step


def skew(v: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) cross-product matrices [v]× (v × w = [v]× w)."""
    S = np.zeros(v.shape + (3,))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def rot_z(yaw: np.ndarray) -> np.ndarray:
    """(n,) yaw [rad] -> (n, 3, 3) rotation matrices about z."""
    c, s = np.cos(yaw), np.sin(yaw)
    R = np.zeros(np.shape(yaw) + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1] = c, -s, s, c
    R[..., 2, 2] = 1.0
    return R


def constraint_matrix(N: int, mu: float) -> sp.csc_matrix:
    """(N·4·5, N·12) friction pyramid and normal-force rows; constant."""
    foot = np.array(
        [[1, 0, -mu], [1, 0, mu], [0, 1, -mu], [0, 1, mu], [0, 0, 1]], dtype=np.float64
    )
    return sp.csc_matrix(sp.block_diag([foot] * (4 * N)))


def constraint_bounds(
    contact: np.ndarray, cfg: QPConfig, unit: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds for ``constraint_matrix`` rows.

    Args:
        contact: (..., N, 4) bool scheduled stance.
        unit: force unit of the QP variables [N].
    Returns:
        l, u (..., N·4·5).
    """
    c = contact[..., None]
    inf = np.inf
    l = np.where(c, [-inf, 0.0, -inf, 0.0, cfg.fz_min / unit], [-inf, 0.0, -inf, 0.0, 0.0])
    u = np.where(c, [0.0, inf, 0.0, inf, cfg.fz_max / unit], [0.0, inf, 0.0, inf, 0.0])
    shape = contact.shape[:-2] + (-1,)
    return l.reshape(shape), u.reshape(shape)


def _pattern_b() -> np.ndarray:
    """(12, 12) bool: entries of B_d that can be nonzero (rpy and ω rows are dense)."""
    m = np.zeros((NX, NU), bool)
    m[0:3] = m[6:9] = True
    m[3:6] = m[9:12] = np.tile(np.eye(3, dtype=bool), 4)
    return m


def _pattern_a() -> np.ndarray:
    """(12, 12) bool: entries of A_d that can be nonzero."""
    m = np.eye(NX, dtype=bool)
    m[0:3, 6:9] = True
    m[3:6, 9:12] |= np.eye(3, dtype=bool)
    return m


_PA = np.argwhere(_pattern_a())  # (nA, 2) row, col
_PB = np.argwhere(_pattern_b())  # (nB, 2)


def dynamics_matrices(
    yaw: np.ndarray, r: np.ndarray, cfg: QPConfig
) -> tuple[np.ndarray, np.ndarray]:
    """Discrete A_d and B_k of every robot and horizon step.

    Args:
        yaw: (n,) yaw used to rotate the inertia and the Euler-rate map [rad].
        r: (n, N, 4, 3) foot positions relative to the COM, world axes [m].
    Returns:
        A_d (n, 12, 12) and B_d (n, N, 12, 12).
    """
    n, N = r.shape[:2]
    dt, m = cfg.dt, cfg.mass
    Rz = rot_z(yaw)  # (n, 3, 3)
    I_w_inv = Rz @ _inverse(cfg.inertia) @ np.swapaxes(Rz, -1, -2)
    # dω/dt per unit force: I_w⁻¹ [r_i]×, feet side by side -> (n, N, 3, 12).
    Bw = np.einsum("nab,nkfbc->nkafc", I_w_inv, skew(r)).reshape(n, N, 3, NU)
    Bd = np.empty((n, N, NX, NU))
    Bd[:, :, 0:3] = np.einsum("nba,nkbc->nkac", Rz, Bw) * (dt * dt / 2)
    Bd[:, :, 3:6] = _FEET_SUM * (dt * dt / (2 * m))
    Bd[:, :, 6:9] = Bw * dt
    Bd[:, :, 9:12] = _FEET_SUM * (dt / m)
    Ad = np.broadcast_to(_EYE_X, (n, NX, NX)).copy()
    Ad[:, 0:3, 6:9] = np.swapaxes(Rz, -1, -2) * dt
    Ad[:, 3:6, 9:12] = np.eye(3) * dt
    return Ad, Bd


_FEET_SUM = np.tile(np.eye(3), 4)  # (3, 12): sums the four feet's forces
_EYE_X = np.eye(NX)


@lru_cache(maxsize=8)
def _inverse_cached(inertia: tuple) -> np.ndarray:
    return np.linalg.inv(np.array(inertia))


def _inverse(inertia: np.ndarray) -> np.ndarray:
    """Inverse inertia, computed once per distinct matrix."""
    return _inverse_cached(tuple(map(tuple, np.asarray(inertia))))


class SparseMPC:
    """One OSQP problem per robot, set up once; each solve updates Ax, q, l, u in place
    and warm-starts from the previous solution.

    ``build`` is vectorised over robots; ``solve_one`` solves robot ``i``.
    """

    def __init__(self, n: int, cfg: QPConfig, gravity: float = 9.81):
        self.cfg, self.n = cfg, n
        N = cfg.horizon
        self.nx, self.nu = N * NX, N * NU
        self._L = np.tile(cfg.weights, N)  # (N·12,)
        # Forces in units of a quarter of the weight: states and inputs then have
        # similar magnitudes, and OSQP converges in fewer iterations.
        self.unit = cfg.mass * gravity / 4
        # Dynamics rows scaled by 0.1/dt (4 at 25 ms): measured as the balance between
        # force accuracy at OSQP's tolerance (mg within 0.1% from a cold start, 2.5%
        # unscaled) and iterations (25; 35 at 1/dt).
        self.row_scale = 0.1 / cfg.dt
        # Gravity's share of each step's equality bound.
        self._c = np.zeros((N, NX))
        self._c[:, 5] = -0.5 * gravity * cfg.dt**2
        self._c[:, 11] = -gravity * cfg.dt
        self._friction = constraint_matrix(N, cfg.friction).tocoo()
        rows, cols, kinds = self._layout()
        # Tag every entry with its place in our value order; CSC sorting gives the map.
        tags = sp.csc_matrix(
            (np.arange(1, len(rows) + 1, dtype=np.float64), (rows, cols)),
            shape=(self.nx + self._friction.shape[0], self.nx + self.nu),
        )
        tags.sort_indices()
        # Where each of our values sits in the CSC data (fixed pattern, filled per solve).
        where = np.empty(len(rows), np.int64)
        where[tags.data.astype(np.int64) - 1] = np.arange(len(rows))
        self._ax_const = np.zeros(len(rows))
        self._ax_const[where[kinds == 0]] = self.row_scale
        self._ax_const[where[kinds == 3]] = self._friction.data
        self._ax_a = where[kinds == 1]  # (N-1)·nA entries of -A_d, step-major
        self._ax_b = where[kinds == 2]  # N·nB entries of -B_k, step-major
        Ad, Bd = dynamics_matrices(np.zeros(1), np.zeros((1, N, 4, 3)), cfg)
        A0 = sp.csc_matrix((self._ax(Ad, Bd)[0], tags.indices, tags.indptr), shape=tags.shape)
        P = sp.diags(
            np.concatenate([self._L, np.full(self.nu, cfg.force_weight * self.unit**2)])
        ).tocsc()
        l0, u0 = self._bounds(np.zeros((1, NX)), Ad, np.ones((N, 4), bool))
        self.solvers = []
        for _ in range(n):
            s = osqp.OSQP()
            s.setup(
                P, np.zeros(self.nx + self.nu), A0, l0[0], u0[0],
                eps_abs=cfg.eps_abs, eps_rel=cfg.eps_rel, max_iter=cfg.max_iter,
                warm_starting=True, polishing=False, verbose=False,
                check_termination=cfg.check_termination, scaling=cfg.scaling, rho=cfg.rho,
            )
            self.solvers.append(s)

    def _layout(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row, column and kind (0: identity, 1: -A_d, 2: -B_k, 3: friction) of every
        constraint-matrix entry; A_d and B_k entries step-major."""
        N, nx = self.cfg.horizon, self.nx
        k = np.arange(N)
        eye = np.arange(NX)
        rows = [(k[:, None] * NX + eye).ravel(), (k[1:, None] * NX + _PA[:, 0]).ravel(),
                (k[:, None] * NX + _PB[:, 0]).ravel(), nx + self._friction.row]
        cols = [(k[:, None] * NX + eye).ravel(), ((k[1:, None] - 1) * NX + _PA[:, 1]).ravel(),
                (nx + k[:, None] * NU + _PB[:, 1]).ravel(), nx + self._friction.col]
        kinds = np.concatenate([np.full(len(r), i) for i, r in enumerate(rows)])
        return np.concatenate(rows), np.concatenate(cols), kinds

    def _ax(self, Ad: np.ndarray, Bd: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """(n, nnz) constraint-matrix data in CSC order, from A_d (n, 12, 12), B_d (n, N, 12, 12).

        ``out``: a buffer already holding the constant entries (``_ax_const``) per row;
        only the A_d and B_k entries are written.
        """
        n = Bd.shape[0]
        data = np.repeat(self._ax_const[None], n, axis=0) if out is None else out
        k = self.row_scale
        data[:, self._ax_a] = np.tile(-k * Ad[:, _PA[:, 0], _PA[:, 1]], self.cfg.horizon - 1)
        data[:, self._ax_b] = -k * self.unit * Bd[:, :, _PB[:, 0], _PB[:, 1]].reshape(n, -1)
        return data

    def _bounds(
        self, x0: np.ndarray, Ad: np.ndarray, contact: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """l, u (n, rows): dynamics equalities (x_0 folded in), then friction bounds.

        Args:
            x0: (n, 12); Ad: (n, 12, 12); contact: (N, 4) or (n, N, 4) bool.
        """
        n = x0.shape[0]
        b = np.broadcast_to(self._c, (n,) + self._c.shape).copy()
        b[:, 0] += np.einsum("nij,nj->ni", Ad, x0)
        b = b.reshape(n, -1) * self.row_scale
        contact = np.broadcast_to(contact, (n,) + np.shape(contact)[-2:])
        lf, uf = constraint_bounds(contact, self.cfg, self.unit)
        return np.concatenate([b, lf], 1), np.concatenate([b, uf], 1)

    def build(
        self, x0: np.ndarray, x_ref: np.ndarray, r: np.ndarray, contact: np.ndarray
    ) -> dict[str, np.ndarray]:
        """QP data for all robots.

        Args:
            x0: (n, 12) current state; x_ref: (n, N, 12) reference x_1..x_N;
            r: (n, N, 4, 3) foot positions relative to the COM, world axes [m];
            contact: (n, N, 4) bool scheduled stance.
        Returns:
            dict of Ax (n, nnz), q (n, N·24), l and u (n, rows).
        """
        Ad, Bd = dynamics_matrices(x0[:, 2], r, self.cfg)
        n = x0.shape[0]
        if n != self.n:  # not this batch's size: fresh arrays
            q = np.concatenate([-x_ref.reshape(n, -1) * self._L, np.zeros((n, self.nu))], axis=1)
            l, u = self._bounds(x0, Ad, contact)
            return {"Ax": self._ax(Ad, Bd), "q": q, "l": l, "u": u}
        # Preallocated buffers: constants stay, only the changing parts are written.
        buf, nx = self._buffers(), self.nx
        self._ax(Ad, Bd, out=buf["Ax"])
        np.multiply(x_ref.reshape(n, -1), self._neg_L, out=buf["q"][:, :nx])
        b = buf["l"][:, :nx].reshape(n, -1, NX)
        b[:] = self._c_scaled
        b[:, 0] += np.einsum("nij,nj->ni", Ad, x0) * self.row_scale
        buf["u"][:, :nx] = buf["l"][:, :nx]
        c = np.repeat(contact.reshape(n, -1), 5, axis=1)  # (n, N·4·5) per friction row
        np.copyto(buf["l"][:, nx:], np.where(c, self._lf_stance, self._lf_swing))
        np.copyto(buf["u"][:, nx:], np.where(c, self._uf_stance, self._uf_swing))
        return buf

    def _buffers(self) -> dict[str, np.ndarray]:
        """The batch's QP data arrays (made once) and the constants ``build`` uses."""
        if getattr(self, "_buf", None) is None:
            n, N, rows = self.n, self.cfg.horizon, self.nx + self._friction.shape[0]
            self._buf = {
                "Ax": np.repeat(self._ax_const[None], n, axis=0),
                "q": np.zeros((n, self.nx + self.nu)),
                "l": np.zeros((n, rows)), "u": np.zeros((n, rows)),
            }
            self._neg_L = -self._L
            self._c_scaled = self._c * self.row_scale
            one = np.ones((1, 1, 4), bool)
            (self._lf_stance, self._uf_stance) = (v[0, :5] for v in constraint_bounds(one, self.cfg, self.unit))
            (self._lf_swing, self._uf_swing) = (v[0, :5] for v in constraint_bounds(~one, self.cfg, self.unit))
            self._lf_stance, self._uf_stance, self._lf_swing, self._uf_swing = (
                np.tile(v, N * 4) for v in (self._lf_stance, self._uf_stance, self._lf_swing, self._uf_swing)
            )
        return self._buf

    def solve_one(self, i: int, data: dict[str, np.ndarray]) -> tuple[np.ndarray | None, str]:
        """Solve robot ``i``'s QP with ``build``'s data.

        Returns:
            (N, 4, 3) planned forces [N] (None when OSQP found no solution), status.
        """
        s = self.solvers[i]
        try:
            s.update(**{k: v[i] for k, v in data.items()})
            res = s.solve(raise_error=False)
        except ValueError as e:  # OSQP refuses bad data (NaN, l > u)
            return None, f"error: {e}"
        ok = res.info.status_val in (1, 2)  # solved, solved inaccurate
        if not ok or not np.all(np.isfinite(res.x)):
            return None, res.info.status
        return res.x[self.nx:].reshape(self.cfg.horizon, 4, 3) * self.unit, res.info.status
