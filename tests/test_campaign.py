"""A small hostile-input campaign in the suite (``tests/campaign.py``; the full one, 2025
cases, is reported in docs/reliability.md with the earlier ones): every surface, no
violation."""

import pytest
from campaign import SURFACES, _acts_on_a_terminal, _formula_cells, campaign, one_line_toml

import cdpr

PER_SURFACE = 6


@pytest.mark.slow
def test_hostile_input_on_every_surface_ends_in_an_exit_code_and_no_traceback():
    outcomes = campaign(PER_SURFACE, seed=17)
    assert outcomes.violations == []
    assert outcomes.total() == PER_SURFACE * len(SURFACES)
    for surface in SURFACES:  # each surface's generator reaches its refusals
        assert outcomes.counts[(surface, "exit 2")] >= 1, (surface, outcomes.counts)
    runs = sum(v for (_, kind), v in outcomes.counts.items() if kind == "exit 0")
    assert runs >= 5, outcomes.counts  # and some inputs are sound enough to run


@pytest.mark.parametrize("name", cdpr.builtin_names())
def test_the_campaigns_scenario_text_is_the_scenario_before_it_is_mutated(name):
    """Nested tables ([controller.model]) included: a mutation changes what it says it does."""
    scenario = cdpr.load(name).override({"controller.model.modes": 3})
    text = "\n".join(one_line_toml(scenario.to_dict())) + "\n"
    assert cdpr.scenario.from_toml(text) == scenario


def test_the_campaigns_user_text_checks_catch_what_they_look_for(tmp_path):
    """The invariants of the user-text surface flag raw escapes and formula cells (the code
    before issue 23 broke both: 16 of 40 cases)."""
    assert [c for c in "ok é α\n\t\x1b\x9b\u202e\u2066\ufeff" if _acts_on_a_terminal(c)] == [
        "\x1b",
        "\x9b",
        "\u202e",
        "\u2066",
        "\ufeff",
    ]
    table = tmp_path / "summary.csv"
    table.write_text('index,description,x\n0,=1+1,-1.5\n1,\'=1+1,-2\n2,@A1,+3\n3,"\tx",nan\n')
    assert _formula_cells(table) == ["=1+1", "@A1", "\tx"]
