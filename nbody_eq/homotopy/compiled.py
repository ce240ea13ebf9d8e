"""The numba-compiled code of :mod:`nbody_eq.homotopy.kernel`, imported by its ``load()`` only
(importing this module imports numba).  Module-level functions, so that ``cache=True`` can key them;
compiled with ``nogil``: they touch no Python object, so tracker threads run them at once
(:mod:`nbody_eq.homotopy.threads`)."""

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.core.extending import intrinsic

from nbody_eq.homotopy.options import TINY

jit = numba.njit(cache=True, nogil=True, fastmath={"nsz", "arcp", "contract", "reassoc"}, boundscheck=False,
                 error_model="numpy")


@jit
def coefficients(kind, gamma, vals, t, w, dw):
    """The coefficients w_e = Σ_j φ_j(t) vals[j, e] of the monomials and their t-derivatives dw (nnz,)."""
    nterms, nnz = vals.shape
    if kind == 0:
        p0, p1, d0 = (1.0 - t) * gamma, t + 0j, -gamma
        for e in range(nnz):
            w[e] = p0 * vals[0, e] + p1 * vals[1, e]
            dw[e] = d0 * vals[0, e] + vals[1, e]
    else:
        for e in range(nnz):
            acc = 0j
            dacc = 0j
            for j in range(nterms - 1, -1, -1):  # Horner in t
                dacc = dacc * t + acc
                acc = acc * t + vals[j, e]
            w[e] = acc
            dw[e] = dacc


@jit
def coefficients_on(kind, gamma, vals, s, r, w, dw):
    """The coefficients at t = s (r = 0), or on a loop about t = 1 of radius r > 0 at t = 1 − r e^{2πis},
    with dw then the derivative in s (the endgame's Cauchy loops)."""
    if r > 0.0:
        e = np.exp(2j * np.pi * s)
        coefficients(kind, gamma, vals, 1.0 - r * e, w, dw)
        f = -2j * np.pi * r * e
        for i in range(dw.shape[0]):
            dw[i] *= f
    else:
        coefficients(kind, gamma, vals, s, w, dw)


@jit
def evaluate_with(row, col_a, col_b, X, chart, H, Jac, Ht, w, dw):
    """H, H_X, H_t at X into H (m,), Jac (m, m), Ht (m,) from the coefficients w, dw at the point's t."""
    m = X.shape[0]
    for i in range(m):
        H[i] = 0j
        Ht[i] = 0j
        for j in range(m):
            Jac[i, j] = 0j
    for e in range(row.shape[0]):
        k, a, b = row[e], col_a[e], col_b[e]
        xa, xb = X[a], X[b]
        p = xa * xb
        H[k] += w[e] * p
        Ht[k] += dw[e] * p
        Jac[k, a] += w[e] * xb
        Jac[k, b] += w[e] * xa
    s = 0j
    for j in range(m):
        s += chart[j] * X[j]
        Jac[m - 1, j] = chart[j]
    H[m - 1] = s - 1.0


@jit
def evaluate(kind, gamma, row, col_a, col_b, vals, X, t, chart, H, Jac, Ht, w, dw):
    """H, H_X, H_t at (X, t) into H (m,), Jac (m, m), Ht (m,); w, dw work arrays (nnz,)."""
    coefficients(kind, gamma, vals, t, w, dw)
    evaluate_with(row, col_a, col_b, X, chart, H, Jac, Ht, w, dw)


@jit
def lu(A, piv):
    """In-place LU with partial pivoting; False if a pivot is exactly zero or not finite."""
    m = A.shape[0]
    for c in range(m):
        p = c
        best = abs(A[c, c].real) + abs(A[c, c].imag)
        for r in range(c + 1, m):
            v = abs(A[r, c].real) + abs(A[r, c].imag)
            if v > best:
                best, p = v, r
        if not (best > 0.0) or not np.isfinite(best):
            return False
        piv[c] = p
        if p != c:
            for j in range(m):
                A[c, j], A[p, j] = A[p, j], A[c, j]
        inv = 1.0 / A[c, c]
        for r in range(c + 1, m):
            f = A[r, c] * inv
            if f != 0:
                A[r, c] = f
                for j in range(c + 1, m):
                    A[r, j] -= f * A[c, j]
            else:
                A[r, c] = 0j
    return True


