"""fmi2GetDirectionalDerivative through fmpy (issue 11): the FMU's derivatives of its smooth
outputs with respect to its Real inputs against central differences of converged FMU solves
(the state saved at the equilibrium, restored, and stepped to p ± h·d), for dead loads,
Morison drag and the catch, axial and yawed flows, unit and random seeded directions; the
identities of the axisymmetric circle and of the dead-load drag; restored states; errors.

Every comparison's tolerance is derived from the solver's stopping rule (largest nodal residual
≤ solver.tolerance) and the step h; each says why it holds.
"""

import math

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import PAPER_K1, free_knots

FMI2_ERROR = 3
FMI2_DISCARD = 2

SMOOTH = [
    "codend.x", "codend.y", "codend.z", "drag.x", "drag.y", "drag.z", "stretch.max",
    "tension.max", "net.length", "net.maxRadius", "catch.frontRadius", "energy",
]
INPUTS = ["flow.x", "flow.y", "flow.z", "opening.a", "opening.b", "catch.blockedMeshes"]
# Outputs that are a maximum over twines or knots (net.length is the largest x): on a
# mirror-symmetric equilibrium two mirror twines or knots tie, and a direction that breaks
# the mirror has only one-sided derivatives there.
MAXIMA = {"stretch.max", "tension.max", "net.length", "net.maxRadius"}

# 20 meshes around, 10 along, 0.1 m meshes (reach 0.64 m, 381 free knots), solved to 1e-10 N
# so that differences of solves resolve the derivatives.
MESHES = (20, 10, 0.1)
TOLERANCE = 1e-10  # N
NET = {
    "net.meshesAround": MESHES[0], "net.meshesAlong": MESHES[1], "net.meshSide": MESHES[2],
    "solver.tolerance": TOLERANCE,
}
MORISON = {"loads.model": 3, "loads.normalCoefficient": 1.2, "loads.tangentialCoefficient": 0.1}
H = 1e-4  # step of the central differences (m/s, m, meshes)
# Central differences are off by h²/6·y''' : relative (h/p)² ≈ 1e-7 for inputs p ≳ 0.3
# (opening semi-axes, and the flow's speed, which sets its yaw scale), with a factor 100 for
# outputs whose third derivative is large beside their first.
TRUNCATION = 1e-5


def start(slave, loads, flow, a, b, blocked=0.0):
    s = slave(parameters={**NET, **loads, "opening.a": a, "opening.b": b,
                          "flow.x": flow[0], "flow.y": flow[1], "flow.z": flow[2],
                          "catch.blockedMeshes": blocked})
    assert s["solver.converged"] and s["solver.residual"] <= TOLERANCE
    return s


def refs(s, names):
    return [s.vars[n].valueReference for n in names]


def derivative(s, direction, unknowns=SMOOTH):
    """d unknowns along `direction` ({input name: component}), from the FMU."""
    return np.array(
        s.fmu.getDirectionalDerivative(refs(s, unknowns), refs(s, list(direction)), list(direction.values()))
    )


def central_difference(s, direction, h=H, outputs=SMOOTH):
    """(y(p + h d) − y(p − h d)) / 2h of the `outputs`, each side a converged FMU step from the
    saved equilibrium at p; the instance is left at p. Also the largest residual."""
    saved, t0 = s.fmu.getFMUstate(), s.time
    p = {k: s[k] for k in direction}
    sides, residual = [], 0.0
    for sign in (1.0, -1.0):
        s.fmu.setFMUstate(saved)
        s.time = t0
        s.fmu.setReal(refs(s, list(direction)), [p[k] + sign * h * d for k, d in direction.items()])
        s.step()
        assert s["solver.converged"], s.last_message()
        residual = max(residual, s["solver.residual"])
        sides.append(np.array([s[n] for n in outputs]))
    s.fmu.setFMUstate(saved)
    s.time = t0
    s.fmu.freeFMUstate(saved)
    return (sides[0] - sides[1]) / (2 * h), residual


