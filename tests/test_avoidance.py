"""Collision cone and collision headings (thesis Ch. 3) against brute force."""

import math

import numpy as np
import pytest

import distswarm as ds
from distswarm.avoidance import closest_approach, collision_cone, in_collision_cone
from distswarm.avoidance.evader import AvoidingUnicycle, CollisionAvoidance, Navigator
from distswarm.geometry import FULL_CIRCLE, arc_contains, arc_union, wrap_angle
from distswarm.params import EncounterParams


def _min_distance_sampled(r, w, t_max=None, n=200_001):
    """Brute force: straight-line motion sampled densely in time."""
    ww = float(w @ w)
    t_max = t_max or (4 * (np.linalg.norm(r) + 1) / math.sqrt(ww) if ww else 1.0)
    t = np.linspace(0.0, t_max, n)
    d = np.linalg.norm(-r[None, :] + t[:, None] * w[None, :], axis=1)
    return float(d.min())


def test_wrap_angle_is_half_open():
    np.testing.assert_allclose(
        wrap_angle([math.pi, -math.pi, 3 * math.pi, 0.5]), [math.pi, math.pi, math.pi, 0.5]
    )


def test_arc_union_merges_across_the_wrap():
    assert arc_union([(3.0, -3.0), (-3.1, -2.0)]) == [(3.0, -2.0)]
    assert arc_union([(0, 1), (1, 2), (2, -3), (-3, 0)]) == [FULL_CIRCLE]
    assert arc_union([(0, 1), (0.5, 1.5), (2.5, -2.5)]) == [(0.0, 1.5), (2.5, -2.5)]
    assert arc_union([]) == []
    assert list(arc_contains([(3.0, -3.0)], [3.1, -3.1, 0.0])) == [True, True, False]


@pytest.mark.slow
def test_theorem_1_against_straight_line_motion():
    """The cone test (Theorem 1) agrees with the closest approach and with sampled motion."""
    rng = np.random.default_rng(0)
    R = 1.0
    agree = 0
    for _ in range(400):
        r = rng.normal(scale=4.0, size=2)
        if np.linalg.norm(r) <= 1.05 * R:
            continue
        w = rng.normal(size=2)
        ca = closest_approach(r, w)
        cone = in_collision_cone(r, w, R)
        if abs(ca.distance - R) < 1e-6:
            continue  # on the boundary: either answer is right
        assert cone == (ca.distance < R)
        sampled = _min_distance_sampled(r, w)
        assert sampled == pytest.approx(ca.distance, abs=1e-3 * (1 + ca.distance))
        agree += 1
    assert agree > 300


def test_lemma_1_a_boundary_velocity_grazes_at_r_pz():
    rng = np.random.default_rng(1)
    for _ in range(100):
        q_e = rng.normal(size=2)
        q_p = q_e + rng.normal(scale=5.0, size=2)
        R = 0.3 + rng.random()
        if np.linalg.norm(q_p - q_e) <= 1.1 * R:
            continue
        _, lam_r, lam_f = collision_cone(q_e, q_p, R)
        for lam in (lam_r, lam_f):
            w = (0.5 + rng.random()) * np.array([math.cos(lam), math.sin(lam)])
            assert closest_approach(q_p - q_e, w).distance == pytest.approx(R, abs=1e-9)


def _brute_headings(q_e, v_e, q_p, v_p, R, betas):
    """Heading β collides iff some neighbour's closest approach is below R (eq. 3.7)."""
    hit = np.zeros(betas.size, dtype=bool)
    for p, v in zip(np.reshape(q_p, (-1, 2)), np.reshape(v_p, (-1, 2)), strict=True):
        r = p - q_e
        for k, b in enumerate(betas):
            w = v_e * np.array([math.cos(b), math.sin(b)]) - v
            hit[k] |= closest_approach(r, w).distance < R
    return hit


