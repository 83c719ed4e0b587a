# Not a shipped case: a scene of docs/accuracy.md, "A whipped cantilever" (2026-12-25). A soft
# cantilever (G = 2e5 Pa, 0.08 m thick, free at x = 0.6) whose end is pulled up at 2 m/s for
# 0.1 s, then released: it whips over and swings back through large rotations. On the defaults
# its map folds at t = 0.161 s in the interface's light half on the compressed (inner) side;
# `--set stabilization=supg` carries it to t = 0.6 s at these cells, not at 1/100.
name: whip
domain: {lower: [0.0, 0.0], upper: [1.0, 1.0]}
mesh: {cells: [50, 50]}
bodies:
  - rectangle: {lower: [-0.05, 0.46], upper: [0.6, 0.54]}
material: {shear: 2.0e5, bulk: 2.0e7, density: 1000.0}
drives:
  - region: {lower: [0.5, 0.46], upper: [0.6, 0.54]}
    velocity: [0.0, 2.0]
    release: 0.1
points:
  - {name: tip, at: [0.58, 0.5]}
time: {t_end: 0.6, dt: 1.0e-3}
output: {interval: 0.02}