def solve_noise(s, residual):
    """How far each smooth output of two equilibria of this net, each with largest nodal
    residual ≤ `residual`, can be apart (the numerator of a central difference's error)."""
    n_free = free_knots(*MESHES[:2])
    # The opening force is the total load minus the free knots' residuals (and a twine's
    # tension carries at most all of them); a roundoff floor for sums of 10^3 terms.
    force = 2 * n_free * residual + 1e-11
    stretch = force / PAPER_K1
    # Positions: a stretch error summed over the 2M twine rows, or the softest mode, the net
    # swinging as a string under tension drag.x along its length (stiffness drag/length).
    position = max(2 * MESHES[1] * MESHES[2] * stretch,
                   force * s["net.length"] / abs(s["drag.x"])) + 1e-13
    # Elastic energy Σ l0 W: each of the 4MN twines changes by T·δL ≤ tension.max·l0·δstretch.
    energy = 4 * MESHES[0] * MESHES[1] * s["tension.max"] * MESHES[2] * stretch + 1e-13
    kind = {"codend": position, "drag": force, "stretch": stretch, "tension": force,
            "net": position, "catch": position, "energy": energy}
    return np.array([kind[n.split(".")[0]] for n in SMOOTH])


def check_against_differences(s, direction, skip=(), label=""):
    exact = derivative(s, direction)
    fd, residual = central_difference(s, direction)
    bound = TRUNCATION * np.maximum(abs(exact), abs(fd)) + solve_noise(s, residual) / H
    for i, name in enumerate(SMOOTH):
        if name in skip:
            continue
        assert abs(exact[i] - fd[i]) <= bound[i], (
            f"{label}: d {name} along {direction}: {exact[i]:.9e} vs differences {fd[i]:.9e} "
            f"(bound {bound[i]:.2e})"
        )
    return exact


def unit(name):
    return {name: 1.0}


def random_directions(seed, names, count=2):
    rng = np.random.default_rng(seed)
    for _ in range(count):
        v = rng.normal(size=len(names))
        yield dict(zip(names, v / np.linalg.norm(v)))


# ---------------------------------------------------------------------------------------
# Against central differences of converged solves


@pytest.mark.parametrize(
    "label, loads, flow, a, b, blocked, columns",
    [
        ("paper, yawed", {}, (1.0, 0.08, 0.02), 0.4, 0.3, 0.0, INPUTS[:5]),
        ("Morison, yawed", MORISON, (1.0, 0.04, 0.03), 0.4, 0.35, 0.0, INPUTS[:5]),
        # Off the circle's symmetries: its rows of equal stretch would tie for the maximum.
        ("Morison + catch, yawed", MORISON, (1.0, 0.02, 0.015), 0.4, 0.37, 2.5,
         ["flow.x", "flow.y", "opening.a", "catch.blockedMeshes"]),
    ],
)
def test_derivatives_equal_central_differences_of_fmu_solves_in_yawed_flows(
    slave, label, loads, flow, a, b, blocked, columns
):
    """Yawed out of both mirror planes, no two twines tie for a maximum: every output."""
    s = start(slave, loads, flow, a, b, blocked)
    for name in columns:
        check_against_differences(s, unit(name), label=label)
    for direction in random_directions(11, columns):
        check_against_differences(s, direction, label=f"{label}, random")


@pytest.mark.parametrize(
    "label, loads, blocked",
    [("paper, axial", {}, 0.0), ("Morison, axial", MORISON, 0.0), ("Morison + catch, axial", MORISON, 2.5)],
)
def test_derivatives_equal_central_differences_of_fmu_solves_in_axial_flow(slave, label, loads, blocked):
    """Axial flow on an ellipse: mirror twines tie for the maxima, so those are compared only
    along directions that keep both mirrors (flow.x, the semi-axes, the catch)."""
    s = start(slave, loads, (1.0, 0.0, 0.0), 0.4, 0.3, blocked)
    columns = INPUTS[:5] + (["catch.blockedMeshes"] if blocked else [])
    for name in columns:
        skip = MAXIMA if name in ("flow.y", "flow.z") else ()
        check_against_differences(s, unit(name), skip=skip, label=label)
    for direction in random_directions(7, columns, count=1):
        check_against_differences(s, direction, skip=MAXIMA, label=f"{label}, random")


SHAPE = [f"profile.{q}[{k}]" for q in ("x", "radius", "openingAngle") for k in range(1, 11)] + [
    "catch.frontOpeningAngle"
]


