"""Stress sweeps of CodEnd.fmu through fmpy (issue 5): extreme flows, yawed and reversed flow,
openings up to and beyond the net's reach, flat and non-elliptic openings, soft to very stiff
twines, abrupt input changes, and a long run of 10,000 steps.

The contract every case checks (`check_converged`, `check_failure`, `stress_step`,
`stress_init`): a call ends either with fmi2OK, finite outputs, solver.converged true and
solver.iterations within the iteration cap, or with fmi2Discard / fmi2Error and a logged message
of that status naming the function; after a failed step, fmi2SetFMUstate with the state saved
before it gives back exactly the previous outputs, and a following reasonable step succeeds.
Where physics or the documented design decides the outcome (the paper's loads fix the opening
force; an opening beyond the reach is refused), the case says so and checks it.

Variables are looked up by name in the model description, never by value reference.

Nets: the small net of conftest.SMALL (20 x 10 meshes of 0.25 m, 401 knots) so that the file
runs in well under two minutes; CODEND_STRESS=long runs every case on the paper net (100 x 52
meshes of 0.05 m, 10,401 knots). Both reach N·l0/π = 1.59 m, so the opening cases are the same.
"""

import math
import os
import statistics
import time

import pytest
from fmpy.fmi1 import FMICallException

from conftest import SMALL, tolerances

OK, DISCARD, ERROR = 0, 2, 3
CATEGORY = {DISCARD: "logStatusDiscard", ERROR: "logStatusError"}

LONG = os.environ.get("CODEND_STRESS") == "long"
PAPER_NET = {"net.meshesAround": 100, "net.meshesAlong": 52, "net.meshSide": 0.05}
NET = PAPER_NET if LONG else SMALL
# What the cases measured to converge on the small net expect (2026-12-24); on the paper net
# (CODEND_STRESS=long) those outcomes were not measured with this expectation, so any clean end.
CONVERGES = "any" if LONG else "ok"
N = NET["net.meshesAround"]
M = NET["net.meshesAlong"]
L0 = NET["net.meshSide"]
REACH = N * L0 / math.pi  # m: the largest circle the net spans unstretched (1.59 m for both nets)

# The paper's dead loads, set explicitly so that a change of the defaults cannot move them.
DRAG_PER_KNOT = 0.03  # N at the reference speed
REFERENCE_SPEED = 1.0  # m/s
PAPER_K = (2777.0, -7884.0, 86618.0)  # N, the paper's twine law
BASE = {
    **NET,
    "loads.model": 1,
    "loads.dragPerKnot": DRAG_PER_KNOT,
    "loads.liftPerKnot": 0.016,
    "loads.referenceSpeed": REFERENCE_SPEED,
}


def key(name):
    return name.replace(".", "__")


def names(s, *causalities):
    return [v.name for v in s.md.modelVariables if v.causality in causalities]


def all_outputs(s):
    """Every output and calculated parameter, solver.solveTime included (a restored state
    brings back its report, so even the wall-clock time must come back bit for bit)."""
    return {n: s[n] for n in names(s, "output", "calculatedParameter")}


def attempt(s, call):
    """Runs one FMU call; returns its status and the messages it logged."""
    start = len(s.messages)
    try:
        call()
        status = OK
    except FMICallException as e:
        status = e.status
    return status, s.messages[start:]


def check_converged(s):
    """fmi2OK side of the contract: finite outputs, converged, within the iteration cap."""
    out = all_outputs(s)
    for name, value in out.items():
        if isinstance(value, float):
            assert math.isfinite(value), (name, value)
    assert out["solver.converged"]
    assert out["solver.residual"] <= s["solver.tolerance"]
    cap, substeps = s["solver.maxIterations"], out["solver.substeps"]
    # solver.iterations sums every solve of the step, failed continuation attempts included
    # (modelDescription.xml), and each solve is capped at solver.maxIterations.
    assert 0 <= out["solver.iterations"] <= cap * max(substeps, 1), out
    if substeps <= 1:
        assert out["solver.iterations"] <= cap, out
    return out


def check_failure(status, logged, function):
    """fmi2Discard / fmi2Error side of the contract: a message of that status names the call."""
    assert status in (DISCARD, ERROR), f"{function} returned {status}: {logged}"
    said = [m for st, cat, m in logged if st == status and cat == CATEGORY[status]]
    # A message names the function and says more than a few words after it.
    assert any(m.startswith(f"{function}: ") and len(m) > len(function) + 20 for m in said), logged
    return said[-1]


