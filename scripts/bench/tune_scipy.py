#!/usr/bin/env python3
"""The Python side of `cargo bench --bench tune`: the same genetic algorithm
(table 4 settings) and marine predators algorithm (table 5) as
`src/tune/ga.rs` and `src/tune/mpa.rs`, operator for operator, with the cost
computed by scipy's LTI simulation.

The cost of (kp, ki) is the ITAE of a 0.5 rad step over 20 s at 50 Hz: the
plant is discretised by zero-order hold (scipy.signal.cont2discrete), the PI
controller is rovpilot's (u_k = kp e_k + I_k, I_k = I_{k-1} + ki e_k dt), and
the closed loop is simulated by scipy.signal.dlsim. That is the closed loop
rovpilot simulates, without its actuator limit, which a 0.5 rad step within
the search bounds never reaches (peak effort below 160 PWM of 400).

Prints one JSON object: for each method the gains, cost, evaluations and
wall seconds.

    .venv/bin/python scripts/bench/tune_scipy.py --plant armax [--seed 1]
"""

import argparse
import json
import math
import time

import numpy as np
from scipy.signal import cont2discrete, dlsim

PLANTS = {
    # Equation 18 and equation 20 (the linear part), differential PWM to yaw.
    "tf": ([0.01394], [1.0, 2.08, 0.4681]),
    "armax": ([6.653e-5, 0.01068], [1.0, 1.563, 0.3512]),
}


class Evaluator:
    def __init__(self, num, den, dt=0.02, horizon_s=20.0, step_rad=0.5):
        numd, dend, _ = cont2discrete((num, den), dt, method="zoh")
        self.numd = np.trim_zeros(np.ravel(numd), "f")
        self.dend = np.ravel(dend)
        self.dt = dt
        self.step = step_rad
        n = int(round(horizon_s / dt))
        self.t = np.arange(n + 1) * dt
        self.u = np.full(n + 1, step_rad)

    def cost(self, kp, ki):
        dt = self.dt
        # C(z) = ((kp + ki dt) z - kp) / (z - 1); closed loop C G / (1 + C G).
        lnum = np.polymul([kp + ki * dt, -kp], self.numd)
        lden = np.polymul([1.0, -1.0], self.dend)
        _, y = dlsim((lnum, np.polyadd(lden, lnum), dt), self.u, t=self.t)
        e = self.step - np.ravel(y)
        c = float(np.trapezoid(self.t * np.abs(e), self.t))
        return c if math.isfinite(c) else math.inf


def ga(ev, rng, kp_b=(50.0, 300.0), ki_b=(0.0, 200.0), n=50, max_gen=200,
       stall=50, tol=1e-3, cross=0.8, elite=2, seed_point=(230.0, 90.0)):
    (kl, kh), (il, ih) = kp_b, ki_b

    def clamp(x):
        return (min(max(x[0], kl), kh), min(max(x[1], il), ih))

    pop = []
    for i in range(n):
        if i < n // 5:
            pop.append(clamp((seed_point[0] + (rng.random() - 0.5) * 0.2 * (kh - kl),
                              seed_point[1] + (rng.random() - 0.5) * 0.2 * (ih - il))))
        else:
            pop.append((kl + rng.random() * (kh - kl), il + rng.random() * (ih - il)))
    evals = [0]

    def evaluate(p):
        evals[0] += len(p)
        return [ev.cost(kp, ki) for kp, ki in p]

    costs = evaluate(pop)
    step, hist = 0.1, []
    for _ in range(max_gen):
        order = sorted(range(n), key=lambda i: costs[i])
        best = costs[order[0]]
        hist.append(best)
        if len(hist) > stall:
            old = hist[-1 - stall]
            if abs(old - best) <= tol * max(abs(old), 1e-12):
                break
        if len(hist) >= 2 and best < hist[-2]:
            step = min(step * 1.5, 0.5)
        else:
            step = max(step * 0.8, 1e-4)
        fit = [1.0 / math.sqrt(r + 1) for r in range(n)]
        n_par = 2 * n
        spacing = sum(fit) / n_par
        ptr0 = rng.random() * spacing
        parents, acc, r = [], fit[0], 0
        for k in range(n_par):
            ptr = ptr0 + k * spacing
            while ptr > acc and r + 1 < n:
                r += 1
                acc += fit[r]
            parents.append(pop[order[r]])
        rng.shuffle(parents)
        nxt = [pop[i] for i in order[:elite]]
        n_cross = round((n - len(nxt)) * cross)
        p = 0
        while len(nxt) < n:
            a, b = parents[p % n_par], parents[(p + 1) % n_par]
            p += 2
            if len(nxt) < elite + n_cross:
                ra, rb = rng.random(), rng.random()
                child = (a[0] + ra * (b[0] - a[0]), a[1] + rb * (b[1] - a[1]))
            else:
                ang = rng.random() * 2 * math.pi
                child = (a[0] + step * (kh - kl) * math.cos(ang),
                         a[1] + step * (ih - il) * math.sin(ang))
            nxt.append(clamp(child))
        pop = nxt
        costs = evaluate(pop)
    i = min(range(n), key=lambda i: costs[i])
    return {"kp": pop[i][0], "ki": pop[i][1], "cost": costs[i], "evaluations": evals[0]}


