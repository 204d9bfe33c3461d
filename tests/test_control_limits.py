"""docs/control.md, "What limits the remaining error": every figure of the section computed by
the run it describes (case 1, ωn = 3 rad/s, massive cables, unless it says otherwise), formatted
with the digits the text gives it; the text must contain it, so the tolerance is half a unit of
the quoted last digit. The runs take about 2 s in all."""

from pathlib import Path

import numpy as np
import pytest
from helpers import flat_text

import cdpr
from cdpr.workspace.frequencies import natural_modes

CONTROL = Path(__file__).parents[1] / "docs" / "control.md"
BASE = cdpr.load("paper-case1").override({"controller.natural_frequency": 3.0})


def error_mm(kind: str, scenario=BASE, **changes) -> float:
    """The max tracking error [mm] of ``kind`` on massive cables ("__" stands for ".")."""
    changes = {k.replace("__", "."): v for k, v in changes.items()}
    overrides = {"controller.kind": kind, **changes}
    return 1e3 * cdpr.simulate(scenario.override(overrides), "massive").max_tracking_error


@pytest.fixture(scope="module")
def text():
    return flat_text(CONTROL)


def test_the_compensated_controllers_error_is_the_cables_dynamics(text):
    ticks = [error_mm("compensated", controller__sample_time=dt) for dt in (1e-3, 5e-4, 2.5e-4)]
    modes = [error_mm("compensated", massive__modes=m) for m in (4, 8, 16)]
    rho = BASE.cables.rhoA
    lighter = [error_mm("compensated", cables__rhoA=rho / k) for k in (2, 4)]
    assert (
        f"Its case-1 error ({ticks[0]:.2f} mm at ωn = 3) does not change with the controller "
        f"tick ({ticks[0]:.2f}, {ticks[1]:.2f}, {ticks[2]:.2f} mm at 1, 0.5, 0.25 ms) nor with "
        f"the plant's modes ({modes[0]:.2f}, {modes[1]:.2f}, {modes[2]:.2f} mm at m = 4, 8, 16)"
        in text
    )
    assert max(ticks + modes) - min(ticks + modes) < 0.01 * ticks[0]  # "does not change"
    assert (
        f"it falls with the cable mass faster than linearly ({lighter[0]:.2f} mm at ρA/2, "
        f"{lighter[1]:.2f} mm at ρA/4)" in text
    )
    assert lighter[0] < ticks[0] / 2 and lighter[1] < lighter[0] / 2
    assert f"adding the dynamics (`model-based`) leaves {error_mm('model-based'):.3f} mm" in text


def test_the_cables_lowest_modes_against_the_circles_turn_rate(text):
    """The lowest mode of each cable with the EE held (the sagging cable between fixed ends),
    at 41 poses along the run's path, against one turn of the circle at v_max."""
    path = cdpr.simulate(BASE, "massless").pose
    plant = cdpr.make_plant(BASE, "massive")
    lowest = np.array(
        [
            natural_modes(plant, plant.equilibrium(path[k])).cable_frequencies[:, 0]
            for k in np.linspace(0, len(path) - 1, 41).round().astype(int)
        ]
    )
    circle = BASE.trajectory
    turn = circle.v_max / (2 * np.pi * circle.radius)  # [Hz]
    low, high = lowest.min(), lowest.max()
    assert (
        f"The 20 m cables' lowest modes along the path ({low:.1f}–{high:.1f} Hz with the EE "
        f"held) are only {low / turn:.0f}–{high / turn:.0f} times faster than the circle's turn "
        f"rate ({turn:.2f} Hz at v_max: a turn in {1 / turn:.1f} s)" in text
    )


def test_the_model_based_controllers_error_is_its_tick_and_its_modes(text):
    ticks = [error_mm("model-based", controller__sample_time=dt) for dt in (1e-3, 5e-4, 2.5e-4)]
    modes = [error_mm("model-based", controller__model__modes=m) for m in (2, 4, 8)]
    assert (
        f"Its error falls with the tick, {ticks[0]:.3f}, {ticks[1]:.4f}, {ticks[2]:.4f} mm at "
        f"1, 0.5, 0.25 ms, and with its own modes up to the plant's ({modes[0]:.3f}, "
        f"{modes[1]:.3f}, {modes[2]:.3f} mm for 2, 4, 8 modes)" in text
    )
    assert ticks == sorted(ticks, reverse=True) and modes == sorted(modes, reverse=True)


def test_on_a_small_robot_the_model_based_error_is_its_held_command(text):
    """Scale 1/8 at the default gains (ωn = 10 rad/s)."""
    small = cdpr.load("paper-case1").override({"robot.scale": 0.125})
    half_tick = error_mm("model-based", small, controller__sample_time=5e-4)
    eight = error_mm("model-based", small, controller__model__modes=8)
    assert (
        f"the model-based controller's error there is its held command ({half_tick:.4f} mm at "
        f"a 0.5 ms tick; {eight:.4f} mm with 8 model modes at 1 ms)" in text
    )
