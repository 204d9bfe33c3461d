"""Random mutations of valid scenario files through `cdpr validate` and `cdpr run`: every case
ends in a valid run or a one-line error naming the field; never a traceback, a hang or a NaN."""

import copy
import math
import re
import tempfile
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

import cdpr
from cdpr.cli import app

BASES = [cdpr.load(name).to_dict() for name in cdpr.builtin_names()]
RUNNER = CliRunner()
OUTCOMES: Counter = Counter()

VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**15), 10**15),
    st.sampled_from([0, 0.0, -1.0, 1e-300, 1e300, -1e300]),
    st.text(max_size=6),
    st.booleans(),
    st.lists(st.floats(-1e3, 1e3), max_size=4),
    st.lists(st.lists(st.floats(-60, 60), min_size=1, max_size=3), max_size=6),
    st.builds(lambda: {"x": 1}),  # a fresh dict each time: mutations may change it
)


def leaves(data):
    """(section, key) of every value; section None for top-level keys."""
    out = [(None, k) for k, v in data.items() if not isinstance(v, dict)]
    out += [(s, k) for s, table in data.items() if isinstance(table, dict) for k in table]
    return out


def mutate(draw, data):
    kind = draw(
        st.sampled_from(
            [
                "value",
                "value",
                "remove",
                "unknown",
                "scale",
                "swap_limits",
                "collinear",
                "coincident",
                "crossing",
                "big_ee",
                "outside",
                "drop_anchor",
                "many_cables",
                "huge_modes",
                "section_scalar",
                "perturb",
                "perturb",
                "perturb",
                "extreme",
            ]
        )
    )
    section, key = draw(st.sampled_from(leaves(data)))
    table = data if section is None else data[section]
    robot = data.get("robot") if isinstance(data.get("robot"), dict) else None
    if kind == "value":
        table[key] = draw(VALUES)
    elif kind == "remove":
        table.pop(key, None)
    elif kind == "unknown":
        table[draw(st.sampled_from(["zzz", "Mass", "radius_m"]))] = draw(VALUES)
    elif kind == "scale" and isinstance(table.get(key), int | float):
        table[key] = table[key] * draw(st.sampled_from([-1.0, 0.0, 1e-9, 1e9, 1e20, -1e20]))
    elif kind == "swap_limits" and isinstance(data.get("cables"), dict):
        c = data["cables"]
        c["f_min"], c["f_max"] = c.get("f_max"), c.get("f_min")
    elif robot and isinstance(robot.get("anchors"), list) and robot["anchors"]:
        anchors, attachments = robot["anchors"], robot.get("attachments")
        if not isinstance(attachments, list):  # an earlier mutation replaced it
            attachments = []
        if kind == "collinear":
            robot["anchors"] = [[float(i), 0.0] for i in range(len(anchors))]
        elif kind == "coincident" and len(anchors) > 1:
            anchors[1] = list(anchors[0])
        elif kind == "crossing" and len(attachments) > 2:
            attachments[0], attachments[2] = attachments[2], attachments[0]
        elif kind == "big_ee" and all(isinstance(p, list) for p in attachments):
            robot["attachments"] = [[50 * v for v in p] for p in attachments]
        elif kind == "outside" and isinstance(data.get("trajectory"), dict):
            data["trajectory"]["center"] = [500.0, 5.0]
        elif kind == "drop_anchor":
            anchors.pop()
        elif kind == "many_cables":
            n = draw(st.integers(3, 70))
            angle = np.linspace(0, 2 * np.pi, n, endpoint=False) + 0.1
            robot["anchors"] = [[20 + 19 * np.cos(a), 5 + 4.9 * np.sin(a)] for a in angle]
            robot["attachments"] = [[0.2 * np.cos(a), 0.2 * np.sin(a)] for a in angle]
    if (
        kind == "perturb"
        and isinstance(table.get(key), int | float)
        and not isinstance(table.get(key), bool)
    ):
        factor = draw(st.floats(0.3, 3.0))
        table[key] = type(table[key])(table[key] * factor) if table[key] else factor
    if kind == "extreme":
        section, key, value = draw(
            st.sampled_from(
                [
                    ("robot", "mass", 1e-3),
                    ("robot", "inertia", 1e-4),
                    ("cables", "damping", 100.0),
                    ("cables", "f_min", 0.0),
                    ("cables", "rhoA", 10.0),
                    ("cables", "EA", 1e3),
                    ("massive", "modes", 1),
                    ("massive", "tension_only", False),
                    ("controller", "natural_frequency", 500.0),
                    ("controller", "infeasible", "error"),
                    ("simulation", "substeps", 1),
                    ("trajectory", "v_max", 100.0),
                    ("robot", "scale", 0.05),
                    ("robot", "scale", 20.0),
                    ("simulation", "gravity", 0.0),
                ]
            )
        )
        if isinstance(data.get(section), dict):
            data[section][key] = value
    if kind == "huge_modes" and isinstance(data.get("massive"), dict):
        data["massive"]["modes"] = draw(st.sampled_from([32, 64, 65, 10**6]))
    if kind == "section_scalar":
        data[draw(st.sampled_from(["robot", "cables", "massive", "controller"]))] = 3