@pytest.mark.parametrize("case", range(12))
def test_collision_headings_against_sampled_headings(case):
    rng = np.random.default_rng(100 + case)
    k = 1 + case % 4
    R = 0.5 + rng.random()
    q_e = rng.normal(size=2)
    while True:
        q_p = q_e + rng.normal(scale=4.0, size=(k, 2))
        if np.all(np.linalg.norm(q_p - q_e, axis=1) > 1.2 * R):
            break
    v_e = 1.0
    speed_ratio = [0.5, 1.0, 1.5, 3.0][case % 4]  # includes v_p > v_e
    th = rng.uniform(-math.pi, math.pi, size=k)
    v_p = speed_ratio * v_e * np.c_[np.cos(th), np.sin(th)]
    arcs = ds.avoidance.collision_headings(q_e, v_e, q_p, v_p, R)
    for s, e in arcs:
        assert -math.pi < s <= math.pi or (s, e) == FULL_CIRCLE
    betas = np.linspace(-math.pi, math.pi, 10_000, endpoint=False)
    want = _brute_headings(q_e, v_e, q_p, v_p, R, betas)
    got = arc_contains(arcs, betas)
    # headings within 1e-9 of an arc end may go either way
    ends = np.array([a for arc in arcs for a in arc if arc != FULL_CIRCLE])
    near = np.zeros(betas.size, dtype=bool)
    if ends.size:
        near = np.min(np.abs(wrap_angle(betas[:, None] - ends[None, :])), axis=1) < 1e-9
    assert np.array_equal(got[~near], want[~near])


def test_collision_headings_special_cases():
    # a fast neighbour coming straight at the evader: every heading collides
    arcs = ds.avoidance.collision_headings([0, 0], 1.0, [5.0, 0.0], [-10.0, 0.0], 1.0)
    assert arcs == [FULL_CIRCLE]
    # a neighbour running away faster than the evader can go: no heading collides
    assert ds.avoidance.collision_headings([0, 0], 1.0, [5.0, 0.0], [3.0, 0.0], 1.0) == []
    # a still neighbour: one arc centred on its direction, half-width asin(R/d)
    arcs = ds.avoidance.collision_headings([0, 0], 1.0, [0.0, 4.0], [0.0, 0.0], 2.0)
    assert len(arcs) == 1
    s, e = arcs[0]
    assert s == pytest.approx(math.pi / 2 - math.pi / 6) and e == pytest.approx(
        math.pi / 2 + math.pi / 6
    )
    # faster than the evader, from the side: the set can split into two arcs
    found_two = False
    rng = np.random.default_rng(5)
    for _ in range(300):
        q_p = rng.normal(scale=3.0, size=2)
        if np.linalg.norm(q_p) <= 1.2:
            continue
        v_p = 2.0 * rng.normal(size=2)
        if np.linalg.norm(v_p) <= 1.0:
            continue
        if len(ds.avoidance.collision_headings([0, 0], 1.0, q_p, v_p, 1.0)) == 2:
            found_two = True
            break
    assert found_two


@pytest.mark.parametrize(
    "args, match",
    [
        (([0, 0], 1.0, [3, 0], [0, 0], 0.0), "R_pz must be > 0"),
        (([0, 0], 0.0, [3, 0], [0, 0], 1.0), "v_e must be > 0"),
        (([0, 0], 1.0, [0.5, 0], [0, 0], 1.0), "already within R_pz=1"),
        (([0, 0], 1.0, [[3, 0], [4, 0]], [0, 0], 1.0), "same shape"),
    ],
)
def test_collision_headings_bad_input(args, match):
    with pytest.raises(ds.ParameterError, match=match):
        ds.avoidance.collision_headings(*args)


# -- deconfliction -------------------------------------------------------------------------
from distswarm.avoidance import least_bad_heading, safe_heading, turn_crosses  # noqa: E402


def _sweep_enters(arcs, start, end, direction, n=20_001):
    """Brute force: sample the turn and ask each sample whether it is inside B_ep."""
    sweep = ((end - start) if direction == 1 else (start - end)) % (2 * math.pi)
    t = np.linspace(0.0, 1.0, n)[1:-1]
    path = start + direction * sweep * t
    return bool(np.any(arc_contains(arcs, path)))


