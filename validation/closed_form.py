"""The exact solution of the vehicle body's equation of motion, written from the physics alone.

This is the suite's reference: it shares no code with the Rust FMU. For inputs held constant over
a step,

    m dv/dt = F_t - F_b sgn(v) - m g sin(theta) - Cr m g cos(theta) sgn(v) - k v|v|,
    k = 1/2 rho_a C_d A_f,

while the car moves in direction s = sgn(v) its speed w = s v >= 0 obeys

    dw/dt = A - beta w^2,   A = (s (F_t - m g sin(theta)) - F_b - Cr m g cos(theta)) / m,
                            beta = k / m.

Derivation of the three branches (tau = omega t):

* A > 0, c = sqrt(A/beta), omega = sqrt(A beta): w = c tanh(phi + tau) with tanh(phi) = w0/c
  when w0 < c, w = c coth(phi + tau) with coth(phi) = w0/c when w0 > c. The addition theorems
  give, for both,  w = (w0 + c T) / (1 + w0 T / c)  with T = tanh(tau), and the distance
  x = (1/beta) ln(cosh(tau) + (w0/c) sinh(tau)); written with cosh(tau) - 1 = 2 sinh(tau/2)^2
  and log1p this loses no digits for small steps.
* A = 0: w = w0 / (1 + beta w0 t), x = ln(1 + beta w0 t) / beta.
* A < 0 (decelerating), c = sqrt(-A/beta): w = c tan(phi - tau) with tan(phi) = w0/c, that is
  w = (w0 - c T) / (1 + w0 T / c), T = tan(tau), and x = (1/beta) ln(cos(tau) + (w0/c) sin(tau)).
  The car stops at t_stop = atan(w0/c) / omega after x_stop = ln(1 + (w0/c)^2) / (2 beta):
  the coast-down time and distance.
* beta = 0 (no drag): uniform acceleration.

At standstill brake and rolling resistance are static friction: the car stays at v = 0 while
|F_t - m g sin(theta)| <= F_b + Cr m g cos(theta), and otherwise starts in the direction of
F_t - m g sin(theta). A stop inside a step splits the step there; braking never reverses the car,
but a slope steeper than friction can (it rolls back, exactly, in the same step).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

#: How closely the FMU must agree with this reference (relative to max(1, |value|), in SI units):
#: two implementations of the same exact solution in double precision, so only round-off
#: separates them. Observed: below 1e-13 over whole drive cycles, random irregular steps, stops
#: and roll-backs. 1e-11 leaves a factor 100 for the different arrangement of the formulas and
#: round-off summed over thousands of steps, and is still nine orders of magnitude below an
#: integration error (Euler at 0.1 s is off by ~1e-2 m/s).
TOLERANCE = 1e-11


@dataclass(frozen=True)
class Body:
    """The parameters of the equation of motion (SI units)."""

    m: float = 1524.0
    g: float = 9.81
    Cr: float = 0.013
    rho_a: float = 1.202
    A_f: float = 2.26
    C_d: float = 0.31

    @property
    def k(self) -> float:
        """Aerodynamic drag coefficient k of F_aero = k v|v|, N s^2/m^2."""
        return 0.5 * self.rho_a * self.C_d * self.A_f


def _flow(A: float, beta: float, w: float, t: float) -> tuple[float, float]:
    """Speed and distance after t of dw/dt = A - beta w^2 from w >= 0 (no stop inside t)."""
    if beta == 0.0:
        return w + A * t, w * t + 0.5 * A * t * t
    if A > 0.0:
        c = math.sqrt(A / beta)
        tau = math.sqrt(A * beta) * t
        T = math.tanh(tau)
        w_new = (w + c * T) / (1.0 + w * T / c)
        x = math.log1p(2.0 * math.sinh(0.5 * tau) ** 2 + (w / c) * math.sinh(tau)) / beta
        return w_new, x
    if A == 0.0:
        return w / (1.0 + beta * w * t), math.log1p(beta * w * t) / beta
    c = math.sqrt(-A / beta)
    tau = math.sqrt(-A * beta) * t
    T = math.tan(tau)
    w_new = (w - c * T) / (1.0 + w * T / c)
    x = math.log1p(-2.0 * math.sin(0.5 * tau) ** 2 + (w / c) * math.sin(tau)) / beta
    return w_new, x


def stop_time_and_distance(A: float, beta: float, w: float) -> tuple[float, float]:
    """When and where dw/dt = A - beta w^2 (A < 0) reaches w = 0 from w >= 0."""
    assert A < 0.0
    if beta == 0.0:
        return w / -A, 0.5 * w * w / -A
    c = math.sqrt(-A / beta)
    omega = math.sqrt(-A * beta)
    return math.atan(w / c) / omega, math.log1p((w / c) ** 2) / (2.0 * beta)


def _resistances(body: Body, theta: float) -> tuple[float, float]:
    """Slope force m g sin(theta) and rolling resistance magnitude Cr m g cos(theta)."""
    return body.m * body.g * math.sin(theta), body.Cr * body.m * body.g * math.cos(theta)


def held(body: Body, F_t: float, F_b: float, theta: float) -> bool:
    """True when static friction keeps a car at rest."""
    slope, roll = _resistances(body, theta)
    return abs(F_t - slope) <= F_b + roll


def advance(body: Body, F_t: float, F_b: float, theta: float,
            x: float, v: float, h: float) -> tuple[float, float]:
    """Position and speed after a step h with the inputs held: the exact solution."""
    slope, roll = _resistances(body, theta)
    beta = body.k / body.m
    remaining = h
    for _ in range(3):  # at most: move, stop, move off the other way
        if v == 0.0:
            if held(body, F_t, F_b, theta):
                return x, 0.0
            s = 1.0 if F_t - slope > 0.0 else -1.0
        else:
            s = 1.0 if v > 0.0 else -1.0
        w = s * v
        A = (s * (F_t - slope) - F_b - roll) / body.m
        if A < 0.0:
            t_stop, x_stop = stop_time_and_distance(A, beta, w)
            if t_stop <= remaining:
                x += s * x_stop
                v = 0.0
                remaining -= t_stop
                if remaining <= 0.0:
                    return x, v
                continue
        w, dx = _flow(A, beta, w, remaining)
        return x + s * dx, s * w
    raise AssertionError("unreachable: a car stops at most once per step")


def acceleration(body: Body, F_t: float, F_b: float, theta: float, v: float) -> float:
    """dv/dt for the inputs at speed v (0 while static friction holds the car)."""
    slope, roll = _resistances(body, theta)
    if v == 0.0:
        if held(body, F_t, F_b, theta):
            return 0.0
        s = 1.0 if F_t - slope > 0.0 else -1.0
    else:
        s = 1.0 if v > 0.0 else -1.0
    return (F_t - s * F_b - slope - s * roll - body.k * v * abs(v)) / body.m


def simulate(body: Body, inputs, steps, x0: float = 0.0, v0: float = 0.0):
    """Run `advance` over a sequence of steps.

    inputs: callable t -> (F_t, F_b, theta) giving the values held over the step from t;
    steps: the communication points t_0 < t_1 < ... Returns lists (x, v) at those points.
    """
    xs, vs = [x0], [v0]
    x, v = x0, v0
    for t0, t1 in zip(steps[:-1], steps[1:]):
        F_t, F_b, theta = inputs(t0)
        x, v = advance(body, F_t, F_b, theta, x, v, t1 - t0)
        xs.append(x)
        vs.append(v)
    return xs, vs
