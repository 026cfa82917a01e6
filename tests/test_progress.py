"""Progress in a log file: plain lines, the first, then at most every ``every_s``, and the last."""

import io

from prpd_core.progress import Progress


def test_lines_in_a_log_are_rate_limited_and_end_with_the_last():
    out = io.StringIO()
    with Progress("PRPD", 100, every_s=3600.0, stream=out, terminal=False) as p:
        for i in range(1, 101):
            p.update(i, f"Δ 70  success {i / 100:.2f}")
    lines = out.getvalue().splitlines()
    assert len(lines) == 2, lines  # the first update and the last, nothing in between within the hour
    assert lines[0].startswith("[PRPD] 1/100 (1 %)") and lines[0].endswith("success 0.01")
    assert lines[1].startswith("[PRPD] 100/100 (100 %)")


def test_every_update_when_due_and_a_last_line_when_stopped_early():
    out = io.StringIO()
    with Progress("bench", 10, every_s=0.0, stream=out, terminal=False) as p:
        for i in range(1, 4):
            p.update(i)
    lines = out.getvalue().splitlines()
    assert [ln.split()[1] for ln in lines] == ["1/10", "2/10", "3/10", "3/10"]  # the last says where it stopped


def test_terminal_draws_a_bar_not_lines():
    out = io.StringIO()
    with Progress("PRPD", 5, stream=out, terminal=True) as p:
        p.update(5, "done")
    assert "[PRPD]" not in out.getvalue()


def test_warp_is_quiet_unless_verbose():
    import os
    import subprocess
    import sys

    code = ("from prpd_core.sim.env import EnvConfig, ExcavationVecEnv\n"
            "import numpy as np\n"
            "env = ExcavationVecEnv(EnvConfig(resolution_mm=70, num_envs=1))\n"
            "env.step(np.zeros((1, 4)))\n"
            "env.close()\n")
    for verbose, shown in (("0", False), ("1", True)):
        env = {**os.environ, "PRPD_VERBOSE": verbose}
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=env)
        assert out.returncode == 0, out.stderr[-2000:]
        assert ("Warp 1." in out.stdout + out.stderr) is shown, (verbose, out.stdout[-500:], out.stderr[-500:])
        assert ("load on device" in out.stdout + out.stderr) is shown
