#!/usr/bin/python3
"""Benchmark 4 peer: SymPy's LagrangesMethod on a planar chain of N point masses, as a Python
user writes it: the Lagrangian from the particles, the Euler-Lagrange equations, the mass matrix
and the forcing. Prints "N seconds" (median of REPEATS runs)."""
import sys
import time

from sympy import cos, sin, symbols
from sympy.core.cache import clear_cache
from sympy.physics.mechanics import (LagrangesMethod, Lagrangian, Particle, Point,
                                     ReferenceFrame, dynamicsymbols)


def derive(n):
    frame = ReferenceFrame("N")
    origin = Point("O")
    origin.set_vel(frame, 0)
    q = dynamicsymbols(f"q1:{n + 1}")
    m = symbols(f"m1:{n + 1}")
    l = symbols(f"l1:{n + 1}")
    g = symbols("g")
    point, particles = origin, []
    for i in range(n):
        p = point.locatenew(f"P{i + 1}", l[i] * sin(q[i]) * frame.x - l[i] * cos(q[i]) * frame.y)
        p.set_vel(frame, p.pos_from(origin).dt(frame))
        particle = Particle(f"pa{i + 1}", p, m[i])
        particle.potential_energy = m[i] * g * p.pos_from(origin).dot(frame.y)
        particles.append(particle)
        point = p
    lagrangian = Lagrangian(frame, *particles)
    method = LagrangesMethod(lagrangian, q)
    method.form_lagranges_equations()
    return method.mass_matrix, method.forcing


def main():
    n = int(sys.argv[1])
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    times = []
    for _ in range(repeats):
        clear_cache()  # every run derives afresh, as elgen does: no results cached from the last
        start = time.perf_counter()
        mass, forcing = derive(n)
        times.append(time.perf_counter() - start)
        assert mass.shape == (n, n) and forcing.shape == (n, 1)
    times.sort()
    print(n, times[len(times) // 2])


if __name__ == "__main__":
    main()
