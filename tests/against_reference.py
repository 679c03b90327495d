"""The comparison every bit-for-bit test of a kernel agent makes: the compiled run of a config and the
plain-Python transcription's run (tests/reference_agents.py) with the same streams, step for step."""

from __future__ import annotations

import reference_agents

from latent.run.simulate import RunConfig, run_streams, simulate_one, world_for


def kernel_equals_reference(config: RunConfig, maze, fast=None, **reference):
    """Run ``config``'s first run on the kernel (or take ``fast``, that run already made) and the
    transcription of ``config.agent`` on ``maze`` (a parsed :class:`latent.world.mazes.Maze`) with
    the run's acting, planning and slip streams; ``reference`` are the transcription's keywords
    besides the protocol's (steps, slip, switch step and, with ``until_optimal``, the greedy
    limits), which come from ``config``. Asserts that the states, actions, next states and final Q
    are the same to the last bit, and that the optimal-policy check stopped both runs or neither.
    Returns the kernel's run (for the caller's further checks)."""
    if fast is None:
        fast = simulate_one(config)
    limits = None if config.until_optimal is None else config.optimal_limits(world_for(config)).tolist()
    reached: list[bool] = []
    act, plan, slip_rng = run_streams(config.seed, 0)
    states, actions, nexts, q = reference_agents.run(
        config.agent,
        maze,
        steps=config.steps,
        slip=config.slip,
        switch_step=config.switch_step,
        act=act,
        plan=plan,
        slip_rng=slip_rng,
        optimal_limits=limits,
        reached=reached,
        **reference,
    )
    assert fast.reached_optimal == bool(reached)
    assert fast.states.tolist() == states
    assert fast.actions.tolist() == actions
    assert fast.next_states.tolist() == nexts
    assert fast.q_final.tobytes() == q.tobytes()
    return fast
