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
the matrices change, and the sparse KKT factorises far more cheaply.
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
    I_w_inv = Rz @ np.linalg.inv(cfg.inertia) @ np.swapaxes(Rz, -1, -2)
    # dω/dt per unit force: I_w⁻¹ [r_i]×, feet side by side -> (n, N, 3, 12).
    Bw = np.einsum("nab,nkfbc->nkafc", I_w_inv, skew(r)).reshape(n, N, 3, NU)
    Bd = np.zeros((n, N, NX, NU))
    Bd[:, :, 0:3] = np.einsum("nba,nkbc->nkac", Rz, Bw) * (dt * dt / 2)
    Bd[:, :, 3:6] = np.tile(np.eye(3), 4) * (dt * dt / (2 * m))
    Bd[:, :, 6:9] = Bw * dt
    Bd[:, :, 9:12] = np.tile(np.eye(3), 4) * (dt / m)
    Ad = np.tile(np.eye(NX), (n, 1, 1))
    Ad[:, 0:3, 6:9] = np.swapaxes(Rz, -1, -2) * dt
    Ad[:, 3:6, 9:12] = np.eye(3) * dt
    return Ad, Bd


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
        # Gravity's share of each step's equality bound.
        self._c = np.zeros((N, NX))
        self._c[:, 5] = -0.5 * gravity * cfg.dt**2
        self._c[:, 11] = -gravity * cfg.dt
        self._friction = constraint_matrix(N, cfg.friction).tocoo()
        rows, cols = self._layout()
        # Tag every entry with its place in our value order; CSC sorting gives the map.
        tags = sp.csc_matrix(
            (np.arange(1, len(rows) + 1, dtype=np.float64), (rows, cols)),
            shape=(self.nx + self._friction.shape[0], self.nx + self.nu),
        )
        tags.sort_indices()
        self._perm = tags.data.astype(np.int64) - 1  # CSC data[i] = values[perm[i]]
        Ad, Bd = dynamics_matrices(np.zeros(1), np.zeros((1, N, 4, 3)), cfg)
        A0 = sp.csc_matrix((self._ax(Ad, Bd)[0], tags.indices, tags.indptr), shape=tags.shape)
        P = sp.diags(np.concatenate([self._L, np.full(self.nu, cfg.force_weight)])).tocsc()
        l0, u0 = self._bounds(np.zeros((1, NX)), Ad, np.ones((N, 4), bool))
        self.solvers = []
        for _ in range(n):
            s = osqp.OSQP()
            s.setup(
                P, np.zeros(self.nx + self.nu), A0, l0[0], u0[0],
                eps_abs=cfg.eps_abs, eps_rel=cfg.eps_rel, max_iter=cfg.max_iter,
                warm_starting=True, polishing=False, verbose=False, check_termination=10,
            )
            self.solvers.append(s)

    def _layout(self) -> tuple[np.ndarray, np.ndarray]:
        """Row and column of every constraint-matrix entry, in ``_ax``'s value order."""
        N, nx = self.cfg.horizon, self.nx
        rows, cols = [], []
        for k in range(N):  # step k: x_{k+1} (cols 12k..), x_k (12(k-1)..), u_k
            r0 = k * NX
            rows.append(r0 + np.arange(NX))
            cols.append(k * NX + np.arange(NX))
            if k > 0:
                rows.append(r0 + _PA[:, 0])
                cols.append((k - 1) * NX + _PA[:, 1])
            rows.append(r0 + _PB[:, 0])
            cols.append(nx + k * NU + _PB[:, 1])
        rows.append(nx + self._friction.row)
        cols.append(nx + self._friction.col)
        return np.concatenate(rows), np.concatenate(cols)

    def _ax(self, Ad: np.ndarray, Bd: np.ndarray) -> np.ndarray:
        """(n, nnz) constraint-matrix data in CSC order, from A_d (n, 12, 12), B_d (n, N, 12, 12)."""
        n, N = Bd.shape[:2]
        ones = np.ones((n, NX))
        a = -Ad[:, _PA[:, 0], _PA[:, 1]]
        b = -Bd[:, :, _PB[:, 0], _PB[:, 1]]
        parts = [ones, b[:, 0]]
        for k in range(1, N):
            parts += [ones, a, b[:, k]]
        parts.append(np.broadcast_to(self._friction.data, (n, self._friction.nnz)))
        return np.concatenate(parts, axis=1)[:, self._perm]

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
        b = b.reshape(n, -1)
        contact = np.broadcast_to(contact, (n,) + np.shape(contact)[-2:])
        lu = [constraint_bounds(c, self.cfg) for c in contact]
        lf = np.stack([x[0] for x in lu])
        uf = np.stack([x[1] for x in lu])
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
        q = np.concatenate([-x_ref.reshape(n, -1) * self._L, np.zeros((n, self.nu))], axis=1)
        l, u = self._bounds(x0, Ad, contact)
        return {"Ax": self._ax(Ad, Bd), "q": q, "l": l, "u": u}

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
        return res.x[self.nx:].reshape(self.cfg.horizon, 4, 3).copy(), res.info.status
