"""The ``invpend sweep`` commands: ``sweep roa`` (the region of attraction, certified) and ``sweep grid`` (every
combination of varied names, each run summarised): parsed options in, results printed and written, exit status.
"""

from __future__ import annotations

import argparse

from invpend_mj.app.arguments import (
    PICK,
    check_outputs,
    estimator_options,
    given,
    picked,
    plant_ranges,
    text_stream,
    write_json_output,
)
from invpend_mj.app.progress import end_line
from invpend_mj.design import options
from invpend_mj.errors import InputError
from invpend_mj.inputs import checks


def sweep_roa(args: argparse.Namespace) -> int:
    from invpend_mj.analysis import roa_sweep
    from invpend_mj.analysis.backends import backend
    from invpend_mj.app.progress import stages
    from invpend_mj.design import laws
    from invpend_mj.model.upright import equilibrium_line

    check_outputs(args, "json", "png")
    pick = picked(args, PICK)
    with options.naming(given(args)):
        law = laws.design_law(args.model, args.controller, options.design_options(args.controller, given(args)), **pick)
    plants = roa_sweep.sweep_plants(args.model, args.limits, args.rate_limiter, **pick)
    checks.check_steps(
        next(iter(plants.values())).model.opt.timestep, args.duration_s, dt_given=False, finer=args.error_estimate
    )
    runner = backend(args.cluster, args.scheduler)
    try:
        result = roa_sweep.sweep(
            args.model,
            plants,
            law,
            resolution_deg=args.resolution_deg,
            duration=args.duration_s,
            map_points=args.map,
            map_case=args.map_case,
            exhaustive=args.exhaustive,
            plants_at=(lambda step: roa_sweep.sweep_plants(args.model, args.limits, args.rate_limiter, step, **pick))
            if args.error_estimate
            else None,
            backend=runner,
            progress=stages(args.model, quiet=args.quiet),
        )
    finally:
        runner.close()
    end_line()
    text, report = text_stream(args), result.to_json()
    print(equilibrium_line(result.equilibrium_offset_deg), file=text)
    for c, v in result.roa_deg.items():
        angle = "theta0" if result.links == 1 else "theta1(0), the other links straight,"
        cert = report["certificate"][c]
        proven = (
            f"; certified up to {cert['theta0_deg']:.3f} deg ({100 * cert['fraction_of_sampled']:.2g} %)"
            if "theta0_deg" in cert
            else f"; {cert['none']}"
        )
        converged = (
            f" (h -> 0: {result.converged_deg[c]:.4f}; error at the step {result.error_est_deg[c]:.2g} deg)"
            if result.converged_deg and result.error_est_deg
            else ""
        )
        print(f"{c}: brought back from {angle} up to {v:.3f} deg (at rest){converged}{proven}", file=text)
    if result.map is not None:
        print(
            f"map of {result.map_case}: {args.map} x {args.map}, {100 * result.map.ok.mean():.1f} % brought back",
            file=text,
        )
    write_json_output(args, report)
    if args.png:
        from invpend_mj.analysis.roa import CASE_LABELS
        from invpend_mj.io.files import write_atomic
        from invpend_mj.io.plots import roa_figure, save

        write_atomic(args.png, lambda tmp: save(roa_figure(report, CASE_LABELS), tmp))
        print(f"wrote {args.png}", file=text)
    return 0


def sweep_grid(args: argparse.Namespace) -> int:
    from pathlib import Path

    from invpend_mj.analysis import grid, grid_checkpoint, grid_points
    from invpend_mj.analysis.backends import backend
    from invpend_mj.sim.signals import parse_noise

    check_outputs(args, "out", "png")
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise InputError('sweep grid writes its table with pyarrow: pip install "invpend-mj[cluster]"') from None
    given_options = given(args)
    options.design_options(args.controller, given_options)  # a fixed option the design does not take: refused here
    definition = grid_points.Definition(
        model=args.model,
        controller=args.controller,
        given=given_options,
        nozzle=args.nozzle,
        limits=args.limits,
        initial={"theta0_deg": args.theta0_deg, "theta_dot0_degps": args.theta_dot0_degps, "x0_m": args.x0_m},
        duration=args.duration_s,
        noise=parse_noise(args.noise).std if args.noise else {},
        seed=args.seed,
        estimator=estimator_options(args),
        **picked(args, PICK),
    )
    from invpend_mj.model.plant import load_plant

    plant = load_plant(args.model, nozzle=args.nozzle, limits=args.limits, **picked(args, PICK))
    checks.check_on_plant(args, h=plant.model.opt.timestep, **plant_ranges(plant), duration=args.duration_s)
    valid = grid_points.valid_names(plant, definition)
    axes = tuple(grid_points.parse_vary(v, valid, plant) for v in args.vary)
    if len({a.name for a in axes}) < len(axes):
        raise InputError("--vary: each name once")
    grid_points.check_fixed(axes, args.given_options, args.q)
    grid_checkpoint.check_clear(Path(args.out), {"--png": args.png})
    if args.png and len(axes) > 2:
        raise InputError(f"--png: the figure shows one or two varied names, not {len(axes)}")
    from dataclasses import replace

    definition = replace(definition, axes=axes)
    runner = backend(args.cluster, args.scheduler)
    try:
        result = grid.sweep(definition, Path(args.out), backend=runner, resume=args.resume, quiet=args.quiet)
    finally:
        runner.close()
    columns = result.columns()
    stops = columns["stop"]
    counts = ", ".join(f"{stops.count(s)} {s}" for s in sorted(set(stops)))
    print(f"{len(stops)} points on {result.backend}: {counts}")
    print(f"wrote {args.out}")
    if args.png:
        from invpend_mj.io.files import write_atomic
        from invpend_mj.io.plots import grid_figure, save

        title = f"{args.controller} on {args.model}, {args.duration_s:g} s runs"
        figure = grid_figure(columns, [a.name for a in axes], title)
        write_atomic(args.png, lambda tmp: save(figure, tmp))
        print(f"wrote {args.png}")
    return 0
