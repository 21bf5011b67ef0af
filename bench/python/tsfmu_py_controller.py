"""The controller FMU written in Python with pythonfmu: what a Python user would build instead.

Same model and algorithm as the Rust controller FMU (ts_model::runtime::ObserverController, paper
example): observer (31) with the injection (19) over ceil(h/dt) sub-steps, explicit (0), implicit
(1, the set-valued sign solved exactly for n_y = 1) or boundary layer (2), and u = -K_z x_hat (34),
with the published gains (63)-(64), alpha = 16, P21 = 1. Same variable names as the Rust FMU
(y[1], u[1], x_hat[1..2], e_y[1], alpha, injection, dt, eps), so one fmpy driver steps both.

Plain Python floats and lists, generic in n_x: for 2-vectors this is about twice as fast as the
same code with numpy arrays (measured: ~55 vs ~110 us per 1 ms step), so it is the fairer peer.

Build: pythonfmu build -f bench/python/tsfmu_py_controller.py --dest target/bench
"""
import math

from pythonfmu import Fmi2Causality, Fmi2Slave, Fmi2Variability, Integer, Real

# (61)
A = [[[-1.0, 2.0], [1.0, 4.0]], [[-1.0, 1.0], [2.0, 8.0]]]
B = [[0.0, 1.0], [0.0, 3.0]]
C = [0.0, 1.0]
# (63)-(64)
G1 = [1.5, 11.5]
G2 = [0.0, 1.0]
K = [[3.21, 9.20], [1.87, 6.23]]


def memberships(z):
    h1 = (math.sin(z) + 1.0) / 2.0
    return (h1, 1.0 - h1)


class TsfmuPyController(Fmi2Slave):
    author = "tsfmu bench"
    description = "Observer (31)/(19) + controller (34) of the paper example, in Python"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.nx = 2
        self.y = 0.0
        self.x_hat = [0.0, 0.0]
        self.alpha = 16.0
        self.injection = 1
        self.dt = 1e-4
        self.eps = 1e-3
        self.register_variable(Real("y[1]", causality=Fmi2Causality.input,
                                    getter=lambda: self.y, setter=self._set_y))
        self.register_variable(Real("u[1]", causality=Fmi2Causality.output, getter=self._u))
        for i in range(self.nx):
            self.register_variable(Real(f"x_hat[{i + 1}]", causality=Fmi2Causality.output,
                                        getter=lambda i=i: self.x_hat[i]))
        self.register_variable(Real("e_y[1]", causality=Fmi2Causality.output,
                                    getter=lambda: self.y - self._cx(self.x_hat)))
        self.register_variable(Real("alpha", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.tunable))
        self.register_variable(Integer("injection", causality=Fmi2Causality.parameter,
                                       variability=Fmi2Variability.tunable))
        self.register_variable(Real("dt", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))
        self.register_variable(Real("eps", causality=Fmi2Causality.parameter,
                                    variability=Fmi2Variability.fixed))

    def _set_y(self, v):
        self.y = v

    def _cx(self, x):
        return sum(C[j] * x[j] for j in range(self.nx))

    def _u(self):
        h = memberships(self.y)
        return -sum(h[i] * sum(K[i][j] * self.x_hat[j] for j in range(self.nx)) for i in range(2))

    def do_step(self, current_time, step_size):
        n_ = self.nx
        y, xh = self.y, self.x_hat
        h = memberships(y)
        az = [[h[0] * A[0][i][j] + h[1] * A[1][i][j] for j in range(n_)] for i in range(n_)]
        bz = [h[0] * B[0][i] + h[1] * B[1][i] for i in range(n_)]
        u = self._u()
        bu = [b * u for b in bz]
        n = max(1, math.ceil(step_size / self.dt - 1e-9))
        d = step_size / n
        m = self.alpha  # alpha ||P21|| P21^-1 with P21 = 1
        for _ in range(n):
            e = y - self._cx(xh)
            xd = [sum(az[i][j] * xh[j] for j in range(n_)) + bu[i] + G1[i] * e for i in range(n_)]
            if self.injection == 1:
                w = [xh[i] + d * xd[i] for i in range(n_)]
                r = y - self._cx(w)
                dm = d * m
                en = 0.0 if abs(r) <= dm else r - math.copysign(dm, r)
                xh = [w[i] + G2[i] * (r - en) for i in range(n_)]
            else:
                den = abs(e)
                if self.injection == 2:
                    den = max(den, self.eps)
                inj = m * e / den if den > 0.0 else 0.0
                xh = [xh[i] + d * (xd[i] + G2[i] * inj) for i in range(n_)]
        self.x_hat = xh
        return True