@jit
def lu_solve(A, piv, b):
    """b <- A⁻¹ b in place from lu(A); False if the result is not finite."""
    m = A.shape[0]
    for c in range(m):
        p = piv[c]
        if p != c:
            b[c], b[p] = b[p], b[c]
    for i in range(m):
        s = b[i]
        for j in range(i):
            s -= A[i, j] * b[j]
        b[i] = s
    ok = True
    for i in range(m - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, m):
            s -= A[i, j] * b[j]
        b[i] = s / A[i, i]
        if not (np.isfinite(b[i].real) and np.isfinite(b[i].imag)):
            ok = False
    return ok


@jit
def norm(x):
    s = 0.0
    for v in x:
        s += v.real * v.real + v.imag * v.imag
    return np.sqrt(s)


@jit
def tangent(row, col_a, col_b, X, chart, out, H, Jac, Ht, w, dw, piv):
    """out = −H_X⁻¹ H_t at X (coefficients w, dw at its t); False if H_X is singular."""
    evaluate_with(row, col_a, col_b, X, chart, H, Jac, Ht, w, dw)
    if not lu(Jac, piv):
        return False
    for i in range(X.shape[0]):
        out[i] = -Ht[i]
    return lu_solve(Jac, piv, out)


@jit
def track(kind, gamma, row, col_a, col_b, vals, radius, Xall, chart_all, t_all, h_all, status, steps, hist_X,
          hist_t, nhist, work, h_max, h_min, newton_tol, max_newton, contraction, max_steps,
          endgame_start, history_ratio, inf_tol_rate, stop_at_infinity, power_min, power_spread,
          power_points, power_span, chart_drift, stall_zone, endgame_stop, settled_tol, finite_x0):
    """Track every path of Xall from t_all with steps h_all (see kernel.run); a path with radius[p] > 0 runs
    once around the loop t = 1 − r e^{2πis}, s from t_all[p] to 1 (the endgame's Cauchy loops)."""
    N, m = Xall.shape
    nnz = row.shape[0]
    history = hist_X.shape[1]
    H = np.empty(m, np.complex128)
    Ht = np.empty(m, np.complex128)
    Jac = np.empty((m, m), np.complex128)
    w = np.empty(nnz, np.complex128)
    dw = np.empty(nnz, np.complex128)
    piv = np.empty(m, np.int64)
    k1 = np.empty(m, np.complex128)
    k2 = np.empty(m, np.complex128)
    k3 = np.empty(m, np.complex128)
    k4 = np.empty(m, np.complex128)
    Z = np.empty(m, np.complex128)
    Y = np.empty(m, np.complex128)
    d = np.empty(m, np.complex128)
    tnew = np.empty(m, np.complex128)
    for p in range(N):
        X = Xall[p]
        chart = chart_all[p]
        t = t_all[p]
        h = h_all[p]
        nev = 1
        nlu = 1
        ncoef = 1
        # w, dw hold the coefficients at t = tw (the RK4 stages k2, k3 share one t, k4 and the corrector
        # another: computed once each)
        coefficients_on(kind, gamma, vals, t, radius[p], w, dw)
        tw = t
        if not tangent(row, col_a, col_b, X, chart, k1, H, Jac, Ht, w, dw, piv):
            status[p] = 2
            work[p, 0], work[p, 1], work[p, 2] = nev, nlu, ncoef
            continue
        succ = 0
        last_r = np.inf
        p_lx = np.nan
        p_ls = np.nan
        p_slope = np.nan
        p_run = 0
        p_s0 = 0.0
        moved = np.inf
        st = -1
        attempts = 0
        while st < 0 and attempts < max_steps:
            attempts += 1
            ha = min(h, 1.0 - t)
            t1 = 1.0 if ha >= 1.0 - t else t + ha
            # RK4 predictor on dX/dt = −H_X⁻¹ H_t (k1: the tangent of the last corrector solve)
            for i in range(m):
                Z[i] = X[i] + 0.5 * ha * k1[i]
            coefficients_on(kind, gamma, vals, t + 0.5 * ha, radius[p], w, dw)
            ncoef += 2  # here and at t1 below
            ok = tangent(row, col_a, col_b, Z, chart, k2, H, Jac, Ht, w, dw, piv)
            if ok:
                for i in range(m):
                    Z[i] = X[i] + 0.5 * ha * k2[i]
                ok = tangent(row, col_a, col_b, Z, chart, k3, H, Jac, Ht, w, dw, piv)
            coefficients_on(kind, gamma, vals, t1, radius[p], w, dw)
            tw = t1
            if ok:
                for i in range(m):
                    Z[i] = X[i] + ha * k3[i]
                ok = tangent(row, col_a, col_b, Z, chart, k4, H, Jac, Ht, w, dw, piv)
            nev += 3
            nlu += 3
            conv = False
            if ok:
                for i in range(m):
                    Y[i] = X[i] + ha / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                # Newton corrector at t1 (contraction required until converged); the converging
                # iteration's factorisation also gives the tangent at its point
                prev = np.inf
                for _ in range(max_newton):
                    evaluate_with(row, col_a, col_b, Y, chart, H, Jac, Ht, w, dw)
                    nev += 1
                    nlu += 1
                    if not lu(Jac, piv):
                        ok = False
                        break
                    for i in range(m):
                        d[i] = -H[i]
                    if not lu_solve(Jac, piv, d):
                        ok = False
                        break
                    for i in range(m):
                        Y[i] += d[i]
                    nd = norm(d) / max(norm(Y), TINY)
                    if not (nd <= contraction * prev or nd < newton_tol):
                        ok = False
                        break
                    prev = nd
                    if nd < newton_tol:
                        for i in range(m):
                            tnew[i] = -Ht[i]
                        ok = lu_solve(Jac, piv, tnew)
                        conv = ok
                        break
                if ok:
                    for i in range(m):
                        if not (np.isfinite(Y[i].real) and np.isfinite(Y[i].imag)):
                            ok = False
            acc = ok and conv
            if acc:
                for i in range(m):
                    Z[i] = Y[i] - X[i]
                moved = norm(Z) / norm(Y)
                for i in range(m):
                    X[i] = Y[i]
                    k1[i] = tnew[i]
                t = t1
                steps[p] += 1
                succ += 1
                if succ >= 3:
                    h = min(2.0 * h, h_max)
                    succ = 0
                r = 1.0 - t
                if r < endgame_start:
                    if r * history_ratio <= last_r:  # endgame history (ring buffer)
                        slot = nhist[p] % history
                        for i in range(m):
                            hist_X[p, slot, i] = X[i]
                        hist_t[p, slot] = t
                        nhist[p] += 1
                        last_r = r
                    if stop_at_infinity and t < 1.0:
                        x0rel = abs(X[0]) / norm(X)
                        lx, ls = np.log(max(x0rel, TINY)), np.log(r)
                        slope = (lx - p_lx) / (ls - p_ls)
                        steady = slope >= power_min and abs(slope - p_slope) <= power_spread * slope
                        p_run = p_run + 1 if steady else 0
                        if steady and p_run == 1:
                            p_s0 = np.exp(p_ls)
                        p_lx, p_ls, p_slope = lx, ls, slope
                        if p_run >= power_points - 2 and x0rel < inf_tol_rate and p_s0 >= power_span * r:
                            st = 3
                # re-choose the chart when |X| drifts (the tangent is recomputed on the new chart)
                nrm = norm(X)
                if nrm > chart_drift or nrm < 1.0 / chart_drift:
                    for i in range(m):
                        X[i] = X[i] / nrm
                        chart[i] = np.conj(X[i])
                    if tw != t:
                        coefficients_on(kind, gamma, vals, t, radius[p], w, dw)
                        ncoef += 1
                        tw = t
                    if not tangent(row, col_a, col_b, X, chart, k1, H, Jac, Ht, w, dw, piv):
                        for i in range(m):
                            k1[i] = 0j
                    nev += 1
                    nlu += 1
                if t >= 1.0:
                    st = 0
            else:
                h *= 0.5
                succ = 0
                if h < h_min:
                    st = 1 if 1.0 - t < stall_zone else 2
                if 1.0 - t < endgame_stop and moved < settled_tol:
                    if abs(X[0]) >= finite_x0 * norm(X):
                        st = 1
        status[p] = st if st >= 0 else 2  # still active: out of steps
        t_all[p] = t
        h_all[p] = h
        work[p, 0], work[p, 1], work[p, 2] = nev, nlu, ncoef



