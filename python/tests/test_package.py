"""The package against the command line: the same JSON for the same options, array shapes
and dtypes, errors as exceptions with the command line's messages, the GIL released."""

import json
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import underactuated as ua
from conftest import DESCRIPTIONS, ROOT, close

ROTARY = "rotary-pendulum"


def test_names_and_a_systems_facts():
    assert ROTARY in ua.names()
    s = ua.System(ROTARY)
    assert s.name == ROTARY and s.n_active == 1
    assert s.coordinates == ["phi", "theta"]
    p = s.parameters
    assert isinstance(p, dict) and p and all(isinstance(v, float) for v in p.values())
    assert s.upright.shape == (2,) and s.upright.dtype == np.float64
    assert np.allclose(s.x0, [0.01, -1.42, 0.05, 0.0])


def test_terms_at_one_state_are_the_command_lines_eval(cli_json):
    s = ua.System("acrobot")
    q, qd = [0.3, -1.2], [0.5, -0.25]
    t = s.terms(q, qd)
    js = cli_json("eval", "acrobot", "--q1=0.3", "--q2=-1.2", "--q1dot=0.5", "--q2dot=-0.25")
    assert t["M11"].shape == (1, 1) and t["B"].shape == (1, 1) and t["M12"].shape == (1,)
    for k in ("M11", "B"):
        assert t[k].tolist() == js[k], k
    for k in ("M12", "h1", "A"):
        assert t[k].tolist() == js[k], k
    for k in ("M22", "h2", "F", "E"):
        assert isinstance(t[k], float) and t[k] == js[k], k


def test_terms_over_arrays_equal_each_states_terms_bit_for_bit():
    s = ua.System("tiptoebot")
    rng = np.random.default_rng(3)
    n, w = 103, s.n_active + 1
    q, qd = rng.uniform(-3, 3, (n, w)), rng.uniform(-2, 2, (n, w))
    many = s.terms(q, qd)
    assert many["M11"].shape == (n, 2, 2) and many["M12"].shape == (n, 2)
    assert many["M22"].shape == (n,) and many["E"].dtype == np.float64
    for k in (0, 1, 50, 101, 102):
        one = s.terms(q[k], qd[k])
        for name, v in one.items():
            assert np.array_equal(np.asarray(v), many[name][k]), (name, k)


def test_terms_over_a_million_states_do_not_hold_the_gil():
    s = ua.System(ROTARY)
    n = 1_000_000
    q = np.zeros((n, 2))
    q[:, 1] = np.linspace(-3, 0.5, n)
    qd = np.ones((n, 2))
    span = {}

    def work():
        span["t0"] = time.perf_counter()
        span["out"] = s.terms(q, qd)
        span["t1"] = time.perf_counter()

    th = threading.Thread(target=work)
    ticks = []
    th.start()
    while th.is_alive():
        ticks.append(time.perf_counter())
    th.join()
    inside = [t for t in ticks if span["t0"] < t < span["t1"]]
    # With the GIL held through the call, this thread could not run while it lasted.
    assert len(inside) > 100, (len(inside), span["t1"] - span["t0"])
    assert span["out"]["E"].shape == (n,) and np.isfinite(span["out"]["E"]).all()


def test_with_parameters_and_linearize():
    s = ua.System(ROTARY)
    name, value = next(iter(s.parameters.items()))
    heavier = s.with_parameters(**{name: 2 * value})
    assert heavier.parameters[name] == 2 * value
    x = [0.1, 0.4, 0.0, 0.2]
    a, b = heavier.terms(x[:2], x[2:]), s.terms(x[:2], x[2:])
    assert any(not np.array_equal(a[k], b[k]) for k in a), name
    lin = s.linearize(x)
    assert lin["A"].shape == (4, 4) and lin["B"].shape == (4, 1)
    assert np.array_equal(lin["dq1dd_du"], s.terms(x[:2], x[2:])["B"])
    with pytest.raises(ua.UnderactuatedError, match="unknown parameter"):
        s.with_parameters(nope=1.0)


def test_the_drawing_has_points_per_configuration():
    s = ua.System(ROTARY)
    d = s.drawing([0.0, 0.5])
    assert d["points"].shape == (len(d["names"]), 3)
    many = s.drawing(np.zeros((5, 2)))
    assert many["points"].shape == (5, len(d["names"]), 3)
    assert all(0 <= a < len(d["names"]) and 0 <= b < len(d["names"]) for a, b in d["segments"])