SIGMA_U = 0.6965745025570554  # Mantegna, beta 1.5


def levy(rng):
    return rng.normal(0.0, SIGMA_U) / abs(rng.standard_normal()) ** (1 / 1.5)


def mpa(ev, rng, lo=50.0, hi=300.0, n=50, iters=300, P=0.5, FADS=0.2):
    def clamp(x):
        return min(max(x, lo), hi)

    prey = [[lo + rng.random() * (hi - lo), lo + rng.random() * (hi - lo)] for _ in range(n)]
    evals = [0]

    def evaluate(x):
        evals[0] += 1
        return ev.cost(x[0], x[1])

    fit = [evaluate(x) for x in prey]
    top, top_fit = list(prey[0]), math.inf
    for it in range(iters):
        for i, f in enumerate(fit):
            if f < top_fit:
                top_fit, top = f, list(prey[i])
        old, old_fit = [list(x) for x in prey], list(fit)
        t = float(it)
        cf = (1 - t / iters) ** (2 * t / iters)
        for i, x in enumerate(prey):
            for d in range(2):
                r, rb, rl = rng.random(), rng.standard_normal(), levy(rng)
                if t < iters / 3:
                    x[d] = x[d] + P * r * (rb * (top[d] - rb * x[d]))
                elif t < 2 * iters / 3:
                    if i < n // 2:
                        x[d] = x[d] + P * r * (rl * (top[d] - rl * x[d]))
                    else:
                        x[d] = top[d] + P * cf * (rb * (rb * top[d] - x[d]))
                else:
                    x[d] = top[d] + P * cf * (rl * (rl * top[d] - x[d]))
                x[d] = clamp(x[d])
        fit = [evaluate(x) for x in prey]
        for i in range(n):
            if old_fit[i] < fit[i]:
                prey[i], fit[i] = old[i], old_fit[i]
        old, old_fit = [list(x) for x in prey], list(fit)
        if rng.random() < FADS:
            for x in prey:
                for d in range(2):
                    if rng.random() < FADS:
                        x[d] = clamp(x[d] + cf * (lo + rng.random() * (hi - lo)))
        else:
            r = rng.random()
            p1 = rng.integers(0, n, n)
            p2 = rng.integers(0, n, n)
            for i in range(n):
                for d in range(2):
                    prey[i][d] = clamp(old[i][d] + (FADS * (1 - r) + r) * (old[p1[i]][d] - old[p2[i]][d]))
        fit = [evaluate(x) for x in prey]
        for i in range(n):
            if old_fit[i] < fit[i]:
                prey[i], fit[i] = old[i], old_fit[i]
    for i, f in enumerate(fit):
        if f < top_fit:
            top_fit, top = f, list(prey[i])
    return {"kp": top[0], "ki": top[1], "cost": top_fit, "evaluations": evals[0]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--plant", choices=sorted(PLANTS), default="armax")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--cost-of", nargs=2, type=float, metavar=("KP", "KI"),
                    help="only print the ITAE of these gains")
    a = ap.parse_args()
    ev = Evaluator(*PLANTS[a.plant])
    if a.cost_of:
        print(json.dumps({"itae": ev.cost(*a.cost_of)}))
        return
    out = {"plant": a.plant}
    for name, fn in (("ga", ga), ("mpa", mpa)):
        rng = np.random.default_rng(a.seed)
        t0 = time.perf_counter()
        r = fn(ev, rng)
        r["wall_s"] = time.perf_counter() - t0
        out[name] = r
    print(json.dumps(out))


if __name__ == "__main__":
    main()
