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
    #: Issue 15's road-load extensions, off by default: the equivalent mass of the rotating parts
    #: (inertia only, kg) and the road-load term linear in speed (N/(m/s)).
    m_rot: float = 0.0
    F1: float = 0.0

    @property
    def k(self) -> float:
        """Aerodynamic drag coefficient k of F_aero = k v|v|, N s^2/m^2."""
        return 0.5 * self.rho_a * self.C_d * self.A_f

    @property
    def me(self) -> float:
        """The inertial mass m + m_rot, kg (weight, rolling and slope forces use m)."""
        return self.m + self.m_rot

    @property
    def paper(self) -> bool:
        """No rotating mass and no linear term: the paper's model."""
        return self.m_rot == 0.0 and self.F1 == 0.0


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
            x: float, v: float, h: float, v_wind: float = 0.0) -> tuple[float, float]:
    """Position and speed after a step h with the inputs held: the exact solution.

    With a rotating mass, a linear term or a wind (headwind positive) it is
    `advance_road_load`'s; the paper's model keeps the branches above."""
    if not body.paper or v_wind != 0.0:
        return advance_road_load(body, F_t, F_b, theta, x, v, h, v_wind)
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


def acceleration(body: Body, F_t: float, F_b: float, theta: float, v: float,
                 v_wind: float = 0.0) -> float:
    """dv/dt for the inputs at speed v (0 while static friction holds the car)."""
    slope, roll = _resistances(body, theta)
    if v == 0.0:
        d = F_t - slope - body.k * v_wind * abs(v_wind)
        if abs(d) <= F_b + roll:
            return 0.0
        s = 1.0 if d > 0.0 else -1.0
    else:
        s = 1.0 if v > 0.0 else -1.0
    q = v + v_wind
    return (F_t - s * F_b - slope - s * roll - body.F1 * v - body.k * q * abs(q)) / body.me


def simulate(body: Body, inputs, steps, x0: float = 0.0, v0: float = 0.0):
    """Run `advance` over a sequence of steps.

    inputs: callable t -> (F_t, F_b, theta) or (F_t, F_b, theta, v_wind) giving the values held
    over the step from t; steps: the communication points t_0 < t_1 < ... Returns lists (x, v)
    at those points.
    """
    xs, vs = [x0], [v0]
    x, v = x0, v0
    for t0, t1 in zip(steps[:-1], steps[1:]):
        u = tuple(inputs(t0))
        x, v = advance(body, *u[:3], x, v, t1 - t0, *u[3:])
        xs.append(x)
        vs.append(v)
    return xs, vs


# --- issue 15: rotating mass, linear term, wind --------------------------------------------------
#
# While the car moves in direction s (w = s v >= 0) in a wind v_wind (headwind positive), the air
# speed along the motion is u = w + c0 with c0 = s v_wind, and
#
#     (m + m_rot) du/dt = s (F_t - m g sin(theta)) - F_b - Cr m g cos(theta) + F1 c0 - F1 u - k u|u|.
#
# While u keeps its sign sigma this is a Riccati equation u' = a2 u^2 + a1 u + a0 with constant
# coefficients (a2 = -sigma k/me, a1 = -F1/me). With u = -y'/(a2 y) it becomes the linear
# y'' - a1 y' + a2 a0 y = 0, y(0) = 1, y'(0) = -a2 u0, so that with p = a1/2, D = p^2 - a2 a0,
# g0 = -a2 u0 - p:
#
#     u(t) = (u0 + (p u0 + a0) S) / (1 + g0 S),   S = tanh(sqrt(D) t)/sqrt(D), t, or
#                                                   tan(sqrt(-D) t)/sqrt(-D)   (D > 0, = 0, < 0)
#     integral of u = -(p t + ln Y(t)) / a2,       Y = cosh + g0 sinh / sqrt(D) (or t, cos, sin)
#
# and a2 = 0 (no drag) is linear. u is monotone in t (an autonomous first-order equation), so the
# two events of a segment, the stop (u = c0, w = 0) and the air speed passing zero (u = 0, where
# sigma flips), are found by bracketing a sign change of u(t) - target on the closed form, to the
# last bit (bisection on the exact solution, not on an approximation).