def test_simulate_is_the_command_lines_json_bit_for_bit(cli):
    opts = dict(switch="box", t_end=30, torque_limit=0.3)
    run = ua.simulate(ROTARY, **opts)
    text = cli("simulate", ROTARY, "--json", *ua.words(**opts))
    assert run.summary_json == text.strip()
    assert run.summary == json.loads(text)
    n = len(run.t)
    assert run.t.dtype == np.float64 and run.t.shape == (n,)
    assert run.x.shape == (n, 4) and run.u.shape == (n, 1) and run.brake.shape == (n, 1)
    assert run.mode.dtype == np.uint8 and set(np.unique(run.mode)) <= {0, 1, 2}
    assert run.caught == run.summary["caught"]
    assert run.t_switch == run.summary["t_switch"]
    assert (run.events["kind"] == "braking").sum() == run.summary["brakings"]
    assert run.events["before"].shape == (len(run.events), 4)
    assert np.all(np.diff(run.t) >= 0)


def test_a_description_file_on_a_rig_is_the_command_line(cli_json):
    path = str(DESCRIPTIONS / "acrobot.toml")
    opts = dict(switch="box", rig="rate=500 encoder=4096", t_end=5)
    run = ua.simulate(path, **opts)
    close(run.summary, cli_json("simulate", path, "--json", *ua.words(**opts)))


def test_errors_are_exceptions_with_the_command_lines_messages(tmp_path):
    with pytest.raises(ua.UnderactuatedError, match="unknown system `nope`"):
        ua.System("nope")
    with pytest.raises(ua.UnderactuatedError, match="unexpected argument '--torque-limt'"):
        ua.simulate(ROTARY, torque_limt=1)
    with pytest.raises(ua.UnderactuatedError, match=r"--rig, column 11: `encodr=2048`: unknown key"):
        ua.simulate(ROTARY, rig="rate=1000 encodr=2048")
    with pytest.raises(ua.UnderactuatedError, match="--torque-limit"):
        ua.simulate(ROTARY, torque_limit=-1)
    bad = tmp_path / "bad.toml"
    bad.write_text('[system]\nname = "bad"\n[parameters\n')
    with pytest.raises(ua.UnderactuatedError, match=r"bad\.toml:3:12"):
        ua.System(bad)
    s = ua.System(ROTARY)
    with pytest.raises(ua.UnderactuatedError, match=r"expected shape \(2,\) or \(n, 2\)"):
        s.terms([0.0, 1.0, 2.0], [0.0, 1.0, 2.0])
    with pytest.raises(ua.UnderactuatedError, match="x: expected 4 values"):
        s.linearize([0.0, 1.0])


def test_every_option_is_a_keyword_and_help_lists_them():
    doc = ua.simulate.__doc__
    for key in ("torque_limit", "rig", "gains", "t_end", "controller", "no_rollout", "x0"):
        assert f"    {key} (" in doc, key
    assert "one of level-set, fantoni-lozano, spong" in doc
    assert "over (" in ua.sweep.__doc__ and "budget (" in ua.tune.__doc__
    assert ua.words(x0=[0.1, -1.5, 0, 0.25], gains={"kp": [70, 70], "ke": 2.2}, json=False) == [
        "--x0=0.1,-1.5,0.0,0.25",
        "--gains=kp=70,70 ke=2.2",
    ]


def test_the_report_is_written(tmp_path):
    run = ua.simulate(ROTARY, switch="box", t_end=10)
    size = run.to_html(tmp_path / "r.html")
    assert size > 10_000 and (tmp_path / "r.html").stat().st_size == size


def test_check_gains_is_the_command_lines_json(cli_json):
    opts = dict(grid=11, t_end=20, switch="box")
    close(ua.check_gains(ROTARY, **opts), cli_json("check-gains", ROTARY, "--json", *ua.words(**opts)))


