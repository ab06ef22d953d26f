"""The three H-infinity designs of Section IV-B.

Every design returns a :class:`Design` whose ``K`` is the ``R^8`` gain of the
control law ``theta' = N^+ K vec e``.  With ``N N^+ = I`` the error dynamics
(8) close to ``vec e' = -K vec e - B_w omega``.

How the three results fit together
----------------------------------
*Theorem 1.*  With ``V = e^T P e``, ``V' = -2 e^T P (K e + B_w omega)``.  The
LMI (9) is the bounded-real lemma of this closed loop exactly when
``P K = G`` (then ``P K + K^T P = 2 G``), i.e. for the gain ``K = P^-1 G``
printed in the theorem.  The proof writes the law as ``N^+ K' P e`` and sets
``G = P K' P``: its ``K'`` is a different matrix, ``K' = P^-1 G P^-1``, and the
gain it applies, ``K' P = P^-1 G``, is the same.  So statement and proof
agree once the two uses of the letter ``K`` are told apart; the gain to
implement is ``P^-1 G``.

*Theorem 2.*  The proof's ``K'`` is chosen as eq. (12),
``K' = (B_w B_w^T / gamma^2 + M) / 2``; the Schur complement of (9) becomes
``I - P M P < 0`` (eq. (13)), which the ARE (11) with ``A = 0``,
``C = alpha I`` gives as ``P M P = alpha I > I`` for ``alpha > 1``.  The
applied gain is ``K = K' P`` (the theorem's ``K-bar``).

*Corollary 1.*  With ``M = sigma I`` the proof solves ``sigma P P = alpha^2 I``
(``alpha`` squared, not the ``alpha I`` of Theorem 2), so ``P = alpha /
sqrt(sigma) I`` and eq. (15).  Eq. (14) as printed is this ``alpha^2``
version: ``closed_form_gain(Bw, gamma, alpha)`` equals
``are_gain(Bw, gamma, alpha**2, sigma_hat I)``.  The "norm" minimised over
``sigma`` is the Frobenius norm (the paper writes ``||.||_2`` and says
Frobenius); the intermediate trace line prints ``sigma^2 I / gamma^2`` where
``sigma^2 I`` is meant, and the final formula is right.
"""

from dataclasses import dataclass, field

import numpy as np

from ._validation import as_array

__all__ = ["Design", "lmi_gain", "are_gain", "closed_form_gain", "sigma_hat", "closed_form_gain_norm",
           "verify_lmi"]

#: Relative tolerance of the independent checks of a returned certificate:
#: eigenvalues are computed to about ``n eps ||A||``; ``2**10 eps`` leaves room
#: for the 9 x 9 LMI matrix and for the ARE residual of scipy's Schur method.
CHECK_TOLERANCE = 2.0**10 * np.finfo(float).eps


@dataclass(frozen=True, eq=False)
class Design:
    """A gain ``K`` for the law ``theta' = N^+ K vec e`` and its certificate.

    Attributes
    ----------
    name : str
        ``"Theorem 1 (LMI)"``, ``"Theorem 2 (ARE)"`` or ``"Corollary 1"``.
    K : numpy.ndarray, shape (8, 8)
        The ``R^8`` gain.
    gamma : float
        The prescribed attenuation level.
    alpha : float or None
        The scalar ``alpha > 1`` of Theorem 2 / Corollary 1.
    P, G : numpy.ndarray, shape (8, 8)
        The certificate of LMI (9): ``K = P^-1 G``.
    M : numpy.ndarray or None
        Theorem 2's positive definite ``M`` (``sigma I`` for Corollary 1).
    sigma : float or None
        Corollary 1's ``sigma_hat``.
    report : dict
        Solver status and the margins of the independently verified conditions:
        ``lmi_max_eig`` (largest eigenvalue of the matrix of (9), < 0),
        ``P_min_eig``, ``G_min_eig`` (> 0), ...
    """

    name: str
    K: np.ndarray
    gamma: float
    alpha: float = None
    P: np.ndarray = None
    G: np.ndarray = None
    M: np.ndarray = None
    sigma: float = None
    report: dict = field(default_factory=dict)


# --- input checks --------------------------------------------------------------

