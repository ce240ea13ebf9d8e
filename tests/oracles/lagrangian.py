"""An independent linearisation and verdict (test oracle, not production code).

The motion relative to the orbit frame, in coordinates s chosen by the caller — per body three
orthonormal axes (orbit axes at the equilibrium), R_i(s) = exp((B_i s_i)~) R_i* — from the Lagrangian

    L = T_in(s, ṡ) − U(s),

T_in the kinetic energy in the inertial frame, U the gravity-gradient potential, both evaluated from
body positions found by walking the tree (no barycentres, no B's, no α, β, γ of (4.1-5..7)):

- mass matrix: the quadratic part of T_in (exact polarisation; velocities by complex-step derivatives);
- gyroscopic matrix: g(s)·ṡ, the part of T_in linear in ṡ, differentiated by central differences in s;
- stiffness: central differences of the complex-step gradient of U.

The verdict then follows the definitions directly: the caller names the free-spin coordinates; their
stiffness rows and columns must vanish (checked, then set to exact zeros); the numerically zero roots
are theirs; the other roots decide: one with positive real part -> unstable; the stiffness without the
spin rows and columns positive definite -> stable; every root on the imaginary axis -> gyroscopic; else
undetermined.
Eigenvalues by scipy's generalised eigensolver on the companion form.  Time in units of 1/ω0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .potential import positions_by_tree_walk

CS = 1e-30  # complex step
FD = 1e-5  # central-difference step in s (radians)
ZERO_ROOT = 1e-6  # |λ| below this times max |λ|: a zero root (of the spins; Jordan blocks spread to ~1e-8)


def skew(v: np.ndarray) -> np.ndarray:
    z = np.zeros_like(v[..., 0])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1), np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def small_rotation(phi: np.ndarray) -> np.ndarray:
    """exp(φ̃) for small φ (|φ| < 1e-2), complex-step safe (Taylor series of Rodrigues' formula)."""
    t2 = (phi * phi).sum(axis=-1)[..., None, None]
    A = 1 - t2 / 6 + t2 * t2 / 120 - t2**3 / 5040
    B = 0.5 - t2 / 24 + t2 * t2 / 720 - t2**3 / 40320
    P = skew(phi)
    return np.eye(3) + A * P + B * (P @ P)


def tree_positions(system, R: np.ndarray) -> np.ndarray:
    """CM positions relative to the system CM (orbit axes) by walking the joints from body 0;
    complex-safe, batched over leading axes of R (..., n, 3, 3)."""
    return positions_by_tree_walk(system, R)


@dataclass(frozen=True)
class Coordinates:
    """R_i(s) = exp(φ̃_i) R_i*, φ = P s: ``R0`` (n, 3, 3) the equilibrium, ``P`` (3n, m) the allowed small
    rotations (orbit axes, body by body), ``spin`` (m,) bool: the free-spin coordinates.  A linear P
    suffices at an equilibrium: the potential's gradient vanishes there, and the gyroscopic 2-form
    pulls back with the first derivative of the parametrisation only."""

    R0: np.ndarray
    P: np.ndarray
    spin: np.ndarray

    def attitudes(self, s: np.ndarray) -> np.ndarray:
        """(..., n, 3, 3) at s (..., m)."""
        n = len(self.R0)
        phi = np.einsum("pm,...m->...p", self.P, s).reshape(*s.shape[:-1], n, 3)
        return small_rotation(phi) @ self.R0


def potential(system, R: np.ndarray) -> np.ndarray:
    """U/ω0² = ½ ∫ [(ρ·x2)² − 3 (ρ·x3)²] dm, from tree positions and each body's second moment."""
    rho = tree_positions(system, R)
    second = 0.5 * np.trace(system.inertias, axis1=1, axis2=2)[:, None, None] * np.eye(3) - system.inertias
    J = np.einsum("...ixa,iab,...iyb->...xy", R, second, R) + np.einsum("i,...ix,...iy->...xy", system.masses,
                                                                          rho, rho)
    return 0.5 * (J[..., 1, 1] - 3.0 * J[..., 2, 2])


def inertial_kinetic_energy(system, coords: Coordinates, s: np.ndarray, sdot: np.ndarray) -> np.ndarray:
    """T_in(s, ṡ): kinetic energy seen from inertial axes (orbit frame turning at ω0 = 1 about x2),
    velocities by complex-step derivatives along ṡ.  s, ṡ (..., 3n) real."""
    R = coords.attitudes(s)
    Rc = coords.attitudes(s + 1j * CS * sdot)
    Rdot = Rc.imag / CS
    r = tree_positions(system, R)
    v = tree_positions(system, Rc).imag / CS
    W = Rdot @ np.swapaxes(R, -1, -2)
    omega = np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], axis=-1)
    Om = np.array([0.0, 1.0, 0.0])
    u = v + np.cross(Om, r)
    w = omega + Om
    J = R @ system.inertias @ np.swapaxes(R, -1, -2)
    return 0.5 * (np.einsum("i,...ix,...ix->...", system.masses, u, u)
                  + np.einsum("...ix,...ixy,...iy->...", w, J, w))


