"""Issue bars on the Newton backend at the paper's solver settings (long: ``make test-long``)."""

import pytest

from prpd_core.sim.checks import run_checks
from prpd_core.sim.env import EnvConfig

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("res", [50.0, 30.0])
def test_all_checks_pass_and_scripted_scoop_succeeds_in_64_episodes(res):
    results = run_checks(EnvConfig(resolution_mm=res, num_envs=16, seed=0), episodes=64)
    failed = [f"{r.name}: {r.value} (bound {r.bound})" for r in results if not r.passed]
    assert not failed, failed