def test_tune_is_the_command_lines_json(cli_json):
    opts = dict(
        switch="box", keep_weights=True, torque_limit=0.3, budget=24, starts=2, spread=0.01,
        margin_iii=0.001, horizon=12, threads=1,
    )
    r = ua.tune(ROTARY, **opts)
    # The command line exits non-zero on its verdict (here: x0 not caught within 12 s),
    # after printing the object; the package returns the verdict instead.
    b = os.environ.get("UNDERACTUATED_BIN") or str(ROOT / "target" / "debug" / "underactuated")
    out = subprocess.run([b, "tune", ROTARY, "--json", *ua.words(**opts)], capture_output=True, text=True)
    js = json.loads(out.stdout)
    assert (out.returncode != 0) == (r.verdict is not None), (out.returncode, r.verdict)
    if r.verdict is not None:
        assert r.verdict in out.stderr
    for k in ("wall_seconds",):
        js.pop(k)
        r.json.pop(k)
    close(r.json, js)
    assert r.gains == js["gains"] and r.snippet.startswith("[control]")
    assert r.gains_arg == js["gains_arg"]


def test_sweep_is_the_command_lines_files(tmp_path, cli):
    opts = dict(over="theta=-2.8:-0.4:3 theta_dot=-1:1:2", t_end=20, threads=1)
    seen = []
    r = ua.sweep(ROTARY, out=tmp_path / "py", progress=lambda d, t: seen.append((d, t)), **opts)
    cli("sweep", ROTARY, *ua.words(out=tmp_path / "cli", **opts))
    assert r.summary == json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert (tmp_path / "py" / "runs.csv").read_text() == (tmp_path / "cli" / "runs.csv").read_text()
    assert len(r.runs) == 6 and r.runs["index"].dtype == np.int64
    assert set(r.runs["law"]) == {"level-set"}
    assert seen and seen[-1] == (6, 6)


def test_an_interrupted_sweep_stops_cleanly_and_resumes(tmp_path):
    # 400 runs: enough that a release build cannot finish them between two of the binding's
    # 100 ms polls for the interrupt (24 could).
    opts = dict(over="theta=-2.8:-0.4:20 theta_dot=-2:2:20", t_end=20, threads=1, chunk=1)
    out = tmp_path / "s"

    def interrupt(done, total):
        if done >= 2:
            os.kill(os.getpid(), signal.SIGINT)

    # A process started in the background by a non-interactive shell inherits SIGINT ignored,
    # and Python then installs no handler: restore the default one for this test.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            ua.sweep(ROTARY, out=out, progress=interrupt, **opts)
    finally:
        signal.signal(signal.SIGINT, previous)
    rows = (out / "runs.csv").read_text().count("\n") - 1
    assert 2 <= rows < 400, rows
    r = ua.sweep(ROTARY, out=out, progress=False, resume=True, **opts)
    assert len(r.runs) == 400


def test_the_controller_and_the_plant_catch_the_rotary_pendulum_from_rest():
    opts = dict(from_rest=True, rig="rate=1000 encoder=2048")
    c, p = ua.Controller(ROTARY, **opts), ua.Plant(ROTARY, **opts)
    assert c.estimates_velocities and c.period == 1e-3 and c.n_active == 1
    quantum = 2 * np.pi / 2048
    x = p.state
    c.reset(0.0, x[:2])
    u = np.zeros(1)
    modes = set()
    caught = None
    for k in range(1, 20_000):
        t = k * c.period
        q, _ = p.step(c.period, u)
        u, mode = c.update(t, np.round(q / quantum) * quantum)
        modes.add(mode)
        p.set_brake(c.last["impulse"] or c.last["brake"])
        if mode == "caught" and caught is None:
            caught = t
        if caught is not None and t > caught + 2:
            break
    assert c.fault is None, c.fault
    assert {"excite", "swing", "caught"} <= modes, modes
    assert caught is not None and caught < 15, caught
    assert c.t_switch == caught
    assert u.shape == (1,) and c.last["estimate"].shape == (4,)


def test_the_controller_wants_velocities_without_encoders_and_faults_on_nan():
    c = ua.Controller(ROTARY, switch="box")
    assert not c.estimates_velocities
    with pytest.raises(ua.UnderactuatedError, match="reads exact velocities"):
        c.update(0.0, [0.0, -1.5])
    with pytest.raises(ua.UnderactuatedError, match="q: expected 2 values"):
        c.update(0.0, [0.0], [0.0, 0.0])
    u, mode = c.update(0.0, [0.0, -1.5], [0.0, 1.0])
    assert np.isfinite(u).all() and mode == "swing"
    u, mode = c.update(0.001, [0.0, float("nan")], [0.0, 1.0])
    assert mode == "fault" and c.fault_kind == "non-finite" and "not finite" in c.fault
    assert np.all(u == 0)
