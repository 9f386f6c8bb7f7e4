"""The axisymmetric boundary-integral solver against exact Stokes solutions (PHYSICS.md §3).

An internal spherical void in an unbounded Newtonian body shrinks at da/dξ = −1/2 exactly
(paper Eq. 7, :mod:`plgafit.healing.levels.sphere`); issue 4 asks the ``nonlinear`` level to
reproduce it to 0.5 % down to a/a0 = 0.1. The solver is not told the answer: it solves the exterior
Stokes problem with the capillary traction on a spectral generating curve at every step. The
sphere's traction is uniform, so the single layer drops out of that check; the kernels are
therefore also checked against the translating sphere (Stokes' solution) and the stresslet
identities, and a spheroid is checked for self-convergence. The tolerances below are a few
times the measured errors (quoted in each test), far inside the 0.5 % target.
"""

import numpy as np
import pytest

from plgafit.healing.levels import sphere
from tests.healing.void_reference import (
    curve_geometry,
    ring_moments,
    stokes_velocity,
    void_radius_history,
)


def _nodes(n):
    return (np.arange(n) + 0.5) * np.pi / n


def _orders(errs):
    errs = np.asarray(errs)
    return np.log2(errs[:-1] / errs[1:])


def test_void_closes_as_eq7_down_to_a_tenth():
    # measured worst relative error in a(ξ) down to a = 0.1: 1.7e-4 at 16 nodes, 1.1e-5 at 32
    xi, a = void_radius_history(1.8, 32)
    assert xi[-1] == pytest.approx(1.8)
    exact = sphere.radius_ratio(xi, 1.0)
    assert exact[-1] == pytest.approx(0.1)
    assert np.max(np.abs(a / exact - 1.0)) < 1e-4
    rate = np.diff(a) / np.diff(xi)
    assert np.max(np.abs(rate / -0.5 - 1.0)) < 1e-4


def test_history_error_falls_with_refinement():
    errors = []
    for n in (16, 32):
        xi, a = void_radius_history(1.8, n)
        errors.append(np.max(np.abs(a / sphere.radius_ratio(xi, 1.0) - 1.0)))
    assert errors[0] < 1e-3
    assert errors[1] < 0.25 * errors[0]


def test_sphere_velocity_converges_at_second_order():
    # measured max |u_n + 1/2| over the nodes: 1.24e-3, 3.3e-4, 8.4e-5 (order 1.9-2.0); the
    # tangential velocity, zero exactly, is of the same size. Spectral geometry: no O(h)
    # panel bias (HEALING_NUMERICS.md).
    errs = []
    for n in (16, 32, 64):
        t = _nodes(n)
        u, geom = stokes_velocity(np.cos(t), np.sin(t))
        un = np.sum(u * geom["n"], axis=0)
        ut = np.sum(u * np.stack([-geom["n"][1], geom["n"][0]]), axis=0)
        errs.append(max(np.max(np.abs(un + 0.5)), np.max(np.abs(ut))))
    assert errs[0] < 3e-3
    assert np.all(_orders(errs) > 1.8)


def test_kernels_reproduce_the_translating_sphere():
    # Single layer: Stokes' sphere moving at U e_x has the uniform traction −(3/2) U e_x, and
    # −(1/8π) ∫ G·f dS is its exterior field. Double layer: ∫ T·n dS = 0 outside the void and
    # −8π I inside. Measured errors at 16/32/64 nodes: 1.7e-3/4.4e-4/1.1e-4 (field) and
    # 0.11/0.028/0.0070 (stresslet, out of 8π): order 2.0.
    xt = np.array([0.0, 1.5, 0.7, 2.0, 0.1])
    st = np.array([2.0, 0.5, 1.1, 0.3, 0.2])   # the last point is inside the void
    r = np.hypot(xt[:4], st[:4])
    pos = np.stack([xt[:4], st[:4]])
    exact = (0.75 * (np.array([1 / r, 0 * r]) + xt[:4] * pos / r**3)
             + 0.25 * (np.array([1 / r**3, 0 * r]) - 3 * xt[:4] * pos / r**5))
    e_sl, e_out, e_in = [], [], []
    for n in (16, 32, 64):
        t = _nodes(n)
        g = curve_geometry(np.cos(t), np.sin(t))
        ring = g["w"] * np.sin(t)
        M, _, T0 = ring_moments(xt, st, np.cos(t), np.sin(t), g["n"][0], g["n"][1])
        u = np.stack([M[0, 0] @ ring, M[1, 0] @ ring]) * 1.5 / (8 * np.pi)
        dl = T0 @ ring
        e_sl.append(np.max(np.abs(u[:, :4] - exact)))
        e_out.append(np.max(np.abs(dl[..., :4])))
        e_in.append(np.max(np.abs(dl[..., 4] + 8 * np.pi * np.eye(2))))
    assert e_sl[-1] < 3e-4 and e_out[-1] < 2e-2 and e_in[-1] < 2e-2
    for errs in (e_sl, e_out, e_in):
        assert np.all(_orders(errs) > 1.8)


def test_spheroid_self_convergence_and_shape_relaxation():
    # A prolate void (axis ratio 1.5, unit volume-equivalent radius): the single layer is now
    # active. Volume-equivalent radius rates at 16/32/64 nodes: −0.51887, −0.50952, −0.50886
    # (differences 9.3e-3, 6.6e-4); the flux ∫u·n dS/4π at 128 nodes gives −0.50880.
    # Surface tension retracts the tips faster than the waist.
    rates, tip, waist = [], None, None
    for n in (16, 32, 64):
        t = _nodes(n)
        x, s = 1.5 ** (2 / 3) * np.cos(t), 1.5 ** (-1 / 3) * np.sin(t)
        u, geom = stokes_velocity(x, s)
        un = np.sum(u * geom["n"], axis=0)
        xi, a = void_radius_history(1e-3, n, aspect=1.5, cfl=1.0)
        rates.append((a[-1] - a[0]) / xi[-1])
        tip, waist = un[0], un[n // 2]
    diffs = np.abs(np.diff(rates))
    assert diffs[1] < 0.25 * diffs[0]
    assert rates[-1] == pytest.approx(-0.5088, abs=5e-4)
    assert tip < waist < 0


def test_bad_input():
    with pytest.raises(ValueError):
        void_radius_history(1.0, 4)
