"""The linearisation by axis classes and its exact block structure — the fast path of the verdicts
for frictionless ball joints without free spins (issue 14).

**Axis classes.** φ_(a, k) is the rotation of body k about x_a; class a (0, 1, 2 for x1, x2, x3)
holds the n rotations about x_a.  A matrix over φ is handled as 3 x 3 *class blocks* of n x n.

**Construction.** With b_ki = R_k B_ki (orbit axes) and the 3n x n matrices V_p[(a, k), i] =
√m_i (b_ki × e_p)_a (p = 0, 1, 2), the sums X_kl = Σ_i m_i b_ki b_liᵀ of :mod:`.linearise` enter as
Σ_p V_p V_pᵀ (tr(X) E − Xᵀ = Σ m ãᵀ b̃, L_D(X) = Σ m ã D b̃, ...), so each of (4.1-4) is one product
per equilibrium plus 3 x 3 body terms on the diagonal:

- α = V_0 V_0ᵀ + V_1 V_1ᵀ + V_2 V_2ᵀ, plus J_k;
- β = C − Cᵀ, C = 2 V_0 V_2ᵀ (exactly skew), plus skew(tr(J_k) e2 − 2 J_k e2);
- γ = V_1 V_1ᵀ − 3 V_2 V_2ᵀ, plus terms linear in Y_k = Σ_l X_kl and J_k;

the body terms by 9 x 9 maps taken from :mod:`.linearise`'s formulas (the two constructions agree to
round-off; tested).  In class blocks, with X^rs = [Σ_i m_i (b_ki)_r (b_li)_s]_kl, these read
α^ac = δ_ac (X^xx + X^yy + X^zz) − X^ca; C^yx = 2X^zy, C^yy = −2X^zx, C^zx = −2X^yy, C^zy = 2X^yx (the
rest 0); γ^xx = X^zz − 3X^yy, γ^xy = 3X^yx, γ^xz = −X^zx, γ^yy = −3X^xx, γ^yz = 0, γ^zz = X^xx and the
transposes (``*_TERMS``) — which blocks can be non-zero.

**Exact structure.** A planar or collinear equilibrium is mapped onto itself by a reflection, under
which the rotations about the axes split into even and odd ones.  Its attitudes and joint vectors then
have exact zeros — a whole class of the b_ki (the plane's normal component), off-diagonal entries of
the J_k — and every block built only from zeros is an exact zero.  Which blocks those are follows from
the zero pattern of b's classes and of J's entries (:func:`zero_key`) through the formulas above
(:func:`structure`): no tolerance decides a block, and a block only *possibly* non-zero is treated as
non-zero.  The work then splits:

- γ's *parts* (classes coupled by a possibly non-zero block) give its eigenvalues;
- the pencil's parts (α, β or γ coupling; unions of γ's) give det(λ²α + λβ + γ) as a product and its
  roots as a union; a part whose γ is positive definite has every root on the imaginary axis and a
  determinant > 0 on the real axis (energy; det(S + K) > 0 for S ≻ 0, K skew);
- a part whose classes take two colours P, Q with α, γ zero between the colours and β zero within
  them (the reflection's signature: β is odd) is a pencil in μ = λ² of half the order::

      det(λ²α + λβ + γ) = det(μ [[α_PP, β_PQ], [0, α_QQ]] + [[γ_PP, 0], [β_QP, γ_QQ]])

  (substitute v_Q = λ w_Q), so its 2m roots are ±√μ of m eigenvalues μ.

Every product is per equilibrium (batched), so that a row's numbers do not depend on the batch it
comes in (serial and worker processes agree exactly), and small enough for OpenBLAS to stay
single-threaded (after a threaded call its threads spin for a while and bill the second core).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from itertools import product

import numpy as np

from nbody_eq.model import System
from nbody_eq.stability.linearise import M_OF_S, D, _lin9, skew

X_, Y_, Z_ = 0, 1, 2
# class blocks as sums of (coefficient, r, s) -> coefficient · X^rs
GAMMA_TERMS: dict[tuple[int, int], tuple[tuple[float, int, int], ...]] = {
    (X_, X_): ((1.0, Z_, Z_), (-3.0, Y_, Y_)), (X_, Y_): ((3.0, Y_, X_),), (X_, Z_): ((-1.0, Z_, X_),),
    (Y_, X_): ((3.0, X_, Y_),), (Y_, Y_): ((-3.0, X_, X_),), (Y_, Z_): (),
    (Z_, X_): ((-1.0, X_, Z_),), (Z_, Y_): (), (Z_, Z_): ((1.0, X_, X_),)}
ALPHA_TERMS = {(a, c): ((-1.0, c, a),) + (((1.0, 0, 0), (1.0, 1, 1), (1.0, 2, 2)) if a == c else ())
               for a in range(3) for c in range(3)}
C_TERMS = {(Y_, X_): ((2.0, Z_, Y_),), (Y_, Y_): ((-2.0, Z_, X_),), (Z_, X_): ((-2.0, Y_, Y_),),
           (Z_, Y_): ((2.0, Y_, X_),)}  # β = C − Cᵀ


def _body_map(func) -> np.ndarray:
    """The 9 x 9 matrix L with func(X)9 = X9 @ L for a linear map ``func`` on 3 x 3 matrices, taken by
    applying it to the unit matrices (the coefficients are small integers and halves: exact)."""
    L = np.zeros((9, 9))
    for r in range(9):
        unit = np.zeros((3, 3))
        unit.flat[r] = 1.0
        L[r] = func(unit[None])[0].ravel()
    return L


def _gamma_diag_y(Y: np.ndarray) -> np.ndarray:
    """γ's diagonal block from Y_k = Σ_l X_kl (as :func:`.linearise._gamma`)."""
    YD = Y @ D
    trace = np.trace(YD, axis1=-2, axis2=-1)[..., None, None]
    return 0.5 * (YD + np.swapaxes(YD, -1, -2)) - trace * np.eye(3)