FIELD_ERROR = re.compile(r"^error: (?P<field>[\w./\[\]-]+)( = .+)?: .+")


def one_line_error(result, fragments=()):
    """Bad input (no fragments): one line 'error: FIELD[ = VALUE]: WHAT IS ALLOWED' a problem
    (a scenario's are all reported at once, each mutation may make one).
    A failed simulation: after the run's findings and events, one 'error: ...' line with one
    of the fragments (time or start), then only its explanation ('  why: …', '  (partial …')."""
    lines = result.stderr.strip().splitlines()
    if not fragments:
        assert lines and all(FIELD_ERROR.match(line) for line in lines), result.stderr
        return
    errors = [k for k, line in enumerate(lines) if line.startswith("error: ")]
    assert len(errors) == 1, result.stderr
    assert any(f in lines[errors[0]] for f in fragments), lines[errors[0]]
    assert all(line.startswith("  ") for line in lines[errors[0] + 1 :]), result.stderr


EXAMPLES = 300
SHARDS = 3  # the campaign in seeded shards of EXAMPLES / SHARDS, so that pytest-xdist spreads it


def one_mutated_scenario(data):
    scenario = copy.deepcopy(data.draw(st.sampled_from(BASES)))
    for _ in range(data.draw(st.integers(1, 3))):
        mutate(data.draw, scenario)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "s.toml"
        try:
            path.write_text(tomli_w.dumps(scenario))
        except (TypeError, UnicodeEncodeError):
            path.write_text("[robot\n")  # an unwritable mutation stands for malformed TOML
        checked = RUNNER.invoke(app, ["validate", str(path)])
        assert checked.exit_code in (0, 2), checked.exception
        if checked.exit_code == 2:
            one_line_error(checked)
            OUTCOMES["rejected by validate"] += 1
            return
        plant = data.draw(st.sampled_from(["massless", "massive"]))
        ran = RUNNER.invoke(
            app,
            [
                "run",
                str(path),
                "--plant",
                plant,
                "--duration",
                "0.02",
                "--no-figures",
                "--out",
                tmp,
            ],
        )
        # validated above, and every plant simulates every robot: it runs or fails (3)
        assert ran.exit_code in (0, 3), (ran.exit_code, ran.stderr, ran.exception)
        result = cdpr.Result.load(Path(tmp) / f"{plant}.nc")
        if ran.exit_code == 3:
            one_line_error(ran, ("t = ", "cannot start"))
            assert result.status == "failed"
            OUTCOMES[f"simulation failed ({plant})"] += 1
            OUTCOMES["why: " + ran.stderr.split(":")[-1].strip()[:60]] += 1
            return
        assert result.status == "ok" and np.isfinite(result.pose).all()
        assert np.isfinite(result.tensions_end).all()
        assert math.isfinite(result.max_tracking_error)
        OUTCOMES[f"ran ({plant})"] += 1


def campaign(shard: int):
    """The shard's examples, each from its own seed: the same examples on every run."""
    return seed(shard)(
        settings(
            max_examples=EXAMPLES // SHARDS,
            deadline=None,
            database=None,
            suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
        )(given(st.data())(one_mutated_scenario))
    )


@pytest.mark.slow
@pytest.mark.parametrize("shard", range(SHARDS))
def test_random_scenario_mutations_end_in_a_run_or_a_one_line_error(shard):
    """Every example ends in one of the outcomes, and each shard exercises all of them: most
    mutations are rejected by validate, some run on each plant (an earlier campaign of 3000
    examples: 88 % rejected, 7 % massless runs, 4 % massive runs, 1 % failed runs)."""
    OUTCOMES.clear()
    campaign(shard)()
    counts = {k: v for k, v in OUTCOMES.items() if not k.startswith("why: ")}
    total = sum(counts.values())
    assert total >= EXAMPLES // SHARDS, counts
    assert counts.get("rejected by validate", 0) >= 0.4 * total, counts
    assert counts.get("ran (massless)", 0) >= 1, counts
    assert counts.get("ran (massive)", 0) >= 1, counts
