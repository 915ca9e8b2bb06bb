"""The ``invpend`` command line: ``main(argv) -> exit status`` (docs/cli.md).

Exit status: 0 success, 2 bad input (one line on stderr, no traceback), 1 anything else.
"""

from __future__ import annotations

import argparse
import logging
import math
import os
import sys
import warnings

# matplotlib's notes (a cache folder it made elsewhere because HOME is not writable) are not ours to
# print; python-control imports matplotlib, so this comes before the imports below
logging.getLogger("matplotlib").setLevel(logging.ERROR)

from . import inputs, interrupts, options  # noqa: E402
from .arguments import PICK, SWITCHES, build_parser, check_outputs, given, picked  # noqa: E402
from .errors import InputError  # noqa: E402
from .files import STDOUT, write_json  # noqa: E402
from .progress import end_line  # noqa: E402


def _cmd_models(args: argparse.Namespace) -> int:
    from .documents import MODELS  # the table alone: no MJCF policy, nothing compiled

    width = max(map(len, MODELS))
    for name, line in MODELS.items():
        print(f"{name:<{width}}  {line}")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from . import validate

    check_outputs(args, "json")
    report = validate.report(args.model, slider=args.slider, hinge=args.hinge)
    print(validate.format_report(report), file=_text(args))
    _write_json(args, report.to_json())
    return 0


def _text(args: argparse.Namespace):
    """Return where a command's text goes: stdout, or stderr when stdout carries ``--json -``."""
    return sys.stderr if getattr(args, "json", None) == STDOUT else sys.stdout


def _write_json(args: argparse.Namespace, obj) -> None:
    if args.json:
        where = write_json(args.json, obj)
        print(f"wrote {where}", file=_text(args))


def _estimator_options(args: argparse.Namespace) -> dict:
    """Return ``--measure`` and its options as ``observer.from_options`` takes them ({} without ``--measure``: the
    table refuses an estimator's option without it)."""
    if args.measure is None:
        return {}
    return {
        "measure": args.measure,
        "kind": args.observer or "luenberger",
        "poles": args.observer_poles,
        "counts": args.counts,
        "delay": args.measure_delay_s,
        "process_std": args.process_std_N,
        "start": args.observer_start,
    }


def _estimator(args: argparse.Namespace, plant, law, lin, tc: float):
    """Return the estimator of ``--measure`` and its options (None without ``--measure``)."""
    from .observer import from_options
    from .signals import parse_noise

    chosen = _estimator_options(args)
    if not chosen:
        return None
    return from_options(plant, law, lin, noise=parse_noise(args.noise).std if args.noise else {}, tc=tc, **chosen)


def _cmd_design(args: argparse.Namespace) -> int:
    from . import design

    check_outputs(args, "json", "png")
    if args.png and not args.controller.startswith("root-locus"):
        raise InputError("--png draws the root locus of root-locus-pd / root-locus-pid")
    with options.naming(given(args)):
        report = design.design(
            args.model,
            args.controller,
            plant=args.plant,
            slider=args.slider,
            hinge=args.hinge,
            theta0=math.radians(args.theta0_deg),
            **options.design_options(args.controller, given(args)),
        )
    from .observer import describe
    from .observer import to_json as observer_json
    from .plant import load_plant

    plant = load_plant(args.model, **picked(args, PICK)) if args.measure else None
    if plant is not None and args.control_period_s is not None:
        from .steps import control_steps

        control_steps(args.control_period_s, plant.model.opt.timestep)  # a period that is not whole steps: refused
    tc = (args.control_period_s or plant.model.opt.timestep) if plant is not None else 0.0
    estimator = _estimator(args, plant, report.law, report.design_model, tc)
    print(design.format_design(report), file=_text(args))
    if estimator is not None:
        print("\n".join(describe(estimator.observer)), file=_text(args))
    for warning in design.warnings(report):
        print(f"invpend: warning: {warning}", file=sys.stderr)
    _write_json(args, report.to_json() | ({"observer": observer_json(estimator.observer)} if estimator else {}))
    if args.png:
        design.draw_root_locus(report, args.png)
        print(f"wrote {args.png}", file=_text(args))
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from . import scenario
    from .plant import load_plant
    from .progress import Progress
    from .signals import parse_disturbance, parse_noise
    from .simulate import RunConfig

    check_outputs(args, "mcap", "json", "mp4")
    plant = load_plant(args.model, **picked(args, SWITCHES), **picked(args, PICK))
    h = args.dt_s or plant.model.opt.timestep
    inputs.check_on_plant(args, h=h, **_ranges(plant), duration=args.duration_s)
    if args.mp4:  # every video option checked before the run, so a bad one leaves no log behind
        from .video import check_options

        check_options(plant, **picked(args, ("fps", "speed", "width", "height", "camera")))
    config = RunConfig(
        duration=args.duration_s,
        initial={plant.angle: math.radians(args.theta0_deg), "x": args.x0_m},  # a chain's: link 1, the rest straight
        control_period=args.control_period_s,
        disturbances=tuple(parse_disturbance(d) for d in args.disturbance),
        noise=parse_noise(args.noise) if args.noise else None,
        seed=args.seed,
        actuation_delay=args.actuation_delay_s,
    )
    reference = picked(args, ("setpoint_m", "step_N"))
    sc, note = scenario.for_run(
        args.model,
        args.controller,
        given(args),
        config,
        **reference,
        timestep=args.dt_s,
        **picked(args, SWITCHES),
        **picked(args, PICK),
    )
    if note:
        print(f"invpend: note: {note}", file=sys.stderr)
    if args.measure is not None:
        from dataclasses import replace

        lin = scenario.design_model(args.model, args.controller, sc.options, **picked(args, PICK))
        estimator = _estimator(args, plant, sc.law, lin, config.control_period or h)
        sc = replace(sc, config=replace(sc.config, estimator=estimator))
    bar = Progress(f"run {args.model}", quiet=args.quiet)
    outcome = scenario.execute(
        sc, mcap_path=args.mcap, progress=bar, keep=bool(args.mp4), error_estimate=args.error_estimate
    )  # kept for the video, which reads it
    bar.close()
    text = _text(args)
    print(f"{outcome.law.name} on {args.model}: {outcome.result.message}", file=text)
    summary = outcome.summary.to_json()
    for key, value in summary.items():
        if key not in ("stop_message",):
            print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}", file=text)
    if args.mcap:
        print(f"wrote {args.mcap}", file=text)
    _write_json(args, summary)
    if args.mp4:
        _render(outcome.plant, {c: outcome.result[c] for c in outcome.result.columns}, args)
    return 0 if outcome.result.stop in ("finished", "fell", "end-stop") else 1


