"""A short co-simulation loop with fmpy's FMU2Slave, as a master embedding CodEnd.fmu would
run it: instantiate, set parameters, initialise, step with changing inputs, read outputs,
save and restore the FMU state (also serialised), and retry a step that returned fmi2Discard.

    scripts/python-env.sh
    .venv/bin/python examples/cosim_loop.py [--fmu CodEnd.fmu]

The inputs mimic a trawl slowing down in a turn: the flow speed drops and yaws, the opening
narrows; a vessel/warp model would feed them and take drag.x/y/z back.
"""

import argparse
import math
import os
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave, fmi2LastSuccessfulTime

REPO = Path(__file__).resolve().parents[1]
DISCARD = 2


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmu", default=os.environ.get("CODEND_FMU", REPO / "CodEnd.fmu"), type=Path)
    args = parser.parse_args()

    md = read_model_description(str(args.fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=extract(str(args.fmu)),
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="codend",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    # A 40 × 20-mesh net of 0.125 m meshes: the paper's reach with 1601 knots.
    fmu.setInteger([vr["net.meshesAround"], vr["net.meshesAlong"]], [40, 20])
    fmu.setReal([vr["net.meshSide"]], [0.125])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()

    outputs = ["drag.x", "drag.y", "codend.x", "codend.y", "stretch.max"]

    def read():
        values = dict(zip(outputs, fmu.getReal([vr[n] for n in outputs])))
        values["iterations"] = fmu.getInteger([vr["solver.iterations"]])[0]
        return values

    def show(t, u, yaw, a, o):
        print(f"t = {t:4.1f} s  U = {u:4.2f} m/s  yaw = {yaw:4.1f}°  a = {a:4.2f} m | "
              f"drag = ({o['drag.x']:7.3f}, {o['drag.y']:6.3f}) N  codend = ({o['codend.x']:6.3f}, "
              f"{o['codend.y']:6.3f}) m  stretch {o['stretch.max']:.5f}  iterations {o['iterations']}")

    t, h = 0.0, 0.5
    saved = None
    for k in range(16):
        u = 1.5 - 0.05 * k
        yaw = 0.5 * k
        a = 0.8 - 0.01 * k
        fmu.setReal(
            [vr["flow.x"], vr["flow.y"], vr["opening.a"]],
            [u * math.cos(math.radians(yaw)), u * math.sin(math.radians(yaw)), a],
        )
        if k == 8:
            saved = fmu.getFMUstate()  # cheap: node positions, inputs, outputs
            saved_t, saved_inputs = t, (u, yaw, a)
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        show(t, u, yaw, a, read())
    fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)  # unchanged inputs
    t += h
    print(f"unchanged step: solver.iterations = {read()['iterations']}")

    # Go back to the state saved before step 8 and redo it: the same numbers.
    fmu.setFMUstate(saved)
    t = saved_t
    fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    t += h
    print("after restoring the state saved at t = %.1f s and redoing the step:" % saved_t)
    show(t, *saved_inputs, read())

    # The serialised form goes to a file or another process, and back.
    blob = fmu.serializeFMUstate(saved)
    restored = fmu.deSerializeFMUstate(blob)
    print(f"serialised state: {len(blob)} bytes")

    # A step the net cannot make (an opening beyond its reach N·l0/π = 1.59 m) returns
    # fmi2Discard; the master restores the state saved before it and goes on.
    before = fmu.getFMUstate()
    fmu.setReal([vr["opening.a"], vr["opening.b"]], [2.0, 2.0])
    try:
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    except FMICallException as e:
        assert e.status == DISCARD
        print(f"opening 2.0 m: discarded; last successful time {fmu.getRealStatus(fmi2LastSuccessfulTime)} s")
        fmu.setFMUstate(before)
        fmu.setReal([vr["opening.a"], vr["opening.b"]], [0.75, 0.75])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        show(t, *saved_inputs[:2], 0.75, read())

    for state in (saved, restored, before):
        fmu.freeFMUstate(state)
    fmu.terminate()
    fmu.freeInstance()


if __name__ == "__main__":
    main()
