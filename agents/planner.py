"""The hunters' target planner: each env's next target over the insects' future paths (straight flight; a
`leave` arena's exit time known), with the body modelled swimming at a constant speed and each catch costing a
fixed overhead. An insect counts as catchable if the model reaches it before it leaves (or the episode ends);
order ``"best"`` catches the most value, then leaves the most time to spare at its tightest catch, then
catches soonest (every order up to `MAX_EXACT_ORDER` live insects; earliest-exit-first beyond);
``"earliest_exit"`` targets the catchable insect that leaves first; ``"nearest"`` the nearest insect. The
oracle plans on the true state (`agents.oracle`), the servo's planned orders on its tracks (`agents.servo`).
"""

from __future__ import annotations

from collections import namedtuple

import numba
import numpy as np

ORDERS = ("best", "earliest_exit", "nearest")
# the planner's model of the body the servo's own gains drive (configs/servo.yaml): what servo:earliest_exit
# plans with. The oracle's own model, for its own gains, is in configs/oracle.yaml.
PLAN_SPEED = 0.6  # m/s: the body's speed (the servo caps it at 0.65 m/s, and it accelerates and settles)
PLAN_OVERHEAD = 0.1  # s per catch: the strike
MAX_EXACT_ORDER = 6  # live insects up to which ``order="best"`` tries every order (6! = 720)
KEEP_TOLERANCE = 0.1  # s: the current target is kept while its order is within this of the best one
# the planner's constants, one record: the order (its index in ORDERS), the model body's speed (m/s) and its
# overhead per catch (s), the tolerance within which the current target is kept (s), the arena's half width
# (m), whether insects leave it there, and the control period (s) (a leaving insect is lost at a step's end)
Plan = namedtuple("Plan", ["order", "speed", "overhead", "keep", "half_width", "leave", "dt"])


def make_plan(order: str, speed: float, overhead: float, keep: float, half_width: float, leave: bool,
              dt: float) -> Plan:
    """A `Plan` with one numba type whatever the caller's number types (one compiled planner)."""
    return Plan(ORDERS.index(order), float(speed), float(overhead), float(keep), float(half_width), bool(leave),
                float(dt))


@numba.njit(cache=True)
def _intercept(hx, hy, px, py, vx, vy, speed):
    """Time (s) for a body at (hx, hy) moving at ``speed`` to meet an insect at (px, py) + (vx, vy) t."""
    a = speed * speed - (vx * vx + vy * vy)
    dx, dy = px - hx, py - hy
    c = dx * dx + dy * dy
    if a <= 1e-12:
        return 0.0 if c == 0.0 else np.inf
    b = dx * vx + dy * vy
    return (b + np.sqrt(b * b + a * c)) / a


@numba.njit(cache=True)
def _exit_time(x, v, a):
    """Time until x + v t leaves [-a, a] (inf if it never does)."""
    if v > 0.0:
        return (a - x) / v
    if v < 0.0:
        return (-a - x) / v
    return np.inf


@numba.njit(cache=True)
def _same_value(c1, c2):
    """Two plans' values are equal: within a relative 1e-9, since sums of the same values in another order
    may differ in the last bit (counts, sums of ones, are exact)."""
    return abs(c1 - c2) <= 1e-9 * max(1.0, abs(c2))


@numba.njit(cache=True)
def _better(c1, m1, s1, c2, m2, s2):
    """Plan 1 (c1 value caught: catches where every insect is worth 1, m1 s of safety, catch times summing to
    s1) beats plan 2."""
    if not _same_value(c1, c2):
        return c1 > c2
    return m1 > m2 or (m1 == m2 and s1 < s2)