def _check_bw(Bw):
    Bw = as_array(Bw, "Bw")
    if Bw.ndim == 1:
        Bw = Bw[:, None]
    if Bw.ndim != 2 or Bw.shape[0] != 8 or Bw.shape[1] < 1:
        raise ValueError(f"Bw must have shape (8,) or (8, m), got {Bw.shape}")
    if not np.any(Bw):
        raise ValueError("Bw is zero: there is no disturbance to attenuate")
    return Bw


def _check_gamma(gamma):
    gamma = float(as_array(gamma, "gamma", ndim_min=0))
    if not gamma > 0:
        raise ValueError(f"gamma must be > 0, got {gamma}")
    return gamma


def _check_alpha(alpha):
    alpha = float(as_array(alpha, "alpha", ndim_min=0))
    if not alpha > 1:
        raise ValueError(f"alpha must be > 1 (Theorem 2 needs C_ARE = alpha I > I), got {alpha}")
    return alpha


def _check_spd(M, name, n=8):
    M = as_array(M, name, ndim_min=2)
    if M.shape != (n, n):
        raise ValueError(f"{name} must have shape ({n}, {n}), got {M.shape}")
    if not np.allclose(M, M.T, rtol=0, atol=CHECK_TOLERANCE * np.abs(M).max()):
        raise ValueError(f"{name} must be symmetric")
    M = 0.5 * (M + M.T)
    low = np.linalg.eigvalsh(M)[0]
    if not low > CHECK_TOLERANCE * np.abs(M).max():
        raise ValueError(f"{name} must be positive definite; its smallest eigenvalue is {low:.3e}")
    return M


# --- the certificate -------------------------------------------------------------

def lmi_matrix(P, G, Bw, gamma):
    """The matrix of LMI (9): ``[[I - 2G, -P B_w], [-B_w^T P, -gamma^2 I]]``."""
    n, m = Bw.shape
    return np.block([[np.eye(n) - 2 * G, -P @ Bw], [-(P @ Bw).T, -gamma**2 * np.eye(m)]])


def verify_lmi(P, G, Bw, gamma):
    """Check Theorem 1's conditions with numpy eigenvalues, independently of any solver.

    Conditions: ``P = P^T > 0``, ``G = G^T > 0`` and the matrix of (9) ``< 0``.
    The LMI is also checked in the scaled form ``diag(I, I/gamma) (9)
    diag(I, I/gamma)`` (same sign, better conditioned when ``gamma`` is small).

    Returns
    -------
    dict
        ``P_min_eig``, ``G_min_eig``, ``lmi_max_eig``, ``lmi_scaled_max_eig``,
        ``symmetry_error``.

    Raises
    ------
    ValueError
        If any condition fails (beyond the rounding tolerance
        :data:`CHECK_TOLERANCE` relative to the matrices' size).
    """
    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    sym = max(np.abs(P - P.T).max() / np.abs(P).max(), np.abs(G - G.T).max() / np.abs(G).max())
    if sym > CHECK_TOLERANCE:
        raise ValueError(f"P and G must be symmetric (relative asymmetry {sym:.3e})")
    Ps, Gs = 0.5 * (P + P.T), 0.5 * (G + G.T)
    L = lmi_matrix(Ps, Gs, Bw, gamma)
    scale = np.ones(L.shape[0])
    scale[8:] = 1.0 / gamma
    Ls = L * scale[:, None] * scale[None, :]
    report = {
        "P_min_eig": float(np.linalg.eigvalsh(Ps)[0]),
        "G_min_eig": float(np.linalg.eigvalsh(Gs)[0]),
        "lmi_max_eig": float(np.linalg.eigvalsh(L)[-1]),
        "lmi_scaled_max_eig": float(np.linalg.eigvalsh(Ls)[-1]),
        "symmetry_error": float(sym),
    }
    if not report["P_min_eig"] > 0:
        raise ValueError(f"P is not positive definite (smallest eigenvalue {report['P_min_eig']:.3e})")
    if not report["G_min_eig"] > 0:
        raise ValueError(f"G is not positive definite (smallest eigenvalue {report['G_min_eig']:.3e})")
    if not (report["lmi_max_eig"] < 0 and report["lmi_scaled_max_eig"] < 0):
        raise ValueError("LMI (9) does not hold: the largest eigenvalue of its matrix is "
                         f"{report['lmi_max_eig']:.3e} (scaled: {report['lmi_scaled_max_eig']:.3e})")
    return report


# --- Theorem 1 --------------------------------------------------------------------