@pytest.mark.parametrize(
    "label, loads, flow, blocked, columns",
    [
        ("paper, yawed", {}, (1.0, 0.08, 0.02), 0.0, INPUTS[:5]),
        ("Morison + catch, yawed", MORISON, (1.0, 0.02, 0.015), 2.5,
         ["flow.x", "flow.y", "opening.a", "catch.blockedMeshes"]),
    ],
)
def test_shape_outputs_derivatives_equal_central_differences(slave, label, loads, flow, blocked, columns):
    """profile.* (10 stations) and catch.frontOpeningAngle through the FMU, from the same kept
    tangents as the other outputs, against differences of converged FMU solves."""
    s = start(slave, loads, flow, 0.4, 0.37 if blocked else 0.3, blocked)
    for name in columns:
        exact = derivative(s, unit(name), SHAPE)
        fd, residual = central_difference(s, unit(name), outputs=SHAPE)
        # Positions move by the solves' error (solve_noise's position bound); an angle by that
        # over the shortest arm of a corner, a mesh side.
        position = solve_noise(s, residual)[SMOOTH.index("codend.x")]
        noise = np.array([position / MESHES[2] if "Angle" in n else position for n in SHAPE])
        bound = TRUNCATION * np.maximum(abs(exact), abs(fd)) + noise / H
        bad = [(n, e, f, b) for n, e, f, b in zip(SHAPE, exact, fd, bound) if abs(e - f) > b]
        assert not bad, f"{label}: d shape / d {name}: {bad}"
        # Not a vacuous check: the profile moves along every input.
        assert np.max(abs(exact[:30])) > 1e-3, exact


def test_a_combined_direction_is_the_sum_of_its_columns(slave):
    """fmi2GetDirectionalDerivative with several knowns is one tangent solve of the combined
    direction; linearity of the tangent makes it Σ_j dv_j · column_j, to the tangent's
    relative accuracy (1e-12 in the 2-norm of dx; 1e-9 leaves room for the outputs read
    through the stiff first twines)."""
    s = start(slave, MORISON, (1.0, 0.04, 0.03), 0.4, 0.35)
    names = INPUTS[:5]
    columns = np.array([derivative(s, unit(n)) for n in names]).T
    for direction in random_directions(3, names):
        combined = derivative(s, direction)
        summed = columns @ np.array([direction[n] for n in names])
        scale = abs(columns).sum(axis=1) + 1e-300
        assert np.all(abs(combined - summed) <= 1e-9 * scale), (combined, summed)


# ---------------------------------------------------------------------------------------
# Identities a wrong derivative cannot satisfy


def drag_jacobian(s):
    """d drag / d flow, rows drag.x/y/z, columns flow.x/y/z."""
    return np.array([derivative(s, unit(f), ["drag.x", "drag.y", "drag.z"]) for f in INPUTS[:3]]).T


@pytest.mark.parametrize("loads", [{}, MORISON], ids=["paper", "Morison"])
def test_the_axisymmetric_circle_under_axial_flow_has_symmetric_drag_derivatives(slave, loads):
    s = start(slave, loads, (1.0, 0.0, 0.0), 0.4, 0.4)
    m = drag_jacobian(s)
    # N = 20 knots around: a quarter turn (5 columns) maps the net, its circle and the axial
    # flow onto themselves with y → z, so the two sideways responses are equal; the mirror
    # planes y = 0 and z = 0 make the cross terms vanish. Up to the equilibrium's asymmetry
    # (residual 1e-10 N per knot against a drag response ~10 N/(m/s): relative 1e-8) and the
    # tangent's accuracy (1e-12): 1e-6 of the diagonal.
    scale = abs(m[1, 1])
    assert scale > 1.0
    assert abs(m[1, 1] - m[2, 2]) <= 1e-6 * scale, m
    for i, j in [(0, 1), (0, 2), (1, 0), (2, 0), (1, 2), (2, 1)]:
        assert abs(m[i, j]) <= 1e-6 * scale, (i, j, m)
    # The cod-end swings with the flow's direction alike in y and z.
    dy = derivative(s, unit("flow.y"), ["codend.y"])[0]
    dz = derivative(s, unit("flow.z"), ["codend.z"])[0]
    assert abs(dy - dz) <= 1e-6 * abs(dy), (dy, dz)


@pytest.mark.parametrize("speed", [0.8, 1.3])
def test_the_dead_load_drag_grows_as_the_square_of_the_speed(slave, speed):
    """Paper loads: every free knot carries D0 (U/U_ref)² along U/|U| and a lift whose sum
    over a ring of knots vanishes to first order in the flow's direction. So the drag is
    n D0 |U| U at axial flow: d drag.x/d flow.x = 2 drag.x/U, and sideways
    d drag.y/d flow.y = d drag.z/d flow.z = drag.x/U."""
    s = start(slave, {}, (speed, 0.0, 0.0), 0.4, 0.3)
    m = drag_jacobian(s)
    drag = s["drag.x"]
    # drag.x is the pull of the twines on the opening, the applied load to within the free
    # knots' residuals (381 · 1e-10 N); the derivative is exact to rounding (1e-12 relative).
    slack = free_knots(*MESHES[:2]) * s["solver.residual"] / speed + 1e-12 * abs(m[0, 0])
    assert abs(m[0, 0] - 2 * drag / speed) <= 2 * slack, (m[0, 0], 2 * drag / speed)
    assert abs(m[1, 1] - drag / speed) <= slack, (m[1, 1], drag / speed)
    assert abs(m[2, 2] - drag / speed) <= slack, (m[2, 2], drag / speed)


