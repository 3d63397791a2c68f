"""The heuristic planner's geometry (paper appendix "Heuristic planner") against hand-computed cases."""

from __future__ import annotations

import math

import torch

from robonaldo.task import planner


def t(x):
    return torch.tensor(x, dtype=torch.float32)


def close(a, b, atol=1e-6):
    torch.testing.assert_close(a, torch.as_tensor(b, dtype=a.dtype), atol=atol, rtol=1e-5)


def test_predicted_ball_position_is_p_plus_v_times_horizon():
    close(planner.predicted_ball_position(t([[1.0, 2.0]]), t([[-2.0, 0.5]]), 0.4), [[0.2, 2.2]])


def test_closest_approach_of_a_ball_passing_at_a_known_offset():
    off = t([0.15, -0.1])
    # the ball rolls at -2 m/s along y = 0.2 towards x = 0.15: it passes the strike offset 0.3 m to its side,
    # at t* = 0.2 s (inside T_h = 0.4)
    d, ts = planner.closest_approach(t([[0.55, 0.2]]), t([[-2.0, 0.0]]), off, 0.4)
    close(d, [0.3])
    close(ts, [0.2])
    # farther away: closest approach beyond the horizon, so t* = T_h and d = |(1.0, 0.3) + 0.4 (-2, 0)|
    d, ts = planner.closest_approach(t([[1.15, 0.2]]), t([[-2.0, 0.0]]), off, 0.4)
    close(d, [math.hypot(0.2, 0.3)])
    close(ts, [0.4])
    # rolling away: t* clamps to 0, d is today's distance; at rest: t* = 0
    d, ts = planner.closest_approach(t([[0.55, 0.2], [0.55, 0.2]]), t([[2.0, 0.0], [0.0, 0.0]]), off, 0.4)
    close(d, [0.5, 0.5])
    close(ts, [0.0, 0.0])


def test_trigger_on_and_off_at_the_boundaries():
    started = torch.tensor([False, False, False, False, True])
    d_min = t([0.2499, 0.25, 0.1, 0.1, 0.1])
    z = t([0.115, 0.115, 0.7499, 0.75, 0.115])
    got = planner.kick_trigger(d_min, z, started, r_thr=0.25, h_max=0.75)
    assert got.tolist() == [True, False, True, False, False]


def test_desired_anchor_steps_half_the_way_capped_at_two_metres():
    anchor = t([[0.0, 0.0], [0.0, 0.0], [1.0, 1.0]])
    ball = t([[1.0, 0.0], [5.0, 0.0], [1.0, 4.0]])
    # 1/2 min(1, 2) = 0.5 along +x; 1/2 min(5, 2) = 1.0 along +x; 1/2 min(3, 2) = 1.0 along +y
    close(planner.desired_anchor(anchor, ball, 2.0), [[0.5, 0.0], [1.0, 0.0], [1.0, 2.0]])


def test_desired_heading_for_balls_at_0_90_and_180_degrees():
    d_b = t([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    s = math.sqrt(0.5)
    # norm([1 + e_x.d, e_x x d]): identity; [1, 0, 0, 1] / sqrt 2 (yaw +90); the half turn's limit (0, 0, 0, 1)
    close(planner.desired_heading(d_b), [[1.0, 0.0, 0.0, 0.0], [s, 0.0, 0.0, s], [0.0, 0.0, 0.0, 1.0]])


def test_ball_direction_is_the_unit_horizontal_direction_and_its_distance():
    d, dist = planner.ball_direction(t([[3.0, 4.0]]), t([[0.0, 0.0]]))
    close(d, [[0.6, 0.8]])
    close(dist, [5.0])
