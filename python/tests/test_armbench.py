"""The package against the CLI: the same figures bit for bit, the same refusals, the same runs."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import armbench
from conftest import ROOT, comparable, example_pid_state_space, lqg_controller

PID_WAT = ROOT / "sample-controllers" / "pid-wat" / "pid.wat"


# -- the models ----------------------------------------------------------------------------


def test_models_are_the_judges_keys():
    keys = armbench.models()
    assert keys[0] == "nom"
    assert keys[1:11] == [f"m1.{i}" for i in range(1, 11)]
    assert keys[11:] == [f"m2.{i}" for i in range(1, 11)]
    assert armbench.models(margin_runs=True)[1:3] == ["nom.gain_x2.5", "nom.delay_x4"]


def test_the_nominal_model_has_its_slopes_and_resonances():
    m = armbench.model("nom")
    assert m.label == "M_nom"
    np.testing.assert_allclose(m.slopes, [50 / 3, 37.5, 175 / 3, 237.5 / 3, 100.0], rtol=1e-12)
    # docs/plant-model.md: 8.8/14.4/41.6 Hz at the softest slope, 12.4/19.1/54.7 Hz at the stiffest.
    np.testing.assert_allclose(m.resonances_hz(m.slopes[0]), [8.8, 14.4, 41.6], atol=0.06)
    np.testing.assert_allclose(m.resonances_hz(m.slopes[-1]), [12.4, 19.1, 54.7], atol=0.06)


def test_model_matrices_are_named_and_shaped_as_the_document():
    m = armbench.model("m1.3")
    c = m.continuous(m.slopes[2])
    assert c.a.shape == (8, 8) and c.b.shape == (8, 3) and c.c.shape == (2, 8) and c.d.shape == (2, 3)
    assert c.inputs == ("u", "w", "v") and c.outputs == ("y", "z") and c.states[0] == "qm"
    d = m.discrete(m.slopes[2])
    extra = m.measurement_delay["states"]
    assert d.a.shape == (8 + extra, 8 + extra) and d.dt == armbench.SAMPLE_TIME_S
    # The zero-order hold of the continuous plant: Φ = exp(A Ts).
    from scipy.linalg import expm

    np.testing.assert_allclose(d.a[:8, :8], expm(c.a * armbench.SAMPLE_TIME_S), rtol=1e-9, atol=1e-12)


def test_to_control_gives_a_python_control_system():
    control = pytest.importorskip("control")
    m = armbench.model("nom")
    sys = m.to_control(m.slopes[0])
    assert isinstance(sys, control.StateSpace) and sys.dt == armbench.SAMPLE_TIME_S
    assert sys.input_labels == ["u", "w", "v"] and sys.output_labels == ["y", "z"]


def test_an_unknown_model_is_refused_with_the_known_keys():
    with pytest.raises(ValueError, match=r"unknown model `m3.1` \(known: nom, "):
        armbench.model("m3.1")
    m = armbench.model("nom")
    with pytest.raises(ValueError, match="is not a slope of M_nom"):
        m.continuous(20.0)


# -- the same figures as the CLI -------------------------------------------------------------


def test_a_pid_in_state_space_form_equals_the_builtin_pid():
    pid = armbench.judge(armbench.Controller.builtin("pid"))
    ss = armbench.judge(example_pid_state_space())
    assert pid.valid and ss.valid
    for key in ("k_total", "k_nom", "k1", "k2"):
        assert getattr(ss, key) == pytest.approx(getattr(pid, key), rel=1e-12, abs=0)
    for s in ("nom", "m1", "m2"):
        for c, v in pid.criteria[s].items():
            assert ss.criteria[s][c] == pytest.approx(v, rel=1e-12, abs=1e-12), (s, c)


def test_the_builtin_pid_is_the_clis_to_the_bit(cli):
    doc = json.loads(cli("judge", "--builtin", "pid", "--json"))
    assert armbench.judge(armbench.Controller.builtin("pid")).document == doc


def test_a_ten_state_lqg_gives_the_clis_figures_and_module(cli, tmp_path):
    k = lqg_controller(10)
    assert k.order == 10
    k.to_json(tmp_path / "lqg.json")
    k.to_wasm(tmp_path / "python.wasm")
    cli("build-controller", str(tmp_path / "lqg.json"), "-o", str(tmp_path / "cli.wasm"))
    assert (tmp_path / "python.wasm").read_bytes() == (tmp_path / "cli.wasm").read_bytes()
    theirs = json.loads(cli("judge", str(tmp_path / "cli.wasm"), "--json"))
    ours = armbench.judge(k)
    assert ours.document["entry"]["r1"]["sha256"] == theirs["entry"]["r1"]["sha256"]
    assert ours.document["fuel"]["r1"] is None and theirs["fuel"]["r1"] is not None
    assert comparable(ours.document) == comparable(theirs)


def test_a_wasm_module_judged_from_python_is_the_clis_result(cli):
    theirs = json.loads(cli("judge", str(PID_WAT), "--json"))
    ours = armbench.judge(armbench.Controller.wasm(str(PID_WAT)))
    assert ours.document == theirs  # the same path, so even the sources agree
    from_bytes = armbench.judge(armbench.Controller.wasm(PID_WAT.read_bytes()))
    assert comparable(from_bytes.document) == comparable(theirs)
    assert from_bytes.document["fuel"] == theirs["fuel"]


def test_noise_free_judging_is_the_clis(cli):
    theirs = json.loads(cli("judge", "--builtin", "pid", "--no-noise", "--json"))
    assert armbench.judge(armbench.Controller.builtin("pid"), noise=False).document == theirs


def test_another_seed_and_the_audit_are_the_clis(cli, tmp_path):
    k = example_pid_state_space()
    k.to_json(tmp_path / "pid.json")
    cli("build-controller", str(tmp_path / "pid.json"), "-o", str(tmp_path / "pid.wasm"))
    theirs = json.loads(cli("judge", str(tmp_path / "pid.wasm"), "--seed", "7", "--audit", "--seeds", "3", "--json"))
    ours = armbench.judge(k, seed=7, audit=True, seeds=3)
    assert comparable(ours.document) == comparable(theirs)


def test_judge_many_judges_each_as_judge_does():
    population = [example_pid_state_space(), armbench.Controller.builtin("pid"), lqg_controller(10)]
    many = armbench.judge_many(population, noise=False)
    for k, r in zip(population, many):
        assert r.document == armbench.judge(k, noise=False, margins=False).document


@pytest.mark.parametrize("design, run", [(example_pid_state_space, "m2.4"), (lqg_controller, "nom")])
def test_simulate_is_trace_csv(cli, tmp_path, design, run):
    k = design()
    k.to_json(tmp_path / "k.json")
    cli("build-controller", str(tmp_path / "k.json"), "-o", str(tmp_path / "k.wasm"))
    cli("judge", str(tmp_path / "k.wasm"), "--trace-csv", f"{run}={tmp_path / 'run.csv'}")
    with open(tmp_path / "run.csv") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], np.array(rows[1:], dtype=np.float64)
    assert header == ["t_s", "y_rad", "u_nm", "z_mm", "w_nm", "v_nm", "gear_deflection_rad"]
    sim = armbench.simulate(k, run)
    assert sim.end is None and len(sim.t) == armbench._armbench.SAMPLES
    for i, column in enumerate(sim):
        # The CSV holds each number's shortest round-trip text: equal values are equal bits.
        assert np.array_equal(column.view(np.uint64), body[:, i].view(np.uint64)), header[i]


def test_a_run_that_fails_says_why():
    # A controller with an unstable pole: the tool runs away, and the simulation says when.
    k = armbench.Controller.state_space([[1.001]], [1.0], [1e4], 0.0, input="y")
    sim = armbench.simulate(k, "nom", noise=False)
    assert sim.end is not None and sim.end.startswith("the tool ran away at sample ")
    assert len(sim.t) < armbench._armbench.SAMPLES


# -- results -------------------------------------------------------------------------------


def test_a_result_explains_itself():
    r = armbench.judge(armbench.Controller.builtin("pid"))
    assert r.verdict == "valid" and r.k_total == pytest.approx(182.6, abs=0.05)
    assert r.k_total == pytest.approx(0.6 * r.k_nom + r.k1 + 0.3 * r.k2, rel=1e-15)
    assert all(q.passed for q in r.requirements)
    # One model vocabulary: keys everywhere, with labels beside them.
    assert {(m.model, m.model_label) for m in r.margins} >= {("nom", "M_nom"), ("m2.10", "M2 #10")}
    assert {(q.model, q.model_label) for q in r.requirements} >= {("nom", "M_nom"), ("m1.5", "M1 #5")}
    assert {run["model"] for run in r.document["runs"]} >= {"nom", "m1.1"}
    assert "K_total" in r.report()
    frame = r.criteria_frame()
    assert list(frame.index[:3]) == ["e1", "e2", "e3"] and frame.loc["t_rms", "weight"] == 5.0
    assert frame["nom_contribution"].sum() == pytest.approx(r.k_nom, rel=1e-12)


def test_each_figure_names_the_model_and_the_time_that_gave_it():
    r = armbench.judge(armbench.Controller.builtin("pid"), noise=False, margins=False)
    where = r.worst_runs
    for s in ("nom", "m1", "m2"):
        assert set(where[s]) == set(r.criteria[s])
        for c, w in where[s].items():
            assert 0.0 <= w["from_s"] <= w["to_s"] <= 55.0, (s, c, w)
            # The named model's own figure is the set's.
            doc = r.document["sets"][s]
            own = doc if s == "nom" else next(m for m in doc["models"] if m["model"] == w["model"])
            assert own["criteria"][c] == r.criteria[s][c], (s, c)
    assert where["nom"]["t_max"]["model"] == "nom" and where["m1"]["e1"]["model"].startswith("m1.")
    # T_MAX's instant is its peak, in the nominal run's trace.
    t_max = where["nom"]["t_max"]["from_s"]
    sim = armbench.simulate(armbench.Controller.builtin("pid"), "nom", noise=False)
    k = int(round(t_max / 0.0005))
    assert abs(sim.u[k]) == r.criteria["nom"]["t_max"]
    frame = r.criteria_frame()
    assert frame.loc["t_max", "m1_model"] == where["m1"]["t_max"]["model"]


def test_plots_draw_the_judges_figures():
    pytest.importorskip("matplotlib")
    import matplotlib

    matplotlib.use("Agg")
    import armbench.plot

    k = armbench.Controller.builtin("pid")
    fig = armbench.judge(k, margins=False).plot("nom")
    assert len(fig.axes) == 2
    rows = armbench.loop_response(k, "nom")
    assert len(rows) == 5 and rows[0]["margins"].gain_margin == pytest.approx(6.19, abs=0.01)
    assert len(armbench.plot.bode(rows).axes) == 2
    armbench.plot.nyquist(k)


def test_the_drawn_loop_margins_are_the_result_documents():
    # loop_response is a second path to SPEC §9's figures: it must give the judge's rows exactly.
    k = lqg_controller(10)
    judged = [m for m in armbench.judge(k, noise=False).margins if m.model == "nom"]
    drawn = [r["margins"] for r in armbench.loop_response(k, "nom")]
    assert len(judged) == len(drawn) == 5
    for a, b in zip(judged, drawn):
        assert (a.spring_slope_nm_per_rad, a.gain_margin, a.phase_margin_deg, a.delay_margin_s, a.sensitivity_peak) == (
            b.spring_slope_nm_per_rad, b.gain_margin, b.phase_margin_deg, b.delay_margin_s, b.sensitivity_peak)


def test_the_loop_and_the_model_are_sampled_on_the_judges_one_grid():
    from armbench import _armbench

    k = armbench.Controller.builtin("pid")
    f = armbench.loop_response(k, "nom")[0]["frequency_hz"]
    # Both ends exact, as the model document's and the site's grids are.
    assert (len(f), f[0], f[-1]) == (2000, 0.1, 999.9)
    assert f.tolist() == _armbench.frequency_grid_hz(0.1, 999.9, 2000)
    model = armbench.model("nom").frequency_response(armbench.model("nom").slopes[0])
    assert model["frequency_hz"].reshape(-1).tolist() == _armbench.frequency_grid_hz(0.1, 1000.0, 200)
    for bad in [(0.0, 10.0, 5), (10.0, 1.0, 5), (1.0, 10.0, 1), (1.0, math.inf, 5)]:
        with pytest.raises(ValueError, match="frequency grid: ") as e:
            _armbench.frequency_grid_hz(*bad)
        assert "\n" not in str(e.value)


def test_an_absurd_gain_is_an_unstable_loop_found_at_once():
    # u = -1.7e308 y overflowed the eigenvalue balancing's norms: the analysis never returned.
    k = armbench.Controller.state_space([[0.0]], [0.0], [0.0], -1.7e308, input="y")
    rows = armbench.loop_response(k, "nom", [1.0, 10.0])
    assert len(rows) == 5 and not any(r["margins"].closed_loop_stable for r in rows)


# -- refusals ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: armbench.Controller.state_space([[1, 2]], [1], [1], 0), r"state_space.a: expected a square n×n matrix, got shape \(1, 2\)"),
        (lambda: armbench.Controller.state_space([[1.0]], [1, 2], [1], 0), r"state_space.b: expected 1 numbers"),
        (lambda: armbench.Controller.state_space([[math.nan]], [1], [1], 0), r"state_space.a\[0\]\[0\]: nan is not a finite number"),
        (lambda: armbench.Controller.state_space([[1j]], [1], [1], 0), r"state_space.a: complex values"),
        (lambda: armbench.Controller.state_space([["x"]], [1], [1], 0), r"state_space.a: expected real numbers"),
        (lambda: armbench.Controller.state_space([[2.0]], [1], [1], 0, input="u"), r"input: expected \"error\""),
        (lambda: armbench.Controller.state_space([[0.5]], [1], [1], 0, output_limits=(5, -5)), r"output_limits_nm"),
        (lambda: armbench.Controller.transfer_function([1], [0, 1]), r"transfer_function: improper \(not causal\)"),
        (lambda: armbench.Controller.builtin("lqr"), r"unknown built-in controller `lqr` \(known: pid\)"),
        (lambda: armbench.Controller.from_json("{}"), r"controller document: schema"),
    ],
)
def test_bad_controllers_are_refused_in_one_line(make, message):
    with pytest.raises(ValueError, match=message) as e:
        make()
    assert "\n" not in str(e.value) and len(str(e.value)) < 600


def test_any_real_dtype_and_layout_is_accepted():
    a = np.asfortranarray(np.array([[0.5, 0.1], [0.0, 0.2]], dtype=np.float32))
    k = armbench.Controller.state_space(a, np.array([1, 0], dtype=np.int64), np.array([[1.0], [0.0]])[:, 0], np.float16(2))
    assert k.order == 2
    # e = 0 - y: u0 = 2·(-1) = -2, x1 = [-1, 0]; u1 = c·x1 + 2·(-0) = -1.
    assert k.respond([1.0, 0.0]).tolist() == [-2.0, -1.0]


def test_python_control_systems_must_be_sampled_at_half_a_millisecond():
    control = pytest.importorskip("control")
    with pytest.raises(ValueError, match=r"continuous-time system; .*control.c2d\(sys, 0.0005, method='zoh'\)"):
        armbench.Controller.from_control(control.tf([1], [1, 1]))
    with pytest.raises(ValueError, match=r"sample time 0.001 s"):
        armbench.Controller.from_control(control.tf([1], [1, -0.5], 0.001))
    k = armbench.Controller.from_control(control.c2d(control.tf([10, 1], [0.01, 1]), 0.0005, method="zoh"))
    assert k.order == 1


def test_a_refused_module_raises_module_error_with_the_clis_reason():
    with pytest.raises(armbench.ModuleError) as e:
        armbench.Controller.wasm(b"\x00asm\x01\x00\x00\x00garbage")
    assert "\n" not in str(e.value)
    with pytest.raises(armbench.ModuleError, match="over the limit of"):
        armbench.Controller.wasm(b"\0" * (9 * 1024 * 1024))
    with pytest.raises(armbench.ModuleError, match="cannot read"):
        armbench.Controller.wasm("/nonexistent/controller.wasm")


def test_bad_options_are_refused_as_the_cli_refuses_them():
    k = armbench.Controller.builtin("pid")
    for kwargs, message in [
        (dict(noise=False, seed=3), "seed: the noise is off"),
        (dict(noise=False, audit=True), "audit: "),
        (dict(seeds=1), "seeds: 1: give 2 to 1000"),
        (dict(secret="x" * 40, seed=2), "secret: a secret scenario draws its own noise seed"),
        (dict(secret="short"), "secret: "),
    ]:
        with pytest.raises(ValueError, match=message):
            armbench.judge(k, **kwargs)
    with pytest.raises(ValueError, match=r"r1: expected an armbench.Controller, got str"):
        armbench.judge("pid.wasm")
