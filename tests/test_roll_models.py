"""examples/roll_models.py: sohn_kim against son_nomoto through the FMU, and the table of docs/VALIDATION.md it prints.

The runs use the native FMU (the same physics as dist/ship.fmu, ~35x faster); without a C compiler
the quick form runs on the pythonfmu FMU and the full table is skipped.
"""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

from native_helpers import REASON, build_once
from test_examples import EXAMPLES, load

README = Path(__file__).resolve().parent.parent / "README.md"
VALIDATION = README.parent / "docs" / "VALIDATION.md"  #: the page that shows the table


@pytest.fixture(scope="module")
def example():
    return load("roll_models")


@pytest.fixture(scope="module")
def fast_fmu(tmp_path_factory, request):
    if REASON is None:
        return build_once(tmp_path_factory)
    return request.getfixturevalue("fmu")


@pytest.fixture(scope="module")
def quick(example, fast_fmu):
    """The --quick form at GM 0.3 m and 3 m: {(GM, kind, key): row}."""
    rows = example.main(["--quick", "--gm", "0.3,3", "--fmu", str(fast_fmu)])
    return {(r["GM"], r["kind"], r["key"]): r for r in rows}


def test_quick_form_runs_four_manoeuvres_at_one_gm(example, fast_fmu, capsys):
    rows = example.main(["--quick", "--fmu", str(fast_fmu)])
    out = capsys.readouterr().out
    assert {r["GM"] for r in rows} == {0.3}
    assert [r["kind"] for r in rows] == ["turn35"] * 3 + ["turn10"] * 3 + ["zz10"] * 2 + ["r1"]
    for label in ("35° turning circle", "10° turning circle", "10°/10° zigzag", "steady turn, 1° rudder"):
        assert label in out
    assert "20°/20°" not in out and "5° rudder" not in out


def test_35_deg_turn_barely_depends_on_the_roll_model(quick):
    assert abs(quick[0.3, "turn35", "tactical_diameter_180_m"]["diff"]) < 1.0  # %
    assert abs(quick[0.3, "turn35", "advance_90_m"]["diff"]) < 2.0  # %
    heel = quick[0.3, "turn35", "steady_heel_deg"]
    assert heel["sohn_kim"] < -1.0 and heel["son_nomoto"] < -1.0, "outward heel in a starboard turn"
    assert abs(heel["diff"]) < 0.1  # deg


def test_small_rudder_at_low_gm_turns_tighter_with_sohn_kim(quick):
    """Sohn & Kim's |v'|φ, |r'|φ terms stay a fixed share of the hull's moment as v', r' shrink;
    Son & Nomoto's cubic ones fade: at 10° and 1° rudder sohn_kim turns markedly faster."""
    td10 = quick[0.3, "turn10", "tactical_diameter_180_m"]["diff"]
    assert td10 < -2.0  # %
    assert abs(td10) > 4 * abs(quick[0.3, "turn35", "tactical_diameter_180_m"]["diff"])
    assert quick[0.3, "turn10", "advance_90_m"]["diff"] < -2.0
    assert quick[0.3, "zz10", "first_overshoot_deg"]["diff"] > 5.0
    assert quick[0.3, "zz10", "second_overshoot_deg"]["diff"] > 5.0
    assert quick[0.3, "r1", "r_deg_s"]["diff"] > 5.0
    # the 10° turn runs faster than the 35° one, so it heels more
    assert quick[0.3, "turn10", "steady_heel_deg"]["sohn_kim"] < quick[0.3, "turn35", "steady_heel_deg"]["sohn_kim"]


def test_the_models_converge_at_high_gm(quick):
    for (gm, kind, key), row in quick.items():
        if gm != 3.0:
            continue
        low = quick[0.3, kind, key]
        assert abs(row["diff"]) < abs(low["diff"]) or abs(row["diff"]) < 0.01, (kind, key)
        if row["diff_unit"] == "%":
            assert abs(row["diff"]) < 1.5, (kind, key, row["diff"])
        else:
            assert abs(row["diff"]) < 0.01, (kind, key, row["diff"])


def test_markdown_table(example, fast_fmu, capsys):
    example.main(["--quick", "--markdown", "--fmu", str(fast_fmu)])
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0] == "| manoeuvre | quantity | GM 0.3 m |" and lines[1] == "|---|---|---|"
    assert len(lines) == 2 + 9
    assert re.fullmatch(r"\| 10° turning circle \| tactical diameter \[m\] \| [\d.]+ / [\d.]+ \(−[\d.]+ %\) \|", lines[6])


@pytest.mark.skipif(REASON is not None, reason=f"the full table needs the native FMU: {REASON}")
def test_readme_shows_the_table_the_example_prints(example, fast_fmu, capsys):
    example.main(["--markdown", "--fmu", str(fast_fmu)])
    table = capsys.readouterr().out.strip()
    assert table.count("\n") == 2 + 12 - 1
    assert table in VALIDATION.read_text(encoding="utf-8"), "docs/VALIDATION.md table differs from roll_models.py --markdown"


def test_coupling_explains_the_difference(example, fast_fmu, capsys):
    """At sohn_kim's steady turns (GM 0.3 m) Sohn & Kim's |v'|phi, |r'|phi yaw moment stays large at
    1° rudder while Son & Nomoto's cubic one fades; at 35° they are alike."""
    rows = {r["rudder_deg"]: r for r in example.main(["--coupling", "--gm", "0.3", "--fmu", str(fast_fmu)])}
    assert "N_roll/N_hull" in capsys.readouterr().out
    assert sorted(rows) == [1.0, 10.0, 35.0]
    for r in rows.values():
        assert r["phi_deg"] < 0 and r["r"] > 0 and r["v"] < 0, "starboard turn, heeling outward, drifting out"
        assert r["sohn_kim"] < 0 and r["son_nomoto"] < 0, "the heel moment works against the hull's, with the rudder"
    assert rows[1.0]["sohn_kim"] < 4 * rows[1.0]["son_nomoto"]  # both negative: at least four times as large
    assert rows[10.0]["sohn_kim"] < rows[10.0]["son_nomoto"]
    assert rows[35.0]["sohn_kim"] == pytest.approx(rows[35.0]["son_nomoto"], rel=0.2)


@pytest.mark.parametrize("args, rc, text", [
    (["--fmu", "no/such.fmu"], 2, "--fmu no/such.fmu: no such file"),
    (["--gm", "0.3,0"], 2, "--gm 0 m must be in (0, 10] m"),
    (["--gm", "deep"], 2, "--gm 'deep': expected comma-separated numbers"),
    (["--quick", "--fmu", "README.md"], 1, "README.md: BadZipFile"),
])
def test_bad_input_is_one_line(args, rc, text):
    r = subprocess.run([sys.executable, str(EXAMPLES / "roll_models.py"), *args], capture_output=True, text=True,
                       cwd=README.parent)
    assert r.returncode == rc, r.stderr
    errors = [line for line in r.stderr.splitlines() if "error" in line]
    assert len(errors) == 1 and text in errors[0] and "Traceback" not in r.stderr, r.stderr