def matrices(system, coords: Coordinates) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(M, G, K): mass, gyroscopic (skew) and stiffness matrices at s = 0 (module docstring)."""
    m = coords.P.shape[1]
    E = np.eye(m)
    zero = np.zeros(m)
    # mass: Q(d) = ½(T(d) + T(−d)) − T(0) = ½ dᵀ M d, polarised
    pairs = E[:, None, :] + E[None, :, :]
    T0 = inertial_kinetic_energy(system, coords, zero, zero)

    def Q(d):
        s0 = np.zeros_like(d)
        return 0.5 * (inertial_kinetic_energy(system, coords, s0, d)
                      + inertial_kinetic_energy(system, coords, s0, -d)) - T0

    Qe = Q(E)
    M = Q(pairs) - Qe[:, None] - Qe[None, :]
    # gyroscopic: g_a(s) = ½(T(s, e_a) − T(s, −e_a));  G_ab = ∂g_a/∂s_b − ∂g_b/∂s_a
    s_pts = np.concatenate([FD * E, -FD * E])  # (2m, m)
    S = np.repeat(s_pts[:, None, :], m, axis=1)  # (2m, m, m): base point, direction a
    D = np.broadcast_to(E, S.shape)
    g = 0.5 * (inertial_kinetic_energy(system, coords, S, D) - inertial_kinetic_energy(system, coords, S, -D))
    dg = (g[:m] - g[m:]) / (2 * FD)  # dg[b, a] = ∂g_a/∂s_b
    G = dg.T - dg
    # stiffness: central differences of the complex-step gradient
    base = np.concatenate([FD * E, -FD * E])
    grad = potential(system, coords.attitudes(base[:, None, :] + 1j * CS * E[None, :, :])).imag / CS
    K = (grad[:m] - grad[m:]) / (2 * FD)
    return M, G, 0.5 * (K + K.T)


@dataclass(frozen=True)
class OracleVerdict:
    verdict: str
    negative_modes: int
    min_stiffness_eigenvalue: float
    max_growth: float
    roots: np.ndarray


def verdict(system, coords: Coordinates, *, springs: np.ndarray | None = None, growth_rtol: float = 1e-6,
            stiffness_rtol: float = 1e-7) -> OracleVerdict:
    """The verdict from the definitions (module docstring); ``springs`` (m,): torsional springs on the
    coordinates (units of ω0²·mass·length², relaxed at the equilibrium)."""
    M, G, K = matrices(system, coords)
    if springs is not None:
        K = K + np.diag(springs)
    spin = coords.spin
    assert np.abs(K[spin]).max(initial=0.0) <= 1e-7 * np.abs(K).max(), "a 'spin' coordinate is stiff"
    K[spin], K[:, spin] = 0.0, 0.0
    m = len(M)
    A = np.block([[np.zeros((m, m)), np.eye(m)], [-K, -G]])
    B = np.block([[np.eye(m), np.zeros((m, m))], [np.zeros((m, m)), M]])
    lam = scipy.linalg.eig(A, B, right=False)
    lam = lam[np.abs(lam) > ZERO_ROOT * np.abs(lam).max()]
    keep = ~spin
    ev = np.linalg.eigvalsh(K[np.ix_(keep, keep)]) if keep.any() else np.zeros(0)
    scale = max(np.abs(lam).max(initial=0.0), 1e-300)
    growth = float(lam.real.max(initial=0.0))
    neg = int((ev < -stiffness_rtol * np.abs(ev).max(initial=0.0)).sum())
    if growth > growth_rtol * scale:
        out = "unstable"
    elif len(ev) and ev[0] > stiffness_rtol * np.abs(ev).max():
        out = "stable"
    elif len(ev) and np.abs(ev).min() > stiffness_rtol * np.abs(ev).max():
        out = "gyroscopic"
    else:
        out = "undetermined"
    return OracleVerdict(out, neg, float(ev[0]) if len(ev) else np.nan, growth, lam)


def spin_coordinates(R0: np.ndarray, spin_axes: dict[int, np.ndarray]) -> Coordinates:
    """Coordinates with, for every body in ``spin_axes`` (body index -> body-axes spin axes, (3,) or
    (3, 3)), its spin axes last and flagged; other bodies' coordinates are rotations about x1, x2, x3."""
    n = len(R0)
    B = np.tile(np.eye(3), (n, 1, 1))
    spin = np.zeros(3 * n, bool)
    R0 = np.asarray(R0, float)
    for i, axes in spin_axes.items():
        axes = np.asarray(axes, float)
        if axes.ndim == 2:  # isotropic at its centre: all three
            spin[3 * i:3 * i + 3] = True
            continue
        a = R0[i] @ (axes / np.linalg.norm(axes))
        p = np.linalg.svd(a[None, :])[2][1:]  # two unit vectors orthogonal to a
        B[i] = np.column_stack([p[0], p[1], a])
        spin[3 * i + 2] = True
    return Coordinates(R0, scipy.linalg.block_diag(*B), spin)