# ------------------------------------------------------------------------------------ endpoint work
@jit
def inverse_frobenius(Jac, piv, col):
    """‖R⁻¹‖_F of R = Jac with its rows scaled to unit norm (Jac is overwritten by R's LU); −1 when R is
    singular (a zero row, a zero pivot, or a non-finite inverse)."""
    m = Jac.shape[0]
    for i in range(m):
        s = 0.0
        for j in range(m):
            s += Jac[i, j].real * Jac[i, j].real + Jac[i, j].imag * Jac[i, j].imag
        if not (s > 0.0) or not np.isfinite(s):
            return -1.0
        s = 1.0 / np.sqrt(s)
        for j in range(m):
            Jac[i, j] *= s
    if not lu(Jac, piv):
        return -1.0
    total = 0.0
    for k in range(m):
        for i in range(m):
            col[i] = 0j
        col[k] = 1.0
        if not lu_solve(Jac, piv, col):
            return -1.0
        total += norm(col) ** 2
    return np.sqrt(total)


@jit
def newton_at(kind, gamma, row, col_a, col_b, vals, Xall, t_all, chart_all, iters, nd_out, ok_out, inv_out):
    """``iters`` Newton steps on H(·, t) = 0 for every row of Xall (updated in place; a step whose
    system is singular is not taken and leaves ``ok_out`` False), the last update relative to |X| into
    ``nd_out`` and ‖R⁻¹‖_F of the row-scaled Jacobian at the final point into ``inv_out``
    (:func:`inverse_frobenius`)."""
    N, m = Xall.shape
    nnz = row.shape[0]
    H = np.empty(m, np.complex128)
    Ht = np.empty(m, np.complex128)
    Jac = np.empty((m, m), np.complex128)
    w = np.empty(nnz, np.complex128)
    dw = np.empty(nnz, np.complex128)
    piv = np.empty(m, np.int64)
    d = np.empty(m, np.complex128)
    for p in range(N):
        X = Xall[p]
        ok = True
        nd = 0.0
        for _ in range(iters):
            evaluate(kind, gamma, row, col_a, col_b, vals, X, t_all[p], chart_all[p], H, Jac, Ht, w, dw)
            for i in range(m):
                d[i] = -H[i]
            ok = lu(Jac, piv) and lu_solve(Jac, piv, d)
            if ok:
                for i in range(m):
                    X[i] += d[i]
                nd = norm(d) / max(norm(X), TINY)
            else:
                nd = 0.0
        ok_out[p] = ok
        nd_out[p] = nd
        evaluate(kind, gamma, row, col_a, col_b, vals, X, t_all[p], chart_all[p], H, Jac, Ht, w, dw)
        inv_out[p] = inverse_frobenius(Jac, piv, d)


