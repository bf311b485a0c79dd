"""The sim node's trial freeze, in this process (issue 9): a trial reset taken while the arm
runs paced must leave it frozen at the reset's time, with no extra physics step, or the
trial's trajectory starts a step late and its tracking error comes out ~11x too big."""

from __future__ import annotations

import time

import pytest

pytestmark = pytest.mark.ros

START = [0.1, 0.1, 0.05, 0.0]


def test_a_trial_reset_during_paced_running_freezes_without_an_extra_step():
    import rclpy
    from arm_traj_interfaces.srv import ResetArm
    from rclpy.parameter import Parameter

    from sim_bridge.sim_node import SimNode

    context = rclpy.Context()
    rclpy.init(context=context)
    # 1 kHz paced: the physics thread is due a step (and waits for the lock) during every
    # reset, which holds the lock for its settle time; the race showed on most resets.
    node = SimNode(
        context=context,
        parameter_overrides=[Parameter("physics_rate_hz", value=1000.0)],
        use_global_arguments=False,
    )
    try:
        extra_steps = []
        for _ in range(8):
            paced = ResetArm.Request(positions=START, trial=False, settle_time=0.0)
            assert node._on_reset(paced, ResetArm.Response()).success
            time.sleep(0.03)  # paced running, as between plans
            trial = ResetArm.Request(positions=START, trial=True, settle_time=0.5)
            response = node._on_reset(trial, ResetArm.Response())
            assert response.success
            frozen_at = response.sim_time.sec + response.sim_time.nanosec * 1e-9
            time.sleep(0.02)
            now = node._epoch + node.sim_time()
            extra_steps.append(round((now - frozen_at) * 1000.0))
        assert extra_steps == [0] * 8
    finally:
        node.stop()
        node.destroy_node()
        rclpy.shutdown(context=context)