def _gamma_diag_j(J: np.ndarray) -> np.ndarray:
    """γ's diagonal block from the body's own inertia J_k (as :func:`.linearise._gamma`)."""
    eye = np.eye(3)
    S = 0.5 * np.trace(J, axis1=-2, axis2=-1)[..., None, None] * eye - J
    P = S @ D + D @ S
    M = _lin9(S, M_OF_S)
    return 0.5 * ((P - np.trace(P, axis1=-2, axis2=-1)[..., None, None] * eye) - (M + np.swapaxes(M, -1, -2)))


def _beta_diag_j(J: np.ndarray) -> np.ndarray:
    """β's diagonal block skew(tr(J) e2 − 2 J e2) (as :func:`.linearise._alpha_beta`)."""
    return skew(np.trace(J, axis1=-2, axis2=-1)[..., None] * np.eye(3)[1] - 2.0 * J[..., :, 1])


L_GAMMA = np.concatenate([_body_map(_gamma_diag_y), _body_map(_gamma_diag_j)])  # [Y9 | J9] @ L
L_BETA = _body_map(_beta_diag_j)  # J9 @ L


# ------------------------------------------------------------------------------------------- inputs
@dataclass(frozen=True)
class Inputs:
    """What α, β, γ of a batch are built from: ``b`` (k, 3, n, n) the vectors √m_i (R_k B_ki)_a at
    [a, k, i]; ``J`` (k, n, 3, 3) the bodies' inertias in orbit axes; ``T`` (k, n, 3, 3) γ's body
    terms."""

    b: np.ndarray
    J: np.ndarray
    T: np.ndarray

    @property
    def n(self) -> int:
        return self.b.shape[-1]

    def take(self, rows: np.ndarray) -> Inputs:
        """The inputs of the selected rows.

        Parameters
        ----------
        rows : numpy.ndarray
            Indices or a mask.

        Returns
        -------
        Inputs
            Those rows.
        """
        return Inputs(self.b[rows], self.J[rows], self.T[rows])


