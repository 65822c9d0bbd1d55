"""Source FMU: QCM reference trajectories, plants.qcm_references.reference (spec section 6):
step sequences (S1) or minimum-jerk moves between waypoints (S2), with q'_des, q''_des.
Variants: QcmReference4 (5 moves, S1 steps by default), QcmReference7 (8 moves, S2 by default).
"""

from dobsim.fmus._component import Component, Output, Parameter
from dobsim.plants import qcm_references as refs


def ports(args):
    n, moves = args
    if (n, moves) == (4, 5):
        W, t0, t1, profile = refs.S1_WAYPOINTS, refs.S1_TIMES, refs.S1_TIMES, refs.STEPS
    elif (n, moves) == (7, 8):
        W, t0, t1, profile = refs.S2_WAYPOINTS, refs.S2_T0, refs.S2_T1, refs.MIN_JERK
    else:
        W, t0, t1, profile = [[0.0] * n] * (moves + 1), [1.0] * moves, [2.0] * moves, refs.MIN_JERK
    return dict(
        n=n, moves=moves,
        description=f"QCM reference, n = {n}, {moves} moves: steps (profile 0) or minimum-jerk "
                    "q = a + (b-a)(10x^3 - 15x^4 + 6x^5) (profile 1), with analytic q', q''",
        parameters=(
            Parameter("waypoints", [list(map(float, w)) for w in W], "", "waypoints (move i: row i -> row i+1)"),
            Parameter("t0", list(map(float, t0)), "s", "move start times (step times for profile 0)"),
            Parameter("t1", list(map(float, t1)), "s", "move end times (unused for profile 0)"),
            Parameter("profile", float(profile), "", "0: steps, 1: minimum jerk"),
        ),
        outputs=(
            Output("q_des", shape=(n,), description="reference q_des"),
            Output("qd_des", shape=(n,), description="reference q'_des"),
            Output("qdd_des", shape=(n,), description="reference q''_des"),
        ),
    )


class QcmReference4(Component):
    output_before_step = False  # step() does nothing
    locals().update(ports((4, 5)))

    def setup(self):
        p = self.p
        if float(p["profile"]) not in (0.0, 1.0):
            raise ValueError(f"profile must be 0 (steps) or 1 (minimum jerk), got {p['profile']}")
        self.args = refs.check_moves(p["waypoints"], p["t0"], p["t1"], int(p["profile"])) + (int(p["profile"]),)

    def output(self):
        q, qd, qdd = refs.reference(self.time, *self.args)
        self.y["q_des"][...], self.y["qd_des"][...], self.y["qdd_des"][...] = q, qd, qdd

    def step(self, t, h):
        pass


VARIANTS = {"QcmReference7": (7, 8)}
