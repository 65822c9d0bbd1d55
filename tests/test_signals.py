"""dobsim.plants.signals: the band-limited white noise against its definition."""
import numpy as np
import pytest

from dobsim.plants.signals import BandLimitedWhiteNoise


@pytest.mark.parametrize("t0", [0.0, -1.0, 2.5])
def test_the_noise_draws_sample_by_sample_from_the_start_time(t0):
    """Sample k holds on [k Ts, (k+1) Ts) the draw k - k0 of default_rng(seed), k0 the sample at t0."""
    noise = BandLimitedWhiteNoise(power=0.02, Ts=0.1, seed=5, n=2, t0=t0)
    draws = np.random.default_rng(5).standard_normal((40, 2)) * np.sqrt(0.02 / 0.1)
    k0 = int(np.floor(t0 / 0.1 + 1e-9))
    for t in t0 + np.array([3.05, 0.0, 0.05, 0.1, 1.999, 2.0]):  # any order: the value depends on t only
        np.testing.assert_array_equal(noise(t), draws[int(np.floor(t / 0.1 + 1e-9)) - k0])


def test_the_noise_before_its_start_time_is_refused():
    noise = BandLimitedWhiteNoise(power=1.0, Ts=0.1, seed=0, t0=-1.0)
    with pytest.raises(ValueError, match=r"t = -1.2 s is before the start time -1 s"):
        noise(-1.2)