class _ScaledLMI:
    """LMI (9) in scaled variables, as a parametrised cvxpy problem.

    With ``beta = ||B_w||_2`` and ``P = (gamma / beta) Q``, the congruence
    ``diag(I, I/gamma)`` turns (9) into ``[[I - 2G, -Q B_w/beta], [., -I]] < 0``:
    every block is of order one whatever ``gamma`` is.  The bound ``G <= t P``
    becomes ``G <= tau Q`` with ``tau = t gamma / beta`` (the infimum over
    feasible points is ``tau = 1`` for one disturbance column).  For a given
    ``tau`` the problem maximises the common margin ``s`` of
    ``Q >= s I``, ``G >= s I``, ``LMI <= -s I`` with ``Q <= I`` (a normalisation
    that keeps the problem bounded; ``Q`` is free up to scale in the bound
    ``G <= tau Q`` only through the LMI), so it is always strictly feasible and
    the solver never has to certify infeasibility.
    """

    def __init__(self, Bw, gamma, bounded, solver):
        import cvxpy as cp

        n, m = Bw.shape
        self.beta = float(np.linalg.norm(Bw, 2))
        self.gamma = gamma
        self.solver = solver
        self.Q = cp.Variable((n, n), symmetric=True)
        self.G = cp.Variable((n, n), symmetric=True)
        self.s = cp.Variable()
        self.tau = cp.Parameter(nonneg=True)
        I, Im = np.eye(n), np.eye(m)
        QB = self.Q @ (Bw / self.beta)
        lmi = cp.bmat([[I - 2 * self.G, -QB], [-QB.T, -Im]])
        constraints = [self.Q >> self.s * I, self.G >> self.s * I, lmi << -self.s * np.eye(n + m),
                       self.Q << I, self.s <= 1]
        if bounded:
            constraints.append(self.tau * self.Q - self.G >> 0)
        self.problem = cp.Problem(cp.Maximize(self.s), constraints)

    def solve(self, tau=0.0):
        import cvxpy as cp

        self.tau.value = tau
        try:
            self.problem.solve(solver=self.solver)
        except cp.error.SolverError as exc:
            raise ValueError(f"the LMI solver {self.solver} failed: {exc}") from exc
        if self.problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or self.s.value is None:
            raise ValueError(f"the LMI solver {self.solver} returned status {self.problem.status!r}")
        scale = self.gamma / self.beta
        Q = 0.5 * (self.Q.value + self.Q.value.T)
        G = 0.5 * (self.G.value + self.G.value.T)
        return float(self.s.value), scale * Q, G, self.problem.status


