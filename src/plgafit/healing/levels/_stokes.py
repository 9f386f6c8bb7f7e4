"""The boundary-integral Stokes solve of the ``nonlinear`` level: surface to velocity.

Given the free surface of the film (its generating curve, axis to wall), :func:`solve_velocity`
returns the velocity of every node under the Young-Laplace traction, with γ = μ = 1 (the
scaling of :mod:`plgafit.healing.levels.film`, which moves the surface with it in time).

Formulation
-----------
The free-slip substrate z = 0 is a symmetry plane, so the film and its mirror image form one
closed body bounded by the free surface Γ, the wall W and their images. For x0 on that
boundary, with n the unit normal into the liquid and f = σ·n,

    ∫ G(x, x0)·f dS = ∫ u·T(x, x0)·n dS − (∫ T⁰(x, x0)·n dS) u(x0),

the boundary-integral equation with the free term written through the rigid-motion identity
∮ T·n dS = 8π c(x0), so it holds at the corner where Γ meets W as well as on smooth parts.
The kernels are the ring-integrated Stokeslet and stresslet of :mod:`plgafit.healing.levels._ring`;
the image carries the mirrored density (u_z, f_z change sign). On Γ, f = γ(∇·n) n is known
and u is unknown; on W, u_r = 0 and f_z = 0 are known, and u_z and f_r are unknown. Rigid
motions, the null space of this interior problem, are excluded by the symmetries.

Discretisation
--------------
- The generating curve is a quintic interpolating spline through the nodes, in the chord
  parameter, extended by symmetry across the axis (r odd, z even) and across the wall (the
  surface meets a free-slip wall at a right angle): the curvature is continuous, so there
  are no panel kinks (HEALING_NUMERICS.md, first trap). The unknown fields are quintic
  splines of their nodal values with the matching parities.
- The wall W is meshed from the corner down to the substrate by :func:`place_nodes`, the
  equidistribution that also places the surface nodes (:mod:`plgafit.healing.levels.film`).
- Collocation at the nodes. Gauss-Legendre points on every element; for the elements near a
  target (closer than twice their length) a 12-point rule, graded as x = u⁴ towards the
  target when the target is an end of the element, which integrates the log singularity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import BSpline, make_interp_spline

from plgafit.errors import HealingError
from plgafit.healing.levels._ring import ring_kernels

__all__ = ["MAX_NODES", "Surface", "Wall", "place_nodes", "solve_velocity"]

_EXT = 6                       # spline nodes added across the axis and past the far end
_NG = 6                        # Gauss-Legendre points per element, far rule
_NNEAR = 12                    # points per element on the near elements
_GRADE = 4                     # x = u^p grading towards the target node
_GX, _GW = np.polynomial.legendre.leggauss(_NG)
_GX, _GW = 0.5 * (_GX + 1.0), 0.5 * _GW
_NX, _NW = np.polynomial.legendre.leggauss(_NNEAR)
_NX, _NW = 0.5 * (_NX + 1.0), 0.5 * _NW
_SX, _SW = _NX**_GRADE, _NW * _GRADE * _NX ** (_GRADE - 1)  # graded: singular at u = 0


# --------------------------------------------------------------------------------------------
# geometry


def _identity_spline(t_ext: np.ndarray, rows: np.ndarray):
    """Quintic spline of the node-to-extended-node map: its coefficients map node values."""
    return make_interp_spline(t_ext, rows, k=5)


@dataclass
class Surface:
    """The free surface from the axis (node 0) to the wall (last node, r = S0)."""

    r: np.ndarray
    z: np.ndarray
    S0: float

    def __post_init__(self) -> None:
        r, z, S0 = self.r, self.z, self.S0
        dt = np.hypot(np.diff(r), np.diff(z))
        self.t = np.concatenate([[0.0], np.cumsum(dt)])
        t = self.t
        n = t.size
        m = min(_EXT, n - 1)
        # mirror across the axis (r odd, z even) and across the wall (r − S0 odd, z even)
        left, right = slice(m, 0, -1), slice(n - 2, n - 2 - m, -1)
        t_ext = np.concatenate([-t[left], t, 2.0 * t[-1] - t[right]])
        r_ext = np.concatenate([-r[left], r, 2.0 * S0 - r[right]])
        z_ext = np.concatenate([z[left], z, z[right]])
        self.geom = make_interp_spline(t_ext, np.stack([r_ext, z_ext], axis=-1), k=5)
        self._t_ext = t_ext
        self._rows = (np.eye(n)[left], np.eye(n), np.eye(n)[right])

    def fields(self):
        """Identity splines of u_z (even at both ends) and u_r (odd at both ends)."""
        lo, mid, hi = self._rows
        return (_identity_spline(self._t_ext, np.vstack([lo, mid, hi])),
                _identity_spline(self._t_ext, np.vstack([-lo, mid, -hi])))

    def at(self, tq: np.ndarray) -> dict:
        """Position, unit normal into the liquid, ∇·n, meridional curvature and |dx/dt|."""
        p, d1, d2 = self.geom(tq), self.geom(tq, 1), self.geom(tq, 2)
        r, z = p[..., 0], p[..., 1]
        r1, z1, r2, z2 = d1[..., 0], d1[..., 1], d2[..., 0], d2[..., 1]
        jac = np.hypot(r1, z1)
        nz, nr = -r1 / jac, z1 / jac
        km = (z2 * r1 - r2 * z1) / jac**3
        with np.errstate(invalid="ignore", divide="ignore"):
            az = np.where(r > 1e-12 * (1.0 + np.abs(z)), nr / r, km)
        return {"r": r, "z": z, "nz": nz, "nr": nr, "kappa": km + az, "km": km, "jac": jac}

    def volume(self) -> float:
        """Liquid volume under the surface, ∫ z d(πr²), by Gauss-Legendre on the spline."""
        t = self.t
        tq = (t[:-1, None] + np.diff(t)[:, None] * _GX[None, :]).ravel()
        wq = (np.diff(t)[:, None] * _GW[None, :]).ravel()
        p, d1 = self.geom(tq), self.geom(tq, 1)
        return float(np.sum(2.0 * np.pi * p[:, 1] * p[:, 0] * d1[:, 0] * wq))


@dataclass
class Wall:
    """The free-slip wall r = S0 from the corner (node 0, z = z_c) down to the substrate."""

    z: np.ndarray
    S0: float

    def __post_init__(self) -> None:
        self.t = self.z[0] - self.z
        t = self.t
        n = t.size
        m = min(_EXT, n - 1)
        hi = slice(n - 2, n - 2 - m, -1)       # mirror across the substrate
        self._t_ext = np.concatenate([t, 2.0 * t[-1] - t[hi]])
        self._rows = (np.eye(n), np.eye(n)[hi])

    def fields(self):
        """Identity splines of u_z (odd across the substrate) and f_r (even)."""
        mid, hi = self._rows
        return (_identity_spline(self._t_ext, np.vstack([mid, -hi])),
                _identity_spline(self._t_ext, np.vstack([mid, hi])))

    def at(self, tq: np.ndarray) -> dict:
        one = np.ones_like(tq)
        return {"r": self.S0 * one, "z": self.z[0] - tq, "nz": 0.0 * one, "nr": -one,
                "kappa": 0.0 * one, "km": 0.0 * one, "jac": one}


#: Node budget of one surface: its dense BIM system, (2 MAX_NODES)² doubles, stays below
#: about 300 MB.
MAX_NODES = 3000


def place_nodes(s: np.ndarray, h: np.ndarray, max_nodes: int = MAX_NODES) -> np.ndarray:
    """Arc lengths of nodes equidistributing 1/h, the first at s[0] and the last at s[-1]."""
    dens = np.concatenate([[0.0], np.cumsum(0.5 * (1.0 / h[1:] + 1.0 / h[:-1]) * np.diff(s))])
    if not (np.isfinite(dens[-1]) and dens[-1] < max_nodes):
        raise HealingError(f"the surface needs more than {max_nodes} nodes: the pore shape "
                           "has left what the nonlinear level can resolve")
    m = max(math.ceil(dens[-1]), 8)
    return np.interp(np.linspace(0.0, dens[-1], m + 1), dens, s)


def _wall_nodes(z_c: float, h_corner: float, h_max: float, eps: float) -> np.ndarray:
    """Wall nodes from the corner down: the corner spacing, growing by ε per unit length."""
    s = np.linspace(0.0, z_c, 400)
    h = np.minimum(h_corner + eps * s, h_max)
    t = place_nodes(s, h)
    if t.size < 6:
        t = np.linspace(0.0, z_c, 6)
    return z_c - t


def _near_rule(kind: np.ndarray):
    """Points and weights on (0, 1) for each near pair: 0 plain, 1 graded to 0, 2 graded to 1."""
    x = np.where(kind[:, None] == 0, _NX[None, :],
                 np.where(kind[:, None] == 1, _SX[None, :], 1.0 - _SX[None, :]))
    w = np.where(kind[:, None] == 0, _NW[None, :], _SW[None, :])
    return x, w


def _piece_operator(x0, s0, piece, fields, signs, single_layer_field: int | None):
    """Everything one boundary piece contributes to the equations at the targets (x0, s0).

    Returns the known single-layer sums (2, P) (the capillary traction, surface only), the
    blocks (2, P, N) acting on each of the piece's node fields, and the constant-density sums
    ∫ T0 (2, 2, P) of the rigid-motion identity.
    """
    t = piece.t
    ta, tb = t[:-1], t[1:]
    P = x0.size
    ga, gb, gm = piece.at(ta), piece.at(tb), piece.at(0.5 * (ta + tb))
    length = np.hypot(gb["r"] - ga["r"], gb["z"] - ga["z"])

    def dist(g):
        return np.hypot(x0[:, None] - g["z"][None, :], s0[:, None] - g["r"][None, :])

    da, db, dm = dist(ga), dist(gb), dist(gm)
    tiny = 1e-10 * (1.0 + np.abs(length))
    near = np.minimum(np.minimum(da, db), dm) < 2.0 * length[None, :]
    kind = np.where(da < tiny[None, :], 1, np.where(db < tiny[None, :], 2, 0))

    out_sl = np.zeros((2, P))
    out_f = [np.zeros((2, P, t.size)) for _ in fields]
    out_t0 = np.zeros((2, 2, P))

    def add(tq, w, rows):
        """Accumulate source points tq (weights w) for the targets ``rows`` (None: all)."""
        g = piece.at(tq)
        w = w * g["jac"]
        ring = w * g["r"]
        if rows is None:
            xx, ss = x0[:, None], s0[:, None]
            gg = {k: v[None, :] if v.ndim == 1 else v for k, v in g.items()}
        else:
            xx, ss, gg = x0[rows], s0[rows], g
        M, T, T0 = ring_kernels(xx, ss, gg["z"], gg["r"], gg["nz"], gg["nr"],
                                constant_density=True)
        Mi, Ti, T0i = ring_kernels(xx, ss, -gg["z"], gg["r"], -gg["nz"], gg["nr"],
                                   constant_density=True)
        contrib_t0 = (T0 + T0i) * ring
        contrib_sl = None
        if single_layer_field is None:
            fz = g["kappa"] * g["nz"] * ring
            fr = g["kappa"] * g["nr"] * ring
            contrib_sl = np.stack([(M[j, 0] - Mi[j, 0]) * fz + (M[j, 1] + Mi[j, 1]) * fr
                                   for j in range(2)])
        blocks = []
        for fi, (sign, comp) in enumerate(signs):
            if single_layer_field is not None and fi == single_layer_field:
                k = -(M[:, comp] + sign * Mi[:, comp]) * ring
            else:
                k = (T[:, comp] + sign * Ti[:, comp]) * ring
            blocks.append(k)
        B = BSpline.design_matrix(np.asarray(tq).ravel(), fields[0].t, fields[0].k)
        if rows is None:
            if contrib_sl is not None:
                out_sl[:] += contrib_sl.sum(axis=-1)
            out_t0[:] += contrib_t0.sum(axis=-1)
            for fi, k in enumerate(blocks):
                kb = np.stack([(B.T @ k[j].T).T for j in range(2)])
                out_f[fi][:] += kb @ fields[fi].c
        else:
            # each point adds to its own target's row
            if contrib_sl is not None:
                for j in range(2):
                    out_sl[j] += np.bincount(rows, contrib_sl[j].ravel(), minlength=P)
            for a in range(2):
                for b_ in range(2):
                    out_t0[a, b_] += np.bincount(rows, contrib_t0[a, b_].ravel(), minlength=P)
            # the rows come sorted by target (np.nonzero), so each target's points are one
            # run: summed by reduceat, with no (targets, points) matrix
            starts = np.flatnonzero(np.r_[True, rows[1:] != rows[:-1]])
            for fi, k in enumerate(blocks):
                Bc = B @ fields[fi].c                           # (points, node fields)
                for j in range(2):
                    out_f[fi][j][rows[starts]] += np.add.reduceat(k[j].ravel()[:, None] * Bc,
                                                                  starts, axis=0)

    # far rule on every element, masked where the pair is near
    tq = (ta[:, None] + (tb - ta)[:, None] * _GX[None, :]).ravel()
    wq = ((tb - ta)[:, None] * _GW[None, :]).ravel()
    mask = np.repeat(~near, _NG, axis=1)
    add(tq, np.where(mask, wq[None, :], 0.0), None)
    # near pairs: a finer rule, graded towards the target where it is an end of the element
    ip, ie = np.nonzero(near)
    if ip.size:
        x, w = _near_rule(kind[ip, ie])
        tn = ta[ie][:, None] + (tb - ta)[ie][:, None] * x
        wn = (tb - ta)[ie][:, None] * w
        ti = np.repeat(ip, x.shape[1])
        add(tn.ravel(), wn.ravel(), ti)
    return out_sl, out_f, out_t0


def solve_velocity(r: np.ndarray, z: np.ndarray, S0: float, wall_spacing: tuple[float, float]):
    """The surface velocity of the capillary flow, at the nodes of a generating curve.

    Parameters
    ----------
    r, z : ndarray, shape (N,)
        Surface nodes from the axis (r[0] = 0) to the wall (r[-1] = S0).
    S0 : float
        Radius of the free-slip wall.
    wall_spacing : (float, float)
        Largest node spacing on the wall and its growth per unit length away from the corner.

    Returns
    -------
    u : ndarray, shape (2, N)
        (u_z, u_r) at the nodes, γ = η = 1; u_r = 0 on the axis and at the wall.
    surface : Surface
        The spline of the nodes (geometry and volume).
    """
    surf = Surface(r, z, S0)
    ns = r.size
    h_corner = float(np.hypot(r[-1] - r[-2], z[-1] - z[-2]))
    wall = Wall(_wall_nodes(float(z[-1]), h_corner, *wall_spacing), S0)
    nw = wall.z.size
    x0 = np.concatenate([z, wall.z[1:]])
    s0 = np.concatenate([r, np.full(nw - 1, S0)])
    sl, (dz_s, dr_s), t0_s = _piece_operator(x0, s0, surf, surf.fields(), ((-1.0, 0), (1.0, 1)),
                                             None)
    _, (dz_w, df_w), t0_w = _piece_operator(x0, s0, wall, wall.fields(), ((-1.0, 0), (1.0, 1)),
                                            1)
    t0 = t0_s + t0_w
    n_t = x0.size
    # columns of the node fields: [u_z surface, u_r surface, u_z wall, f_r wall]
    A = np.concatenate([dz_s, dr_s, dz_w, df_w], axis=2)        # (2, targets, fields)
    tgt = np.arange(n_t)
    col_uz = np.concatenate([np.arange(ns), 2 * ns + np.arange(1, nw)])
    col_ur = np.arange(ns, 2 * ns)
    for j in range(2):
        A[j, tgt, col_uz] -= t0[j, 0]
        A[j, tgt[:ns], col_ur] -= t0[j, 1, :ns]
    # the corner is node ns-1 of the surface and node 0 of the wall: one u_z
    A[:, :, ns - 1] += A[:, :, 2 * ns]
    rows_z = np.concatenate([np.arange(ns), ns + np.arange(nw - 2)])
    rows_r = np.concatenate([np.arange(1, ns), ns + np.arange(nw - 1)])
    cols = np.concatenate([np.arange(ns), ns + np.arange(1, ns - 1),
                           2 * ns + np.arange(1, nw - 1), 2 * ns + nw + np.arange(nw)])
    K = np.vstack([A[0][rows_z][:, cols], A[1][rows_r][:, cols]])
    rhs = np.concatenate([sl[0][rows_z], sl[1][rows_r]])
    x = np.linalg.solve(K, rhs)
    u = np.zeros((2, ns))
    u[0] = x[:ns]
    u[1, 1:ns - 1] = x[ns:2 * ns - 2]
    return u, surf
