"""The cod-ends people build, through the FMU (issue 14): net.meshType (diamond, T90, square),
net.knotSide, twine.openingStiffness and the profile.* outputs, against cold library solves of
the same scenes (`codend solve --json`) and against the counts the README's net convention
gives. What is checked here is the FMU's wiring — every parameter reaches the scene, every
output reads the right quantity; the families' physics (force balance, symmetry, refinement)
is tested in tests/mesh_families.rs and tests/bending.rs."""

import pytest

from conftest import cli_solve, tolerances

N, M, L0 = 20, 10, 0.1  # meshes around and along, mesh side (m): reach 0.64 m
KNOT_SIDE = 0.01  # m, the T90 knot bar
MESH_TYPES = {1: "diamond", 2: "t90", 3: "square"}
# Openings within each net's reach (a square net's first row spans N l0 = 2 m around, less than
# the diamond's). Both sides solve with the default settings: the cold T90 ellipse goes through
# the circle first (15 Newton iterations; 256 from the guess on the ellipse, over the default
# cap of 200, before that route; issue 14).
OPENINGS = {"diamond": (0.4, 0.3), "t90": (0.4, 0.3), "square": (0.3, 0.25)}


def node_count(mesh):
    """Knots of a generated net (README, The net convention): 2M rows of N knots plus the
    cod-end node (diamond), 2M rows of N bars of two knots plus it (T90), M rows of N (square)."""
    return {"diamond": 2 * M * N + 1, "t90": 4 * M * N + 1, "square": M * N + 1}[mesh]


def fmu_parameters(mesh_type, opening_stiffness=0.0, stations=10, opening=None):
    a, b = opening or OPENINGS[MESH_TYPES[mesh_type]]
    return {
        "net.meshesAround": N,
        "net.meshesAlong": M,
        "net.meshSide": L0,
        "net.meshType": mesh_type,
        "net.knotSide": KNOT_SIDE,
        "twine.openingStiffness": opening_stiffness,
        "profile.stations": stations,
        "opening.a": a,
        "opening.b": b,
    }


def library_scene(mesh, opening_stiffness=0.0, opening=None):
    net = {"mesh": mesh, "meshes_around": N, "meshes_along": M, "mesh_side": L0}
    if mesh == "t90":
        net["knot_side"] = KNOT_SIDE
    a, b = opening or OPENINGS[mesh]
    return {
        "net": net,
        "opening": {"shape": "ellipse", "a": a, "b": b},
        "law": {"k": [2777.0, -7884.0, 86618.0], "opening_stiffness": opening_stiffness},
        "flow": [1.0, 0.0, 0.0],
    }


def station_rows(rows, stations):
    """Station s = 1..S at row round((s-1)(R-1)/(S-1)) (the profile.stations description)."""
    if stations == 1:
        return [0]
    return [round(s * (rows - 1) / (stations - 1)) for s in range(stations)]


def assert_same_equilibrium(s, library, mesh, stations):
    out = s.outputs()
    assert out["solver.converged"]
    # Both stop at residual <= solver.tolerance: the bounds of conftest.tolerances.
    tol = tolerances(max(out["solver.residual"], library["residual"]), N, M, L0)
    for k, name in enumerate("xyz"):
        assert abs(out[f"codend.{name}"] - library["codend"][k]) <= tol["position"]
        assert abs(out[f"drag.{name}"] - library["opening_force"][k]) <= tol["force"]
    assert abs(out["stretch.max"] - library["max_stretch"]) <= tol["stretch"]
    assert s["net.nodes"] == library["nodes"] == node_count(mesh)
    assert s["net.twines"] == library["twines"]
    profile = library["profile"]
    rows = len(profile["x"])
    for station, row in enumerate(station_rows(rows, stations), start=1):
        assert abs(s[f"profile.x[{station}]"] - profile["x"][row]) <= tol["position"]
        assert abs(s[f"profile.radius[{station}]"] - profile["radius"][row]) <= tol["position"]
        # An angle read from positions within tol["position"] over twines of length ~l0.
        angle_tol = 4 * tol["position"] / L0
        assert abs(s[f"profile.openingAngle[{station}]"] - profile["opening_angle"][row]) <= angle_tol
    for station in range(stations + 1, 11):
        # Stations beyond profile.stations read 0 (the description).
        assert s[f"profile.x[{station}]"] == 0.0
        assert s[f"profile.radius[{station}]"] == 0.0


@pytest.mark.parametrize("mesh_type", MESH_TYPES.keys(), ids=MESH_TYPES.values())
def test_each_mesh_type_equals_the_library_solve_of_the_same_scene(slave, tmp_path, mesh_type):
    mesh = MESH_TYPES[mesh_type]
    s = slave(parameters=fmu_parameters(mesh_type))
    assert_same_equilibrium(s, cli_solve(library_scene(mesh), tmp_path), mesh, 10)


def test_opening_stiffness_reaches_the_scene_and_opens_the_meshes(slave, tmp_path):
    # On the circle, whose sector guess takes the stiffness in (0 iterations). With an ellipse
    # the full solve is slow or fails: 357 iterations at 0.01 N.m/rad on 0.4 x 0.3, no
    # convergence in 400 at 0.05 (measured, `codend solve`; issue 14).
    stiffness = 0.01  # N.m/rad: a third of the drag moment of a mesh (0.03 N x 0.1 m)
    circle = (0.4, 0.4)
    s = slave(parameters=fmu_parameters(1, stiffness, stations=4, opening=circle))
    library = cli_solve(library_scene("diamond", stiffness, opening=circle), tmp_path)
    assert_same_equilibrium(s, library, "diamond", 4)
    free = slave(parameters=fmu_parameters(1, stations=4, opening=circle), name="free")
    # Corners held towards 90 degrees resist the flow's closing of the meshes: behind the
    # opening the stiff net's meshes are more open than the free net's (station 2 is knot
    # row 6 of 20: measured 1.35 rad against 0.92).
    station = 2
    assert s[f"profile.openingAngle[{station}]"] > free[f"profile.openingAngle[{station}]"] + 0.1