def lmi_gain(Bw, gamma, *, objective="min_gain_norm", margin=1e-6, rel_tol=1e-4, solver="CLARABEL"):
    """Theorem 1: solve LMI (9) for ``P, G > 0`` and return ``K = P^-1 G``.

    The LMI is solved in the congruent form ``diag(I, I/gamma) (9)
    diag(I, I/gamma) <= -margin I`` (the ``-gamma^2 I`` block of (9) is tiny
    for small ``gamma``; scaled, both diagonal blocks are of order one), with
    ``P >= margin I`` and ``G >= margin I`` to make the strict inequalities
    strict.

    Objective.  The LMI has a cone of solutions and their gains range from
    barely sufficient to arbitrarily large.  ``"min_gain_norm"`` returns the
    smallest ``t`` (to relative accuracy ``rel_tol``) for which (9) and
    ``G <= t P`` are feasible: ``G <= t P`` says that every eigenvalue of
    ``K = P^-1 G`` (which is similar to ``P^-1/2 G P^-1/2``, so has real
    positive eigenvalues) is at most ``t``.  This generalized-eigenvalue
    problem is quasi-convex and is solved by bisection on ``t``, one convex
    feasibility problem per step.  Minimising ``||P^-1 G||_2`` directly is not
    convex; minimising ``||G||`` with ``P`` normalised (``P >= I``) is, but it
    is not scale invariant (it pins ``P`` at the wrong scale and returns gains
    of order ``B_w^T B_w / gamma^2``).  For a single disturbance column the
    infimum is ``t* = ||B_w|| / gamma`` (``K -> t* I``: the DC gain
    ``||K^-1 B_w||`` must not exceed ``gamma``, so no gain with all
    eigenvalues below ``||B_w|| / gamma`` can work for ``K = kI``), which the
    tests check.  ``"feasibility"`` returns the solver's first feasible point
    of (9), the theorem as stated.

    Parameters
    ----------
    Bw : array_like, shape (8, m)
    gamma : float
        Prescribed H-infinity level, > 0.
    objective : {"min_gain_norm", "feasibility"}
    margin : float
        Strictness margin of every inequality (on the scaled LMI).
    rel_tol : float
        Relative accuracy of the bisection on ``t``.
    solver : str
        cvxpy solver; CLARABEL (interior point, accurate) by default.

    Returns
    -------
    Design
        ``report`` holds the solver status, the bisection bound ``t``,
        ``largest_eigenvalue_K``, ``gain_norm`` (spectral norm of ``K``) and the
        margins of :func:`verify_lmi`.

    Raises
    ------
    ValueError
        On bad input, an infeasible LMI, or a solution that fails the
        independent check.
    """
    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    margin = float(margin)
    if not margin > 0:
        raise ValueError(f"margin must be > 0, got {margin}")
    if objective not in ("min_gain_norm", "feasibility"):
        raise ValueError(f"objective must be 'min_gain_norm' or 'feasibility', got {objective!r}")

    report = {"solver": solver, "objective": objective, "margin": margin}
    if objective == "feasibility":
        s, P, G, status = _ScaledLMI(Bw, gamma, False, solver).solve()
        if not s >= margin:
            raise ValueError(f"LMI (9) is infeasible: the best margin is {s:.3e} < {margin:.3e}")
        report.update(status=status, solver_margin=s)
    else:
        lmi = _ScaledLMI(Bw, gamma, True, solver)
        upper = 4.0                    # tau = 4: K = 4 ||Bw|| / gamma I is feasible with margin
        best = lmi.solve(upper)
        if not best[0] >= margin:
            raise ValueError(f"LMI (9) is infeasible: the best margin is {best[0]:.3e} < {margin:.3e}")
        lower, steps = 0.0, 0
        while upper - lower > rel_tol * upper:
            mid = 0.5 * (lower + upper)
            trial = lmi.solve(mid)
            if trial[0] >= margin:
                upper, best = mid, trial
            else:
                lower = mid
            steps += 1
        s, P, G, status = best
        report.update(status=status, solver_margin=s, t=upper * lmi.beta / gamma, bisection_steps=steps)
    report.update(verify_lmi(P, G, Bw, gamma))
    K = np.linalg.solve(P, G)
    report["largest_eigenvalue_K"] = float(np.max(np.linalg.eigvals(K).real))
    report["gain_norm"] = float(np.linalg.norm(K, 2))
    return Design(name="Theorem 1 (LMI)", K=K, gamma=gamma, P=P, G=G, report=report)


# --- Theorem 2 --------------------------------------------------------------------

def are_gain(Bw, gamma, alpha, M):
    """Theorem 2: ``K = (B_w B_w^T / gamma^2 + M) P / 2`` with ``P`` from the ARE (11).

    The ARE ``A^T P + P A - P M P + C = 0`` with ``A = 0`` and ``C = alpha I``
    is ``P M P = alpha I``; it is solved with
    :func:`scipy.linalg.solve_continuous_are` (``a = 0``, ``b = I``,
    ``r = M^-1``, ``q = alpha I``), its residual checked, and the certificate
    ``G = P K`` checked against LMI (9) by :func:`verify_lmi`.  (The unique
    positive definite solution is ``sqrt(alpha) M^-1/2``.)

    Parameters
    ----------
    Bw : array_like, shape (8, m)
    gamma : float, > 0
    alpha : float, > 1
    M : array_like, shape (8, 8), symmetric positive definite

    Returns
    -------
    Design
        ``report`` holds ``are_residual`` (relative), and the LMI margins.

    Raises
    ------
    ValueError
        On bad input (``gamma <= 0``, ``alpha <= 1``, ``M`` not SPD, wrong
        shapes) or a failed check.
    """
    from scipy.linalg import solve_continuous_are

    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    alpha = _check_alpha(alpha)
    M = _check_spd(M, "M")
    n = Bw.shape[0]
    # P M P = alpha I is solved for M / ||M|| and rescaled (P = P_unit / sqrt(||M||)): sigma_hat grows as
    # 1/gamma^2, and an unscaled r = M^-1 of order 1e-8 costs scipy's Schur method digits.
    scale = np.linalg.norm(M, 2)
    try:
        P_unit = solve_continuous_are(np.zeros((n, n)), np.eye(n), alpha * np.eye(n), np.linalg.inv(M / scale))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"the ARE (11) could not be solved: {exc}") from exc
    P = 0.5 * (P_unit + P_unit.T) / np.sqrt(scale)
    residual = np.abs(P @ M @ P - alpha * np.eye(n)).max() / alpha
    if not residual < 2.0**10 * CHECK_TOLERANCE * np.linalg.cond(M):
        raise ValueError(f"the ARE (11) solution has a large relative residual {residual:.3e}")
    K_prime = 0.5 * (Bw @ Bw.T / gamma**2 + M)           # eq. (12)
    K = K_prime @ P
    G = P @ K_prime @ P
    report = {"solver": "scipy.linalg.solve_continuous_are", "are_residual": float(residual)}
    report.update(verify_lmi(P, G, Bw, gamma))
    report["gain_norm"] = float(np.linalg.norm(K, 2))
    return Design(name="Theorem 2 (ARE)", K=K, gamma=gamma, alpha=alpha, P=P, G=G, M=M, report=report)


