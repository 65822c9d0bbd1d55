"""Scenario signals: the plant's environment (references, disturbances, noise, faults).

Plain functions of time and plain classes; the source FMUs in fmus/ wrap them. Shapes: a
channel vector of length n unless stated.
"""
import numpy as np


def sine_sum(t, offset, amplitude, omega, phase):
    """offset + sum_k a_k sin(w_k t + phi_k) (float)."""
    terms = np.asarray(amplitude) * np.sin(np.asarray(omega) * t + np.asarray(phase))
    return float(offset) + float(terms.sum())


class BandLimitedWhiteNoise:
    """Simulink's Band-Limited White Noise block: a zero-order-held Gaussian sequence.

    Sample k holds on [k Ts, (k+1) Ts) the value sqrt(power / Ts) * n_k, n_k ~ N(0, I_n) drawn
    from ``numpy.random.default_rng(seed)``, one draw per sample and channel (row k - k0 of a
    standard-normal (K, n) array, k0 the sample holding at the start time t0). The value at
    time t depends only on (seed, Ts, power, t0, t), not on the step of the master that asks
    for it.
    """

    BLOCK = 4096

    def __init__(self, power, Ts, seed, n=1, t0=0.0):
        power = np.broadcast_to(np.asarray(power, dtype=float), (n,))
        if Ts <= 0:
            raise ValueError(f"sample time Ts must be > 0, got {Ts}")
        if np.any(power < 0):
            raise ValueError(f"noise power must be >= 0, got {power}")
        self.scale = np.sqrt(power / Ts)
        self.Ts, self.n = float(Ts), n
        self.rng = np.random.default_rng(int(seed))
        self.draws = np.empty((0, n))
        self.t0, self.k0 = float(t0), self._sample(t0)

    def _sample(self, t):
        return int(np.floor(t / self.Ts + 1e-9))  # sample index; the tolerance absorbs t = k*Ts rounding

    def __call__(self, t):
        k = self._sample(t) - self.k0
        if k < 0:
            raise ValueError(f"t = {t:g} s is before the start time {self.t0:g} s")
        while k >= len(self.draws):
            self.draws = np.vstack([self.draws, self.rng.standard_normal((self.BLOCK, self.n))])
        return self.scale * self.draws[k]


def window(t, u, t_on, t_off, gain_on, gain_off, offset_on, offset_off):
    """gain_on u + offset_on on [t_on, t_off), gain_off u + offset_off elsewhere."""
    if t_on <= t < t_off:
        return gain_on * u + offset_on
    return gain_off * u + offset_off


def quantize(u, h):
    """Simulink Quantizer: h * round(u / h) (round half away from zero)."""
    u, h = np.asarray(u, dtype=float), np.asarray(h, dtype=float)
    if np.any(h <= 0):
        raise ValueError(f"quantization interval h must be > 0, got {h}")
    q = u / h
    return h * np.sign(q) * np.floor(np.abs(q) + 0.5)
