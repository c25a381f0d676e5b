"""Heading autopilot FMU for the OSP example: PID on heading with rudder limit (pythonfmu slave).

rudder = sat(Kp·e + Ki·∫e dt − Kd·r, rudder_limit), e = psi_order − psi wrapped to (−π, π];
the order steps from psi_order0 to psi_order1 at the communication point nearest t_change (a master
that adds up its step, as fmpy's simulate_ssp does, reaches 59.99999999996 instead of 60). The integral only runs within
10° of the order (no wind-up during the course change). Output held over each step.
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Real


class Autopilot(Fmi2Slave):
    author = "shipfmu developers"
    description = "PID heading autopilot (example for the SR-108 ship FMU)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.psi = 0.0
        self.r = 0.0
        self.rudder = 0.0
        self.psi_order0 = 0.0
        self.psi_order1 = math.radians(30.0)
        self.t_change = 60.0
        self.Kp = 1.5
        self.Ki = 0.002
        self.Kd = 50.0
        self.rudder_limit = math.radians(35.0)
        self.integral = 0.0
        self.t = 0.0
        for name, desc in (("psi", "ship heading [rad]"), ("r", "ship yaw rate [rad/s]")):
            self.register_variable(Real(name, causality=Fmi2Causality.input, description=desc))
        self.register_variable(Real("rudder", causality=Fmi2Causality.output, description="rudder order [rad]"))
        for name, desc in (("psi_order0", "heading order before t_change [rad]"),
                           ("psi_order1", "heading order from t_change on [rad]"),
                           ("t_change", "time of the course change [s]"), ("Kp", "proportional gain [rad/rad]"),
                           ("Ki", "integral gain [1/s]"), ("Kd", "yaw-rate gain [s]"),
                           ("rudder_limit", "rudder order limit [rad]")):
            self.register_variable(Real(name, causality=Fmi2Causality.parameter,
                                        variability=Fmi2Variability.tunable, description=desc))

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.t = start_time

    def do_step(self, current_time, step_size):
        order = self.psi_order1 if current_time + 0.5 * step_size >= self.t_change else self.psi_order0
        e = math.remainder(order - self.psi, 2.0 * math.pi)
        if abs(e) < math.radians(10.0):
            self.integral += e * step_size
        u = self.Kp * e + self.Ki * self.integral - self.Kd * self.r
        self.rudder = max(-self.rudder_limit, min(self.rudder_limit, u))
        self.t = current_time + step_size
        return True