# ---------------------------------------------------------------------------------------
# Restored states


def all_columns(s, names=INPUTS):
    return [derivative(s, unit(n)).tolist() for n in names]


def test_a_restored_state_gives_the_same_derivatives_bit_for_bit(slave):
    s = start(slave, MORISON, (1.0, 0.04, 0.03), 0.4, 0.35, 1.5)
    s.step()
    saved = s.fmu.getFMUstate()
    at_saved = all_columns(s)
    blob = s.fmu.serializeFMUstate(saved)
    # Step on (the kept factorisation is then another equilibrium's), come back.
    s.set(flow__x=1.1, opening__a=0.38)
    s.step()
    assert all_columns(s) != at_saved
    s.fmu.setFMUstate(saved)
    s.time = 1.0
    assert all_columns(s) == at_saved
    # Serialised, and restored into a fresh instance that was never initialised.
    other = slave(name="other")
    state = other.fmu.deSerializeFMUstate(blob)
    other.fmu.setFMUstate(state)
    other.time = 1.0
    assert all_columns(other) == at_saved
    for st in (saved,):
        s.fmu.freeFMUstate(st)
    other.fmu.freeFMUstate(state)


def test_derivatives_in_initialization_mode_equal_those_after_it(slave, model_description, unzipdir):
    """In initialization mode the derivative call solves the first equilibrium itself; the
    same equilibrium after fmi2ExitInitializationMode gives the same derivatives exactly."""
    s = slave()
    s.fmu.setupExperiment(startTime=0.0)
    s.set(**{k.replace(".", "__"): v for k, v in NET.items()}, opening__a=0.4, opening__b=0.3)
    s.fmu.enterInitializationMode()
    during = all_columns(s, INPUTS[:5])
    s.fmu.exitInitializationMode()
    assert all_columns(s, INPUTS[:5]) == during


# ---------------------------------------------------------------------------------------
# Errors


def expect_error(s, call, says):
    with pytest.raises(FMICallException) as e:
        call()
    assert e.value.status == FMI2_ERROR
    status, category, message = s.messages[-1]
    assert status == FMI2_ERROR and category == "logStatusError", message
    assert message.startswith("fmi2GetDirectionalDerivative") and says in message, message


def test_no_derivative_before_an_equilibrium_exists(slave):
    s = slave()
    # Instantiated, not initialised: the call is out of order.
    expect_error(s, lambda: derivative(s, unit("flow.x")), "")
    # In initialization mode with an opening the net cannot reach: the call tries to solve
    # the first equilibrium, which fails, and says so.
    s.fmu.setupExperiment(startTime=0.0)
    s.set(**{k.replace(".", "__"): v for k, v in NET.items()}, opening__a=1.0, opening__b=1.0)
    s.fmu.enterInitializationMode()
    expect_error(s, lambda: derivative(s, unit("flow.x")), "equilibrium")


def test_no_derivative_after_a_discarded_step_until_a_state_is_restored(slave):
    s = start(slave, {}, (1.0, 0.0, 0.0), 0.4, 0.3)
    s.step()
    saved = s.fmu.getFMUstate()
    before = all_columns(s, INPUTS[:5])
    s.set(flow__x=1e300)  # finite, so accepted; its loads overflow the solver
    with pytest.raises(FMICallException) as e:
        s.step()
    assert e.value.status == FMI2_DISCARD
    expect_error(s, lambda: derivative(s, unit("flow.x")), "discarded")
    s.fmu.setFMUstate(saved)
    s.time = 1.0
    assert all_columns(s, INPUTS[:5]) == before
    s.fmu.freeFMUstate(saved)


def test_bookkeeping_outputs_and_parameters_are_refused(slave):
    s = start(slave, {}, (1.0, 0.0, 0.0), 0.4, 0.3)
    expect_error(s, lambda: derivative(s, unit("flow.x"), ["solver.residual"]), "solver.residual")
    expect_error(s, lambda: derivative(s, unit("twine.k1")), "twine.k1")
    expect_error(s, lambda: derivative(s, unit("flow.x"), ["flow.y"]), "flow.y")
    expect_error(s, lambda: derivative(s, {"flow.x": math.nan}), "finite")
    # The instance goes on.
    assert np.all(np.isfinite(derivative(s, unit("flow.x"))))