def test_turn_crosses_against_sampling():
    rng = np.random.default_rng(8)
    for _ in range(300):
        k = rng.integers(1, 4)
        starts = rng.uniform(-math.pi, math.pi, size=k)
        arcs = arc_union([(s, s + rng.uniform(0.1, 1.5)) for s in starts])
        a, b = rng.uniform(-math.pi, math.pi, size=2)
        for d in (1, -1):
            got = turn_crosses(arcs, a, b, d)
            ends = [x for arc in arcs for x in arc]
            if (
                min(
                    abs(wrap_angle(np.array(ends) - a)).min(),
                    abs(wrap_angle(np.array(ends) - b)).min(),
                )
                < 1e-3
            ):
                continue  # starting or ending on a boundary: sampling cannot decide
            assert got == _sweep_enters(arcs, a, b, d)


@pytest.mark.parametrize("rule", ["current", "desired"])
def test_safe_heading_never_turns_through_b_ep(rule):
    rng = np.random.default_rng(9)
    checked = 0
    for _ in range(1000):
        q_p = rng.normal(scale=4.0, size=(int(rng.integers(1, 4)), 2))
        if np.any(np.linalg.norm(q_p, axis=1) < 1.3):
            continue
        v_p = rng.normal(scale=0.6, size=q_p.shape)
        arcs = ds.avoidance.collision_headings([0, 0], 1.0, q_p, v_p, 1.0)
        if arcs == [FULL_CIRCLE]:
            continue
        desired, current = rng.uniform(-math.pi, math.pi, size=2)
        if arcs and arc_contains(arcs, current):
            continue  # already on a collision course: crossing cannot be avoided
        target, active = safe_heading(arcs, desired, current, boundary=rule)
        assert active == (target != wrap_angle(desired))
        if arcs and arc_contains(arcs, desired):
            assert active
        assert not arc_contains(arcs, target)  # a boundary or the desired heading
        assert not (
            turn_crosses(arcs, current, target, 1) and turn_crosses(arcs, current, target, -1)
        )
        if active:  # no reachable boundary point is closer (to φ0, or along the way from φe)
            ends = [x for arc in arcs for x in arc]

            def way(x, arcs=arcs, current=current):  # the turn to x crossing no arc, or None
                for d in (1, -1):
                    if not turn_crosses(arcs, current, x, d):
                        return (
                            (x - current) % (2 * math.pi)
                            if d == 1
                            else (current - x) % (2 * math.pi)
                        )
                return None

            reach = [x for x in ends if way(x) is not None]
            if rule == "desired":
                offs = [abs(wrap_angle(x - desired)) for x in reach]
                assert abs(wrap_angle(target - desired)) <= min(offs) + 1e-12
            else:
                assert way(target) <= min(way(x) for x in reach) + 1e-12
        checked += 1
    assert checked > 500


def test_safe_heading_special_cases():
    arcs = [(0.5, 1.5)]
    assert safe_heading(arcs, 0.0, 0.0) == (0.0, False)
    assert safe_heading([], 1.0, 0.0) == (1.0, False)
    assert safe_heading(arcs, 0.7, 0.0) == (0.5, True)  # closest reachable boundary
    assert safe_heading(arcs, 1.4, 0.0, boundary="desired") == (1.5, True)  # the long way
    assert safe_heading(arcs, 1.4, 0.0) == (0.5, True)  # the default rule: nearest along the gap
    target, active = safe_heading(arcs, 1.0, 1.2)  # already inside: nearest way out
    assert active and target == 1.5
    with pytest.raises(ds.ParameterError, match="every heading collides"):
        safe_heading([FULL_CIRCLE], 0.0, 0.0)
    # every heading collides: the least bad one maximises the closest approach, here
    # d*(β) = 5 |sin β| / ‖(cos β + 10, sin β)‖ in closed form (always closing)
    b = least_bad_heading([0, 0], 1.0, [[5.0, 0.0]], [[-10.0, 0.0]], samples=720)
    grid = np.linspace(-math.pi, math.pi, 720, endpoint=False)
    d = 5 * np.abs(np.sin(grid)) / np.hypot(np.cos(grid) + 10, np.sin(grid))
    assert 5 * abs(math.sin(b)) / math.hypot(math.cos(b) + 10, math.sin(b)) == pytest.approx(
        d.max(), abs=1e-12
    )


# -- the evader never turns through B_ep (issue 14) ------------------------------------------

from evader_oracle import BETAS, one_step_turns  # noqa: E402
from evader_oracle import blocked_brute_force as _blocked_brute_force  # noqa: E402

