"""Stellar-structure laws and equations: small pure functions shared by both solution routes.

The four equations of a static, spherically symmetric star in radiative equilibrium
(Kippenhahn, Weigert & Weiss 2012, "Stellar Structure and Evolution", 2nd ed., eqs. 10.1-10.4,
with the radiative gradient of eq. 5.28 written with :math:`a c = 4\\sigma`):

.. math::
    \\frac{dm}{dr} = 4\\pi r^2\\rho, \\qquad
    \\frac{dP}{dr} = -\\frac{G m \\rho}{r^2}, \\qquad
    \\frac{dL}{dr} = 4\\pi r^2\\rho\\varepsilon, \\qquad
    \\frac{dT}{dr} = -\\frac{3\\kappa\\rho L}{64\\pi\\sigma r^2 T^3},

with the ideal gas :math:`P = \\mathcal{R}\\rho T/\\mu` (:math:`\\mathcal{R} = k_B/m_H`), optionally
plus radiation pressure :math:`P_{rad} = a_{rad} T^4/3` (:math:`a_{rad} = 4\\sigma/c`; Kippenhahn
et al. 2012, chapter 13; off by default, ``a_rad = 0``), a
power-law opacity :math:`\\kappa = \\kappa_0\\rho^a T^b` (Kramers: :math:`a = 1, b = -3.5`) and
energy generation :math:`\\varepsilon = \\varepsilon_0\\rho^\\lambda T^\\nu`.

The integrators carry :math:`y = (m, \\ln P, L, \\ln T)`: near the surface :math:`P` and
:math:`T` fall as powers of the depth and logarithms keep their relative accuracy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "StarLaws",
    "density",
    "opacity",
    "energy_generation",
    "radiative_gradient",
    "structure_rhs",
    "mass_gradient",
    "hydrostatic_gradient",
    "polytropic_structure",
    "central_expansion",
    "envelope",
    "adiabatic_gradient",
    "gas_pressure_fraction",
    "photosphere",
    "GRAD_AD_IDEAL",
]

#: adiabatic gradient of a monatomic ideal gas, :math:`(\\gamma - 1)/\\gamma` with gamma = 5/3
GRAD_AD_IDEAL = 0.4


@dataclass(frozen=True)
class StarLaws:
    """Constants and exponents of the material laws (dimensionless units, G = M = R = 1 by
    default).

    Attributes
    ----------
    G : gravitational constant.
    mu : mean molecular weight.
    gas_constant : :math:`k_B/m_H`.
    sigma : Stefan-Boltzmann constant.
    kappa0, a, b : opacity :math:`\\kappa_0\\rho^a T^b`.
    eps0, lam, nu : energy generation :math:`\\varepsilon_0\\rho^\\lambda T^\\nu`.
    a_rad : radiation constant :math:`a = 4\\sigma/c` of :math:`P_{rad} = a T^4/3`; 0 (the
        default) is the pure ideal gas.
    """

    G: float
    mu: float
    gas_constant: float
    sigma: float
    kappa0: float
    a: float
    b: float
    eps0: float
    lam: float
    nu: float
    a_rad: float = 0.0

    @property
    def gas_factor(self) -> float:
        """:math:`\\mu/\\mathcal{R}`, so that :math:`\\rho = (\\mu/\\mathcal{R}) P/T`."""
        return self.mu / self.gas_constant


def radiation_pressure(laws: StarLaws, T):
    """Radiation pressure :math:`P_{rad} = a_{rad} T^4/3` (Kippenhahn et al. 2012, chapter 13)."""
    return laws.a_rad * T**4 / 3.0


def gas_pressure(laws: StarLaws, P, T):
    """Gas pressure :math:`P_{gas} = P - a_{rad} T^4/3` of the total pressure ``P``."""
    if laws.a_rad == 0.0:
        # the pure gas skips T^4: results bitwise those of the gas-only model, and a wild
        # trial temperature cannot overflow in a term that is multiplied by zero
        return P
    return P - radiation_pressure(laws, T)


def gas_pressure_fraction(laws: StarLaws, P, T):
    """:math:`\\beta = P_{gas}/P` (1 for the pure gas)."""
    return gas_pressure(laws, P, T) / P


def density(laws: StarLaws, P, T):
    """Density from the total pressure: :math:`\\rho = \\mu (P - a_{rad}T^4/3)/(\\mathcal{R} T)`."""
    return laws.gas_factor * gas_pressure(laws, P, T) / T


def adiabatic_gradient(beta):
    """Adiabatic gradient of a monatomic ideal gas mixed with radiation.

    .. math:: \\nabla_{ad} = \\frac{8 - 6\\beta}{32 - 24\\beta - 3\\beta^2},

    with :math:`\\beta = P_{gas}/P`, the form
    :math:`[1 + (1-\\beta)(4+\\beta)/\\beta^2]/[5/2 + 4(1-\\beta)(4+\\beta)/\\beta^2]` of
    Kippenhahn et al. (2012, chapter 13) and Hansen & Kawaler (1994, chapter 3) multiplied
    through by :math:`\\beta^2` so that :math:`\\beta = 0` is finite: 2/5 for the pure gas
    (:math:`\\beta = 1`), 1/4 for pure radiation.
    """
    beta = np.asarray(beta, dtype=float)
    return (8.0 - 6.0 * beta) / (32.0 - 24.0 * beta - 3.0 * beta**2)


def opacity(laws: StarLaws, rho, T):
    """Power-law opacity :math:`\\kappa = \\kappa_0 \\rho^a T^b` (Kramers: a = 1, b = -7/2)."""
    return laws.kappa0 * rho**laws.a * T**laws.b


def energy_generation(laws: StarLaws, rho, T):
    """Nuclear energy generation per unit mass :math:`\\varepsilon_0 \\rho^\\lambda T^\\nu`."""
    return laws.eps0 * rho**laws.lam * T**laws.nu


def radiative_gradient(laws: StarLaws, P, T, L_over_m, rho):
    """Radiative temperature gradient (Kippenhahn et al. 2012, eq. 5.28):

    .. math:: \\nabla_{rad} = \\frac{d\\ln T}{d\\ln P}\\Big|_{rad}
              = \\frac{3 \\kappa L P}{64 \\pi \\sigma G m T^4}.

    ``L_over_m`` is :math:`L/m` (at the centre its limit :math:`\\varepsilon_c`).
    """
    return 3.0 * opacity(laws, rho, T) * L_over_m * P / (64.0 * math.pi * laws.sigma * laws.G
                                                         * T**4)


def mass_gradient(r, rho):
    """Mass conservation :math:`dm/dr = 4\\pi r^2 \\rho`."""
    return 4.0 * math.pi * r * r * rho


def hydrostatic_gradient(r, m, rho, G):
    """Hydrostatic equilibrium :math:`dP/dr = -G m \\rho / r^2`."""
    return -G * m * rho / (r * r)


def structure_rhs(r, y, laws: StarLaws):
    """Right-hand side of the four structure equations in :math:`y = (m, \\ln P, L, \\ln T)`.

    Vectorised over columns of ``y`` (as :func:`scipy.integrate.solve_bvp` calls it).
    """
    m, lnP, L, lnT = y
    P, T = np.exp(lnP), np.exp(lnT)
    rho = density(laws, P, T)
    dm = mass_gradient(r, rho)
    dlnP = hydrostatic_gradient(r, m, rho, laws.G) / P
    dL = dm * energy_generation(laws, rho, T)
    dlnT = -3.0 * opacity(laws, rho, T) * rho * L / (64.0 * math.pi * laws.sigma * r * r * T**4)
    return np.array([dm, dlnP, dL, dlnT])


def central_expansion(r, P_c, T_c, laws: StarLaws):
    """Series of the structure variables about the centre, to second order in ``r``.

    With :math:`\\rho_c, \\kappa_c, \\varepsilon_c` the central values
    (Kippenhahn et al. 2012, eqs. 11.3-11.6):

    .. math::
        m = \\tfrac{4\\pi}{3}\\rho_c r^3, \\quad
        P = P_c - \\tfrac{2\\pi}{3} G \\rho_c^2 r^2, \\quad
        L = \\tfrac{4\\pi}{3}\\rho_c\\varepsilon_c r^3, \\quad
        T = T_c - \\frac{\\kappa_c \\rho_c^2 \\varepsilon_c}{32 \\sigma T_c^3} r^2.

    Returns
    -------
    ndarray
        :math:`(m, \\ln P, L, \\ln T)` at ``r``.
    """
    rho_c = density(laws, P_c, T_c)
    eps_c = energy_generation(laws, rho_c, T_c)
    kappa_c = opacity(laws, rho_c, T_c)
    r2 = r * r
    m = 4.0 * math.pi / 3.0 * rho_c * r2 * r
    P = P_c - 2.0 * math.pi / 3.0 * laws.G * rho_c**2 * r2
    T = T_c - kappa_c * rho_c**2 * eps_c * r2 / (32.0 * laws.sigma * T_c**3)
    return np.array([m, math.log(P), m * eps_c, math.log(T)])


def envelope_index(laws: StarLaws) -> float:
    """Index :math:`n_e` of the radiative-zero envelope, :math:`P \\propto T^{1 + n_e}`.

    For :math:`m = M`, :math:`L = L_s` and :math:`\\kappa = \\kappa_0\\rho^a T^b`,
    :math:`dP/dT = 64\\pi\\sigma G M T^3/(3\\kappa L)` integrates to
    :math:`P^{1+a} \\propto T^{4+a-b}` (Kippenhahn et al. 2012, section 11.2), so
    :math:`n_e = (4 + a - b)/(1 + a) - 1 = (3 - b)/(1 + a)`; for Kramers (:math:`a = 1`,
    :math:`b = -3.5`) :math:`n_e = 3.25`, i.e. :math:`P \\propto T^{4.25}`.

    Examples
    --------
    >>> envelope_index(StarLaws(G=1.0, mu=1.0, gas_constant=1.0, sigma=1.0, kappa0=1.0,
    ...                         a=1.0, b=-3.5, eps0=1.0, lam=1.0, nu=4.0))
    3.25
    """
    return (4.0 + laws.a - laws.b) / (1.0 + laws.a) - 1.0


def envelope(r, M, R, L_s, laws: StarLaws):
    """Radiative-zero envelope solution: the surface layer where :math:`m = M`, :math:`L = L_s`.

    For the pure gas:

    .. math::
        T = \\frac{G M \\mu}{(n_e + 1)\\mathcal{R}}\\left(\\frac{1}{r} - \\frac{1}{R}\\right),
        \\qquad
        P = \\left[\\frac{1 + a}{4 + a - b}\\,
            \\frac{64\\pi\\sigma G M}{3\\kappa_0 (\\mu/\\mathcal{R})^a L_s}\\right]^{1/(1+a)}
            T^{(4 + a - b)/(1 + a)},

    which satisfies :math:`T = P = 0` at :math:`r = R` (Kippenhahn et al. 2012, eq. 11.13 for
    Kramers opacity). Valid while the mass and luminosity of the layer above ``r`` are
    negligible; :func:`envelope_mass_and_luminosity` measures them.

    With radiation pressure the density is :math:`\\mu\\beta P/(\\mathcal{R}T)`; at constant
    :math:`\\beta` the envelope equations are those of the pure gas with :math:`\\mu \\to
    \\mu\\beta`, so :math:`T = \\beta T_{gas}`, :math:`P = \\beta^{(4-b)/(1+a)} P_{gas}` with
    :math:`\\beta` from :func:`envelope_beta`. Exact for constant opacity (Eddington's
    standard model, where :math:`\\beta` is constant); otherwise a local approximation
    whose error is of order :math:`d\\beta/d\\ln T`, small where :math:`1 - \\beta \\ll 1`.

    Returns
    -------
    P, T : ndarray
        Total pressure and temperature.
    """
    r = np.asarray(r, dtype=float)
    n_e = envelope_index(laws)
    T = laws.G * M * laws.gas_factor / (n_e + 1.0) * (1.0 / r - 1.0 / R)
    coefficient = ((1.0 + laws.a) / (4.0 + laws.a - laws.b) * 64.0 * math.pi * laws.sigma
                   * laws.G * M / (3.0 * laws.kappa0 * laws.gas_factor**laws.a * L_s))
    P = coefficient ** (1.0 / (1.0 + laws.a)) * T ** (n_e + 1.0)
    if laws.a_rad == 0.0:
        return P, T
    beta = envelope_beta(radiation_pressure(laws, T) / P, laws)
    return beta ** ((4.0 - laws.b) / (1.0 + laws.a)) * P, beta * T


def envelope_beta(ratio, laws: StarLaws):
    """:math:`\\beta` of the envelope from :math:`c = P_{rad}/P` of the pure-gas envelope.

    :math:`T \\propto \\beta` and :math:`P \\propto \\beta^{(4-b)/(1+a)}` (see
    :func:`envelope`) make :math:`1 - \\beta = P_{rad}/P = c\\,\\beta^s` with
    :math:`s = (4a + b)/(1 + a)` (0 for constant opacity, 1/4 for Kramers). The left side
    falls and the right rises with :math:`\\beta` on (0, 1], so the root is unique; a
    bounded Newton iteration in :math:`\\beta` from 1 finds it.
    """
    c = np.asarray(ratio, dtype=float)
    s = (4.0 * laws.a + laws.b) / (1.0 + laws.a)
    if s == 0.0:
        # constant opacity: P_rad/P is the same at every depth (Eddington's standard model)
        return 1.0 - c
    beta = np.ones_like(c)
    for _ in range(60):
        f = 1.0 - beta - c * beta**s
        step = f / (1.0 + s * c * beta ** (s - 1.0))
        # the root lies in (0, 1]: a step past zero is halved towards it
        beta = np.where(beta + step > 0.0, beta + step, 0.5 * beta)
        if np.all(np.abs(step) <= 1e-15 * beta):
            break
    return beta


def photosphere(M, R, L_s, laws: StarLaws):
    """Surface pressure and temperature of an Eddington grey atmosphere at :math:`\\tau = 2/3`.

    .. math::
        T^4 = T_{eff}^4 = \\frac{L}{4\\pi R^2\\sigma}, \\qquad
        P = \\frac{2}{3}\\,\\frac{g}{\\kappa(\\rho(P, T), T)}, \\quad g = \\frac{G M}{R^2}

    (Eddington 1926, chapter X; Kippenhahn et al. 2012, section 4.3; Hansen & Kawaler 1994,
    section 4.1: hydrostatic equilibrium :math:`dP/d\\tau = g/\\kappa` integrated over the
    optical depth 2/3 above the photosphere at constant opacity). With :math:`\\kappa =
    \\kappa_0\\rho^a T^b` the pressure is implicit unless :math:`a = 0`; Newton's method in
    :math:`\\ln P_{gas}` solves :math:`P\\kappa = 2g/3`, whose left side increases with
    :math:`P_{gas}` for :math:`a > -1`.

    Returns
    -------
    P, T : float
        Total pressure and effective temperature at :math:`r = R`.

    Raises
    ------
    ValueError
        If the Newton iteration does not converge (it is bounded).
    """
    T = (L_s / (4.0 * math.pi * R * R * laws.sigma)) ** 0.25
    target = 2.0 * laws.G * M / (3.0 * R * R)
    P_rad = float(radiation_pressure(laws, T)) if laws.a_rad else 0.0
    # start: the pure gas has P^(1+a) = target * (mu/R_gas T)^-a / (kappa0 T^b) exactly
    ln_gas = math.log(target / (laws.kappa0 * T**laws.b * (laws.gas_factor / T) ** laws.a)) / (
        1.0 + laws.a)
    for _ in range(100):
        P_gas = math.exp(ln_gas)
        P = P_gas + P_rad
        kappa = laws.kappa0 * (laws.gas_factor * P_gas / T) ** laws.a * T**laws.b
        f = math.log(P * kappa / target)
        # d ln(P kappa)/d ln P_gas = P_gas/P + a
        step = -f / (P_gas / P + laws.a)
        ln_gas += step
        # quadratic convergence: once the step is 1e-12 the error left is far below 1e-16
        if abs(step) < 1e-12:
            break
    else:
        raise ValueError(f"photosphere: no pressure found for L={L_s!r}, M={M!r}, R={R!r}")
    return math.exp(ln_gas) + P_rad, T


_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(24)


def envelope_mass_and_luminosity(r_s, M, R, L_s, laws: StarLaws) -> tuple[float, float]:
    """Mass and luminosity generated in the envelope layer :math:`r_s < r < R`.

    :math:`\\Delta m = \\int 4\\pi r^2\\rho\\,dr`, :math:`\\Delta L = \\int 4\\pi r^2\\rho
    \\varepsilon\\,dr` over the envelope solution, by 24-point Gauss-Legendre (the integrand
    vanishes as a power :math:`(R - r)^{n_e}` of the depth; both are tiny and only enter as
    first-order corrections to :math:`m(r_s) = M - \\Delta m`, :math:`L(r_s) = L_s - \\Delta L`).
    """
    half = 0.5 * (R - r_s)
    r = r_s + half * (1.0 + _GAUSS_X)
    P, T = envelope(r, M, R, L_s, laws)
    rho = density(laws, P, T)
    dm = 4.0 * math.pi * r**2 * rho * _GAUSS_W * half
    return float(np.sum(dm)), float(np.sum(dm * energy_generation(laws, rho, T)))


@dataclass(frozen=True)
class HydrostaticModel:
    """A star built by integrating mass and hydrostatic equilibrium outwards to :math:`P = 0`.

    Attributes
    ----------
    R, M : radius (first zero of the pressure) and mass.
    rho_c, P_c : central values.
    nfev : right-hand-side evaluations.
    """

    R: float
    M: float
    rho_c: float
    P_c: float
    nfev: int
    _sol: object = None
    _density: object = None

    def m(self, r):
        """Enclosed mass on ``[0, R]``."""
        return self._sol(np.asarray(r, dtype=float))[0]

    def P(self, r):
        """Pressure on ``[0, R]``."""
        return np.maximum(self._sol(np.asarray(r, dtype=float))[1], 0.0)

    def rho(self, r):
        """Density from the equation of state."""
        return self._density(self.P(r))


def polytropic_structure(n: float, K: float, rho_c: float, G: float = 1.0,
                         rtol: float = 1e-12) -> HydrostaticModel:
    """Integrate :func:`mass_gradient` and :func:`hydrostatic_gradient` with the polytropic
    equation of state :math:`P = K\\rho^{1 + 1/n}` from the centre to :math:`P = 0`.

    The same two equations as the radiative star; the result is checked against the
    Lane-Emden solution (:math:`R = \\alpha\\xi_1`, :math:`M = 4\\pi\\alpha^3\\rho_c
    (-\\xi_1^2\\theta'_1)`, :math:`\\alpha^2 = (n+1) K \\rho_c^{1/n - 1}/(4\\pi G)`).
    The start at :math:`r_0` uses the second-order central series of :math:`m` and :math:`P`.

    Raises
    ------
    ValueError
        If ``n`` is not in (0, 5) or ``K``, ``rho_c``, ``G`` are not positive and finite.
    """
    from scipy.integrate import solve_ivp

    if not (0.0 < n < 5.0):
        raise ValueError(f"polytropic structure needs 0 < n < 5 (finite radius), got n={n!r}")
    for name, value in (("K", K), ("rho_c", rho_c), ("G", G)):
        if not (value > 0) or not math.isfinite(value):
            raise ValueError(f"{name} must be positive and finite, got {value!r}")
    P_c = K * rho_c ** (1.0 + 1.0 / n)
    alpha = math.sqrt((n + 1.0) * P_c / (4.0 * math.pi * G * rho_c**2))
    r0 = 1e-4 * alpha

    def eos(P):
        # P <= 0 only past the surface inside a trial step: zero density there
        return (np.maximum(P, 0.0) / K) ** (n / (n + 1.0))

    def rhs(r, y):
        rho = eos(y[1])
        return [mass_gradient(r, rho), hydrostatic_gradient(r, y[0], rho, G)]

    # P has a zero of order n + 1 at the surface, too flat to locate; w = P/rho = K rho^(1/n)
    # vanishes linearly, so the last stretch is integrated with w as the independent variable
    # (dw/dr = -G m / ((n+1) r^2), from the same hydrostatic gradient), landing on w = 0
    def switch(r, y):
        return y[1] - 1e-4 * P_c

    switch.terminal = True
    switch.direction = -1
    y0 = [4.0 * math.pi / 3.0 * rho_c * r0**3, P_c - 2.0 * math.pi / 3.0 * G * rho_c**2 * r0**2]
    core = solve_ivp(rhs, (r0, 1e3 * alpha), y0, method="DOP853", rtol=rtol,
                     atol=rtol * 1e-3 * P_c, dense_output=True, events=switch)
    if core.status != 1:
        raise RuntimeError(f"polytropic structure n={n}: no surface found ({core.message})")
    r_s = float(core.t_events[0][0])
    m_s, P_s = core.y_events[0][0]
    w_s = P_s / eos(P_s)

    def rhs_w(w, y):
        r, m = float(y[0]), float(y[1])
        # dw/dr = (dP/dr)/((n+1) rho): the hydrostatic gradient per unit density
        drdw = (n + 1.0) / hydrostatic_gradient(r, m, 1.0, G)
        return [drdw, mass_gradient(r, (float(w) / K) ** n) * drdw]

    outer = solve_ivp(rhs_w, (w_s, 0.0), [r_s, m_s], method="DOP853", rtol=rtol,
                      atol=rtol * 1e-3 * alpha)
    R, M = float(outer.y[0, -1]), float(outer.y[1, -1])
    envelope = solve_ivp(rhs, (r_s, R), [m_s, P_s], method="DOP853", rtol=rtol,
                         atol=rtol * 1e-3 * P_s, dense_output=True)

    def piecewise(r):
        return np.where(r <= r_s, core.sol(np.minimum(r, r_s)), envelope.sol(np.maximum(r, r_s)))

    def dense(r):
        # the centre's values from the series, so that r = 0 is defined
        r = np.asarray(r, dtype=float)
        inner = r < r0
        out = piecewise(np.clip(r, r0, R))
        out[0] = np.where(inner, 4.0 * math.pi / 3.0 * rho_c * r**3, out[0])
        out[1] = np.where(inner, P_c - 2.0 * math.pi / 3.0 * G * rho_c**2 * r**2, out[1])
        return out

    return HydrostaticModel(R=R, M=M, rho_c=rho_c, P_c=P_c,
                            nfev=core.nfev + outer.nfev + envelope.nfev, _sol=dense,
                            _density=eos)
