"""Finite-time sliding-mode control with higher-order disturbance observers (paper 001, after Yang-Li-Yu).

Plant class (1), state x (n,):

    x_i' = x_{i+1} + d_i(x, t),  i = 1..n-1;     x_n' = a(x) + b u + d_n;     y = x_1

* :class:`DisturbanceObserver` -- the order-r observer (2)/(3) of one channel (read with typos T1, T2):

      h_j  = p_j + l_j x_i                    h_1 = d_ih, h_2 = d_ih', ..., h_r (estimate of d_i^(r-1))
      p_j' = -l_j (f + h_1) + h_{j+1},  j < r;     p_r' = -l_r (f + h_1)

  with f the known part of x_i' (x_{i+1}, or a(x) + b u for channel n). Error dynamics
  e' = D e + E d^(r), D = [[-l_1, 1, 0..], ..., [-l_r, 0, .., 0]], characteristic polynomial
  s^r + l_1 s^(r-1) + ... + l_r (:func:`hurwitz_gains` reads the l's off chosen poles).
* :class:`SmcDo` -- the sliding surface, the modified surface sigma* = sigma - sigma(0) e^{-alpha t},
  the control law (4) (literal, or with the full cancellation of the estimate derivatives) and the
  adaptive law (7)-(8) theta_hat' = rho x sigma* for an unknown linear part theta . x of x_n'.
"""
from __future__ import annotations

import math

import numpy as np
from scipy.linalg import expm

from dobsim.plants.integrate import hold_discretisation


def hurwitz_gains(poles):
    """Coefficients (k_1..k_r) of prod_j (s + s_j) = s^r + k_1 s^(r-1) + ... + k_r.

    poles: (r,) positive magnitudes s_j [1/s] (the roots are -s_j)."""
    s = np.asarray(poles, dtype=float)
    if s.ndim != 1 or s.size == 0 or not np.all(np.isfinite(s)) or np.any(s <= 0):
        raise ValueError(f"poles must be a non-empty list of positive magnitudes s_j (roots -s_j), got {poles}")
    return np.real(np.poly(-s))[1:]


def observer_gains(poles):
    """DO gains (l_1..l_r) from the pole magnitudes: (s+s1)..(s+sr) = s^r + l_1 s^(r-1) + .. + l_r."""
    return hurwitz_gains(poles)


def surface_gains(poles):
    """Surface coefficients (c_1..c_{n-1}) from (s+s_4)(s+s_5)(s+s_6) = s^3 + c_3 s^2 + c_2 s + c_1."""
    return hurwitz_gains(poles)[::-1].copy()


def sat(s, eps):
    """Boundary-layer switching function (T6): sign(s) if |s| > eps, s / eps otherwise."""
    return s / eps if abs(s) <= eps else math.copysign(1.0, s)


class DisturbanceObserver:
    """Order-r disturbance observer (2)/(3) for one channel of a strict-feedback system.

    l: (r,) gains l_1..l_r (must make D Hurwitz). State p (r,). ``estimates(x_i)`` returns
    h = (d_ih, d_ih', .., d_ih^(r-1)). Between samples ``step`` integrates p exactly for inputs
    (x_i, f) that are held or linear in time between two samples (hold discretisation of the
    linear observer, so the gains up to ~1e5 impose no step-size limit of their own).
    """

    def __init__(self, l, name="l"):
        l = np.asarray(l, dtype=float)
        if l.ndim != 1 or l.size == 0 or not np.all(np.isfinite(l)):
            raise ValueError(f"{name}: observer gains must be a non-empty vector, got {l}")
        r = l.size
        shift = np.eye(r, k=1)
        D = shift.copy()
        D[:, 0] -= l
        if np.any(np.linalg.eigvals(D).real >= 0):
            raise ValueError(f"{name}: observer gains {l.tolist()} do not make D Hurwitz "
                             f"(eigenvalues {np.round(np.linalg.eigvals(D), 6).tolist()})")
        self.l, self.r, self.D = l, r, D
        # p' = D p + g_x x_i + g_f f
        self.G = np.column_stack([shift @ l - l[0] * l, -l])
        self.p = np.zeros(r)
        self._h = None

    def poles(self):
        return np.linalg.eigvals(self.D)

    def start(self, x_i):
        """All estimates start at 0: p(0) = -l x_i(0)."""
        self.p = -self.l * float(x_i)

    def estimates(self, x_i, p=None):
        return (self.p if p is None else p) + self.l * x_i

    def derivative(self, p, x_i, f):
        """p' of (2)/(3)."""
        h = p + self.l * x_i
        nxt = np.append(h[1:], 0.0)
        return -self.l * (f + h[0]) + nxt

    def _discretise(self, h):
        if h != self._h:
            # inputs w(s) = w0 + (s/h) (w1 - w0) on [0, h]: augmented exponential gives the exact
            # zero- and first-order-hold input matrices at once
            self._Phi, self._Gam0, self._Gam1 = hold_discretisation(self.D, self.G, h, expm, first_order=True)
            self._h = h
        return self._Phi, self._Gam0, self._Gam1

    def step(self, x_i, f, h, x_i_end=None, f_end=None):
        """Advance p by h [s], exactly for inputs that are held (x_i, f) or, when the values at the
        end of the step are given, that go linearly from (x_i, f) to (x_i_end, f_end)."""
        Phi, Gam0, Gam1 = self._discretise(h)
        w0 = np.array([x_i, f])
        p = Phi @ self.p + Gam0 @ w0
        if x_i_end is not None:
            p += Gam1 @ (np.array([x_i_end, f_end]) - w0)
        self.p = p
        return p


