"""Loads that follow the net through the FMU (issue 6): Morison drag (loads.model 3) and the
catch (input catch.blockedMeshes, parameters catch.pressureCoefficient, water.density), against
cold library solves of the same scenes and against physics."""

import math

import pytest
from fmpy.fmi1 import FMICallException

from conftest import free_knots, tolerances

# 20 meshes around, 10 along, 0.1 m: reach 0.64 m, 401 knots.
NET = {"net.meshesAround": 20, "net.meshesAlong": 10, "net.meshSide": 0.1}
MORISON = {"loads.model": 3, "loads.normalCoefficient": 1.2, "loads.tangentialCoefficient": 0.1}


def library_scene(flow, a, b, blocked, loads="morison"):
    """The same scene for `codend solve` (format at the top of src/scene/config.rs)."""
    scene = {
        "net": {"meshes_around": 20, "meshes_along": 10, "mesh_side": 0.1},
        "opening": {"shape": "ellipse", "a": a, "b": b},
        "flow": list(flow),
        "catch": {"blocked_meshes": blocked, "pressure_coefficient": 1.4, "water_density": 1025},
    }
    if loads == "morison":
        scene["loads"] = {
            "model": "morison",
            "water_density": 1025,
            "twine_diameter": 0.004,
            "normal_coefficient": 1.2,
            "tangential_coefficient": 0.1,
        }
    return scene


def compare(out, library):
    # Both stop at residual ≤ solver.tolerance: the bounds of conftest.tolerances.
    tol = tolerances(max(out["solver.residual"], library["residual"]), 20, 10, 0.1)
    for k, name in enumerate("xyz"):
        assert abs(out[f"codend.{name}"] - library["codend"][k]) <= tol["position"]
        assert abs(out[f"drag.{name}"] - library["opening_force"][k]) <= tol["force"]
    assert abs(out["stretch.max"] - library["max_stretch"]) <= tol["stretch"]


def test_morison_and_catch_steps_equal_cold_library_solves(slave, tmp_path):
    from conftest import cli_solve

    s = slave(parameters={**NET, **MORISON, "opening.a": 0.4, "opening.b": 0.3})
    out = s.outputs()
    assert out["solver.converged"]
    assert s["catch.frontRadius"] == 0.0
    compare(out, cli_solve(library_scene((1, 0, 0), 0.4, 0.3, 0), tmp_path))
    drag_without_catch = out["drag.x"]
    for speed, blocked in [(1.0, 3.0), (1.2, 3.0), (1.2, 4.5)]:
        s.set(flow__x=speed, catch__blockedMeshes=blocked)
        s.step(0.5)
        out = s.outputs()
        assert out["solver.converged"]
        assert s["solver.loadUpdates"] > 0, "loads that follow the net are re-evaluated"
        radius = s["catch.frontRadius"]
        assert 0.0 < radius < 0.4
        library = cli_solve(library_scene((speed, 0, 0), 0.4, 0.3, blocked), tmp_path)
        compare(out, library)
        assert abs(radius - library["catch_front_radius"]) <= 1e-6
    # The catch adds its drag (its exact size is the next test's).
    s.set(flow__x=1.0, catch__blockedMeshes=3.0)
    s.step(0.5)
    assert s["drag.x"] > drag_without_catch


def test_catch_drag_is_the_pressure_on_the_front_circle(slave):
    # No flow loads (paper model with zero drag and lift): the whole drag is the catch's,
    # p·(front polygon area) exactly, p π r² up to the N-gon factor sin(2π/N)/(2π/N).
    s = slave(
        parameters={
            **NET,
            "opening.a": 0.4,
            "opening.b": 0.4,
            "loads.dragPerKnot": 0.0,
            "loads.liftPerKnot": 0.0,
            "catch.blockedMeshes": 4.0,
        }
    )
    assert s["solver.converged"]
    p = 0.5 * 1025 * 1.4 * 1.0**2
    r = s["catch.frontRadius"]
    n = 20
    polygon_factor = math.sin(2 * math.pi / n) / (2 * math.pi / n)
    # The free knots' residuals (≤ 1e-6 N each) bound the balance of the opening force; by
    # symmetry the sideways components vanish at the exact equilibrium, so the same bound
    # holds for them (the solve is symmetric only up to its stopping rule).
    balance = free_knots(20, 10) * 1e-6
    assert abs(s["drag.x"] - p * math.pi * r**2 * polygon_factor) <= balance
    assert abs(s["drag.y"]) <= balance and abs(s["drag.z"]) <= balance


def test_bad_catch_input_is_an_error_and_the_state_is_kept(slave):
    s = slave(parameters={**NET, **MORISON, "opening.a": 0.4, "opening.b": 0.4, "catch.blockedMeshes": 2.0})
    good = s.outputs()
    state = s.fmu.getFMUstate()
    # Negative: refused by the setter (min = 0 in the model description).
    with pytest.raises(FMICallException):
        s.set(catch__blockedMeshes=-1.0)
    assert "catch.blockedMeshes" in s.last_message()
    # More than the net's 10 meshes: the step cannot be taken.
    s.set(catch__blockedMeshes=10.5)
    with pytest.raises(FMICallException):
        s.step(0.5)
    assert "blocked meshes" in s.last_message()
    s.fmu.setFMUstate(state)
    assert s.outputs() == good
    s.set(catch__blockedMeshes=2.5)
    s.step(0.5)
    assert s["solver.converged"]
    s.fmu.freeFMUstate(state)