def check_opening_force(s, out, fixed_knots):
    """The paper's loads: drag D0 (|U|/U_ref)² along U on every free knot and a lift
    perpendicular to U, so the force on the opening along U is D0 (|U|/U_ref)² times the free
    knots, up to the free knots' residual forces at the equilibrium."""
    u = [s["flow.x"], s["flow.y"], s["flow.z"]]
    speed = math.sqrt(sum(c * c for c in u))
    n_free = out["net.nodes"] - fixed_knots
    drag = [out["drag.x"], out["drag.y"], out["drag.z"]]
    # n_free·residual: what the residuals can leave unbalanced; 1e-9 N: roundoff of the sums.
    bound = n_free * out["solver.residual"] + 1e-9
    if speed == 0:
        assert all(abs(f) <= bound for f in drag), drag  # no flow, no load
        return
    along = sum(f * c for f, c in zip(drag, u)) / speed
    expected = DRAG_PER_KNOT * (speed / REFERENCE_SPEED) ** 2 * n_free
    assert abs(along - expected) <= bound, (along, expected)


def stress_step(s, inputs, expect="any", fixed_knots=N):
    """One step from the current equilibrium to `inputs` under the contract. `expect`: "ok"
    (physics and design say the step must succeed), "discard" (the design refuses it), or
    "any". Returns the status and the step's message (None on success)."""
    saved = s.fmu.getFMUstate()
    before = all_outputs(s)
    before_inputs = {n: s[n] for n in names(s, "input")}
    s.set(**{key(n): v for n, v in inputs.items()})
    status, logged = attempt(s, s.step)
    message = None
    if status == OK:
        check_opening_force(s, check_converged(s), fixed_knots)
    else:
        message = check_failure(status, logged, "fmi2DoStep")
        # The previous equilibrium is kept, with finite outputs, and says it did not converge.
        kept = all_outputs(s)
        assert not kept["solver.converged"]
        assert all(math.isfinite(v) for v in kept.values() if isinstance(v, float)), kept
        s.fmu.setFMUstate(saved)
        assert all_outputs(s) == before, "the saved state gives back the previous outputs"
        assert {n: s[n] for n in before_inputs} == before_inputs, "and the previous inputs"
        # A reasonable step: 5 % more flow from the restored equilibrium.
        s.set(flow__x=before_inputs["flow.x"] * 1.05 + 0.05)
        again, logged = attempt(s, s.step)
        assert again == OK, logged
        check_opening_force(s, check_converged(s), fixed_knots)
    s.fmu.freeFMUstate(saved)
    if expect == "ok":
        assert status == OK, message
    elif expect == "discard":
        assert status == DISCARD
    return status, message


def start_value(s, name):
    v = s.vars[name]
    return {"Real": float, "Integer": int, "Boolean": lambda x: x == "true"}.get(v.type, str)(
        v.start
    )


def stress_init(slave, parameters, expect="any", fixed_knots=N):
    """fmi2ExitInitializationMode (a cold solve) at `parameters` (including the starting
    inputs) under the contract. After a failure the state saved in initialisation mode is
    restored (out of the Error state, parameters back), the changed parameters are set to the
    small net's or their start values, and the initialisation then succeeds. Returns the
    initialised slave, or None after a failure."""
    s = slave()
    s.fmu.setupExperiment(startTime=0.0)
    s.set(**{key(n): v for n, v in {**BASE, **parameters}.items()})
    s.fmu.enterInitializationMode()
    saved = s.fmu.getFMUstate()
    status, logged = attempt(s, s.fmu.exitInitializationMode)
    if expect == "ok":
        assert status == OK, logged
    elif expect == "error":
        assert status == ERROR, logged
    if status == OK:
        check_opening_force(s, check_converged(s), fixed_knots)
        s.fmu.freeFMUstate(saved)
        return s
    check_failure(status, logged, "fmi2ExitInitializationMode")
    status, logged = attempt(s, lambda: s.step())
    assert status == ERROR, "the Error state refuses a step"
    s.fmu.setFMUstate(saved)
    for name, value in parameters.items():
        assert s[name] == value, f"{name} comes back with the state"
    recovery = {n: BASE.get(n, start_value(s, n)) for n in parameters}
    s.set(**{key(n): v for n, v in recovery.items()})
    status, logged = attempt(s, s.fmu.exitInitializationMode)
    assert status == OK, logged
    check_opening_force(s, check_converged(s), N)
    s.fmu.freeFMUstate(saved)
    return None