class SmcDo:
    """DO-based finite-time SMC, control law (4), optionally adaptive (7)-(8).

    n: number of states; c: (n-1,) surface coefficients c_1..c_{n-1} (c_n = 1);
    observers: {channel i (1-based): DisturbanceObserver} (channels without one have estimate 0);
    a_known(x) -> float: the known part of a(x); b: the nominal input gain (scalar, != 0);
    k_l, k_s: linear and switching gains; eps: boundary layer of sat; alpha [1/s]: sigma* decay;
    full_cancel: also cancel sum c_{j+1} h_i(j-i+2) (the estimate derivatives; T5) -- False is the
    literal law (4); rho, theta0: adaptive law (8) theta_hat' = rho x sigma* for the unknown part
    theta . x of x_n' (rho = 0: theta_hat stays at theta0; theta0 = None: no theta term).

    Sliding surface (T3):  sigma = sum_i c_i x_i + sum_{i<n} sum_{j=i}^{n-1} c_{j+1} h_i(j-i+1)
    Control (4)/(7):       u = -(1/b) [a(x) + theta_hat.x + d_nh + alpha sigma(0) e^{-alpha t}
                                        + sum_{i<n} c_i (x_{i+1} + d_ih) + k_l sigma* + k_s sat(sigma*)]
    """

    def __init__(self, n, c, observers, a_known, b, k_l, k_s, eps, alpha,
                 full_cancel=False, rho=0.0, theta0=None):
        c = np.asarray(c, dtype=float)
        if c.shape != (n - 1,) or not np.all(np.isfinite(c)):
            raise ValueError(f"c must hold the {n - 1} surface coefficients c_1..c_{n - 1}, got {c}")
        self.cc = np.append(c, 1.0)  # c_1..c_n with c_n = 1
        if not b or not math.isfinite(b):
            raise ValueError(f"b (nominal input gain) must be finite and non-zero, got {b}")
        for name, val in dict(k_l=k_l, k_s=k_s, rho=rho).items():
            if not (math.isfinite(val) and val >= 0):
                raise ValueError(f"{name} must be >= 0, got {val}")
        for name, val in dict(eps=eps, alpha=alpha).items():
            if not (math.isfinite(val) and val > 0):
                raise ValueError(f"{name} must be > 0, got {val}")
        for i in observers:
            if not 1 <= i <= n:
                raise ValueError(f"observer channel {i} outside 1..{n}")
        self.n, self.obs = n, dict(observers)
        self.a_known, self.b = a_known, float(b)
        self.k_l, self.k_s, self.eps, self.alpha = float(k_l), float(k_s), float(eps), float(alpha)
        self.full_cancel, self.rho = bool(full_cancel), float(rho)
        self.theta_hat = None if theta0 is None else np.array(theta0, dtype=float).reshape(n)
        self.sigma0, self.t0 = 0.0, 0.0
        # (c_{j+1}, i, k) of the surface's estimate terms c_{j+1} h_i(j-i+1), k = j-i+1, and of their
        # derivatives c_{j+1} h_i(k+1) (full cancellation); only estimates that exist (k <= r)
        terms = [(self.cc[j], i, j - i + 1) for i in range(1, n) for j in range(i, n) if i in self.obs]
        self._sigma_terms = [(cf, i, k) for cf, i, k in terms if k <= self.obs[i].r]
        self._cancel_terms = [(cf, i, k + 1) for cf, i, k in terms if k + 1 <= self.obs[i].r]

    # --- pieces -------------------------------------------------------------------------
    def estimates(self, x, ps=None):
        """{channel: h (r,)} from the measured x (and observer states ps, default the current ones)."""
        return {i: o.estimates(x[i - 1], None if ps is None else ps[i]) for i, o in self.obs.items()}

    @staticmethod
    def _h(est, i, k):
        """h_i(k), the estimate of d_i^(k-1); 0 where there is no observer or k > r."""
        h = est.get(i)
        return float(h[k - 1]) if h is not None and k <= h.size else 0.0

    def sigma(self, x, est):
        """sigma = sum_i c_i x_i + sum_{i<n} sum_{j=i}^{n-1} c_{j+1} h_i(j-i+1)   (T3)."""
        s = float(self.cc @ x)
        for cf, i, k in self._sigma_terms:
            s += cf * est[i][k - 1]
        return s

    def sigma_star(self, sigma, t):
        return sigma - self.sigma0 * math.exp(-self.alpha * (t - self.t0))

    def nominal_drift(self, x):
        """a(x) as the controller knows it: a_known(x) + theta_hat . x."""
        a = float(self.a_known(x))
        if self.theta_hat is not None:
            a += float(self.theta_hat @ x)
        return a

    def start(self, x0, t0=0.0):
        """Initialise the observers (estimates 0) and remember sigma(0) from the first measurement."""
        x0 = np.asarray(x0, dtype=float)
        for i, o in self.obs.items():
            o.start(x0[i - 1])
        self.t0 = float(t0)
        self.sigma0 = self.sigma(x0, self.estimates(x0))

    def output(self, t, x):
        """Control and inspection signals at time t [s] for the measured x (n,); no state change.

        Returns dict(u, sigma, sigma_star, est={channel: h})."""
        x = np.asarray(x, dtype=float)
        cc, n = self.cc, self.n
        est = self.estimates(x)
        sig = self.sigma(x, est)
        decay = self.sigma0 * math.exp(-self.alpha * (t - self.t0))
        ss = sig - decay
        br = self.nominal_drift(x) + self._h(est, n, 1) + self.alpha * decay
        for i in range(1, n):
            br += cc[i - 1] * (x[i] + self._h(est, i, 1))
        if self.full_cancel:
            for cf, i, k in self._cancel_terms:
                br += cf * est[i][k - 1]
        br += self.k_l * ss + self.k_s * sat(ss, self.eps)
        return dict(u=-br / self.b, sigma=sig, sigma_star=ss, est=est)

    def step(self, t, h, x, u, x_end=None):
        """Advance observers and theta_hat from t to t + h [s] with u held.

        x: measured state at t. x_end: the measured state at t + h if known (then x is taken as
        linear between the two samples, a first-order hold); None holds x over the step."""
        x = np.asarray(x, dtype=float)
        x1 = None if x_end is None else np.asarray(x_end, dtype=float)
        n = self.n
        f_n = self.nominal_drift(x) + self.b * u
        f_n1 = None if x1 is None else self.nominal_drift(x1) + self.b * u

        def xs(frac):  # measured state at t + frac h
            return x if x1 is None else x + frac * (x1 - x)

        def advance(a, b):  # observers from t + a h to t + b h
            xa, xb, fa, fb = xs(a), xs(b), f_n, f_n
            if x1 is not None:
                fa, fb = f_n + a * (f_n1 - f_n), f_n + b * (f_n1 - f_n)
            for i, o in self.obs.items():
                if x1 is None:
                    o.step(xa[i - 1], xa[i] if i < n else fa, (b - a) * h)
                else:
                    o.step(xa[i - 1], xa[i] if i < n else fa, (b - a) * h,
                           xb[i - 1], xb[i] if i < n else fb)

        if self.theta_hat is None or self.rho == 0.0:
            advance(0.0, 1.0)
            return
        # theta_hat' = rho x sigma*: sigma* does not depend on theta_hat, so integrate the product by
        # Simpson's rule over the exactly stepped observer (two half steps)
        vals = []
        for frac in (0.0, 0.5, 1.0):
            if frac > 0:
                advance(frac - 0.5, frac)
            xf = xs(frac)
            vals.append(xf * self.sigma_star(self.sigma(xf, self.estimates(xf)), t + frac * h))
        self.theta_hat = self.theta_hat + self.rho * h * (vals[0] + 4.0 * vals[1] + vals[2]) / 6.0


