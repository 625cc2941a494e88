#!/usr/bin/python3
"""Benchmark 5 peer: the smooth run (orthogonal double pendulum, experiment (a), t = 0..20) and
the buffered run (furze_pivot, t = 0..20, theta1_dot -> -r theta1_dot at |theta1| = 0.5) with
scipy.integrate.solve_ivp (DOP853, events) on a right-hand side lambdified from SymPy's
LagrangesMethod, as a Python user writes them; rtol = atol = 1e-10. The derivation and
lambdify are done once; each run is timed alone. Prints
  smooth <seconds> <final theta1> <final theta2>
  buffered <seconds> <impacts> <t reached> <first impact time>"""
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp
from sympy import cos, lambdify, sin, symbols
from sympy.physics.mechanics import (LagrangesMethod, Lagrangian, Particle, Point,
                                     ReferenceFrame, dynamicsymbols)

TOL = 1e-10


def orthogonal_pendulum_rhs():
    frame = ReferenceFrame("N")
    origin = Point("O")
    origin.set_vel(frame, 0)
    q1, q2 = dynamicsymbols("theta1 theta2")
    g, m1, m2, l1, l2 = symbols("g m1 m2 l1 l2")
    p1 = origin.locatenew("P1", l1 * sin(q1) * frame.x - l1 * cos(q1) * frame.z)
    p2 = p1.locatenew("P2", l2 * sin(q2) * frame.y - l2 * cos(q2) * frame.z)
    for p in (p1, p2):
        p.set_vel(frame, p.pos_from(origin).dt(frame))
    a = Particle("a", p1, m1)
    b = Particle("b", p2, m2)
    a.potential_energy = m1 * g * p1.pos_from(origin).dot(frame.z)
    b.potential_energy = m2 * g * p2.pos_from(origin).dot(frame.z)
    method = LagrangesMethod(Lagrangian(frame, a, b), [q1, q2])
    method.form_lagranges_equations()
    state = [q1, q2, q1.diff(), q2.diff()]
    args = (state, g, m1, m2, l1, l2)
    mass = lambdify(args, method.mass_matrix_full, "numpy")
    forcing = lambdify(args, method.forcing_full, "numpy")

    def make(params):
        def rhs(t, y):
            return np.linalg.solve(mass(y, *params), forcing(y, *params)).ravel()
        return rhs
    return make


def smooth(make):
    rhs = make((9.8, 60.0, 80.0, 2.0, 2.5))
    y0 = [-0.5222969, 1.2566606, 0.047522, -1.7836296]
    start = time.perf_counter()
    sol = solve_ivp(rhs, (0.0, 20.0), y0, method="DOP853", rtol=TOL, atol=TOL)
    return time.perf_counter() - start, sol.y[:, -1]


def buffered(make, cap=2000):
    rhs = make((9.8, 1.0, 80.0, 0.05, 2.5))
    theta_star, r = 0.5, 0.3

    def lower(t, y):
        return y[0] + theta_star
    lower.terminal, lower.direction = True, -1

    def upper(t, y):
        return y[0] - theta_star
    upper.terminal, upper.direction = True, 1

    y = np.array([-0.5, 1.931, 0.659, -1.378])
    t, impacts = 0.0, []
    start = time.perf_counter()
    while t < 20.0 and len(impacts) < cap:
        # After a reset the guard is zero at the start: a short first step keeps solve_ivp from
        # taking the whole next flight in one step and finding the restart point again.
        first = 1e-6 if impacts else None
        sol = solve_ivp(rhs, (t, 20.0), y, method="DOP853", rtol=TOL, atol=TOL, events=(lower, upper),
                        first_step=first)
        if sol.status != 1:  # reached the end (or failed)
            t = sol.t[-1]
            break
        hit = 0 if sol.t_events[0].size else 1
        t = float(sol.t_events[hit][0])
        y = sol.y_events[hit][0].copy()
        y[0] = -theta_star if hit == 0 else theta_star
        y[2] = -r * y[2]
        impacts.append(t)
    return time.perf_counter() - start, impacts, t


def median(values):
    values = sorted(values)
    return values[len(values) // 2]


def main():
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    make = orthogonal_pendulum_rhs()
    runs = [smooth(make) for _ in range(repeats)]
    final = runs[-1][1]
    print("smooth", median([r[0] for r in runs]), final[0], final[1])
    runs = [buffered(make) for _ in range(repeats)]
    _, impacts, reached = runs[-1]
    print("buffered", median([r[0] for r in runs]), len(impacts), reached, impacts[0] if impacts else "nan")


if __name__ == "__main__":
    main()
