"""Sweep the flow speed through CodEnd.fmu with fmpy and plot the drag on the opening and the
cod-end position against it (PNG).

    scripts/python-env.sh --examples        # fmpy, pytest, matplotlib in .venv
    .venv/bin/python examples/fmpy_sweep.py [--fmu CodEnd.fmu] [--out out/fmpy_sweep.png] [--small]

One instance does the whole sweep: each speed is a communication step, warm-started from the
previous equilibrium. Under the paper's dead loads the drag grows as U² exactly (0.03 N per
free knot at 1 m/s); the plot shows that parabola next to the FMU's values.
"""

import argparse
import os
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

REPO = Path(__file__).resolve().parents[1]


def sweep(fmu_path, speeds, parameters):
    md = read_model_description(str(fmu_path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipdir = extract(str(fmu_path))
    fmu = FMU2Slave(
        guid=md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="sweep",
    )
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    for name, value in parameters.items():
        if isinstance(value, int):
            fmu.setInteger([vr[name]], [value])
        else:
            fmu.setReal([vr[name]], [value])
    fmu.setReal([vr["flow.x"]], [speeds[0]])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()

    names = ["drag.x", "codend.x", "net.maxRadius", "solver.residual"]
    rows = []
    t = 0.0
    for u in speeds:
        fmu.setReal([vr["flow.x"]], [u])
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=1.0)
        t += 1.0
        values = fmu.getReal([vr[n] for n in names])
        iterations = fmu.getInteger([vr["solver.iterations"]])[0]
        rows.append([u, *values, iterations])
        print(f"U = {u:5.2f} m/s  drag.x = {values[0]:9.3f} N  codend.x = {values[1]:7.4f} m  "
              f"max radius = {values[2]:6.4f} m  iterations = {iterations}")
    fmu.terminate()
    fmu.freeInstance()
    return np.array(rows)


def plot(rows, out, title):
    import matplotlib

    matplotlib.use("Agg")  # no display needed
    import matplotlib.pyplot as plt

    u, drag, codend = rows[:, 0], rows[:, 1], rows[:, 2]
    i_ref = np.argmin(abs(u - 1.0))
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 4), constrained_layout=True)
    ax1.plot(u, drag, "o", label="CodEnd.fmu")
    fine = np.linspace(0, u.max(), 200)
    ax1.plot(fine, drag[i_ref] * (fine / u[i_ref]) ** 2, "-", label="drag(1 m/s) · U²")
    ax1.set_xlabel("flow speed U (m/s)")
    ax1.set_ylabel("drag.x (N)")
    ax1.set_title("Force on the opening")
    ax1.legend()
    ax1.grid(True, alpha=0.3)
    ax2.plot(u, codend, "o-")
    ax2.set_xlabel("flow speed U (m/s)")
    ax2.set_ylabel("codend.x (m)")
    ax2.set_title("Cod-end position behind the opening")
    ax2.grid(True, alpha=0.3)
    fig.suptitle(title)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--fmu", default=os.environ.get("CODEND_FMU", REPO / "CodEnd.fmu"), type=Path)
    parser.add_argument("--out", default=REPO / "out" / "fmpy_sweep.png", type=Path)
    parser.add_argument("--small", action="store_true", help="a 20 × 10-mesh net instead of the paper's")
    args = parser.parse_args()
    speeds = np.round(np.arange(0.25, 2.01, 0.125), 3)
    if args.small:
        parameters = {"net.meshesAround": 20, "net.meshesAlong": 10, "net.meshSide": 0.25}
        title = "20 × 10 meshes, l0 = 0.25 m, circular opening r = 0.8 m"
    else:
        parameters = {}
        title = "Paper cod-end: 100 × 52 meshes, l0 = 0.05 m, circular opening r = 0.8 m"
    rows = sweep(args.fmu, speeds, parameters)
    plot(rows, args.out, title)


if __name__ == "__main__":
    main()