def flexjoint_controller(order=3, do_poles=(50.0, 50.0, 50.0), l2=None, l4=None,
                         surface_poles=(5.0, 5.0, 5.0), c=None, k_l=50.0, k_s=5.0, alpha=5.0,
                         eps=0.05, a1=50.0, a3=-0.5, b=0.5, full_cancel=False, observer=True):
    """Case-1 controller (n = 4, observers on d2 and d4) with the spec's base parameters.

    l2/l4 given directly override do_poles; c given directly overrides surface_poles.
    a(x) = a1 x1 + a3 x3 and b are the designer's nominal model (printed (14): 50, -0.5, 0.5).
    observer=False: the plain SMC baseline (all estimates fixed at 0)."""
    if order < 1:
        raise ValueError(f"order must be >= 1, got {order}")
    gains = observer_gains(np.asarray(do_poles, dtype=float)[:order]) if (l2 is None or l4 is None) else None
    obs = {}
    if observer:
        obs = {2: DisturbanceObserver(gains if l2 is None else l2, "l2"),
               4: DisturbanceObserver(gains if l4 is None else l4, "l4")}
    cvec = surface_gains(surface_poles) if c is None else c
    return SmcDo(4, cvec, obs, lambda x: a1 * x[0] + a3 * x[2], b, k_l, k_s, eps, alpha, full_cancel)