CASES = [
    ("deterministic", "desired", 0),
    ("deterministic", "current", 1),
    ("random-side", "desired", 2),
]


@pytest.mark.parametrize("policy, boundary, seed", CASES)
def test_evader_never_turns_through_b_ep_brute_force(policy, boundary, seed):
    # every one-step turn of AvoidingUnicycle against the brute-force B_ep of its own cone
    # (tests/evader_oracle.py: 1-3 intruders at 0.3-0.95 v_e, heading >= 1° outside B_ep)
    turns, crossings, short_way_crossings = one_step_turns(
        seed, 2500, policy=policy, boundary=boundary
    )
    assert turns >= 400
    assert crossings == 0
    if boundary == "desired":  # the hard case is in the sample: the short way crosses
        assert short_way_crossings > 0
    else:  # the closer end along the gap is at most half the gap away, under π: the short way
        assert short_way_crossings == 0


def test_gap_turn_goes_the_way_inside_the_gap():
    from distswarm.avoidance.deconfliction import gap_turn

    arcs = [(0.5, 1.5)]
    assert gap_turn(arcs, 0.0, 1.5) == pytest.approx(-(2 * math.pi - 1.5))  # the long way, CW
    assert gap_turn(arcs, 0.0, 0.5) == pytest.approx(0.5)
    assert gap_turn(arcs, 0.0, -2.0) == pytest.approx(-2.0)
    assert gap_turn(arcs, 3.0, 1.5) == pytest.approx(-1.5)
    assert gap_turn(arcs, 0.0, 1.0) == pytest.approx(1.0)  # a target inside B_ep: short way
    assert gap_turn([], 0.0, 3.0) == pytest.approx(3.0)
    assert gap_turn(arcs, 1.0, 1.5) == pytest.approx(0.5)  # from inside: the short way out
    # a heading an ulp clockwise of an arc's end, which arc_contains counts as outside: it
    # is at the gap's end, not 2π round (it was -2π, a full turn through the arc)
    e = -1.1986363058299236
    arcs = [(2.3045650208541266, e)]
    phi = np.nextafter(e, -4.0)
    assert not arc_contains(arcs, phi)
    assert abs(gap_turn(arcs, phi, e)) < 1e-12
    assert safe_heading(arcs, -1.25, phi, boundary="current") == (e, True)
    # on an arc's start, to the other end of the gap: the long way, clockwise
    arcs = [(-2.47325044709054, -2.131027365421927), (1.196683385018728, math.pi)]
    turn = gap_turn(arcs, 1.196683385018728, -2.131027365421927)
    assert turn == pytest.approx(-(1.196683385018728 + 2.131027365421927))


def test_safe_heading_boundary_rules():
    arcs = [(0.5, 1.5)]
    # φ0 = 1.4 is blocked; closest to it is 1.5 (reached the long way round), closest to the
    # current heading 0 along the gap is 0.5
    assert safe_heading(arcs, 1.4, 0.0, boundary="desired") == (1.5, True)
    assert safe_heading(arcs, 1.4, 0.0, boundary="current") == (0.5, True)
    assert safe_heading(arcs, 1.4, 0.0) == (0.5, True)  # "current" is the default (eq. 3.12)
    assert CollisionAvoidance(R_pz=1.0).boundary == "current"
    assert safe_heading(arcs, 1.4, 2.0, boundary="current") == (1.5, True)
    assert safe_heading(arcs, -1.0, 0.0, boundary="current") == (-1.0, False)
    with pytest.raises(ds.ParameterError, match="boundary must be one of"):
        safe_heading(arcs, 1.4, 0.0, boundary="nearest")
    with pytest.raises(ds.ParameterError, match="boundary must be one of"):
        CollisionAvoidance(R_pz=1.0, boundary="nearest")