def inputs(system: System, R: np.ndarray) -> Inputs:
    """The :class:`Inputs` of a batch of attitudes.

    Parameters
    ----------
    system : System
        The system.
    R : numpy.ndarray
        Attitudes (k, n, 3, 3).

    Returns
    -------
    Inputs
        What the block matrices are built from.
    """
    n, k = system.n, len(R)
    Bt = np.swapaxes(system.B * np.sqrt(system.masses)[None, :, None], -1, -2)  # (n, 3, n): √m_i B_ki
    b = np.ascontiguousarray(np.swapaxes(R @ Bt, 1, 2))
    flat = b.reshape(k, 3 * n, n)
    rho = b.sum(axis=2)  # (k, 3, n): √m_i ρ_i, ρ_i = Σ_l b_li the CM of body i
    Y = np.swapaxes((flat @ np.swapaxes(rho, -1, -2)).reshape(k, 3, n, 3), 1, 2)  # Σ_i m_i b_ki ρ_iᵀ
    J = inertias(system, R)
    T = np.concatenate([Y.reshape(k, n, 9), J.reshape(k, n, 9)], axis=-1) @ L_GAMMA
    return Inputs(b, J, T.reshape(k, n, 3, 3))


def inertias(system: System, R: np.ndarray) -> np.ndarray:
    """J_k = R_k I_k R_kᵀ, as sums of outer products of R's columns over the non-zero entries of the I_k.

    Parameters
    ----------
    system : System
        The system.
    R : numpy.ndarray
        Attitudes (k, n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (k, n, 3, 3).
    """
    J = np.zeros(R.shape)
    inertias = system.inertias
    for a in range(3):
        for c in range(3):
            w = inertias[:, a, c]
            if np.any(w):
                J += (R[..., :, a] * w[:, None])[..., :, None] * R[..., None, :, c]
    return J


# ------------------------------------------------------------------------------------------- structure
def zero_key(inp: Inputs) -> np.ndarray:
    """Per row, the exact zeros the block structure follows from, as bits: 1 << a where the class a of
    every b_ki is zero, 1 << (3 + 3a + c) where (J_k)_ac is zero for every body.

    Parameters
    ----------
    inp : Inputs
        The batch.

    Returns
    -------
    numpy.ndarray
        Integer keys (k,).
    """
    k = len(inp.b)
    zb = ~inp.b.reshape(k, 3, -1).any(axis=-1)
    zj = ~inp.J.any(axis=1).reshape(k, 9)
    return zb @ (1 << np.arange(3)) + (zj @ (1 << np.arange(3, 12)))


@dataclass(frozen=True)
class Part:
    """A pencil part: its classes, its γ parts' positions in ``Structure.gamma``, and its colours."""

    classes: tuple[int, ...]
    gamma: tuple[int, ...]
    colours: tuple[int, ...] | None


@dataclass(frozen=True)
class Structure:
    """The parts of γ (classes each) and of the pencil for one :func:`zero_key`."""

    gamma: tuple[tuple[int, ...], ...]
    pencil: tuple[Part, ...]


def _parts(coupled: np.ndarray) -> tuple[tuple[int, ...], ...]:
    """Connected classes of a symmetric (3, 3) coupling pattern."""
    parts: list[set[int]] = []
    for a in range(3):
        linked = [p for p in parts if any(coupled[a, c] for c in p)]
        merged = {a}.union(*linked)
        parts = [p for p in parts if p not in linked] + [merged]
    return tuple(sorted(tuple(sorted(p)) for p in parts))


