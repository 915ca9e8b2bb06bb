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

from invpend_mj import interrupts  # noqa: E402
from invpend_mj.app import sweeps  # noqa: E402
from invpend_mj.app.arguments import (  # noqa: E402
    PICK,
    SWITCHES,
    build_parser,
    check_outputs,
    estimator_of,
    given,
    picked,
    plant_ranges,
    text_stream,
    write_json_output,
)
from invpend_mj.app.progress import end_line  # noqa: E402
from invpend_mj.design import options  # noqa: E402
from invpend_mj.errors import InputError  # noqa: E402
from invpend_mj.inputs import checks  # noqa: E402


def _cmd_models(args: argparse.Namespace) -> int:
    from invpend_mj.documents import MODELS  # the table alone: no MJCF policy, nothing compiled

    width = max(map(len, MODELS))
    for name, line in MODELS.items():
        print(f"{name:<{width}}  {line}")
    return 0


def _cmd_validate(args: argparse.Namespace) -> int:
    from invpend_mj.linear import validate

    check_outputs(args, "json")
    report = validate.report(args.model, slider=args.slider, hinge=args.hinge)
    print(validate.format_report(report), file=text_stream(args))
    write_json_output(args, report.to_json())
    return 0


def _cmd_design(args: argparse.Namespace) -> int:
    from invpend_mj.design import laws

    check_outputs(args, "json", "png")
    if args.png and not args.controller.startswith("root-locus"):
        raise InputError("--png draws the root locus of root-locus-pd / root-locus-pid")
    with options.naming(given(args)):
        report = laws.design(
            args.model,
            args.controller,
            plant=args.plant,
            slider=args.slider,
            hinge=args.hinge,
            theta0=math.radians(args.theta0_deg),
            **options.design_options(args.controller, given(args)),
        )
    from invpend_mj.model.plant import load_plant
    from invpend_mj.sim.observer import describe
    from invpend_mj.sim.observer import to_json as observer_json

    plant = load_plant(args.model, **picked(args, PICK)) if args.measure else None
    if plant is not None and args.control_period_s is not None:
        from invpend_mj.sim.steps import control_steps

        control_steps(args.control_period_s, plant.model.opt.timestep)  # a period that is not whole steps: refused
    tc = (args.control_period_s or plant.model.opt.timestep) if plant is not None else 0.0
    estimator = estimator_of(args, plant, report.law, report.design_model, tc)
    print(laws.format_design(report), file=text_stream(args))
    if estimator is not None:
        print("\n".join(describe(estimator.observer)), file=text_stream(args))
    for warning in laws.warnings(report):
        print(f"invpend: warning: {warning}", file=sys.stderr)
    write_json_output(args, report.to_json() | ({"observer": observer_json(estimator.observer)} if estimator else {}))
    if args.png:
        laws.draw_root_locus(report, args.png)
        print(f"wrote {args.png}", file=text_stream(args))
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from invpend_mj.app import scenario
    from invpend_mj.app.progress import Progress
    from invpend_mj.model.plant import load_plant
    from invpend_mj.sim.signals import parse_disturbance, parse_noise
    from invpend_mj.sim.simulate import RunConfig

    check_outputs(args, "mcap", "json", "mp4")
    plant = load_plant(args.model, **picked(args, SWITCHES), **picked(args, PICK))
    h = args.dt_s or plant.model.opt.timestep
    checks.check_on_plant(args, h=h, **plant_ranges(plant), duration=args.duration_s)
    if args.mp4:  # every video option checked before the run, so a bad one leaves no log behind
        from invpend_mj.io.video import check_options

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

        from invpend_mj.design import laws

        lin = laws.design_model(args.model, args.controller, sc.options, **picked(args, PICK))
        estimator = estimator_of(args, plant, sc.law, lin, config.control_period or h)
        sc = replace(sc, config=replace(sc.config, estimator=estimator))
    bar = Progress(f"run {args.model}", quiet=args.quiet)
    outcome = scenario.execute(
        sc, mcap_path=args.mcap, progress=bar, keep=bool(args.mp4), error_estimate=args.error_estimate
    )  # kept for the video, which reads it
    bar.close()
    text = text_stream(args)
    print(f"{outcome.law.name} on {args.model}: {outcome.result.message}", file=text)
    summary = outcome.summary.to_json()
    for key, value in summary.items():
        if key not in ("stop_message",):
            print(f"  {key}: {value:.6g}" if isinstance(value, float) else f"  {key}: {value}", file=text)
    if args.mcap:
        print(f"wrote {args.mcap}", file=text)
    write_json_output(args, summary)
    if args.mp4:
        _render(outcome.plant, {c: outcome.result[c] for c in outcome.result.columns}, args)
    return 0 if outcome.result.stop in ("finished", "fell", "end-stop") else 1


def _render(plant, columns: dict, args: argparse.Namespace) -> None:
    from invpend_mj.app.progress import Progress
    from invpend_mj.io.video import even_size, write_mp4

    width, height = even_size(args.width, args.height)
    if (width, height) != (args.width, args.height):
        print(f"invpend: note: rendering {width} x {height}: H.264 with yuv420p needs even sizes", file=sys.stderr)
    bar = Progress(f"render {args.mp4}", quiet=args.quiet)
    video_options = picked(args, ("fps", "speed", "camera", "quality"))
    write_mp4(plant, columns, args.mp4, width=width, height=height, **video_options, progress=bar)
    bar.close()
    print(f"wrote {args.mp4}", file=text_stream(args))


def _cmd_render(args: argparse.Namespace) -> int:
    from invpend_mj.io.mcapread import recorded

    check_outputs(args, "mp4")
    plant, columns = recorded(args.log)
    times = columns["t_s"]
    checks.check_speed(args.speed, args.fps, h=plant.model.opt.timestep, duration=float(times[-1] - times[0]) or 0.0)
    _render(plant, columns, args)
    return 0


def _cmd_identify(args: argparse.Namespace) -> int:
    from invpend_mj.analysis import identify
    from invpend_mj.io.files import write_atomic
    from invpend_mj.io.plots import save
    from invpend_mj.model.plant import load_plant

    check_outputs(args, "json", "png")
    plant = load_plant(args.model)
    result = identify.from_options(args.log, args.model, plant, args.fit)
    print(identify.format_result(result), file=text_stream(args))
    write_json_output(args, result.to_json())
    if args.png:
        figure = identify.figure(result, f"{args.model} fitted to {args.log}")
        write_atomic(args.png, lambda tmp: save(figure, tmp))
        print(f"wrote {args.png}", file=text_stream(args))
    return 0


def _cmd_reproduce(args: argparse.Namespace) -> int:
    import time

    from invpend_mj.app.reproduce import reproduce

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
    "sweep roa": sweeps.sweep_roa,
    "sweep grid": sweeps.sweep_grid,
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
        from invpend_mj.io.gl_backend import failure

        print(f"invpend: error: {failure('MuJoCo cannot load this GL backend', exc)}", file=sys.stderr)
        return 2
    # MuJoCo's warnings as one line on stderr, not also a MUJOCO_LOG.TXT in the user's folder;
    # a run stops on them and says when (invpend_mj.sim.simulate)
    mujoco.set_mju_user_warning(lambda text: print(f"invpend: MuJoCo: {' '.join(text.split())}", file=sys.stderr))
    try:
        with interrupts.handled(), warnings.catch_warnings():
            warnings.simplefilter("default")  # each distinct warning once, as one line (below), whatever the caller's
            warnings.showwarning = _warning_line
            args = build_parser().parse_args(argv)
            checks.check(args.command, args)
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