# Error-free transformations (the FMA product, Knuth's sum): exact in IEEE double arithmetic, so compiled
# without fastmath (reassociation or contraction would cancel the error terms), and so is every function
# that calls them (numba may compile a callee with its caller's flags).
exact = numba.njit(cache=True, nogil=True, boundscheck=False, error_model="numpy")


@intrinsic
def fma(typingctx, a, b, c):
    """a b + c rounded once (LLVM's llvm.fma: the instruction where the CPU has it, else libm's fma)."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen


@exact
def two_prod(a, b):
    """p, e with p = fl(a b) and p + e = a b exactly."""
    p = a * b
    return p, fma(a, b, -p)


@exact
def add_triple(v, a, b, acc):
    """acc (3,) += v a b: acc[0] + acc[1] the compensated sum of the leading parts (Sum2 of Ogita, Rump and
    Oishi), acc[2] the sum of the products' small parts; the result is accurate to about eps² of the terms."""
    h, l1 = two_prod(a, b)
    p, l2 = two_prod(v, h)
    s = acc[0] + p
    z = s - acc[0]
    acc[1] += (acc[0] - (s - z)) + (p - z)
    acc[0] = s
    acc[2] += l2 + v * l1


@exact
def residual_dd(row, col_a, col_b, vr, vi, xr, xi, cplx, out_r, out_i, acc):
    """F_k = Σ_e v_e X_a X_b (X = (1, x)) in compensated double-double accumulation, rounded to double
    into out_r, out_i; with ``cplx`` False (real forms and real x) the imaginary parts are not computed."""
    neq = out_r.shape[0]
    for k in range(neq):
        for c in range(6):
            acc[k, c] = 0.0
    for e in range(row.shape[0]):
        k, a, b = row[e], col_a[e], col_b[e]
        ar = 1.0 if a == 0 else xr[a - 1]
        br = 1.0 if b == 0 else xr[b - 1]
        re = acc[k, 0:3]
        add_triple(vr[e], ar, br, re)
        if cplx:
            ai = 0.0 if a == 0 else xi[a - 1]
            bi = 0.0 if b == 0 else xi[b - 1]
            im = acc[k, 3:6]
            add_triple(-vr[e], ai, bi, re)
            add_triple(-vi[e], ar, bi, re)
            add_triple(-vi[e], ai, br, re)
            add_triple(vr[e], ar, bi, im)
            add_triple(vr[e], ai, br, im)
            add_triple(vi[e], ar, br, im)
            add_triple(-vi[e], ai, bi, im)
    for k in range(neq):
        out_r[k] = acc[k, 0] + (acc[k, 1] + acc[k, 2])
        out_i[k] = acc[k, 3] + (acc[k, 4] + acc[k, 5]) if cplx else 0.0