def _ranges(plant) -> dict:
    """The plant's ranges ``inputs.check_on_plant`` checks an initial state against."""
    return {"x_range": plant.x_range, "fall_limit_deg": math.degrees(plant.fall_limit)}


def _render(plant, columns: dict, args: argparse.Namespace) -> None:
    from .progress import Progress
    from .video import even_size, write_mp4

    width, height = even_size(args.width, args.height)
    if (width, height) != (args.width, args.height):
        print(f"invpend: note: rendering {width} x {height}: H.264 with yuv420p needs even sizes", file=sys.stderr)
    bar = Progress(f"render {args.mp4}", quiet=args.quiet)
    video_options = picked(args, ("fps", "speed", "camera", "quality"))
    write_mp4(plant, columns, args.mp4, width=width, height=height, **video_options, progress=bar)
    bar.close()
    print(f"wrote {args.mp4}", file=_text(args))


def _cmd_render(args: argparse.Namespace) -> int:
    from .mcapread import recorded

    check_outputs(args, "mp4")
    plant, columns = recorded(args.log)
    times = columns["t_s"]
    inputs.check_speed(args.speed, args.fps, h=plant.model.opt.timestep, duration=float(times[-1] - times[0]) or 0.0)
    _render(plant, columns, args)
    return 0


def _cmd_identify(args: argparse.Namespace) -> int:
    from . import identify
    from .plant import load_plant

    check_outputs(args, "json", "png")
    plant = load_plant(args.model)
    result = identify.from_options(args.log, args.model, plant, args.fit)
    print(identify.format_result(result), file=_text(args))
    _write_json(args, result.to_json())
    if args.png:
        from .files import write_atomic
        from .plots import save

        figure = identify.figure(result, f"{args.model} fitted to {args.log}")
        write_atomic(args.png, lambda tmp: save(figure, tmp))
        print(f"wrote {args.png}", file=_text(args))
    return 0


def _cmd_sweep_roa(args: argparse.Namespace) -> int:
    from . import roa, scenario
    from .backends import backend
    from .progress import stages
    from .upright import equilibrium_line

    check_outputs(args, "json", "png")
    pick = picked(args, PICK)
    with options.naming(given(args)):
        law = scenario.design_law(
            args.model, args.controller, options.design_options(args.controller, given(args)), **pick
        )
    plants = roa.sweep_plants(args.model, args.limits, args.rate_limiter, **pick)
    inputs.check_steps(
        next(iter(plants.values())).model.opt.timestep, args.duration_s, dt_given=False, finer=args.error_estimate
    )
    runner = backend(args.cluster, args.scheduler)
    try:
        result = roa.sweep(
            args.model,
            plants,
            law,
            resolution_deg=args.resolution_deg,
            duration=args.duration_s,
            map_points=args.map,
            map_case=args.map_case,
            exhaustive=args.exhaustive,
            plants_at=(lambda step: roa.sweep_plants(args.model, args.limits, args.rate_limiter, step, **pick))
            if args.error_estimate
            else None,
            backend=runner,
            progress=stages(args.model, quiet=args.quiet),
        )
    finally:
        runner.close()
    end_line()
    text, report = _text(args), result.to_json()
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
    _write_json(args, report)
    if args.png:
        from .files import write_atomic
        from .plots import roa_figure, save
        from .roa import CASE_LABELS

        write_atomic(args.png, lambda tmp: save(roa_figure(report, CASE_LABELS), tmp))
        print(f"wrote {args.png}", file=text)
    return 0


