"""`shipfmu trial ...`, `shipfmu report` and examples/gm_study.py, end to end through the FMU."""
from __future__ import annotations

import importlib.util
import json
import re
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from shipfmu.cli import main
from shipfmu.tools.files import is_our_png
import shipfmu.trials.cli  # noqa: F401  (before a test replaces run_imo_trials: the CLI reads its defaults at import)
from shipfmu.trials import L, TrialSetup, run_imo_trials, write_report
from shipfmu.trials.imo import evaluate, report_json

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def test_cli_turning_json_has_the_reference_metrics(fmu, reference_metrics, tmp_path):
    """The issue's command, in a fresh process: JSON under metrics.json's key names, same values."""
    png = tmp_path / "turn.png"
    r = subprocess.run([sys.executable, "-m", "shipfmu.cli", "trial", "turning", "--rudder", "35", "--gm", "0.3",
                        "--roll-model", "son_nomoto", "--json", "--fmu", str(fmu), "--out", str(png)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    got = json.loads(r.stdout)
    ref = reference_metrics["turning"]["turn_d35_gm0.3"]
    for k in ("advance_90_m", "transfer_90_m", "tactical_diameter_180_m", "advance_180_m", "steady_turning_diameter_m",
              "steady_heel_deg", "max_outward_heel_deg", "max_inward_heel_deg", "steady_speed_loss_frac",
              "drift_angle_steady_deg", "time_to_90deg_s", "time_to_180deg_s", "U_steady_m_s"):
        assert got[k] == pytest.approx(ref[k], rel=5e-4), k
    assert got["roll_model"] == "son_nomoto" and got["plot"] == str(png) and png.stat().st_size > 30_000


def test_cli_zigzag_port_first_json(fmu, tmp_path, capsys):
    rc = main(["trial", "zigzag", "--rudder", "10", "--first", "port", "--duration", "250", "--step", "0.05",
               "--json", "--fmu", str(fmu), "--out", str(tmp_path / "zz.png")])
    assert rc == 0
    m = json.loads(capsys.readouterr().out)
    assert m["first_side"] == "port" and m["heading_extrema"][0]["psi_deg"] < -10.0
    assert 2.0 < m["first_overshoot_deg"] < 6.0 and m["time_to_first_execute_s"] > 20.0
    assert (tmp_path / "zz.png").stat().st_size > 30_000


def test_cli_zigzag_says_on_its_line_why_an_overshoot_is_missing(fmu, tmp_path, capsys):
    rc = main(["trial", "zigzag", "--duration", "100", "--step", "0.05", "--fmu", str(fmu), "--out",
               str(tmp_path / "zz.png")])
    text = capsys.readouterr().out
    assert rc == 0 and "first_overshoot_deg" in text
    line, = [ln for ln in text.splitlines() if "second_overshoot_deg" in ln]
    assert line.split() == ["second_overshoot_deg", "not", "reached", "by", "100", "s", "(run", "ended", "before",
                            "the", "second", "rudder", "reversal)"]


def test_cli_stopping_states_the_validity_limit(fmu, tmp_path, capsys):
    rc = main(["trial", "stopping", "--fmu", str(fmu), "--out", str(tmp_path / "stop.png")])
    text = capsys.readouterr().out
    assert rc == 0
    assert "track_reach_m" in text and "track_reach_valid_m" in text
    assert "U_min = 0.5 m/s" in text and "four-quadrant series" in text and "18.83 s" in text
    reach = float(re.search(r"track_reach_m\s+([\d.]+)", text).group(1))
    assert 2 * L < reach < 15 * L


def test_cli_spiral_ctrl_c_keeps_partial_results(fmu, tmp_path):
    """A real SIGINT: the run stops after the current step (the FMU is not interrupted inside a
    step), prints the finished points as JSON, writes the partial plot and exits with 130."""
    png = tmp_path / "spiral.png"
    p = subprocess.Popen([sys.executable, "-m", "shipfmu.cli", "trial", "spiral", "--fmu", str(fmu), "--h-max", "0.1",
                          "--step", "2", "--hold-min", "900", "--json", "--out", str(png)],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = ""
    while "1/33 pts" not in seen:  # the first point is done: the loop (and its Ctrl-C handler) runs
        c = p.stderr.read(1)
        assert c, f"the spiral ended before its first point: {seen}"
        seen += c
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=600)
    err = seen + err
    assert p.returncode == 130, err
    assert "Traceback" not in err and "interrupted" in err
    m = json.loads(out)
    assert m["interrupted"] is True and m["complete"] is False
    assert m["n_points"] < 33 and png.stat().st_size > 20_000


@pytest.fixture(scope="module")
def imo(fmu, tmp_path_factory):
    """The MSC.137(76) trials once for this module (0.05 s zigzag steps, 0.1 s RK4: quicker)."""
    out = tmp_path_factory.mktemp("report")
    setup = TrialSetup(h_max=0.1)
    return setup, run_imo_trials(fmu, setup, out_dir=out, zigzag_step=0.05, progress=False), out


def test_imo_criteria_values_and_limits(imo):
    setup, results, _ = imo
    crit, info = evaluate(results)
    assert not results["interrupted"] and len(crit) == 13
    V = float(results["turning_starboard"].runs["run"]["U"][0])
    assert info["L_over_V_s"] == pytest.approx(L / V) and 23.0 < info["L_over_V_s"] < 25.0
    assert info["zigzag_10_first_limit_deg"] == pytest.approx(5 + 0.5 * L / V)
    assert info["zigzag_10_second_limit_deg"] == pytest.approx(17.5 + 0.75 * L / V)
    adv = [c for c in crit if c.name.startswith("advance")]
    assert [c.limit for c in adv] == [4.5, 4.5] and [c.side for c in adv] == ["starboard", "port"]
    td = [c for c in crit if c.name.startswith("tactical")]
    assert [c.limit for c in td] == [5.0, 5.0] and td[0].value == pytest.approx(td[1].value, rel=1e-9)
    assert td[0].value == pytest.approx(725.2 / L, rel=2e-3), "docs/TRIALS.md: 725.2 m at GM 0.3, sohn_kim"
    for c in crit:
        assert c.passed and c.margin == pytest.approx(c.limit - c.value)
    stop = [c for c in crit if c.clause == "5.3.4"][0]
    # the stopping criterion says what it rests on: the four-quadrant data and the estimated astern interactions
    assert stop.limit == 15.0 and "four-quadrant" in stop.note and "estimated" in stop.note
    assert "indicative" in stop.note


def test_report_markdown_and_self_contained_html(imo, tmp_path):
    setup, results, out = imo
    md = write_report(results, setup, out / "report.md")
    text = md.read_text()
    assert text.count("| PASS |") == 13 and "FAIL" not in text.split("## Limitations")[0]
    assert "MSC.137(76)" in text and "L/V" in text and "U_min = 0.5 m/s" in text
    for img in re.findall(r"!\[[^]]*\]\(([^)]+)\)", text):
        assert (md.parent / img).is_file(), img
    assert len(re.findall(r"!\[", text)) == 9
    html = write_report(results, setup, tmp_path / "r.html").read_text()
    assert html.count("data:image/png;base64,") == 9 and "src='http" not in html and "src=\"http" not in html
    assert html.count("class='pass'") == 13


def test_cli_report_prints_and_writes(fmu, imo, tmp_path, capsys, monkeypatch):
    """The command's wiring, fed with the module's trial results (running them again would take ~10 s)."""
    import shipfmu.trials.imo as imo_mod
    setup, results, _ = imo
    monkeypatch.setattr(imo_mod, "run_imo_trials", lambda *a, **k: results)
    rc = main(["report", "--fmu", str(fmu), "--h-max", "0.1", "-o", str(tmp_path / "rep.html"), "--json", "--check"])
    data = json.loads(capsys.readouterr().out)
    assert rc == 0 and data["all_passed"] is True and len(data["criteria"]) == 13
    assert Path(data["report"]).suffix == ".html" and Path(data["report"]).stat().st_size > 200_000
    assert data == {**report_json(results, setup), "report": data["report"]}
    rc = main(["report", "--fmu", str(fmu), "--h-max", "0.1", "-o", str(tmp_path / "md")])
    text = capsys.readouterr().out
    assert rc == 0 and text.count("PASS") == 13 and (tmp_path / "md" / "report.md").is_file()
    # an earlier report of ours is recognised by its content and replaced (a README.md is not: test_trials_errors)
    for out in (tmp_path / "rep.html", tmp_path / "md"):
        assert main(["report", "--fmu", str(fmu), "--h-max", "0.1", "-o", str(out)]) == 0, capsys.readouterr().err
    assert imo_mod.is_report(tmp_path / "md" / "report.md", "md") and imo_mod.is_report(tmp_path / "rep.html", "html")
    assert all(is_our_png(r.plot) for k, r in results.items() if k != "interrupted")  # signed by save_figure


def test_gm_study_example(fmu, tmp_path):
    spec = importlib.util.spec_from_file_location("gm_study", EXAMPLES / "gm_study.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    res = mod.run(fmu=fmu, out=tmp_path, gms=(0.3, 3.0), models=("sohn_kim", "son_nomoto"), turn_duration=400.0,
                  zigzag_duration=260.0, zigzag_step=0.05, spiral_rudders=(5.0, 0.0, -5.0), spiral_step=2.0,
                  spiral_hold_min=180.0, h_max=0.25, progress=False)  # coarse RK4: the plumbing, not the numbers
    assert not res["interrupted"] and len(res["rows"]) == 4
    for name in ("turning_tracks", "turning_roll", "zigzag_tracks", "zigzag_heading_roll", "spiral"):
        assert res["figures"][name].stat().st_size > 30_000, name
    rows = {(r["model"], r["GM_m"]): r for r in res["rows"]}
    sk03, sk3 = rows[("sohn_kim", 0.3)], rows[("sohn_kim", 3.0)]
    assert sk03["steady_heel_deg"] < sk3["steady_heel_deg"] < 0 and sk03["tactical_diameter_180_m"] < sk3["tactical_diameter_180_m"]
    assert sk03["zz_first_overshoot_deg"] > sk3["zz_first_overshoot_deg"]
    text = " ".join(res["statement"])
    assert "the smaller the GM, the larger the heel" in text and "smaller GM turns tighter" in text
    assert "smaller GM gives larger overshoots" in text and "sohn_kim against son_nomoto" in text
    assert "stays close" not in text  # the conclusion follows the numbers (see the next test)
    assert "course-stable" in text
    summary = res["summary"].read_text()
    assert "| GM [m] |" in summary and summary.count("![") == 5
    assert (tmp_path / "table.csv").read_text().count("\n") == 5


def test_gm_study_compares_the_models_from_its_numbers():
    spec = importlib.util.spec_from_file_location("gm_study", EXAMPLES / "gm_study.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    g = (0.3, 0.5, 3.0)
    # the --quick study's numbers: close in the 35 deg turn, not in the zigzag at low GM
    text = mod.compare_models({"advance_90_m": [-1.5, -1.1, -0.2], "tactical_diameter_180_m": [-0.4, -0.3, -0.1],
                               "zigzag first_overshoot_deg": [7.9, 4.9, 0.9]}, g)
    assert text.endswith(" — largest +7.9 % (zigzag first_overshoot_deg at GM 0.3 m): within 2 % in advance_90_m, "
                         "tactical_diameter_180_m; they differ in zigzag first_overshoot_deg (up to 7.9 % at GM 0.3 m), "
                         "each difference shrinking as GM grows.")
    assert "close to the existing one" not in text
    text = mod.compare_models({"advance_90_m": [-1.5, -1.1, -0.2], "tactical_diameter_180_m": [-0.4, 0.6, -0.1]}, g)
    assert text.endswith(" — largest -1.5 % (advance_90_m at GM 0.3 m): the models agree within 2 % in every "
                         "quantity here.")
    text = mod.compare_models({"steady_heel_deg": [3.0, 5.0, 1.0]}, g)
    assert text.endswith("they differ in steady_heel_deg (up to 5.0 % at GM 0.5 m).")


def test_report_pdf_is_a_multi_page_pdf(imo, tmp_path):
    setup, results, _ = imo
    pdf = write_report(results, setup, tmp_path / "report.pdf")
    import shipfmu.trials.imo as imo_mod
    assert imo_mod.is_report(pdf, "pdf") and not imo_mod.is_report(pdf, "md")
    data = pdf.read_bytes()
    assert data.startswith(b"%PDF")
    pages = len(re.findall(rb"/Type\s*/Page\b", data))
    assert pages >= 1 + 9, "text page(s), then one page per figure"


def test_cli_html_report_is_one_file(fmu, imo, tmp_path, monkeypatch):
    """The trials draw their PNGs in a scratch folder: nothing but the .html lands beside it."""
    import shipfmu.trials.imo as imo_mod
    setup, results, _ = imo
    seen = {}

    def fake(fmu_, setup_, out_dir, **kw):
        seen["out_dir"] = Path(out_dir)
        return results
    monkeypatch.setattr(imo_mod, "run_imo_trials", fake)
    assert main(["report", "--fmu", str(fmu), "-o", str(tmp_path / "r.html"), "--no-progress"]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r.html"]
    assert seen["out_dir"].resolve() != tmp_path.resolve() and not seen["out_dir"].exists()
    html = (tmp_path / "r.html").read_text()
    assert not re.findall(r"<img[^>]*src=['\"](?!data:image/png;base64,)", html)
    assert "model is symmetric" in html and "Son &amp; Nomoto" in html


def test_cli_report_refuses_an_unknown_suffix(fmu, tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["report", "--fmu", str(fmu), "-o", str(tmp_path / "r.docx")])
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown report format '.docx'" in err


def test_interrupted_report_claims_no_verdict(imo, tmp_path):
    setup, results, _ = imo
    part = {k: v for k, v in results.items() if k.startswith("turning")}
    part["interrupted"] = True
    text = write_report(part, setup, tmp_path / "r.md").read_text()
    verdict = text.split("## Verdict")[1].split("## Criteria")[0]
    assert "INTERRUPTED" in text and "No verdict" in verdict and "pass" not in verdict.replace("PASS", "")
    assert "All" not in verdict
    assert report_json(part, setup)["all_passed"] is False


# ---------------------------------------------------------------- what the output looks like

def test_sample_times_carry_no_float_noise(fmu):
    """Times that are samples read as the step's decimals (9.7, not 9.700000000000001); interpolated
    ones are left as they are."""
    from shipfmu.trials import turning_trial, zigzag_trial
    from shipfmu.trials.runs import SAMPLE_TIMES
    t = turning_trial(fmu, TrialSetup(), 35.0, duration=300.0, plot=False).metrics
    z = zigzag_trial(fmu, TrialSetup(), 20.0, 20.0, duration=300.0, step=0.05, plot=False).metrics
    for m, decimals in ((t, 1), (z, 2)):
        for k in SAMPLE_TIMES:
            for v in (m[k] if isinstance(m.get(k), list) else [m[k]] if k in m else []):
                assert v == round(v, decimals) and len(repr(v).split(".")[1]) <= decimals, (k, v)
    assert "time_max_inward_heel_s" in t and len(z["rudder_reversal_times_s"]) >= 3 and "period_s" in z


def test_an_interrupted_spiral_says_its_stability_is_not_determined(monkeypatch, tmp_path, capsys):
    from shipfmu.trials import runs
    from shipfmu.trials.common import TrialResult
    m = {"course_stable": None, "interrupted": True, "branches": {"down": [], "up": []}, "all_settled": False,
         "fmu_warnings": [], "validity": []}
    monkeypatch.setattr(runs, "spiral_trial", lambda *a, **k: TrialResult("spiral", m, {}, tmp_path / "s.png",
                                                                         interrupted=True))
    f = tmp_path / "ship.fmu"  # never built: the fake trial does not run it
    monkeypatch.setattr("shipfmu.trials.cli._fmu", lambda a: f)
    assert main(["trial", "spiral", "--fmu", str(f), "--no-progress", "--out", str(tmp_path / "s.png")]) == 130
    out = capsys.readouterr().out
    assert "course stable: not determined (interrupted);" in out and "None" not in out


def test_report_names_a_criterion_and_its_side_in_one_pair_of_parentheses():
    from shipfmu.trials.imo import Criterion, _summary_lines
    ok = [Criterion("5.3.1", "tactical diameter (turning circle)", "starboard", 4.1, 5.0, "L"),
          Criterion("5.3.3.3", "20°/20° zigzag: first overshoot", "port first", 6.0, 25.0, "deg")]
    line, = _summary_lines(ok)
    assert "Smallest margin: tactical diameter (turning circle, starboard), 4.10 L against 5.00 L" in line
    bad = ok + [Criterion("5.3.1", "advance (turning circle)", "port", 4.6, 4.5, "L")]
    assert _summary_lines(bad)[1:] == ["- advance (turning circle, port): 4.60 L > 4.50 L"]


def test_the_metric_column_fits_the_longest_name(fmu, tmp_path, capsys):
    from shipfmu.tools.metrics import format_metrics
    assert format_metrics({"a": 1.0, "b" * 40: 2.0}, ["a", "b" * 40]).splitlines()[0] == "  a" + " " * 40 + "     1.000"
    rc = main(["trial", "turning", "--fmu", str(fmu), "--duration", "300", "--current", "1,90", "--no-progress",
               "--out", str(tmp_path / "t.png")])
    lines = [ln for ln in capsys.readouterr().out.splitlines() if re.match(r"  \w+ +(-?[\d.]+|n/a)$", ln)]
    assert rc == 0 and any(ln.split()[0].startswith("water_") for ln in lines) and len(lines) > 10
    assert len({len(ln) for ln in lines}) == 1, "every value ends in one column"
    assert max(len(ln.split()[0]) for ln in lines) > 28  # a long water_* name did set the width