@lru_cache(maxsize=4096)
def structure(key: int) -> Structure:
    """The parts and colourings that the exact zeros of ``key`` imply.

    Parameters
    ----------
    key : int
        A key of :func:`zero_key`.

    Returns
    -------
    Structure
        The parts (classes of rotations) and their colourings.
    """
    zb = [(key >> a) & 1 == 1 for a in range(3)]
    zj = np.array([(key >> (3 + r)) & 1 == 1 for r in range(9)]).reshape(3, 3)
    px = np.array([[not (zb[r] or zb[s]) for s in range(3)] for r in range(3)])  # X^rs possibly ≠ 0
    pj = ~zj

    def possible(terms, body: np.ndarray, ac: int, with_y: bool) -> bool:
        """Whether a class block can be non-zero: some X^rs of its terms, or an input of its body
        terms (rows of ``body``: Y9 then J9 ``with_y``, else J9) can be."""
        if any(px[r, s] for _, r, s in terms):
            return True
        for row in np.flatnonzero(body[:, ac]):
            if with_y and row < 9:
                if px[row // 3, row % 3]:
                    return True
            elif pj[(row - 9 * with_y) // 3, (row - 9 * with_y) % 3]:
                return True
        return False

    g = np.array([[possible(GAMMA_TERMS[a, c], L_GAMMA, 3 * a + c, True) for c in range(3)]
                  for a in range(3)])
    al = np.array([[possible(ALPHA_TERMS[a, c], np.eye(9), 3 * a + c, False) for c in range(3)]
                   for a in range(3)])
    be = np.array([[possible(C_TERMS.get((a, c), ()) + C_TERMS.get((c, a), ()), L_BETA, 3 * a + c, False)
                    for c in range(3)] for a in range(3)])
    g, al, be = g | g.T, al | al.T, be | be.T
    gamma_parts = _parts(g)
    ag = g | al
    pencil = []
    for classes in _parts(ag | be):
        inside = tuple(i for i, p in enumerate(gamma_parts) if p[0] in classes)
        pencil.append(Part(classes, inside, colouring(classes, ag, be)))
    return Structure(gamma_parts, tuple(pencil))


def colouring(classes: tuple[int, ...], ag: np.ndarray, be: np.ndarray) -> tuple[int, ...] | None:
    """A colour (0 or 1) per class of a part such that α and γ vanish between the colours and β within
    them.

    Parameters
    ----------
    classes : tuple of int
        The part's classes.
    ag : numpy.ndarray
        (3, 3) possibly non-zero pattern of α and γ between classes.
    be : numpy.ndarray
        (3, 3) possibly non-zero pattern of β.

    Returns
    -------
    tuple of int or None
        The colours (the first class 0), or None when there is no such colouring.
    """
    for rest in product((0, 1), repeat=len(classes) - 1):
        colour = dict(zip(classes, (0, *rest), strict=True))
        if all(not (ag[a, c] if colour[a] != colour[c] else be[a, c]) for a in classes for c in classes):
            return tuple(colour[a] for a in classes)
    return None


# ------------------------------------------------------------------------------------------- assembly
def _diagonal(M: np.ndarray, d: int, n: int) -> np.ndarray:
    """The body blocks of M (k, dn, dn) over d classes as a writable view (k, d, d, n): [i, j, k] is
    M[(i, k), (j, k)]."""
    k, m = M.shape[0], M.shape[-1]
    step = M.itemsize
    return np.lib.stride_tricks.as_strided(M, (k, d, d, n), (m * m * step, n * m * step, n * step,
                                                            (m + 1) * step))


# (b × e_p)_a = sign · b_r: CROSS[p][a] = (sign, r), or None where it is zero
CROSS = ({1: (1.0, 2), 2: (-1.0, 1)},  # b × e1 = (0, b3, −b2)
         {0: (-1.0, 2), 2: (1.0, 0)},  # b × e2 = (−b3, 0, b1)
         {0: (1.0, 1), 1: (-1.0, 0)})  # b × e3 = (b2, −b1, 0)


def _cross(b: np.ndarray, classes: tuple[int, ...], ps: tuple[int, ...]) -> np.ndarray:
    """[V_p for p in ps] restricted to the rows of ``classes``: (k, dn, len(ps) n), V_p[(a, k), i] =
    √m_i (b_ki × e_p)_a."""
    k, n = b.shape[0], b.shape[-1]
    V = np.zeros((k, len(classes), n, len(ps), n))
    for i, a in enumerate(classes):
        for j, p in enumerate(ps):
            entry = CROSS[p].get(a)
            if entry is not None:
                np.multiply(b[:, entry[1]], entry[0], out=V[:, i, :, j, :])
    return V.reshape(k, len(classes) * n, len(ps) * n)


def _add_body(M: np.ndarray, body: np.ndarray, classes: tuple[int, ...]) -> np.ndarray:
    """M (k, dn, dn) plus the body terms (k, n, 3, 3) of the given classes on the diagonal."""
    n = body.shape[1]
    diag = _diagonal(M, len(classes), n)
    ix = np.array(classes)
    diag += np.moveaxis(body[:, :, ix[:, None], ix[None, :]], 1, -1)
    return M


def gamma_part(inp: Inputs, classes: tuple[int, ...]) -> np.ndarray:
    """γ restricted to the given classes, rows and columns class by class: V_1 V_1ᵀ − 3 V_2 V_2ᵀ plus the
    body terms.

    Parameters
    ----------
    inp : Inputs
        The batch.
    classes : tuple of int
        The classes of the part.

    Returns
    -------
    numpy.ndarray
        (k, dn, dn).
    """
    n = inp.n
    V = _cross(inp.b, classes, (1, 2))
    W = V * np.repeat([1.0, -3.0], n)
    return _add_body(W @ np.swapaxes(V, -1, -2), inp.T, classes)


def alpha_beta_part(inp: Inputs, classes: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """α and β restricted to the given classes (:func:`pencil_part`).

    Parameters
    ----------
    inp : Inputs
        The batch.
    classes : tuple of int
        The classes of the part.

    Returns
    -------
    tuple of numpy.ndarray
        α and β (k, dn, dn).
    """
    return pencil_part(inp, classes)[:2]


def pencil_part(inp: Inputs, classes: tuple[int, ...], gamma: np.ndarray | None = None
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """α, β, γ restricted to the given classes, from one set of V_p: α = Σ_p V_p V_pᵀ plus J; β = C − Cᵀ
    (C = 2 V_0 V_2ᵀ, exactly skew) plus the body terms; γ as :func:`gamma_part` (unless given).

    Parameters
    ----------
    inp : Inputs
        The batch.
    classes : tuple of int
        The classes of the part.
    gamma : numpy.ndarray, optional
        γ of the part, when already computed.

    Returns
    -------
    tuple of numpy.ndarray
        α, β, γ (k, dn, dn).
    """
    n, k = inp.n, len(inp.b)
    V = _cross(inp.b, classes, (0, 1, 2))
    A = _add_body(V @ np.swapaxes(V, -1, -2), inp.J, classes)
    C = (2.0 * V[:, :, :n]) @ np.swapaxes(V[:, :, 2 * n:], -1, -2)
    body = (inp.J.reshape(k, n, 9) @ L_BETA).reshape(k, n, 3, 3)
    B = _add_body(C - np.swapaxes(C, -1, -2), body, classes)
    if gamma is None:
        V12 = V[:, :, n:]
        gamma = _add_body((V12 * np.repeat([1.0, -3.0], n)) @ np.swapaxes(V12, -1, -2), inp.T, classes)
    return A, B, gamma


def class_order(n: int, classes: tuple[int, ...] = (0, 1, 2)) -> np.ndarray:
    """Indices into the body-by-body φ (3k + a) of the rotations of the given classes, class by class:
    M_part = M[p][:, p].

    Parameters
    ----------
    n : int
        Number of bodies.
    classes : tuple of int
        The classes (rotation axes 0, 1, 2).

    Returns
    -------
    numpy.ndarray
        The indices.
    """
    return np.concatenate([np.arange(n) * 3 + a for a in classes])


def mu_roots(a: np.ndarray, b: np.ndarray, g: np.ndarray, colours: tuple[int, ...]) -> np.ndarray:
    """The 2m roots ±√μ of det(λ²α + λβ + γ) for part matrices with the given colours per class (module
    docstring): μ = eigenvalues of −A⁻¹G.

    Parameters
    ----------
    a, b, g : numpy.ndarray
        α, β, γ of the part (k, m, m).
    colours : tuple of int
        The colour of each class (:func:`colouring`).

    Returns
    -------
    numpy.ndarray
        Complex roots (k, 2m).
    """
    n = a.shape[-1] // len(colours)
    local = np.repeat(np.array(colours), n)
    same = local[:, None] == local[None, :]
    upper = (local[:, None] == 0) & (local[None, :] == 1)
    A = np.where(same, a, 0.0) + np.where(upper, b, 0.0)
    G = np.where(same, g, 0.0) + np.where(upper.T, b, 0.0)
    s = np.sqrt(np.linalg.eigvals(-np.linalg.solve(A, G)).astype(complex))
    return np.concatenate([s, -s], axis=-1)
