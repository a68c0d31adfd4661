"""Figures of the simulated workcell (issue 9): ``shapegrasp bench sim``.

Prints, for the demo sponge (``sponge-heart``) and its selected grasp:

* one quasi-static increment (Newton to tolerance, contact included) on the default
  4 mm mesh: median wall time, node count, Newton iterations per increment, increments
  per millimetre of travel, and the split of one Newton iteration (scikit-fem's generic
  assembly against the P1 kernel, LU factorisation, GMRES reuse of the last LU);
* ``best_open_loop`` for the demo grasp: wall time and result;
* the time per increment on 4, 3 and 2 mm meshes (how the cost grows with the nodes).

Timings are wall-clock on whatever else the machine is running.
"""

from __future__ import annotations

import time

import numpy as np

from experiments.sim import Workcell
from experiments.sim.figure import demo_cell
from experiments.sim.material import assemble_skfem
from experiments.sim.openloop import best_open_loop

__all__ = ["run"]


def _squeeze(mesh_size: float, travel: float, step: float = 1.0) -> Workcell:
    cell = demo_cell(0.0, mesh_size=mesh_size)
    for _ in range(int(round(travel / step))):
        cell.hand.move(np.full(3, step))
    return cell


def _timeit(fn, repeat: int) -> float:
    samples = []
    for _ in range(repeat):
        tic = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - tic)
    return float(np.median(samples))


def run(quick: bool = False) -> None:
    """Print the workcell's figures.

    Parameters
    ----------
    quick : bool
        Shorter squeezes (8 mm instead of 20 mm; 4 mm for the mesh scaling) and a
        smaller open-loop search (directions with components 0 or 1, on a 6 mm mesh).
    """
    travel = 8.0 if quick else 20.0
    cell = _squeeze(4.0, travel)
    log = cell.solver.log
    ms = 1e3 * np.asarray(log.seconds)
    nodes = cell.mesh.nodes.shape[0]
    print(
        f"workcell increment  demo sponge, 4 mm mesh: {nodes} nodes, "
        f"{cell.mesh.triangles.shape[0]} triangles, {cell.mesh.boundary.size} boundary"
    )
    print(
        f"  squeeze {travel:g} mm in 1 mm moves: {log.increments} increments "
        f"({log.increments / log.travel:.2f} per mm), {log.cuts} cut"
    )
    print(
        f"  time per increment: median {np.median(ms):.1f} ms, "
        f"p90 {np.percentile(ms, 90):.1f} ms, max {ms.max():.1f} ms (target <= 50 ms)"
    )
    its = np.asarray(log.iterations)
    print(
        f"  Newton iterations per increment: median {np.median(its):.0f}, "
        f"mean {its.mean():.2f}, max {its.max()}"
    )
    print(
        f"  linear solves: {log.factorisations} LU factorisations, "
        f"{log.reused} GMRES solves on a reused LU; largest accepted contact-state "
        f"violation {log.accepted_violation:.3g} N"
    )
    # the split of one Newton iteration at the final state
    solver = cell.solver
    u = solver.u
    t_kernel = _timeit(lambda: solver.kernel.assemble(u), 15)
    t_skfem = _timeit(
        lambda: assemble_skfem(solver.mesh.nodes, solver.mesh.triangles, solver.foam, u), 5
    )
    _, K, _ = solver._residual(
        u,
        solver.centres,
        solver.anchors,
        (solver.contact.active, solver.contact.slip, solver.contact.direction),
        True,
    )
    import scipy.sparse.linalg as sla

    t_lu = _timeit(
        lambda: sla.splu(K.tocsc(), permc_spec="MMD_AT_PLUS_A", options={"SymmetricMode": True}),
        10,
    )
    print(
        f"  one tangent + forces: scikit-fem forms {1e3 * t_skfem:.1f} ms, "
        f"P1 kernel {1e3 * t_kernel:.1f} ms (cross-checked to 1e-10 in the tests); "
        f"LU {1e3 * t_lu:.1f} ms"
    )
    s = cell.state
    print(
        f"  final state: status {s.status}, normal forces {np.round(s.normal_force, 2)} N, "
        f"min area ratio {s.min_area_ratio:.3f}, penetration {s.penetration:.4f} mm"
    )

    task, grasp = cell.task, cell.grasp
    tic = time.perf_counter()
    if quick:
        result = best_open_loop(grasp, task, mesh_size=6.0, levels=(0.0, 1.0), max_evaluations=6)
    else:
        result = best_open_loop(grasp, task)
    elapsed = time.perf_counter() - tic
    print(
        f"best_open_loop  demo grasp{' (quick: 6 mm mesh, levels 0/1)' if quick else ''}: "
        f"{elapsed:.1f} s (target <= 30 s), travel {np.round(result.travel, 2)} mm, "
        f"error {result.initial_error:.2f} -> {result.error:.2f} mm "
        f"(reduction {result.reduction:.1%}), {result.simulations} simulations, "
        f"{result.evaluations} evaluated states"
    )

    print("scale  time per increment against the mesh")
    span = 4.0 if quick else 10.0
    for size in (4.0, 3.0, 2.0):
        c = _squeeze(size, span)
        lg = c.solver.log
        print(
            f"  {size:g} mm: {c.mesh.nodes.shape[0]:5d} nodes, median "
            f"{1e3 * np.median(lg.seconds):6.1f} ms per increment, "
            f"{np.mean(lg.iterations):.2f} Newton iterations, "
            f"{lg.increments / lg.travel:.2f} increments per mm"
        )


if __name__ == "__main__":
    run()
