"""Centroidal convex MPC (Di Carlo et al. 2018), condensed and solved with OSQP.

State x = (roll, pitch, yaw, p (3), ω (3), v (3)): 12 values, world axes, COM of the
whole robot. Input u = ground reaction forces of the 4 feet, world axes (12). Linear
model (small roll/pitch, ω×Iω dropped, inertia rotated by yaw only):

    d(rpy)/dt = Rz(yaw)ᵀ ω,   dp/dt = v,
    dω/dt = I_w⁻¹ Σ r_i × f_i,   dv/dt = Σ f_i / m + g,

with r_i the foot position relative to the COM at each horizon step (stance feet stay
where they are while the COM moves along the reference, which matters at 1.6 m/s).
Its continuous A has A² = 0, so the zero-order-hold discretisation is exact:
A_d = I + A dt, B_d = (I dt + A dt²/2) B.

Condensed over N steps: X = Φ x0 + C + Γ U with Γ[k, j] = (I + (k-j) A dt) B_j for
j ≤ k. Cost (X - X_ref)ᵀ L (X - X_ref) + α |U|² gives P = Γᵀ L Γ + α I (dense,
upper triangle kept) and q = Γᵀ L (Φ x0 + C - X_ref). Constraints per foot and step
(fixed matrix; only bounds change): friction pyramid |fx|, |fy| ≤ μ fz written as four
rows, and fz ∈ [fz_min, fz_max] for stance feet, fz ∈ [0, 0] for swing feet (which
forces the tangential forces to 0 too).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

NX = 12  # state size
NU = 12  # 4 feet × 3 force components
_ROWS_PER_FOOT = 5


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


def skew(v: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 3, 3) cross-product matrices [v]× (v × w = [v]× w)."""
    z = np.zeros_like(v[..., 0])
    x, y, w = v[..., 0], v[..., 1], v[..., 2]
    return np.stack(
        [np.stack([z, -w, y], -1), np.stack([w, z, -x], -1), np.stack([-y, x, z], -1)], -2
    )


def rot_z(yaw: np.ndarray) -> np.ndarray:
    """(n,) yaw [rad] -> (n, 3, 3) rotation matrices about z."""
    c, s = np.cos(yaw), np.sin(yaw)
    o, z = np.ones_like(yaw), np.zeros_like(yaw)
    return np.stack([np.stack([c, -s, z], -1), np.stack([s, c, z], -1), np.stack([z, z, o], -1)], -2)


def input_matrices(r: np.ndarray, yaw: np.ndarray, cfg: QPConfig) -> tuple[np.ndarray, np.ndarray]:
    """Discrete input matrices B_j and A·B_j of every horizon step.

    Args:
        r: (n, N, 4, 3) foot positions relative to the COM, world axes [m].
        yaw: (n,) yaw used to rotate the inertia and the Euler-rate map [rad].
    Returns:
        B_d (n, N, 12, 12) and dt·A·B_d (n, N, 12, 12).
    """
    n, N = r.shape[:2]
    Rz = rot_z(yaw)  # (n, 3, 3)
    I_w_inv = Rz @ np.linalg.inv(cfg.inertia) @ np.swapaxes(Rz, -1, -2)  # (n, 3, 3)
    Bc = np.zeros((n, N, NX, NU))
    # ω rows: I_w⁻¹ [r_i]× per foot; v rows: I/m per foot.
    Bc[:, :, 6:9, :] = (
        np.einsum("nab,nkfbc->nkafc", I_w_inv, skew(r)).reshape(n, N, 3, NU)
    )
    Bc[:, :, 9:12, :] = np.tile(np.eye(3) / cfg.mass, 4)
    AB = _apply_a(Bc, Rz)  # continuous A times Bc
    dt = cfg.dt
    Bd = Bc * dt + AB * (dt * dt / 2)  # exact ZOH because A² = 0
    return Bd, _apply_a(Bd, Rz) * dt


def _apply_a(M: np.ndarray, Rz: np.ndarray) -> np.ndarray:
    """Continuous A @ M for M (n, N, 12, k): rpy rows get Rzᵀ ω rows, p rows get v rows."""
    out = np.zeros_like(M)
    out[:, :, 0:3] = np.einsum("nba,nkbc->nkac", Rz, M[:, :, 6:9])
    out[:, :, 3:6] = M[:, :, 9:12]
    return out


def free_response(x0: np.ndarray, N: int, cfg: QPConfig, gravity: float) -> np.ndarray:
    """Predicted states with zero force, Φ x0 + C.

    Args:
        x0: (n, 12) current state.
    Returns:
        (n, N, 12) states x_1..x_N.
    """
    yaw = x0[:, 2]
    Rz = rot_z(yaw)
    k = np.arange(1, N + 1)[None, :, None] * cfg.dt  # (1, N, 1) elapsed time [s]
    x = np.repeat(x0[:, None, :], N, axis=1)
    x[:, :, 0:3] += np.einsum("nba,nb->na", Rz, x0[:, 6:9])[:, None, :] * k
    x[:, :, 3:6] += x0[:, None, 9:12] * k
    x[:, :, 5] -= 0.5 * gravity * k[..., 0] ** 2
    x[:, :, 11] -= gravity * k[..., 0]
    return x