# --- Corollary 1 ------------------------------------------------------------------

def sigma_hat(Bw, gamma):
    """Corollary 1's ``sigma_hat = sqrt(2) B_w^T B_w / (4 gamma^2)``.

    It minimises the Frobenius norm of eq. (15) over ``sigma``.  For several
    disturbance columns (``m > 1``) the same minimisation gives
    ``||B_w^T B_w||_F / (sqrt(8) gamma^2)``, which is what is returned (it
    reduces to the paper's formula for ``m = 1``).
    """
    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    return float(np.linalg.norm(Bw.T @ Bw) / (np.sqrt(8.0) * gamma**2))


def closed_form_gain_norm(Bw, gamma, alpha):
    """The paper's norm of Corollary 1's gain, ``(alpha/gamma) sqrt((1 + sqrt 8) B_w^T B_w / 2)``.

    It is the Frobenius norm of eq. (14).  For ``m > 1`` the general value
    ``(alpha/gamma) sqrt((sqrt 8 ||B_w^T B_w||_F + ||B_w||_F^2) / 2)`` is
    returned (equal to the paper's for ``m = 1``).
    """
    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    alpha = _check_alpha(alpha)
    c = np.linalg.norm(Bw.T @ Bw)
    t = np.linalg.norm(Bw) ** 2
    return float(alpha / gamma * np.sqrt((np.sqrt(8.0) * c + t) / 2))


def closed_form_gain(Bw, gamma, alpha):
    """Corollary 1: the closed-form gain of eq. (14).

    .. math::

        \\bar K = \\frac{1}{\\gamma}\\Big(B_w B_w^T + \\frac{\\sqrt 2}{4} B_w^T B_w I\\Big)
                 \\frac{\\alpha}{\\sqrt{\\sqrt 2\\, B_w^T B_w}}

    computed as eq. (15), ``alpha / (2 sqrt(sigma)) (B_w B_w^T / gamma^2 +
    sigma I)`` with ``sigma = sigma_hat``, which is eq. (14) for one disturbance
    column and its generalisation (see :func:`sigma_hat`) for several.  The
    certificate is ``P = alpha / sqrt(sigma) I`` (from ``sigma P P = alpha^2
    I``, the corollary's proof) and ``G = P K``; it is checked against LMI (9).
    This equals :func:`are_gain` with ``alpha**2`` and ``M = sigma_hat I``.

    Parameters
    ----------
    Bw : array_like, shape (8, m)
    gamma : float, > 0
    alpha : float, > 1

    Returns
    -------
    Design
        ``report["frobenius_norm"]`` equals :func:`closed_form_gain_norm`.
    """
    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    alpha = _check_alpha(alpha)
    n = Bw.shape[0]
    sigma = sigma_hat(Bw, gamma)
    p = alpha / np.sqrt(sigma)
    K = 0.5 * p * (Bw @ Bw.T / gamma**2 + sigma * np.eye(n))     # eq. (15)
    P = p * np.eye(n)
    G = P @ K
    report = {"solver": "closed form"}
    report.update(verify_lmi(P, G, Bw, gamma))
    report["frobenius_norm"] = float(np.linalg.norm(K))
    report["gain_norm"] = float(np.linalg.norm(K, 2))
    return Design(name="Corollary 1", K=K, gamma=gamma, alpha=alpha, P=P, G=G, M=sigma * np.eye(n),
                  sigma=sigma, report=report)