# ---------------------------------------------------------------------------------------
# Flow: speed, yaw, reversal


SPEEDS = [0.0, 1e-3, 0.1, 1.0, 3.0, 5.0]  # m/s


@pytest.mark.parametrize("speed", SPEEDS)
def test_flow_speed_as_a_step(slave, speed):
    s = stress_init(slave, {}, expect="ok")
    stress_step(s, {"flow.x": speed}, expect="ok")


@pytest.mark.parametrize("speed", SPEEDS + [0.01, 0.05])
def test_flow_speed_from_a_cold_start(slave, speed):
    # The circle in axial flow has its axisymmetric equilibrium at every speed: its guess (by
    # continuation in the law's stiffness at low speed, where the loads are tiny) is it.
    s = stress_init(slave, {"flow.x": speed}, expect="ok")
    if speed > 0.0:
        assert s["solver.iterations"] == 0


YAWS = {
    # Unit speed in the x-y plane. Yawed flow swings the whole net round: a step turns it in
    # turns of at most 15° (5° beyond 75° off the axis) inside the step, a cold start through
    # the axial flow the same way; reversed flow is the mirror image of the axial equilibrium in
    # the opening's plane (0 iterations). Measured on the small net (2026-12-24): all converge
    # (the one step 0 → 90° had failed, fmi2Discard after 1,702 iterations, before the turns).
    "yaw-45": (math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0),
    "yaw-90": (0.0, 1.0, 0.0),
    "reversed": (-1.0, 0.0, 0.0),
}


@pytest.mark.parametrize("flow", YAWS.values(), ids=YAWS.keys())
def test_yawed_and_reversed_flow_as_a_step(slave, flow):
    s = stress_init(slave, {}, expect="ok")
    stress_step(s, dict(zip(["flow.x", "flow.y", "flow.z"], flow)), CONVERGES)


@pytest.mark.parametrize("flow", YAWS.values(), ids=YAWS.keys())
def test_yawed_and_reversed_flow_from_a_cold_start(slave, flow):
    stress_init(slave, dict(zip(["flow.x", "flow.y", "flow.z"], flow)), CONVERGES)


# ---------------------------------------------------------------------------------------
# Openings: size up to and beyond the reach, flat ellipse, rectangle, four knots

SHAPES = {1: "ellipse", 2: "rectangle", 3: "four-knots"}
# Largest opening a = b the net spans with unstretched twines (README, "The net convention"):
# a circle of circumference 2N·l0; a rectangle of perimeter 8a = 2N·l0; four knots a quarter
# turn (N/4 meshes, 2·(N/4)·l0 of twine) apart, a chord of a·√2.
REACHES = {1: REACH, 2: N * L0 / 4, 3: N * L0 / 2 / math.sqrt(2)}


def opening_cases():
    for shape in SHAPES:
        reach = REACHES[shape]
        for a in [0.05, 0.4, 1.2, 0.99 * reach, 1.01 * reach, 1.3 * reach]:
            # Beyond the reach the design refuses the opening (fmi2Discard, "cannot be reached");
            # within it every case converges (measured 2026-12-24) but the cold start of the
            # 0.05 m four-knot opening, which may fail.
            expect = "discard" if a > reach else CONVERGES
            yield pytest.param(shape, a, expect, id=f"{SHAPES[shape]}-{a:.3f}m")


@pytest.mark.parametrize("shape, a, expect", list(opening_cases()))
def test_opening_size_as_a_step(slave, shape, a, expect):
    fixed = 4 if shape == 3 else N
    s = stress_init(slave, {"opening.shape": shape}, expect="ok", fixed_knots=fixed)
    status, message = stress_step(s, {"opening.a": a, "opening.b": a}, expect, fixed)
    if expect == "discard":
        assert "cannot be reached" in message, message


@pytest.mark.parametrize("shape, a, expect", list(opening_cases()))
def test_opening_size_from_a_cold_start(slave, shape, a, expect):
    fixed = 4 if shape == 3 else N
    # The first equilibrium of an unreachable opening is an initialisation error.
    expect = "error" if expect == "discard" else expect
    if shape == 3 and a == 0.05:
        expect = "any"
    stress_init(slave, {"opening.shape": shape, "opening.a": a, "opening.b": a}, expect, fixed)