@numba.njit(cache=True)
def _plan_one(pos, vel, alive, value, hx, hy, remaining, cur, plan):
    """One env's target slot (or -1): see the module doc."""
    order, speed, overhead, keep, half_width, leave, dt = plan
    K = alive.shape[0]
    idx = np.empty(K, dtype=np.int64)
    n = 0
    for k in range(K):
        if alive[k]:
            idx[n] = k
            n += 1
    if n == 0:
        return -1
    px, py, vx, vy = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    deadline, first_t = np.empty(n), np.empty(n)
    for i in range(n):
        k = idx[i]
        px[i], py[i], vx[i], vy[i] = pos[k, 0], pos[k, 1], vel[k, 0], vel[k, 1]
        deadline[i] = remaining
        if leave:  # lost at the end of the step that takes it out
            t_out = min(_exit_time(px[i], vx[i], half_width), _exit_time(py[i], vy[i], half_width))
            deadline[i] = min(remaining, np.ceil(t_out / dt) * dt)
        first_t[i] = _intercept(hx, hy, px[i], py[i], vx[i], vy[i], speed) + overhead
    if order == 2:  # nearest (horizontally)
        best, best_d = -1, np.inf
        for i in range(n):
            d = (px[i] - hx) ** 2 + (py[i] - hy) ** 2
            if d < best_d:
                best, best_d = i, d
        return idx[best]
    fallback = 0
    for i in range(n):
        if first_t[i] < first_t[fallback]:
            fallback = i
    if order == 1 or n > MAX_EXACT_ORDER:  # earliest exit among the catchable, then the soonest caught
        best = -1
        for i in range(n):
            if first_t[i] <= deadline[i] and (best < 0 or deadline[i] < deadline[best]
                                               or (deadline[i] == deadline[best] and first_t[i] < first_t[best])):
                best = i
        return idx[best if best >= 0 else fallback]
    # best: depth-first over every order, the most value caught (the most catches where each insect is worth
    # 1), then the most time to spare, then the smallest sum of catch times
    cur_i = -1
    for i in range(n):
        if idx[i] == cur:
            cur_i = i
    choice = np.zeros(n + 1, dtype=np.int64)
    path = np.zeros(n + 1, dtype=np.int64)
    sx, sy, st, ssum, smin = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    sval = np.empty(n + 1)  # the prefix's value
    sx[0], sy[0], st[0], ssum[0], smin[0], sval[0] = hx, hy, 0.0, 0.0, np.inf, 0.0
    first_count = np.full(n, -1.0)  # each first target's best plan: its value, ...
    first_sum = np.full(n, np.inf)
    first_min = np.full(n, -np.inf)
    used = 0
    d = 0
    while d >= 0:
        if choice[d] >= n:  # every extension of this prefix tried: the prefix itself is a plan
            f = path[0]
            if d > 0 and _better(sval[d], smin[d], ssum[d], first_count[f], first_min[f], first_sum[f]):
                first_count[f], first_min[f], first_sum[f] = sval[d], smin[d], ssum[d]
            d -= 1
            if d >= 0:
                used &= ~(1 << path[d])
                choice[d] += 1
            continue
        j = choice[d]
        if (used >> j) & 1:
            choice[d] += 1
            continue
        t0 = st[d]
        tc = t0 + _intercept(sx[d], sy[d], px[j] + vx[j] * t0, py[j] + vy[j] * t0, vx[j], vy[j], speed) + overhead
        if tc > deadline[j]:
            choice[d] += 1
            continue
        path[d] = j
        used |= 1 << j
        sx[d + 1], sy[d + 1] = px[j] + vx[j] * tc, py[j] + vy[j] * tc
        st[d + 1], ssum[d + 1] = tc, ssum[d] + tc
        sval[d + 1] = sval[d] + value[idx[j]]
        smin[d + 1] = min(smin[d], deadline[j] - tc)
        d += 1
        choice[d] = 0
    best = -1
    for i in range(n):
        if first_count[i] > 0 and (best < 0 or _better(first_count[i], first_min[i], first_sum[i],
                                                        first_count[best], first_min[best], first_sum[best])):
            best = i
    if best < 0:
        return idx[fallback]
    if cur_i >= 0 and _same_value(first_count[cur_i], first_count[best]) \
            and first_min[cur_i] >= first_min[best] - keep and first_sum[cur_i] <= first_sum[best] + keep:
        return cur
    return idx[best]


@numba.njit(cache=True)
def plan_targets(pos, vel, alive, value, head, remaining, current, replan, plan, out):
    """Each env's target slot out (B,) (-1: none), replanned where ``replan`` (B,), else kept while alive.
    pos, vel (B, K, 3), alive (B, K), value (B, K) each insect's worth (order "best" maximizes the value
    caught), head (B, 3), remaining (B,) s left in the episode; ``plan`` the planner's constants (`Plan`)."""
    for b in range(pos.shape[0]):
        cur = current[b]
        if not replan[b] and cur >= 0 and alive[b, cur]:
            out[b] = cur
        else:
            out[b] = _plan_one(pos[b], vel[b], alive[b], value[b], head[b, 0], head[b, 1], remaining[b], cur, plan)