def case2_controller(c1=10.0, alpha=1.0, k1=10.0, k2=0.0, eps=0.01, l1=(100.0, 20.0), rho=10.0,
                     adaptive=True, cos_known=False):
    """Case-2 controller (7)-(8): n = 2, 2nd-order DO on d1, theta_hat' = rho x sigma*, b = 1.

    k1 is the switching gain, k2 the linear gain; cos_known: d2h = cos x2 (else 0, T9)."""
    a_known = (lambda x: math.cos(x[1])) if cos_known else (lambda x: 0.0)
    return SmcDo(2, [c1], {1: DisturbanceObserver(l1, "l1")}, a_known, 1.0, k2, k1, eps, alpha,
                 rho=rho if adaptive else 0.0, theta0=np.zeros(2))


class SampledSmcDo:
    """Sampled-data implementation of an :class:`SmcDo` law, as a digital controller runs it.

    At each sample t_k it reads x_k and puts out u_k = law(t_k, x_k), held until t_{k+1}. Between
    samples it integrates its observers (and theta_hat) with u_k held and the measured state either
    held at x_k (zero-order hold) or, with ``first_order_hold``, on the line from x_k to the next
    sample x_{k+1} -- available when the controller steps after the plant (Gauss-Seidel, plant
    first), so the observer integral is second-order accurate in the sample interval.
    """

    def __init__(self, law, first_order_hold=True):
        self.law, self.foh = law, bool(first_order_hold)
        self.x_last, self.u_held, self._cache = None, 0.0, None

    def initialise(self, t0, x0):
        """First sample: all estimates 0, sigma(0) remembered, u_0 computed."""
        x0 = np.array(x0, dtype=float)
        self.law.start(x0, t0)
        self.x_last, self._cache = x0, None
        self.u_held = self.output(t0, x0)["u"]

    def output(self, t, x):
        key = (t, tuple(np.asarray(x, dtype=float).tolist()))
        if self._cache is None or self._cache[0] != key:  # the master asks twice per step
            self._cache = (key, self.law.output(t, x))
        return self._cache[1]

    def advance(self, t, h, x_sample):
        """Integrate from t to t + h [s] and take the new sample ``x_sample``: the state at t + h
        (first-order hold) or at t (zero-order hold, x held over the step)."""
        x = np.array(x_sample, dtype=float)
        if self.foh:
            self.law.step(t, h, self.x_last, self.u_held, x)
        else:
            self.law.step(t, h, x, self.u_held)
        self.x_last, self._cache = x, None
        self.u_held = self.output(t + h, x)["u"]
        return self.u_held