@jit
def affine_eval(row, col_a, col_b, v, x, F, Jac):
    """F (neq,) and dF/dx (neq, nvar) of F_k = Σ_e v_e X_a X_b at the affine point x (X = (1, x))."""
    neq = F.shape[0]
    for k in range(neq):
        F[k] = 0j
        for j in range(neq):
            Jac[k, j] = 0j
    for e in range(row.shape[0]):
        k, a, b = row[e], col_a[e], col_b[e]
        xa = 1.0 + 0j if a == 0 else x[a - 1]
        xb = 1.0 + 0j if b == 0 else x[b - 1]
        F[k] += v[e] * xa * xb
        if a > 0:
            Jac[k, a - 1] += v[e] * xb
        if b > 0:
            Jac[k, b - 1] += v[e] * xa


@exact  # not fastmath: it calls the error-free transformations, which must not inherit fastmath flags
def refine_affine(row, col_a, col_b, v, xall, iters, extended_from, cplx, last):
    """Newton on F(x) = 0 for every row of xall (in place): ``iters`` steps, the residual of steps
    k >= ``extended_from`` in compensated arithmetic (:func:`residual_dd`); a singular step is not
    taken.  The last update relative to |x| into ``last`` (inf when no step was taken)."""
    N, nvar = xall.shape
    F = np.empty(nvar, np.complex128)
    Jac = np.empty((nvar, nvar), np.complex128)
    piv = np.empty(nvar, np.int64)
    fr = np.empty(nvar)
    fi = np.empty(nvar)
    xr = np.empty(nvar)
    xi = np.empty(nvar)
    acc = np.empty((nvar, 6))
    vr = v.real.copy()
    vi = v.imag.copy()
    for p in range(N):
        x = xall[p]
        last[p] = np.inf
        for k in range(iters):
            affine_eval(row, col_a, col_b, v, x, F, Jac)
            if k >= extended_from:
                for i in range(nvar):
                    xr[i] = x[i].real
                    xi[i] = x[i].imag
                residual_dd(row, col_a, col_b, vr, vi, xr, xi, cplx, fr, fi, acc)
                for i in range(nvar):
                    F[i] = fr[i] + 1j * fi[i]
            for i in range(nvar):
                F[i] = -F[i]
            if lu(Jac, piv) and lu_solve(Jac, piv, F):
                for i in range(nvar):
                    x[i] += F[i]
                last[p] = norm(F) / max(norm(x), TINY)
            else:
                last[p] = 0.0


@exact
def residuals_dd(row, col_a, col_b, vr, vi, xr_all, xi_all, cplx, out):
    """|F_k(x)| of every row in compensated arithmetic (:func:`residual_dd`) into out (N, neq)."""
    N, nvar = xr_all.shape
    fr = np.empty(nvar)
    fi = np.empty(nvar)
    acc = np.empty((nvar, 6))
    for p in range(N):
        residual_dd(row, col_a, col_b, vr, vi, xr_all[p], xi_all[p], cplx, fr, fi, acc)
        for k in range(nvar):
            out[p, k] = np.sqrt(fr[k] * fr[k] + fi[k] * fi[k])
