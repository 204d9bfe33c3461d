"""The paper reproduction: its findings at the named setting, and the report's numbers."""

import json

import pytest
from helpers import REPRODUCTION

import cdpr
from cdpr.reproduce import Settings

pytestmark = REPRODUCTION  # the module's named runs and the session's reproduction, once

F_MIN = 500.0


@pytest.fixture(scope="module")
def named():
    """The four runs of the named reproduction setting (default settings)."""
    settings = Settings()
    return {
        (case, plant): cdpr.simulate(cdpr.load(case).override(settings.named()), plant)
        for case in ("paper-case1", "paper-case2")
        for plant in ("massless", "massive")
    }


def test_massless_error_is_below_10_mm_in_both_cases(named):
    assert named["paper-case1", "massless"].max_tracking_error < 0.010
    assert named["paper-case2", "massless"].max_tracking_error < 0.010


def test_case1_massive_error_is_more_than_ten_times_massless_and_tensions_hit_the_floor(named):
    massive, massless = named["paper-case1", "massive"], named["paper-case1", "massless"]
    assert massive.max_tracking_error >= 10 * massless.max_tracking_error
    assert massive.max_tracking_error > 0.20  # the paper's "more than 20 cm"
    assert massive.tensions_commanded.min() == pytest.approx(F_MIN, abs=1e-6)
    assert massless.tensions_commanded.min() > F_MIN + 100  # the massless run stays clear


def test_case2_is_much_closer_to_massless_than_case1(named):
    def ratio(case):
        return (
            named[case, "massive"].max_tracking_error / named[case, "massless"].max_tracking_error
        )

    assert ratio("paper-case2") < 0.5 * ratio("paper-case1")


@pytest.mark.slow
def test_reproduce_writes_report_figures_and_animation(reproduction):
    names = {p.name for p in reproduction.iterdir()}
    for stem in (
        "fig2-paths",
        "fig3-tracking-error",
        "fig4-tensions",
        "fig5-cable-shapes",
        "fig6-sensitivity",
        "fig7-controllers",
    ):
        assert {f"{stem}.png", f"{stem}.svg"} <= names
    assert {"report.md", "report.html", "results.json", "animation-paper-case1.gif"} <= names
    html = (reproduction / "report.html").read_text()
    assert "data:image/png;base64," in html and "<img src='fig" not in html  # self-contained
    md = (reproduction / "report.md").read_text()
    # every image of report.md is in the page as its file's bytes, none left as a placeholder
    import base64
    import re

    linked = re.findall(r"!\[[^\]]*\]\(([^)\s]+)", md)
    embedded = re.findall(r'<img src="data:image/(?:png|gif);base64,([^"]+)"', html)
    assert len(linked) >= 7 and len(embedded) == len(linked) and "cdprfigure" not in html
    for name, data in zip(linked, embedded, strict=True):
        assert base64.b64decode(data) == (reproduction / name).read_bytes(), name
    assert "| verdict |" in md and "How to rerun" in md
    assert "## Compensating cable mass" in md and "### Ablation" in md


def test_report_has_contents_that_link_its_sections_terms_and_the_animation(reproduction):
    import re

    from PIL import Image

    html = (reproduction / "report.html").read_text()
    from urllib.parse import unquote

    links = [unquote(x) for x in re.findall(r'<a href="#([^"]+)"', html)]
    ids = re.findall(r'<h2 id="([^"]+)"', html)
    assert len(links) >= 8 and links == ids  # every section listed, every link lands
    assert "data:image/gif;base64," in html  # the animation, embedded
    assert "infeasible tick" in html and "docs/model.md" in html
    with Image.open(reproduction / "animation-paper-case1.gif") as gif:
        assert gif.size[0] >= 800 and gif.n_frames > 20


@pytest.mark.slow
def test_a_report_value_equals_a_direct_simulate_result(reproduction):
    data = json.loads((reproduction / "results.json").read_text())
    run = next(
        r
        for r in data["runs"]
        if r["group"] == "named" and r["case"] == "paper-case1" and r["plant"] == "massive"
    )
    direct = cdpr.simulate(cdpr.load("paper-case1").override(run["overrides"]), "massive")
    # exact, across processes: each loads the kernels the session's warm-up
    # cached (conftest), so the compile state is part of the set-up
    assert run["summary"]["max_tracking_error"] == direct.max_tracking_error
    md = (reproduction / "report.md").read_text()
    assert f"{1e3 * direct.max_tracking_error:.2f}" in md
    # the fifth: a PID tuned by the paper's rule without feed-forward (ωn = 75 rad/s) loses
    # only 3 % on massive cables (measured directly), where the paper's controller's error
    # grows 17 times: the deterioration depends on the controller
    assert [f["verdict"] for f in data["findings"]] == ["agrees"] * 4 + ["partly"]


def test_the_implicit_findings_verdict_follows_the_growth_of_the_error():
    from cdpr.reproduce.findings import generality_verdict

    assert generality_verdict(16.0) == "agrees" and generality_verdict(1.0) == "agrees"
    assert generality_verdict(0.035) == "partly" and generality_verdict(0.99) == "partly"
    assert generality_verdict(0.0) == "differs" and generality_verdict(-0.2) == "differs"


def test_a_bandwidth_scan_whose_error_rises_is_explained():
    """The measured case-1 massive errors at ωn = 1, 1.5, 2 rad/s (629, 1297, 382 mm with
    197, 266, 756 clamped ticks); case 2 falling: only case 1 is explained."""
    from types import SimpleNamespace

    from cdpr.reproduce.report import _saturation_note

    measured = {1.0: (0.629, 197), 1.5: (1.297, 266), 2.0: (0.382, 756)}

    def summary(group, case, plant, **changes):
        wn = changes["controller.natural_frequency"]
        error, ticks = measured[wn] if case == "paper-case1" else (0.1 / wn, 0)
        return {"max_tracking_error": error, "infeasible_ticks": ticks}

    rep = SimpleNamespace(settings=SimpleNamespace(bandwidths=(1.0, 1.5, 2.0)), summary=summary)
    (note,) = _saturation_note(rep)
    assert "case 1: the massive error at ωn = 1.5 rad/s (1297 mm) exceeds" in note[1]
    assert "266 and 197 ticks" in note[1] and "case 2" not in note[1]
    measured[1.5] = (0.5, 0)
    assert _saturation_note(rep) == []


def test_fast_runs_coarser_scans_of_the_same_study(monkeypatch, tmp_path):
    """`cdpr reproduce --fast` (the session runs the full command) runs ``Settings.fast()``:
    fewer modes, a shorter hold, and each scan a part of the full one's."""
    from typer.testing import CliRunner

    import cdpr.reproduce
    from cdpr.cli import app

    class Planned(Exception):
        pass

    seen = []

    def planned(settings, workers, progress=None):
        seen.append(settings)
        raise Planned

    monkeypatch.setattr(cdpr.reproduce, "reproduce", planned)
    done = CliRunner().invoke(app, ["reproduce", "--fast", "--out", str(tmp_path)])
    assert isinstance(done.exception, Planned), done.output
    (fast,), full = seen, Settings()
    assert fast == Settings.fast() and fast.label == "fast"
    assert fast.modes < full.modes and fast.hold < full.hold
    for scan in ("bandwidths", "pid_bandwidths", "dampings", "mode_counts", "mismatches"):
        assert set(getattr(fast, scan)) < set(getattr(full, scan)), scan
