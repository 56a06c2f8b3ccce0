"""A quick comparison of two builds of hydroarm, row by row: batches of 100,000 `lin2010`
states (RNEA dry and wet, CRBA, ABA) and one wet `inverse_dynamics` call, in process CPU
time, best of several rounds. It prints one line; run it alternately under each build's
interpreter, on one thread, and compare the lines:

    git worktree add /tmp/old OLD_COMMIT && cd /tmp/old && maturin build --release -o /tmp/wheel
    python3 -m venv /tmp/oldvenv && /tmp/oldvenv/bin/pip install numpy /tmp/wheel/*.whl
    for i in 1 2 3; do
      RAYON_NUM_THREADS=1 .venv/bin/python benches/bench_builds.py
      RAYON_NUM_THREADS=1 /tmp/oldvenv/bin/python benches/bench_builds.py
    done

(`docs/benchmarks.md`, "After the tree reshape", was measured this way.)
"""

import time

import numpy as np

import hydroarm as ha

arm = ha.load("lin2010"); dry = arm.with_fluid(None)
rng = np.random.default_rng(0)
Q = rng.normal(size=(100_000, 3))
q1 = np.array([0.1, 0.6, -0.4])
def cpu(f, k=15):
    best = 1e9
    for _ in range(k):
        t = time.process_time(); f(); best = min(best, time.process_time() - t)
    return best
def cpu1(f, n=20000, k=7):
    best = 1e9
    for _ in range(k):
        t = time.process_time()
        for _ in range(n): f()
        best = min(best, (time.process_time() - t) / n)
    return best
r = {"dry": cpu(lambda: dry.inverse_dynamics(Q, Q, Q)) / 1e5 * 1e9,
     "wet": cpu(lambda: arm.inverse_dynamics(Q, Q, Q)) / 1e5 * 1e9,
     "one wet": cpu1(lambda: arm.inverse_dynamics(q1, q1, q1)) * 1e9,
     "mass_matrix batch": cpu(lambda: arm.mass_matrix(Q), 5) / 1e5 * 1e9,
     "fd batch": cpu(lambda: arm.forward_dynamics(Q, Q, Q), 5) / 1e5 * 1e9}
print(" ".join(f"{k}={v:.1f}" for k, v in r.items()))
