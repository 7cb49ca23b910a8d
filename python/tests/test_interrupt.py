"""Ctrl-C during a long call: a child process starts a `simulate` / `run` that would take minutes
(a 10-hour drive at 10 Hz), the test sends it SIGINT and checks that the call raised
KeyboardInterrupt instead of completing, that an interrupted `run` left its output folder empty
(no partial files), and that the next `run` of the same process runs (the stop is withdrawn).
No timing is asserted; the timeout only ends a child that was not interrupted."""

import json
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from conftest import ROOT

CHILD = textwrap.dedent(
    """
    import json, os, sys
    import skypol
    text = open(sys.argv[2]).read().replace("duration_s = 60.0", "duration_s = 36000.0")
    sc = skypol.Scenario.from_toml(text)
    out = {}
    try:
        print("ready", flush=True)
        if sys.argv[1] == "simulate":
            skypol.simulate(sc)
        else:
            skypol.run(sc, os.path.join(sys.argv[3], "long"))
        out["result"] = "completed"
    except KeyboardInterrupt:
        out["result"] = "KeyboardInterrupt"
    if sys.argv[1] == "run":
        long = os.path.join(sys.argv[3], "long")
        # a stop that lands before the run created its folder leaves no folder at all
        out["left"] = sorted(os.listdir(long)) if os.path.isdir(long) else []
        summary = skypol.run(skypol.Scenario.default(), os.path.join(sys.argv[3], "next"))
        out["next_run_samples"] = summary["n_samples"]
    print(json.dumps(out), flush=True)
    """
)


@pytest.mark.parametrize("call", ["simulate", "run"])
def test_ctrl_c_interrupts_a_long_call(tmp_path, call):
    scenario = ROOT / "skies" / "default.toml"
    assert "duration_s = 60.0" in scenario.read_text()
    p = subprocess.Popen(
        [sys.executable, "-c", CHILD, call, str(scenario), str(tmp_path)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        assert p.stdout.readline().strip() == "ready"
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        out, err = p.communicate(timeout=300)
    finally:
        p.kill()
    assert p.returncode == 0, err
    res = json.loads(out.strip().splitlines()[-1])
    assert res["result"] == "KeyboardInterrupt", res
    if call == "run":
        assert res["left"] == [], f"an interrupted run left {res['left']}"
        assert res["next_run_samples"] == 600
