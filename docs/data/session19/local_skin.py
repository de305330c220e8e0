# Usage: python3 local_skin.py CHECKPOINT (a run folder's checkpoint.json; session 19 used the D/dp 20 Re 100
# sweep case resumed to t = 20.4 s). How long the neighbour list of that state would stay valid under the
# whole-domain spread test and under a per-block one, with the velocities times the step as displacements.
import json, math, sys
c = json.load(open(sys.argv[1]))
P = c['particles']
pos = P['position']; vel = P['velocity']
l0 = 0.05; R = 3.1 * l0; s = 0.3 * l0; dt = 0.002
h = (R + s) / 2
xs = [p[0] for p in pos]; ys = [p[1] for p in pos]
x0, y0 = min(xs), min(ys)
Lx = 21.0  # period (approx, only for wrapping cell indices)
nx = int((max(xs) - x0) / h) + 1; ny = int((max(ys) - y0) / h) + 1
box = {}
for (x, y), (u, v) in zip(pos, vel):
    cidx = (int((x - x0) / h), int((y - y0) / h))
    b = box.get(cidx)
    if b is None:
        box[cidx] = [u, u, v, v]
    else:
        b[0] = min(b[0], u); b[1] = max(b[1], u); b[2] = min(b[2], v); b[3] = max(b[3], v)
us = [v[0] for v in vel]; vs = [v[1] for v in vel]
# global diameter (bbox diagonal, an upper bound like the code's 8-direction width)
gdiam = math.hypot(max(us) - min(us), max(vs) - min(vs))
print(f"cells {nx} x {ny}, global velocity diameter {gdiam:.3f} m/s, max speed {max(math.hypot(a,b) for a,b in vel):.3f}")
k_global = s / (dt * gdiam)
print(f"global criterion: valid for {k_global:.2f} steps")
def local_diam(K):
    worst = 0.0
    for (cx, cy), b in box.items():
        for dx in range(-K, K + 1):
            for dy in range(-K, K + 1):
                q = box.get(((cx + dx) % nx, cy + dy))
                if q is None: continue
                d = math.hypot(max(b[1], q[1]) - min(b[0], q[0]), max(b[3], q[3]) - min(b[2], q[2]))
                worst = max(worst, d)
    return worst
for K in (2, 3, 4):
    ld = local_diam(K)
    print(f"K={K}: worst local velocity diameter {ld:.3f} m/s -> valid for {s/(dt*ld):.2f} steps; needs global spread <= {K*h - R:.4f} m = {(K*h-R)/l0:.2f} l0, reached after {(K*h-R)/(dt*gdiam):.2f} steps")