def test_arc_union_keeps_exact_ends_and_sampled_membership():
    rng = np.random.default_rng(11)
    grid = np.linspace(-math.pi, math.pi, 20_001)
    for _ in range(2000):
        s = float(rng.uniform(-math.pi, math.pi))
        e = float(wrap_angle(s + rng.uniform(1e-6, 2 * math.pi - 1e-6)))
        assert arc_union([(s, e)]) == [(s, e)]  # one arc comes back exactly, never split
        L = float(np.mod(e - s, 2 * math.pi))  # the same arc with its end written s + L
        (u,) = arc_union([(s, s + L)]) if s + L != s else [(s, e)]
        assert abs(np.mod(u[1] - u[0], 2 * math.pi) - L) < 1e-9
        k = int(rng.integers(1, 5))
        arcs = [
            (float(a), float(wrap_angle(a + rng.uniform(0.01, 2.0))))
            for a in rng.uniform(-math.pi, math.pi, k)
        ]
        u = arc_union(arcs)
        if u == [FULL_CIRCLE]:
            assert all(any(arc_contains([a], g) for a in arcs) for g in grid[::500])
            continue
        np.testing.assert_array_equal(
            arc_contains(u, grid), np.any([arc_contains([a], grid) for a in arcs], axis=0)
        )
        starts = [a for a, _ in u]
        assert starts == sorted(starts) and len(set(starts)) == len(starts)


def test_arc_union_of_tiny_and_nearly_full_arcs_given_out_of_range():
    tiny = arc_union([(6.4229140048741975, 6.422914004874198)])  # 8.9e-16 long
    assert tiny != [FULL_CIRCLE] and len(tiny) == 1
    assert np.mod(tiny[0][1] - tiny[0][0], 2 * math.pi) < 1e-12
    full = arc_union([(-1.22768837477663, 5.0554969324029555)])  # 2π less an ulp
    assert full == [FULL_CIRCLE] or np.mod(full[0][1] - full[0][0], 2 * math.pi) > 6.28


def test_blocked_evader_records_inside_at_both_radii():
    # three still neighbours 120° apart at 1.06: every heading collides at 1.05 and at 1
    ang = np.array([0.0, 2.0, 4.0]) * math.pi / 3
    ring = np.column_stack([1.06 * np.cos(ang), 1.06 * np.sin(ang), ang])
    poses = np.vstack([[0.0, 0.0, 0.3], ring])
    vel = np.vstack([[math.cos(0.3), math.sin(0.3)], np.zeros((3, 2))])
    ev = AvoidingUnicycle(1.0, Navigator(heading=0.0), CollisionAvoidance(R_pz=1.0))
    ev.control(0, 0.0, poses, vel, 0.1, np.random.default_rng(0))
    assert ev.info["blocked"] == 1.0 and ev.info["inside"] == 1.0 and ev.info["inside_pz"] == 1.0
    orca_avoid = CollisionAvoidance(R_pz=1.0, policy="orca")
    orca = AvoidingUnicycle(1.0, Navigator(heading=0.0), orca_avoid)
    orca.control(0, 0.0, poses, vel, 0.1, np.random.default_rng(0))
    assert orca.info["inside"] == 0.0 and orca.info["inside_pz"] == 0.0  # not computed


def test_recorded_inside_b_ep_against_brute_force():
    from distswarm.sim.encounters import encounter_metrics, run_encounter

    checked = inside = 0
    for seed in range(6):
        res = run_encounter(EncounterParams(intruders=1 + seed % 3, t_final=24.0), seed=seed)
        nu, rec = res.info["nu"][:, 0], res.info["inside_pz"][:, 0]
        for k in np.flatnonzero(nu > 0):
            P = res.poses[k]
            v_p = res.speed[k, 1:, None] * np.column_stack([np.cos(P[1:, 2]), np.sin(P[1:, 2])])
            if np.any(np.hypot(*(P[1:, :2] - P[0, :2]).T) <= 1.0):
                assert rec[k] == 1.0
                continue
            blocked = _blocked_brute_force(P[0, :2], 1.0, P[1:, :2], v_p, 1.0)
            near = np.abs(wrap_angle(BETAS - P[0, 2])) <= 2e-3
            if blocked[near].all() != blocked[near].any():
                continue  # on a boundary: sampling cannot decide
            assert rec[k] == float(blocked[near].all())
            checked += 1
            inside += rec[k]
        m = encounter_metrics(res)
        avoiding = nu[: len(rec)] > 0
        if avoiding.any():
            assert m["inside_pz_fraction"] == pytest.approx(rec[avoiding].mean())
    assert checked >= 200 and inside > 0  # both outcomes were checked