class _Riccati:
    """u' = a2 u^2 + a1 u + a0 from u(0) = u0, in closed form (see above)."""

    def __init__(self, a2: float, a1: float, a0: float, u0: float):
        self.a2, self.a1, self.a0, self.u0 = a2, a1, a0, u0
        self.p = 0.5 * a1
        self.D = self.p * self.p - a2 * a0
        self.g0 = -a2 * u0 - self.p
        self.root = math.sqrt(abs(self.D))
        self.pole = math.inf  # where Y reaches 0 (u unbounded); never inside a physical segment
        if a2 != 0.0:
            r, g = self.root, self.g0
            if self.D < 0.0:
                # cos(r t) + (g/r) sin(r t) = 0 first at r t = pi/2 + atan(g/r)
                self.pole = (0.5 * math.pi + math.atan(g / r)) / r
            elif self.D > 0.0 and g / r < -1.0:
                self.pole = math.atanh(-r / g) / r
            elif self.D == 0.0 and g < 0.0:
                self.pole = -1.0 / g

    def _S(self, t: float) -> float:
        r = self.root
        if self.D > 0.0:
            return math.tanh(r * t) / r
        if self.D < 0.0:
            return math.tan(r * t) / r
        return t

    def u(self, t: float) -> float:
        if self.a2 == 0.0:
            return self._linear(t)[0]
        S = self._S(t)
        return (self.u0 + (self.p * self.u0 + self.a0) * S) / (1.0 + self.g0 * S)

    def area(self, t: float) -> float:
        """The integral of u from 0 to t."""
        if self.a2 == 0.0:
            return self._linear(t)[1]
        r, g = self.root, self.g0
        if self.D > 0.0:
            z = r * t
            if z < 1.0:
                ln_y = math.log1p(2.0 * math.sinh(0.5 * z) ** 2 + (g / r) * math.sinh(z))
            else:
                ln_y = z + math.log(0.5 * (1.0 + g / r) + 0.5 * (1.0 - g / r) * math.exp(-2.0 * z))
        elif self.D < 0.0:
            z = r * t
            ln_y = math.log1p(-2.0 * math.sin(0.5 * z) ** 2 + (g / r) * math.sin(z))
        else:
            ln_y = math.log1p(g * t)
        return -(self.p * t + ln_y) / self.a2

    def _linear(self, t: float) -> tuple[float, float]:
        a1, a0, u0 = self.a1, self.a0, self.u0
        if a1 == 0.0:
            return u0 + a0 * t, u0 * t + 0.5 * a0 * t * t
        z = a1 * t
        e = math.expm1(z)
        # expm1(z) - z without cancellation for small z
        if abs(z) < 1e-2:
            e_minus_z = z * z * (0.5 + z * (1.0 / 6.0 + z * (1.0 / 24.0 + z * (1.0 / 120.0 + z / 720.0))))
        else:
            e_minus_z = e - z
        c = a1 * u0 + a0
        return u0 + c * e / a1, u0 * t + c * e_minus_z / (a1 * a1)

    def time_to(self, target: float, limit: float) -> float:
        """The first t in (0, limit] with u(t) = target, or inf: u is monotone, so a sign change
        of u - target over [0, limit] brackets it; bisection to the last bit."""
        f0 = self.u0 - target
        if f0 == 0.0 or not limit > 0.0:
            return math.inf  # moving away from it (a segment starts on its own event)
        f1 = self.u(limit) - target
        if f1 != 0.0 and (f1 > 0.0) == (f0 > 0.0):
            return math.inf
        lo, hi = 0.0, limit
        while True:
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                return hi
            fm = self.u(mid) - target
            if fm == 0.0 or (fm > 0.0) != (f0 > 0.0):
                hi = mid
            else:
                lo = mid


def advance_road_load(body: Body, F_t: float, F_b: float, theta: float,
                      x: float, v: float, h: float, v_wind: float = 0.0) -> tuple[float, float]:
    """`advance` with the rotating mass, the linear term and the wind, in closed form: segment by
    segment between the events (stop, air speed through zero), static friction at standstill
    against the driving force less the wind's force on the parked car, -k v_wind|v_wind|."""
    slope, roll = _resistances(body, theta)
    d, resist, k, me, f1 = F_t - slope, F_b + roll, body.k, body.me, body.F1
    remaining = h
    for _ in range(16):
        if not remaining > 0.0:
            return x, v
        if v == 0.0:
            ds = d - k * v_wind * abs(v_wind)
            if abs(ds) <= resist:
                return x, 0.0
            s = 1.0 if ds > 0.0 else -1.0
        else:
            s = 1.0 if v > 0.0 else -1.0
        c0 = s * v_wind
        u0 = s * v + c0
        a0 = (s * d - resist + f1 * c0) / me
        sigma = (1.0 if u0 > 0.0 else -1.0) if u0 != 0.0 else (1.0 if a0 >= 0.0 else -1.0)
        seg = _Riccati(-sigma * k / me, -f1 / me, a0, u0)
        # Just short of a pole: u is unbounded there, far past both events (never reached in a
        # physical segment: the stop or the flip comes first).
        limit = min(remaining, seg.pole * (1.0 - 1e-9))
        t_stop = seg.time_to(c0, limit)
        t_flip = seg.time_to(0.0, limit)
        t_event = min(t_stop, t_flip)
        if t_event <= remaining:
            x += s * (seg.area(t_event) - c0 * t_event)
            remaining -= t_event
            # at a stop w = 0; at the flip u = 0, so w = -c0 (a tailwind the car just caught up with)
            v = 0.0 if t_stop <= t_flip else s * -c0
            continue
        w = max(seg.u(remaining) - c0, 0.0)
        return x + s * (seg.area(remaining) - c0 * remaining), s * w
    raise AssertionError("more events in one step than the motion allows")
