"""Write the bundled example: a mass-spring-damper under PD control with a step reference and a
noisy position measurement. Run: python -m ssp.example.make"""
from pathlib import Path

from dobsim.ssp._writer import System

HERE = Path(__file__).parent


def msd_pd():
    s = System("msd_pd", "Mass-spring-damper (m=1, c=0.4, k=4) under PD control (kp=16, kd=4), "
               "unit step reference at t=0, band-limited white noise on the measured position",
               stop=10.0, step=1e-3, master="gauss-seidel")
    s.component("reference", "SineSum", {"offset": 1.0})
    s.component("noise", "WhiteNoise", {"power": 1e-7, "Ts": 0.01, "seed": 42})
    s.component("sensor", "Sum")
    s.component("plant", "MassSpringDamper", {"m": 1.0, "c": 0.4, "k": 4.0})
    s.component("controller", "PdController", {"kp": 16.0, "kd": 4.0})
    s.connect("plant.x", "sensor.u1")
    s.connect("noise.y", "sensor.u2")
    s.connect("reference.y", "controller.r")
    s.connect("sensor.y", "controller.x")
    s.connect("plant.v", "controller.v")
    s.connect("controller.F", "plant.F")
    return s


def main():
    msd_pd().write(HERE / "msd_pd.ssd")


if __name__ == "__main__":
    main()
