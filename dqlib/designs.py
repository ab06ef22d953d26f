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
``I - P M P < 0`` (eq. (13)), which the ARE (11) with ``A_ARE = 0``,
``C_ARE = c I`` gives as ``P M P = c I > I`` for ``c > 1`` (the paper's
``alpha``; :func:`are_gain` calls it ``c_are``).  The applied gain is
``K = K' P`` (the theorem's ``K-bar``).

*Corollary 1.*  With ``M = sigma I`` the proof solves ``sigma P P = alpha^2 I``
(``alpha`` squared, not Theorem 2's ``alpha I``), so ``P = alpha /
sqrt(sigma) I`` and eq. (15).  Eq. (14) as printed is this ``alpha^2``
version.  To keep one meaning per name, :func:`are_gain` calls Theorem 2's
scalar ``c_are`` (``C_ARE = c_are I``) and :func:`closed_form_gain` calls
Corollary 1's ``alpha`` (it enters the gain linearly):
``closed_form_gain(Bw, gamma, alpha).K == are_gain(Bw, gamma, alpha**2, sigma_hat I).K``.
The "norm" minimised over
``sigma`` is the Frobenius norm (the paper writes ``||.||_2`` and says
Frobenius); the intermediate trace line prints ``sigma^2 I / gamma^2`` where
``sigma^2 I`` is meant, and the final formula is right.
"""

from dataclasses import dataclass, field

import numpy as np

from ._validation import as_disturbance_matrix, as_positive_scalar, check_shape

__all__ = ["Certificate", "Design", "lmi_gain", "are_gain", "closed_form_gain", "sigma_hat",
           "closed_form_gain_norm", "lmi_matrix", "verify_lmi", "CHECK_TOLERANCE", "MIN_REL_TOL"]

#: Relative tolerance of the independent checks of a returned certificate:
#: eigenvalues are computed to about ``n eps ||A||``; ``2**10 eps`` leaves room
#: for the 9 x 9 LMI matrix and for the ARE residual of scipy's Schur method.
CHECK_TOLERANCE = 2.0**10 * np.finfo(float).eps

#: Tightest relative accuracy accepted for :func:`lmi_gain`'s bisection: the
#: interior-point solver meets its constraints to about 1e-8, so a tighter
#: bisection would only chase solver noise (and ``rel_tol`` below about 1e-16
#: would never terminate in floating point).
MIN_REL_TOL = 1e-9


@dataclass(frozen=True, eq=False)
class Certificate:
    """The variables of LMI (9) that certify a design, and their margins.

    Attributes
    ----------
    P : numpy.ndarray, shape (8, 8)
        ``P = P^T > 0``, the Lyapunov matrix of eq. (10).
    G : numpy.ndarray, shape (8, 8)
        ``G = G^T > 0`` with ``G = P K`` (the applied gain is ``K = P^-1 G``).
    lmi_max_eig : float
        Largest eigenvalue of the scaled LMI matrix ``diag(I, I/gamma) (9)
        diag(I, I/gamma)`` (< 0; same sign as (9), well conditioned for any
        ``gamma``).
    P_min_eig : float
        Smallest eigenvalue of ``P`` (> 0).
    G_min_eig : float
        Smallest eigenvalue of ``G`` (> 0).
    schur_max_eig : float or None
        Largest eigenvalue of the well-scaled Schur complement on which
        :func:`verify_lmi` decides (< 0).
    """

    P: np.ndarray
    G: np.ndarray
    lmi_max_eig: float
    P_min_eig: float
    G_min_eig: float
    schur_max_eig: float = None


@dataclass(frozen=True, eq=False)
class Design:
    """A gain ``K`` for the law ``theta' = N^+ K vec e`` and its certificate.

    Every design function returns this type with the same fields; what is not
    defined for a design is ``None``.

    Attributes
    ----------
    name : str
        ``"Theorem 1 (LMI)"``, ``"Theorem 2 (ARE)"`` or ``"Corollary 1"``.
    K : numpy.ndarray, shape (8, 8)
        The ``R^8`` gain (``K-bar`` of Theorem 2 and Corollary 1).
    gamma : float
        The prescribed attenuation level of Definition 1.
    certificate : Certificate
        ``P``, ``G = P K`` and the margins of LMI (9), checked by
        :func:`verify_lmi`.
    info : dict
        ``solver``, ``status`` and ``objective`` (always), and the solver's
        extras under ``info["extras"]``.
    alpha : float or None
        Corollary 1's ``alpha > 1`` (enters eq. (14) linearly).
    c_are : float or None
        The scalar of ``C_ARE = c_are I`` in the ARE (11), ``> 1`` (Theorem 2;
        ``alpha**2`` for Corollary 1).
    M : numpy.ndarray or None
        Theorem 2's positive definite ``M`` (``sigma I`` for Corollary 1).
    sigma : float or None
        Corollary 1's ``sigma_hat``.
    """

    name: str
    K: np.ndarray
    gamma: float
    certificate: Certificate
    info: dict = field(default_factory=dict)
    alpha: float = None
    c_are: float = None
    M: np.ndarray = None
    sigma: float = None

    @property
    def spectral_norm(self):
        """``||K||_2``, the largest singular value of ``K``."""
        return float(np.linalg.norm(self.K, 2))

    @property
    def frobenius_norm(self):
        """``||K||_F``, the norm Corollary 1 minimises over ``M = sigma I``."""
        return float(np.linalg.norm(self.K))


def _info(solver, status, objective, **extras):
    return {"solver": solver, "status": status, "objective": objective, "extras": extras}


# --- input checks --------------------------------------------------------------

def _check_bw(Bw):
    Bw = as_disturbance_matrix(Bw, "Bw")
    if not np.any(Bw):
        raise ValueError("Bw is zero: there is no disturbance to attenuate (pass the B_w = H-(x_d) C8 B of eq. (8))")
    return Bw


def _check_gamma(gamma):
    return as_positive_scalar(gamma, "gamma", hint="the H-infinity level of Definition 1")


def _check_spd(M, name, n=8):
    M = check_shape(M, name, (n, n))
    size = np.abs(M).max()
    if not np.allclose(M, M.T, rtol=0, atol=CHECK_TOLERANCE * size):
        raise ValueError(f"{name} must be symmetric")
    M = 0.5 * (M + M.T)
    low = np.linalg.eigvalsh(M)[0]
    if not low > CHECK_TOLERANCE * size:
        raise ValueError(f"{name} must be positive definite; its smallest eigenvalue is {low:.3e}")
    return M


def _check_certificate_matrix(X, name):
    X = check_shape(X, name, (8, 8))
    size = np.abs(X).max()
    if size == 0:
        raise ValueError(f"{name} is zero; it must be positive definite")
    sym = np.abs(X - X.T).max() / size
    if sym > CHECK_TOLERANCE:
        raise ValueError(f"{name} must be symmetric (relative asymmetry {sym:.3e})")
    return 0.5 * (X + X.T)


# --- the certificate -------------------------------------------------------------

def lmi_matrix(P, G, Bw, gamma):
    """The matrix of LMI (9): ``[[I - 2G, -P B_w], [-B_w^T P, -gamma^2 I]]``.

    Parameters
    ----------
    P : numpy.ndarray, shape (8, 8)
        Symmetric ``P``.
    G : numpy.ndarray, shape (8, 8)
        Symmetric ``G``.
    Bw : numpy.ndarray, shape (8, m)
        Disturbance matrix of eq. (8).
    gamma : float
        The H-infinity level.

    Returns
    -------
    numpy.ndarray, shape (8 + m, 8 + m)
    """
    n, m = Bw.shape
    return np.block([[np.eye(n) - 2 * G, -P @ Bw], [-(P @ Bw).T, -gamma**2 * np.eye(m)]])


def verify_lmi(P, G, Bw, gamma):
    """Check Theorem 1's conditions with NumPy eigenvalues, independently of any solver.

    Conditions: ``P = P^T > 0``, ``G = G^T > 0`` and the matrix of (9) ``< 0``.

    How the LMI is decided.  The ``-gamma^2 I`` block of (9) falls below the
    rounding error of the other blocks for small ``gamma`` and, for large
    ``G`` (a large ``alpha`` or ``c_are``), so does the LMI's margin: the sign
    of the largest eigenvalue of (9) itself, or of its scaled form, is then
    decided by round-off.  (9) is instead decided on a well-scaled equivalent:
    by the Schur complement (9) holds iff ``S = I - 2G + P B_w B_w^T P /
    gamma^2 < 0``, and, congruent with ``G^-1/2``, iff

    .. math::

        T = G^{-1} - 2 I + W W^T < 0, \\qquad W = G^{-1/2} P B_w / \\gamma,

    whose entries are of order one whenever the design is (for Theorem 2,
    ``T`` has eigenvalues in ``(-2, 0)`` plus ``G^-1`` terms).  ``T`` must be
    negative by more than :data:`CHECK_TOLERANCE` times its norm.  The
    certificate also reports the largest eigenvalue of the scaled LMI
    ``diag(I, I/gamma) (9) diag(I, I/gamma) = [[I - 2G, -P B_w / gamma], [.,
    -I]]`` (same sign as (9)).

    Parameters
    ----------
    P : array_like, shape (8, 8)
        Candidate ``P``.
    G : array_like, shape (8, 8)
        Candidate ``G``.
    Bw : array_like, shape (8,) or (8, m)
        Disturbance matrix of eq. (8).
    gamma : float
        The H-infinity level, > 0.

    Returns
    -------
    Certificate

    Raises
    ------
    ValueError
        If any condition fails, or on bad input.
    """
    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    P = _check_certificate_matrix(P, "P")
    G = _check_certificate_matrix(G, "G")
    n, m = Bw.shape
    p_min = float(np.linalg.eigvalsh(P)[0])
    g_eig, g_vec = np.linalg.eigh(G)
    if not p_min > CHECK_TOLERANCE * np.abs(P).max():
        raise ValueError(f"P is not positive definite (smallest eigenvalue {p_min:.3e})")
    if not g_eig[0] > CHECK_TOLERANCE * np.abs(G).max():
        raise ValueError(f"G is not positive definite (smallest eigenvalue {g_eig[0]:.3e})")
    g_inv_sqrt = (g_vec / np.sqrt(g_eig)) @ g_vec.T
    W = g_inv_sqrt @ (P @ Bw) / gamma
    T = (g_vec / g_eig) @ g_vec.T - 2.0 * np.eye(n) + W @ W.T
    T = 0.5 * (T + T.T)
    t_max = float(np.linalg.eigvalsh(T)[-1])
    resolution = CHECK_TOLERANCE * np.linalg.norm(T, 2)
    Ls = np.block([[np.eye(n) - 2 * G, -P @ Bw / gamma], [-(P @ Bw).T / gamma, -np.eye(m)]])
    lmi_max = float(np.linalg.eigvalsh(Ls)[-1])
    if not t_max < -resolution:
        raise ValueError("LMI (9) does not hold: its Schur complement, scaled by G^-1/2, has the largest "
                         f"eigenvalue {t_max:.3e} (it must be below -{resolution:.1e}, the rounding resolution)")
    return Certificate(P=P, G=G, lmi_max_eig=lmi_max, P_min_eig=p_min, G_min_eig=float(g_eig[0]),
                       schur_max_eig=t_max)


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


_OBJECTIVES = ("min_eigenvalue_bound", "feasibility")


def lmi_gain(Bw, gamma, *, objective="min_eigenvalue_bound", margin=1e-6, rel_tol=1e-4, solver="CLARABEL"):
    """Theorem 1: solve LMI (9) for ``P, G > 0`` and return ``K = P^-1 G``.

    The LMI is solved in the congruent form ``diag(I, I/gamma) (9)
    diag(I, I/gamma) <= -margin I`` (the ``-gamma^2 I`` block of (9) is tiny
    for small ``gamma``; scaled, both diagonal blocks are of order one), with
    ``P >= margin I`` and ``G >= margin I`` to make the strict inequalities
    strict.

    Objective.  The LMI has a cone of solutions and their gains range from
    barely sufficient to arbitrarily large.  ``"min_eigenvalue_bound"``
    returns the smallest ``t`` (to relative accuracy ``rel_tol``) for which (9)
    and ``G <= t P`` are feasible: ``G <= t P`` says that every eigenvalue of
    ``K = P^-1 G`` (which is similar to ``P^-1/2 G P^-1/2``, so has real
    positive eigenvalues) is at most ``t``.  It minimises a bound on ``K``'s
    eigenvalues, not a norm of ``K`` (the name says so).  This
    generalized-eigenvalue problem is quasi-convex and is solved by bisection
    on ``t``, one convex feasibility problem per step.  Minimising
    ``||P^-1 G||_2`` directly is not convex; minimising ``||G||`` with ``P``
    normalised (``P >= I``) is, but it is not scale invariant (it pins ``P``
    at the wrong scale and returns gains of order ``B_w^T B_w / gamma^2``).
    For a single disturbance column the infimum is ``t* = ||B_w|| / gamma``
    (``K -> t* I``: the DC gain ``||K^-1 B_w||`` must not exceed ``gamma``, so
    no gain with all eigenvalues below ``||B_w|| / gamma`` can work for
    ``K = kI``), which the tests check.  ``"feasibility"`` returns the
    solver's first feasible point of (9), the theorem as stated.

    Parameters
    ----------
    Bw : array_like, shape (8,) or (8, m)
        Disturbance matrix ``B_w = H-(x_d) C8 B`` of eq. (8).
    gamma : float
        Prescribed H-infinity level of Definition 1, > 0.
    objective : {"min_eigenvalue_bound", "feasibility"}
        What to return among the feasible points (see above).
    margin : float, optional
        Strictness margin of every inequality (on the scaled LMI), > 0.
    rel_tol : float, optional
        Relative accuracy of the bisection on ``t``, in ``[1e-9, 1)``
        (:data:`MIN_REL_TOL`: the solver is accurate to about 1e-8).
    solver : str, optional
        An installed cvxpy solver; CLARABEL (interior point, accurate) by
        default.

    Returns
    -------
    Design
        ``certificate`` from :func:`verify_lmi`; ``info["extras"]`` holds
        ``margin``, ``solver_margin`` (the solver's common margin ``s``), and
        for ``"min_eigenvalue_bound"`` the bound ``t``, ``bisection_steps`` and
        ``largest_eigenvalue_K``.

    Raises
    ------
    ValueError
        On bad input (a non-positive, non-finite or vector ``gamma``, ``Bw``
        of the wrong shape or zero, ``rel_tol`` outside ``[1e-9, 1)``, an
        unknown ``objective`` or ``solver``), an infeasible LMI, or a solution
        that fails the independent check.

    Examples
    --------
    >>> import numpy as np, dqlib
    >>> Bw = np.eye(8)[:, :1]
    >>> d = dqlib.lmi_gain(Bw, 0.1, rel_tol=1e-3)
    >>> bool(10.0 <= np.max(np.linalg.eigvals(d.K).real) <= 10.0 * (1 + 2e-3))  # t* = ||Bw|| / gamma
    True
    """
    import cvxpy as cp

    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    margin = as_positive_scalar(margin, "margin", hint="the strictness margin of the scaled LMI")
    rel_tol = as_positive_scalar(rel_tol, "rel_tol", hint="relative accuracy of the bisection")
    if not MIN_REL_TOL <= rel_tol < 1:
        raise ValueError(f"rel_tol must be in [{MIN_REL_TOL:g}, 1), got {rel_tol:g}: the bisection stops at a "
                         "relative width rel_tol, and the solver meets its constraints to about 1e-8")
    if objective == "min_gain_norm":
        raise ValueError("objective 'min_gain_norm' is now called 'min_eigenvalue_bound' (it minimises a bound "
                         "on the eigenvalues of K, not a norm)")
    if objective not in _OBJECTIVES:
        raise ValueError(f"objective must be one of {_OBJECTIVES}, got {objective!r}")
    if not isinstance(solver, str) or solver.upper() not in cp.installed_solvers():
        raise ValueError(f"solver must be the name of an installed cvxpy solver {cp.installed_solvers()}, "
                         f"got {solver!r}")
    solver = solver.upper()

    if objective == "feasibility":
        s, P, G, status = _ScaledLMI(Bw, gamma, False, solver).solve()
        if not s >= margin:
            raise ValueError(f"LMI (9) is infeasible: the best margin is {s:.3e} < {margin:.3e}")
        extras = dict(margin=margin, solver_margin=s)
    else:
        lmi = _ScaledLMI(Bw, gamma, True, solver)
        upper = 4.0                    # tau = 4: K = 4 ||Bw|| / gamma I is feasible with margin
        best = lmi.solve(upper)
        if not best[0] >= margin:
            raise ValueError(f"LMI (9) is infeasible: the best margin is {best[0]:.3e} < {margin:.3e}")
        lower, steps = 0.0, 0
        max_steps = int(np.ceil(np.log2(1.0 / rel_tol))) + 2    # the width halves each step
        while upper - lower > rel_tol * upper and steps < max_steps:
            mid = 0.5 * (lower + upper)
            trial = lmi.solve(mid)
            if trial[0] >= margin:
                upper, best = mid, trial
            else:
                lower = mid
            steps += 1
        s, P, G, status = best
        extras = dict(margin=margin, solver_margin=s, t=upper * lmi.beta / gamma, bisection_steps=steps)
    certificate = verify_lmi(P, G, Bw, gamma)
    K = np.linalg.solve(P, G)
    extras["largest_eigenvalue_K"] = float(np.max(np.linalg.eigvals(K).real))
    return Design(name="Theorem 1 (LMI)", K=K, gamma=gamma, certificate=certificate,
                  info=_info(solver, status, objective, **extras))


# --- Theorem 2 ---------------------------------------------------------------------

def are_gain(Bw, gamma, c_are, M):
    """Theorem 2: ``K = (B_w B_w^T / gamma^2 + M) P / 2`` with ``P`` from the ARE (11).

    The ARE ``A^T P + P A - P M P + C_ARE = 0`` with ``A_ARE = 0`` and
    ``C_ARE = c_are I`` is ``P M P = c_are I``; it is solved with
    :func:`scipy.linalg.solve_continuous_are` (``a = 0``, ``b = I``,
    ``r = M^-1``, ``q = c_are I``), for ``M / ||M||`` and rescaled, its
    residual checked, and the certificate ``G = P K`` checked against LMI (9)
    by :func:`verify_lmi`.  (The unique positive definite solution is
    ``sqrt(c_are) M^-1/2``.)  The gain is eq. (12) times ``P``.

    The paper calls this scalar ``alpha``; it is named ``c_are`` here because
    Corollary 1's ``alpha`` is its square root:
    ``closed_form_gain(Bw, gamma, alpha)`` equals
    ``are_gain(Bw, gamma, alpha**2, sigma_hat(Bw, gamma) * I)``.

    Parameters
    ----------
    Bw : array_like, shape (8,) or (8, m)
        Disturbance matrix ``B_w = H-(x_d) C8 B`` of eq. (8).
    gamma : float
        Prescribed H-infinity level, > 0.
    c_are : float
        ``C_ARE = c_are I``; Theorem 2 needs ``C_ARE > I``, so ``c_are > 1``.
    M : array_like, shape (8, 8)
        Symmetric positive definite matrix of eq. (12).

    Returns
    -------
    Design
        With ``c_are`` and ``M`` set; ``info["extras"]["are_residual"]`` is
        the relative residual of ``P M P = c_are I``.

    Raises
    ------
    ValueError
        On bad input (``gamma <= 0``, ``c_are <= 1``, ``M`` not symmetric
        positive definite, wrong shapes, non-finite values) or a failed check.

    Examples
    --------
    >>> import numpy as np, dqlib
    >>> d = dqlib.are_gain(np.eye(8)[:, :1], 0.1, 4.0, np.eye(8))
    >>> bool(np.allclose(d.certificate.P, 2.0 * np.eye(8)))   # sqrt(c_are) M^-1/2
    True
    """
    from scipy.linalg import solve_continuous_are

    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    c_are = as_positive_scalar(c_are, "c_are", lower=1.0, hint="Theorem 2 needs C_ARE = c_are I > I")
    M = _check_spd(M, "M")
    n = Bw.shape[0]
    # P M P = c I is solved for M / ||M|| and rescaled (P = P_unit / sqrt(||M||)): sigma_hat grows as
    # 1/gamma^2, and an unscaled r = M^-1 of order 1e-8 costs scipy's Schur method digits.  Likewise for
    # c / ||c||: P = sqrt(c) P_1.
    scale = np.linalg.norm(M, 2)
    try:
        P_unit = solve_continuous_are(np.zeros((n, n)), np.eye(n), np.eye(n), np.linalg.inv(M / scale))
    except (np.linalg.LinAlgError, ValueError) as exc:
        raise ValueError(f"the ARE (11) could not be solved: {exc}") from exc
    P = np.sqrt(c_are) * 0.5 * (P_unit + P_unit.T) / np.sqrt(scale)
    residual = float(np.abs(P @ M @ P - c_are * np.eye(n)).max() / c_are)
    if not residual < 2.0**10 * CHECK_TOLERANCE * np.linalg.cond(M):
        raise ValueError(f"the ARE (11) solution has a large relative residual {residual:.3e}")
    K_prime = 0.5 * (Bw @ Bw.T / gamma**2 + M)           # eq. (12)
    K = K_prime @ P
    G = P @ K_prime @ P
    certificate = verify_lmi(P, G, Bw, gamma)
    return Design(name="Theorem 2 (ARE)", K=K, gamma=gamma, certificate=certificate,
                  info=_info("scipy.linalg.solve_continuous_are", "solved",
                             "none (Theorem 2: any M > 0 gives a design)", are_residual=residual),
                  c_are=c_are, M=M)


# --- Corollary 1 ------------------------------------------------------------------

def sigma_hat(Bw, gamma):
    """Corollary 1's ``sigma_hat = sqrt(2) B_w^T B_w / (4 gamma^2)``.

    It minimises the Frobenius norm of eq. (15) over ``sigma``.  For several
    disturbance columns (``m > 1``) the same minimisation gives
    ``||B_w^T B_w||_F / (sqrt(8) gamma^2)``, which is what is returned (it
    reduces to the paper's formula for ``m = 1``).

    Parameters
    ----------
    Bw : array_like, shape (8,) or (8, m)
        Disturbance matrix of eq. (8).
    gamma : float
        Prescribed H-infinity level, > 0.

    Returns
    -------
    float
    """
    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    return float(np.linalg.norm(Bw.T @ Bw) / (np.sqrt(8.0) * gamma**2))


def _check_alpha(alpha):
    return as_positive_scalar(alpha, "alpha", lower=1.0, hint="Corollary 1 holds for alpha > 1")


def closed_form_gain_norm(Bw, gamma, alpha):
    """The paper's norm of Corollary 1's gain, ``(alpha/gamma) sqrt((1 + sqrt 8) B_w^T B_w / 2)``.

    It is the Frobenius norm of eq. (14).  For ``m > 1`` the general value
    ``(alpha/gamma) sqrt((sqrt 8 ||B_w^T B_w||_F + ||B_w||_F^2) / 2)`` is
    returned (equal to the paper's for ``m = 1``).

    Parameters
    ----------
    Bw : array_like, shape (8,) or (8, m)
        Disturbance matrix of eq. (8).
    gamma : float
        Prescribed H-infinity level, > 0.
    alpha : float
        Corollary 1's scalar, > 1.

    Returns
    -------
    float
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
    ``alpha`` enters linearly; in Theorem 2's terms this is
    ``are_gain(Bw, gamma, alpha**2, sigma_hat I)`` (``c_are = alpha**2``).

    Parameters
    ----------
    Bw : array_like, shape (8,) or (8, m)
        Disturbance matrix ``B_w = H-(x_d) C8 B`` of eq. (8).
    gamma : float
        Prescribed H-infinity level, > 0.
    alpha : float
        Corollary 1's scalar, > 1.

    Returns
    -------
    Design
        With ``alpha``, ``c_are = alpha**2``, ``sigma`` and ``M = sigma I``;
        its ``frobenius_norm`` equals :func:`closed_form_gain_norm`.

    Raises
    ------
    ValueError
        On bad input (``gamma <= 0``, ``alpha <= 1``, wrong shapes, a zero
        ``Bw``, non-finite values) or a failed check.

    Examples
    --------
    >>> import numpy as np, dqlib
    >>> d = dqlib.closed_form_gain(np.eye(8)[:, :1], 0.1, 2.0)
    >>> bool(np.isclose(d.frobenius_norm, dqlib.closed_form_gain_norm(np.eye(8)[:, :1], 0.1, 2.0)))
    True
    """
    Bw = _check_bw(Bw)
    gamma = _check_gamma(gamma)
    alpha = _check_alpha(alpha)
    n = Bw.shape[0]
    sigma = sigma_hat(Bw, gamma)
    p = alpha / np.sqrt(sigma)
    K = 0.5 * p * (Bw @ Bw.T / gamma**2 + sigma * np.eye(n))     # eq. (15)
    P = p * np.eye(n)
    certificate = verify_lmi(P, P @ K, Bw, gamma)
    return Design(name="Corollary 1", K=K, gamma=gamma, certificate=certificate,
                  info=_info("closed form", "closed form",
                             "min Frobenius norm of eq. (15) over M = sigma I (Corollary 1)"),
                  alpha=alpha, c_are=alpha**2, M=sigma * np.eye(n), sigma=sigma)
