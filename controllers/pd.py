"""PD position controller with derivative on the measured velocity.

    F = kp (r - x) - kd v                                     [N]
"""


class PD:
    def __init__(self, kp, kd):
        self.kp, self.kd = kp, kd

    def force(self, r, x, v):
        return self.kp * (r - x) - self.kd * v
