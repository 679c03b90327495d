"""Each agent family compiles the loop once (issue 21): every built-in agent and model variant of a
family runs through one overload of :func:`latent.run.loop.advance` and one of ``finish``, typed on
the family's ``Params`` (agents and model variants are run-time flags, never a specialisation).
A second overload of a family (a literal argument, an array of another layout or dtype) is another
5-20 s of CPU compile in a fresh clone and another load in every process; ``benchmarks/compile.py``
prints the figures."""

from __future__ import annotations

import json
import subprocess
import sys

# A fresh process, so that nothing another test ran in this worker counts.
SCRIPT = r"""
import json
from latent.agents.params import AgentParams
from latent.agents.registry import FAMILY
from latent.run import loop
from latent.run.simulate import RunConfig, simulate
for agent in FAMILY:
    variants = [{}]
    if agent in ("dyna-q", "dyna-q+", "prioritized-sweeping"):
        variants += [{"model": "sample"}, {"model": "expected"}]
    if agent in ("dyna-q", "dyna-q+"):
        variants.append({"planning_sample": "states"})
    for v in variants:
        for episodes in (None, 3):  # a step budget with a switch; an episode protocol
            simulate(RunConfig(maze="blocking", agent=agent, params=AgentParams(**v), steps=None if episodes else 120,
                               episodes=episodes, max_steps=400 if episodes else None,
                               switch_step=60 if not episodes else None, slip=0.1 if v else 0.0, runs=1))
# the Params argument: advance's third, finish's first
print(json.dumps({name: [s[i].instance_class.__module__ for s in d.signatures]
                  for name, d, i in (("advance", loop.advance, 2), ("finish", loop.finish, 0))}))
"""


def test_one_overload_per_family():
    from latent.agents.registry import FAMILY

    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, check=True).stdout
    overloads = json.loads(out.splitlines()[-1])
    families = sorted(f"latent.agents.{f}" for f in set(FAMILY.values()))
    for name, params_modules in overloads.items():
        assert sorted(params_modules) == families, (name, params_modules)
