"""``Component.prepare``: the set-up a run's steps would do, done at initialisation, changing nothing.

The environment builds the PyIRI/MSIS day grids of every UT day the run spans (so that no
step of a distributed run does unbounded work, docs/ros2-protocol.md); a run that prepares
equals, sample for sample, one that does not, and builds no grid while stepping.
"""

from __future__ import annotations

from components.models.daygrid import clear_grid_cache
from edtsim.orchestrator import Orchestrator
from edtsim.runtypes import CollectingObserver
from edtsim.scenario import find_scenario, load_scenario
from edtsim.transports import inprocess

MIDNIGHT = ["start=1980-04-15T23:58:00Z", "duration_s=600", "dt_s=60"]


class _Prepare(CollectingObserver):
    """Calls ``prepare(end)`` on the environment right after the initialisation (as a node does)."""

    def __init__(self, env, end_ns):
        super().__init__()
        self.env, self.end_ns, self.lines, self.builds_after_prepare = env, end_ns, None, None

    def on_step(self, k, t_ns, values):
        if k == 0:
            self.lines = self.env.prepare(self.end_ns)
            self.builds_after_prepare = {n: m.builds for n, m in self.env.grid_models().items()}
        super().on_step(k, t_ns, values)


def _run(prepare: bool):
    clear_grid_cache()
    scenario = load_scenario(find_scenario("baseline"), overrides=MIDNIGHT)
    handles = inprocess.make_handles(scenario)
    env = handles["environment"].component
    obs = _Prepare(env, scenario.n_steps * scenario.dt_ns) if prepare else CollectingObserver()
    Orchestrator(handles, dt_ns=scenario.dt_ns, n_steps=scenario.n_steps, observers=[obs]).run()
    return obs, {n: m.builds for n, m in env.grid_models().items()}


def test_the_environment_builds_every_day_grid_of_the_run_at_initialisation_and_nothing_changes():
    plain, builds_plain = _run(prepare=False)
    prepared, builds = _run(prepare=True)
    # the baseline's PyIRI ionosphere (its atmosphere is the thesis formula, no grid)
    assert prepared.builds_after_prepare == builds == {"ionosphere": 2}  # 15 and 16 April, both at t0
    assert builds_plain == builds  # the lazy run builds the same grids, at the step crossing midnight
    assert len(prepared.lines) == 1 and "2 UT day(s) from 1980-04-15" in prepared.lines[0]
    assert len(plain.samples) == len(prepared.samples) == 11
    for (ka, ta, va), (kb, tb, vb) in zip(plain.samples, prepared.samples):
        assert (ka, ta) == (kb, tb) and [k for k in va if va[k] != vb[k]] == []  # bit for bit


def test_a_component_without_costly_set_up_prepares_nothing():
    from components.registry import component_classes

    orbit = component_classes()["orbit"]()
    assert orbit.prepare(10**12) == []