@pytest.mark.parametrize("a", [0.8, 1.2])
def test_flat_ellipse(slave, a):
    # b/a = 0.05: the opening is nearly a slit; many twines go slack.
    s = stress_init(slave, {}, expect="ok")
    stress_step(s, {"opening.a": a, "opening.b": 0.05 * a}, CONVERGES)
    stress_init(slave, {"opening.a": a, "opening.b": 0.05 * a}, CONVERGES)


# ---------------------------------------------------------------------------------------
# Twine stiffness

K1 = [10.0, 100.0, 1e3, 1e4, 1e5, 1e6, 1e7]  # N


@pytest.mark.parametrize("law", ["linear", "cubic"])
@pytest.mark.parametrize("k1", K1)
def test_twine_stiffness(slave, k1, law):
    # Cubic: the paper's law scaled to k1, so that it stays a valid (stiffening) law.
    scale = 0.0 if law == "linear" else k1 / PAPER_K[0]
    k = {"twine.k1": k1, "twine.k2": PAPER_K[1] * scale, "twine.k3": PAPER_K[2] * scale}
    s = stress_init(slave, k, CONVERGES)
    if s is not None:
        stress_step(s, {"flow.x": 1.5}, CONVERGES)


@pytest.mark.parametrize("k1", [10.0, 100.0])
def test_a_soft_k1_under_the_paper_k2_k3_is_refused_as_a_softening_law(slave, k1):
    # k1 + 2 k2 s + 3 k3 s² < 0 for some strain s when k2² > 3 k1 k3: no convex energy.
    assert PAPER_K[1] ** 2 > 3 * k1 * PAPER_K[2]
    s = slave()
    s.fmu.setupExperiment(startTime=0.0)
    s.set(**{key(n): v for n, v in BASE.items()}, twine__k1=k1)
    s.fmu.enterInitializationMode()
    status, logged = attempt(s, s.fmu.exitInitializationMode)
    assert "bad twine law" in check_failure(status, logged, "fmi2ExitInitializationMode")


@pytest.mark.parametrize("k1", [1e6, 1e7])
def test_a_circle_with_stiff_twines_reaches_its_equilibrium(slave, k1):
    # A circle in axial flow has an axisymmetric equilibrium for every k1 > 0 (the one-sector
    # problem the initial guess solves, by continuation in the law's stiffness where the law
    # is stiff for its load): the guess is the equilibrium, no Newton iteration is needed.
    s = stress_init(slave, {"twine.k1": k1, "twine.k2": 0.0, "twine.k3": 0.0}, expect="ok")
    assert s["solver.iterations"] == 0


# ---------------------------------------------------------------------------------------
# Abrupt input changes: the warm-started equilibrium equals a fresh instance's


PHYSICAL = ["codend.x", "codend.y", "codend.z", "drag.x", "drag.y", "drag.z", "stretch.max"]


def assert_same_equilibrium(a, b):
    """Two equilibria of the same net and inputs, each within its residual, agree to the
    bounds of conftest.tolerances (forces, stretches, positions)."""
    tol = tolerances(max(a["solver.residual"], b["solver.residual"]), N, M, L0)
    bound = {"codend": tol["position"], "drag": tol["force"], "stretch": tol["stretch"]}
    for name in PHYSICAL:
        assert abs(a[name] - b[name]) <= bound[name.split(".")[0]], (name, a[name], b[name])


@pytest.mark.parametrize(
    "start, change",
    [
        ({"flow.x": 0.5}, {"flow.x": 3.0}),
        ({"flow.x": 3.0}, {"flow.x": 0.5}),
        ({"opening.a": 0.8, "opening.b": 0.8}, {"opening.a": 0.3, "opening.b": 0.3}),
        ({"opening.a": 0.3, "opening.b": 0.3}, {"opening.a": 0.8, "opening.b": 0.8}),
    ],
    ids=["flow-0.5-to-3", "flow-3-to-0.5", "opening-0.8-to-0.3", "opening-0.3-to-0.8"],
)
def test_abrupt_change_between_steps(slave, start, change):
    s = stress_init(slave, start, expect="ok")
    stress_step(s, change, expect="ok")
    fresh = stress_init(slave, {**start, **change}, expect="ok")
    assert_same_equilibrium(all_outputs(s), all_outputs(fresh))