def _cmd_sweep_grid(args: argparse.Namespace) -> int:
    from pathlib import Path

    from . import grid
    from .backends import backend
    from .signals import parse_noise

    check_outputs(args, "out", "png")
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise InputError('sweep grid writes its table with pyarrow: pip install "invpend-mj[cluster]"') from None
    given_options = given(args)
    options.design_options(args.controller, given_options)  # a fixed option the design does not take: refused here
    definition = grid.Definition(
        model=args.model,
        controller=args.controller,
        given=given_options,
        nozzle=args.nozzle,
        limits=args.limits,
        initial={"theta0_deg": args.theta0_deg, "theta_dot0_degps": args.theta_dot0_degps, "x0_m": args.x0_m},
        duration=args.duration_s,
        noise=parse_noise(args.noise).std if args.noise else {},
        seed=args.seed,
        estimator=_estimator_options(args),
        **picked(args, PICK),
    )
    from .plant import load_plant

    plant = load_plant(args.model, nozzle=args.nozzle, limits=args.limits, **picked(args, PICK))
    inputs.check_on_plant(args, h=plant.model.opt.timestep, **_ranges(plant), duration=args.duration_s)
    valid = grid.valid_names(plant, definition)
    axes = tuple(grid.parse_vary(v, valid, plant) for v in args.vary)
    if len({a.name for a in axes}) < len(axes):
        raise InputError("--vary: each name once")
    grid.check_fixed(axes, args.given_options, args.q)
    grid.check_clear(Path(args.out), {"--png": args.png})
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
        from .files import write_atomic
        from .plots import grid_figure, save

        title = f"{args.controller} on {args.model}, {args.duration_s:g} s runs"
        figure = grid_figure(columns, [a.name for a in axes], title)
        write_atomic(args.png, lambda tmp: save(figure, tmp))
        print(f"wrote {args.png}")
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    import time

    from .reproduce import reproduce

    start = time.perf_counter()
    out = reproduce(args.out, video=not args.no_video, quiet=args.quiet, only=args.only)
    print(
        f"report written to {out}/ ({time.perf_counter() - start:.0f} s): {out / 'report.html'}, "
        f"{out / 'report.md'}, {out / 'results.json'}"
    )
    return 0


COMMANDS = {
    "models": _cmd_models,
    "validate": _cmd_validate,
    "design": _cmd_design,
    "run": _cmd_run,
    "render": _cmd_render,
    "identify": _cmd_identify,
    "reproduce": _cmd_reproduce,
    "sweep roa": _cmd_sweep_roa,
    "sweep grid": _cmd_sweep_grid,
}
"""Command (``arguments.build_parser``'s ``command``) -> the function that runs it."""


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """Print a Python warning (a library's: scipy's, numpy's) as one line on stderr, without its source line."""
    end_line()
    print(f"invpend: warning: {' '.join(str(message).split())} ({category.__name__})", file=sys.stderr)


def main(argv: list[str] | None = None) -> int:
    """Run the ``invpend`` command line; return its exit status."""
    try:
        import mujoco  # MuJoCo loads the MUJOCO_GL backend when it is imported
    except Exception as exc:
        from .gl_backend import failure

        print(f"invpend: error: {failure('MuJoCo cannot load this GL backend', exc)}", file=sys.stderr)
        return 2
    # MuJoCo's warnings as one line on stderr, not also a MUJOCO_LOG.TXT in the user's folder;
    # a run stops on them and says when (invpend_mj.simulate)
    mujoco.set_mju_user_warning(lambda text: print(f"invpend: MuJoCo: {' '.join(text.split())}", file=sys.stderr))
    try:
        with interrupts.handled(), warnings.catch_warnings():
            warnings.simplefilter("default")  # each distinct warning once, as one line (below), whatever the caller's
            warnings.showwarning = _warning_line
            args = build_parser().parse_args(argv)
            inputs.check(args.command, args)
            try:
                return COMMANDS[args.command](args)
            finally:
                end_line()  # a message below starts its own line
    except InputError as exc:
        print(f"invpend: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of stdout went away (``| head``): stop quietly
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except OSError as exc:  # the machine, not the input: a full disk, a file-size limit
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"invpend: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as exc:  # SIGINT or SIGTERM: every temporary output is gone by now
        print(f"invpend: {interrupts.describe(exc)}", file=sys.stderr)
        return interrupts.exit_status(exc)


if __name__ == "__main__":
    sys.exit(main())