def condensed_gamma(Bd: np.ndarray, dtAB: np.ndarray) -> np.ndarray:
    """Γ (n, N·12, N·12): Γ[k, j] = B_j + (k-j) dt A B_j for j ≤ k, else 0."""
    n, N = Bd.shape[:2]
    lag = np.arange(N)[:, None] - np.arange(N)[None, :]  # (k, j)
    mask = (lag >= 0).astype(np.float64)
    G = mask[None, :, :, None, None] * (
        Bd[:, None] + lag[None, :, :, None, None] * dtAB[:, None]
    )  # (n, k, j, 12, 12)
    return G.transpose(0, 1, 3, 2, 4).reshape(n, N * NX, N * NU)


def constraint_matrix(N: int, mu: float) -> sp.csc_matrix:
    """(N·4·5, N·12) friction pyramid and normal-force rows; constant."""
    foot = np.array(
        [[1, 0, -mu], [1, 0, mu], [0, 1, -mu], [0, 1, mu], [0, 0, 1]], dtype=np.float64
    )
    return sp.csc_matrix(sp.block_diag([foot] * (4 * N)))


def constraint_bounds(contact: np.ndarray, cfg: QPConfig) -> tuple[np.ndarray, np.ndarray]:
    """Bounds for ``constraint_matrix`` rows.

    Args:
        contact: (N, 4) bool scheduled stance.
    Returns:
        l, u (N·4·5,).
    """
    c = contact.astype(np.float64).reshape(-1)  # (N·4,)
    inf = np.full_like(c, np.inf)
    zero = np.zeros_like(c)
    l = np.stack([-inf, zero, -inf, zero, cfg.fz_min * c], -1).reshape(-1)
    u = np.stack([zero, inf, zero, inf, cfg.fz_max * c], -1).reshape(-1)
    return l, u


class CondensedMPC:
    """One OSQP problem per robot, set up once; each solve updates P, q, l, u in place.

    ``build`` is vectorised over robots; ``solve_one`` solves robot ``i``.
    """

    def __init__(self, n: int, cfg: QPConfig, gravity: float = 9.81):
        self.cfg, self.n, self.gravity = cfg, n, gravity
        N = cfg.horizon
        nv = N * NU
        self.sqrt_L = np.sqrt(np.tile(cfg.weights, N))  # (N·12,)
        # Upper triangle of a dense (nv, nv) matrix in CSC order: the fixed P pattern.
        cols = np.concatenate([np.full(j + 1, j) for j in range(nv)])
        rows = np.concatenate([np.arange(j + 1) for j in range(nv)])
        self._triu = (rows, cols)
        P0 = sp.csc_matrix((np.ones(len(rows)), (rows, cols)), shape=(nv, nv))
        assert np.array_equal(P0.indices, rows)  # CSC data order == our order
        self.A = constraint_matrix(N, cfg.friction)
        l0, u0 = constraint_bounds(np.ones((N, 4), bool), cfg)
        self.solvers = []
        for _ in range(n):
            s = osqp.OSQP()
            s.setup(
                P0, np.zeros(nv), self.A, l0, u0,
                eps_abs=cfg.eps_abs, eps_rel=cfg.eps_rel, max_iter=cfg.max_iter,
                warm_starting=True, polishing=False, verbose=False,
                adaptive_rho=True, check_termination=10,
            )
            self.solvers.append(s)

    def build(
        self, x0: np.ndarray, x_ref: np.ndarray, r: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Cost data for all robots.

        Args:
            x0: (n, 12) current state; x_ref: (n, N, 12) reference x_1..x_N;
            r: (n, N, 4, 3) foot positions relative to the COM, world axes [m].
        Returns:
            Px (n, nnz) upper-triangle data of P, q (n, N·12).
        """
        cfg = self.cfg
        Bd, dtAB = input_matrices(r, x0[:, 2], cfg)
        G = condensed_gamma(Bd, dtAB) * self.sqrt_L[None, :, None]  # L^½ Γ
        P = np.swapaxes(G, 1, 2) @ G
        P[:, np.arange(P.shape[1]), np.arange(P.shape[1])] += cfg.force_weight
        err = (free_response(x0, cfg.horizon, cfg, self.gravity) - x_ref).reshape(self.n, -1)
        q = np.einsum("nij,ni->nj", G, err * self.sqrt_L)
        return P[:, self._triu[0], self._triu[1]], q

    def solve_one(
        self, i: int, Px: np.ndarray, q: np.ndarray, contact: np.ndarray
    ) -> tuple[np.ndarray | None, str]:
        """Solve robot ``i``'s QP.

        Args:
            Px: (nnz,) and q: (N·12,) from ``build``; contact: (N, 4) bool.
        Returns:
            (N, 4, 3) forces [N] (None when OSQP found no solution) and the status.
        """
        l, u = constraint_bounds(contact, self.cfg)
        s = self.solvers[i]
        try:
            s.update(Px=Px, q=q, l=l, u=u)
            res = s.solve(raise_error=False)
        except ValueError as e:  # bad data (NaN, l > u) is refused by OSQP
            return None, f"error: {e}"
        status = res.info.status
        ok = res.info.status_val in (1, 2)  # solved, solved inaccurate
        if not ok or not np.all(np.isfinite(res.x)):
            return None, status
        return res.x.reshape(self.cfg.horizon, 4, 3).copy(), status