# ---------------------------------------------------------------------------------------
# A long run


def rss_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")


STEPS = 10_000


def test_ten_thousand_steps_do_not_drift_leak_or_slow_down(slave):
    s = stress_init(slave, {}, expect="ok")
    start = all_outputs(s)
    fmu, vr = s.fmu, {n: v.valueReference for n, v in s.vars.items()}
    inputs = [vr[n] for n in ["flow.x", "flow.y", "opening.a", "opening.b"]]
    reals = [vr[n] for n in ["codend.x", "drag.x", "solver.residual"]]
    converged = [vr["solver.converged"]]
    at_start = [1.0, 0.0, 0.8, 0.8]
    durations, memory = [], {}
    t = 0.0
    for k in range(1, STEPS + 1):
        # One slow period: flow 0.8-1.2 m/s with a little yaw, opening 0.7-0.9 m by 0.75-0.85 m;
        # the last step is exactly at the start inputs.
        phase = 2 * math.pi * k / STEPS
        values = [
            1.0 + 0.2 * math.sin(phase),
            0.02 * math.sin(2 * phase),
            0.8 + 0.1 * math.sin(phase),
            0.8 - 0.05 * math.sin(phase),
        ]
        fmu.setReal(inputs, at_start if k == STEPS else values)
        began = time.perf_counter()
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=0.01)
        durations.append(time.perf_counter() - began)
        t += 0.01
        assert fmu.getBoolean(converged)[0], f"step {k}: {s.last_message()}"
        assert all(math.isfinite(x) for x in fmu.getReal(reals)), f"step {k}"
        if k in (1000, STEPS):
            memory[k] = rss_bytes()
    s.time = t
    end = all_outputs(s)
    assert end["solver.converged"] and end["solver.residual"] <= s["solver.tolerance"]

    # No drift: back at the start inputs, the equilibrium of a fresh instance.
    fresh = stress_init(slave, {}, expect="ok")
    assert_same_equilibrium(end, all_outputs(fresh))
    assert_same_equilibrium(end, start)

    # No leak: after the first 1000 steps (allocator and caches warm), 9000 more steps may not
    # grow the process by 8 MiB: a leak of one knot array (401 knots · 24 B ≈ 10 kB) per step
    # would add 86 MiB, and one of 1 kB per step 8.6 MiB.
    grown = memory[STEPS] - memory[1000]
    assert grown < 8 * 2**20, f"RSS grew by {grown / 2**20:.1f} MiB over {STEPS - 1000} steps"

    # No slow-down: the inputs of the first and last 1000 steps are mirror images, so the work
    # is the same; the median drops the odd preempted step, and 3x leaves room for the two
    # shared cores of CI being busier at one end of the run (a drift check, not a speed test).
    # 0.1 ms: the jitter of Python's own per-call overhead, which a 0.5 ms step cannot hide.
    first, last = statistics.median(durations[:1000]), statistics.median(durations[-1000:])
    assert last <= 3 * first + 1e-4, f"median step {first * 1e3:.3f} ms -> {last * 1e3:.3f} ms"


# ---------------------------------------------------------------------------------------
# Budgets: memory and time (issue 16)


@pytest.mark.parametrize(
    "parameters, says",
    [
        # The paper net (10,401 knots) needs tens of MB: refused from its mesh counts.
        ({"solver.memoryLimit": 10}, "not enough memory: a net of 10401 knots and 20800 twines"),
        # No first equilibrium of the paper net fits in a microsecond, whatever the machine.
        ({"solver.maxSeconds": 1e-6}, "no equilibrium reached: the wall-clock time budget ran out"),
    ],
)
def test_the_memory_limit_and_the_time_budget_refuse_an_initialisation(slave, parameters, says):
    s = slave()
    s.fmu.setupExperiment(startTime=0.0)
    s.set(**{key(n): v for n, v in parameters.items()})
    s.fmu.enterInitializationMode()
    with pytest.raises(FMICallException) as e:
        s.fmu.exitInitializationMode()
    assert e.value.status == ERROR
    status, category, message = s.messages[-1]
    assert category == CATEGORY[ERROR] and message.startswith("fmi2ExitInitializationMode: ")
    assert says in message, message
    # Reset: the defaults build the same net.
    s.fmu.reset()
    s.initialize({})
    assert s["solver.converged"] and s["net.nodes"] == 10401
