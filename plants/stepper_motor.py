"""Stepper-motor drive unit of Liu et al. 2024, section 5.2 (spec section 8 reconstruction).

    x' = Am x + Bm (u + f),   x = [theta - theta_ref, omega, Eq]   (deviation from the target)

theta [rad], omega [rad/s], Eq (the paper's third state, unitless here). This is eq. (1) with
D = B = Bm, c0 = 0, psi = 0 and L = I_3 (all three states measured), so it reuses
:class:`plants.continuum_arm.UncertainLinearPlant`. The absolute output is
y = [theta, omega, Eq] = x + [theta_ref, 0, 0]; the measurement noise and the clamp fault f are
scenario signals from source FMUs.
"""
import math

import numpy as np

from dobsim.plants.continuum_arm import UncertainLinearPlant

A31 = -0.5  # sign lost in the extraction; spec section 8 (+0.5 is also Hurwitz)
AM = np.array([[0.0, 1.0, 0.0], [-0.9, -1.625, -0.5], [A31, 0.0, -5.1635]])
BM = np.array([[0.0], [0.0], [0.52]])
THETA_REF = math.pi / 3
X0 = np.array([-math.pi / 3, 0.0, 0.0])   # theta(0) = 0


class StepperMotor(UncertainLinearPlant):
    """Section 5.2 plant: linear, D = B, L = I; ``y_abs`` adds the set point back."""

    def __init__(self, Am=AM, Bm=BM, theta_ref=THETA_REF, x0=X0, max_substep=1e-3):
        super().__init__(Am, Bm, Bm, np.eye(np.shape(Am)[0]), c0=0.0, x0=x0, psi_gain=0.0,
                         max_substep=max_substep)
        self.offset = np.zeros(self.n)
        self.offset[0] = float(theta_ref)

    @property
    def y_abs(self):
        """[theta, omega, Eq] = x + [theta_ref, 0, 0]."""
        return self.x + self.offset
