"""``fspgen`` command line (DESIGN.md contract 5).

Each sub-command is a thin shell over a module that does the work; the only
logic here is argument parsing and turning a FspgenError into one line on
stderr with exit status 2. The modules are imported inside the command that needs
them, and the choices (methods, languages, microcontrollers) come from light
registries, so ``fspgen show`` or ``fspgen export`` never imports torch.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from .errors import FspgenError, guarded


def _cmd_env(args: argparse.Namespace) -> int:
    from .envs import MultiLegWalker

    if args.render:
        from .writing import check_output_name

        check_output_name(args.render, ".gif")
    env = MultiLegWalker(legs=args.legs, render_mode="rgb_array" if args.render else None)
    info = env.describe()
    for key, value in info.items():
        print(f"{key:18s} {value}")
    if args.render:
        from .envs.render import save_gif
        from .gaits import hand_gait
        from .rollout import rollout

        policy = hand_gait(args.legs)
        frames: list = []
        ep = rollout(env, policy.act, seed=args.seed, steps=args.steps, frames=frames)
        save_gif(frames, args.render)
        print(f"rendered {len(frames)} frames of the hand-written gait to {args.render} "
              f"(distance {ep.distance:.2f} m in {ep.steps} steps)")
    return 0


def _cmd_show(args: argparse.Namespace) -> int:
    from .policy import load_policy
    from .show import show

    print(show(load_policy(args.policy), latex=args.latex))
    return 0


def _cmd_eval(args: argparse.Namespace) -> int:
    from .evaluation import evaluate_policy, size_text
    from .policy import load_policy

    policy = load_policy(args.policy)
    result = evaluate_policy(policy, episodes=args.episodes, seed=args.seed, progress=not args.json,
                             fresh_world=True if args.fresh_world else None)
    if args.json:
        print(json.dumps(result))
    else:
        print(f"distance in {result['steps']} steps over {result['episodes']} episodes: "
              f"{result['distance_mean']:.2f} ± {result['distance_std']:.2f} m "
              f"(return {result['return_mean']:.1f} ± {result['return_std']:.1f}, falls {result['falls']}; "
              f"{size_text(result)}; torque {result['effort_mean']:.0%} of full on average, "
              f"{result['saturated']:.0%} of motor-steps saturated)")
    return 0


def _cmd_export(args: argparse.Namespace) -> int:
    from .export import export
    from .policy import load_policy

    for path in export(load_policy(args.policy), args.lang, Path(args.output), args.prefix, source=args.policy,
                       layout=args.layout, math=args.math):
        print(path)
    return 0


def _cmd_verify(args: argparse.Namespace) -> int:
    from .harness.verify import verify
    from .policy import load_policy

    if args.episodes < 0:
        raise FspgenError(f"--episodes must be at least 0, got {args.episodes}")
    return verify(load_policy(args.policy), args.lang, args.json, seeds=args.seeds, mcu_targets=tuple(args.target),
                  episodes=args.episodes, math=args.math)


def _cmd_mcu(args: argparse.Namespace) -> int:
    from .harness.mcu.project import describe, project, run_project
    from .policy import load_policy

    out = Path(args.output)
    paths = project(load_policy(args.policy), args.target, out, source=args.policy, count=args.vectors,
                    math=args.math)
    if not args.run:
        for path in paths:
            print(path)
        print(f"build and check on the emulator: make -C {out} run")
        return 0
    result = run_project(out, args.target)
    if args.json:
        print(json.dumps(result))
    else:
        print(f"{args.target}: {'PASS' if result['pass'] else 'FAIL'}  {describe(result)}")
    return 0 if result["pass"] else 1


def _cmd_bench(args: argparse.Namespace) -> int:
    from .harness.bench import bench
    from .policy import load_policy

    print(bench(load_policy(args.policy), repeats=args.repeats, as_json=args.json))
    return 0


def _cmd_experiment(args: argparse.Namespace) -> int:
    from .experiment.run import experiment

    return experiment(args.methods, args.legs, args.seeds, args.budget, Path(args.output), args.set,
                      args.episodes, gifs=not args.no_gifs, backend=args.backend, address=args.address or None,
                      adopt=args.adopt)


def _cmd_train(args: argparse.Namespace) -> int:
    from .train import run_training

    return run_training(args)


MATH_HELP = ("C: libm (default); fast: table-driven sin/cos/exp/log within 1e-6 of libm, several times "
             "fewer cycles on an AVR; simd: branch-free polynomials within 1e-6 that gcc -O3 -fno-trapping-math "
             "vectorises across legs on hosts with AVX2/AVX-512/NEON (see README)")


COUNTS = {"eval": {"episodes": 1, "seed": 0}, "env": {"steps": 1, "seed": 0}, "verify": {"seeds": 1, "episodes": 0},
          "bench": {"repeats": 1}, "mcu": {"vectors": 1}, "experiment": {"episodes": 1}}
"""The least value of each command's count flags (``fspgen train``'s are its config's, checked there)."""


def _check_counts(args: argparse.Namespace) -> None:
    """A count below its least value is refused in one line, before any work (never silently raised)."""
    for name, least in COUNTS.get(args.command, {}).items():
        value = getattr(args, name, None)
        if value is not None and value < least:
            raise FspgenError(f"--{name} must be at least {least}, got {value}")
    if getattr(args, "output", None) is not None and not str(args.output).strip():
        raise FspgenError("-o/--output: empty; name a folder")
    if getattr(args, "seed", None) is not None and args.seed >= 2 ** 32:
        raise FspgenError(f"--seed must be below 2^32, got {args.seed}")


def _help_method(argv: list[str] | None) -> str | None:
    """The ``--method`` of ``fspgen train --method M --help``: that help shows M's flags only."""
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] != "train" or not {"-h", "--help"} & set(argv):
        return None
    for i, word in enumerate(argv):
        if word == "--method" and i + 1 < len(argv):
            return argv[i + 1]
        if word.startswith("--method="):
            return word.partition("=")[2]
    return None


def _add_run_commands(sub, help_method: str | None) -> None:
    """train, experiment, env: the commands that run the walker (``help_method``: see ``_help_method``)."""
    from .train import add_train_arguments, registry


    p = sub.add_parser("train", help=f"learn a policy ({', '.join(registry.methods())})")
    add_train_arguments(p, help_method)
    p.set_defaults(func=_cmd_train)

    p = sub.add_parser("experiment", help="the paper's grid: Tables I-III and Figures 4-6 from one command")
    p.add_argument("--methods", default="fsp-dimx,fsp", help="comma-separated --method names")
    p.add_argument("--legs", default="2,4", help="comma-separated leg counts")
    p.add_argument("--seeds", default="0", help="comma-separated seeds")
    p.add_argument("--budget", choices=registry.BUDGETS, default="smoke",
                   help="each cell's work budget (as fspgen train --budget): demo: make demo's; smoke: seconds per "
                   "cell, a first look; default: fspgen train's defaults (the README's tables); paper: 1000 "
                   "iterations x batch 1000")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override a training field in every cell (repeatable), e.g. --set iterations=10")
    p.add_argument("--episodes", type=int, default=None, help="evaluation episodes per cell (default: 10 for "
                   "smoke, 100 otherwise)")
    p.add_argument("--no-gifs", action="store_true", help="skip the walker GIFs")
    p.add_argument("--adopt", action="append", default=[], metavar="RUN",
                   help="a run trained apart from the grid (its folder, or its policy.json; repeatable), taken in as "
                   "the cell of its own method, legs and seed and evaluated like one the grid trained; the tables "
                   "give its own command and work (e.g. a TD3 run of 1M steps, resumed across days)")
    p.add_argument("--backend", choices=("pool", "ray"), default="pool",
                   help="ray: every cell is a Ray task of one CPU (run directories on a shared file system)")
    p.add_argument("--address", default="", help="with --backend ray: the cluster (auto, HOST:PORT); empty: local")
    p.add_argument("-o", "--output", default="runs/experiment")
    p.set_defaults(func=_cmd_experiment)

    p = sub.add_parser("env", help="inspect an environment: dims, body, a rendered clip")
    p.add_argument("--legs", type=int, default=2)
    p.add_argument("--render", metavar="OUT.gif")
    p.add_argument("--steps", type=int, default=300)
    p.add_argument("--seed", type=int, default=0)
    p.set_defaults(func=_cmd_env)


def _add_policy_commands(sub) -> None:
    """eval, show, bench: the commands that read a policy."""
    from .spec import EVAL_SEED, MAX_EPISODE_STEPS

    p = sub.add_parser("eval", help=f"distance traversed in {MAX_EPISODE_STEPS} steps, mean ± std")
    p.add_argument("policy")
    p.add_argument("--episodes", type=int, default=100)
    p.add_argument("--seed", type=int, default=EVAL_SEED, help="first episode seed")
    p.add_argument("--fresh-world", action="store_true",
                   help="a new Box2D world every episode, as in training (default: the env's; at 2 legs one world "
                        "for all episodes, as BipedalWalker-v3)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_eval)

    p = sub.add_parser("show", help="the policy as equations, raw and simplified")
    p.add_argument("policy")
    p.add_argument("--latex", action="store_true", help="also print LaTeX")
    p.set_defaults(func=_cmd_show)

    p = sub.add_parser("bench", help="nanoseconds per control step, per backend")
    p.add_argument("policy")
    p.add_argument("--repeats", type=int, default=7)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_bench)


def _add_export_commands(sub) -> None:
    """export, verify, mcu: the commands that write and check controllers."""
    from .export.fastmath import MATHS
    from .export.targets import names as languages
    from .harness.mcu.targets import TARGETS

    p = sub.add_parser("export", help="write a standalone C99 or Python controller")
    p.add_argument("policy")
    p.add_argument("--lang", choices=languages(), required=True)
    p.add_argument("-o", "--output", default="exports/policy")
    p.add_argument("--prefix", default="fsp_policy")
    p.add_argument("--layout", choices=("plain", "cmake", "arduino"), default="plain",
                   help="cmake: also a CMakeLists.txt with a library target and an arm-none-eabi toolchain file; "
                   "arduino: an Arduino library (library.properties, src/, examples/Walk/Walk.ino)")
    p.add_argument("--math", choices=MATHS, default="libm", help=MATH_HELP)
    p.set_defaults(func=_cmd_export)

    p = sub.add_parser("verify", help="exported controller vs reference, open and closed loop")
    p.add_argument("policy")
    p.add_argument("--lang", choices=(*languages(), "all"), default="all")
    p.add_argument("--seeds", type=int, default=3, help="rollout seeds for the recorded observations")
    p.add_argument("--episodes", type=int, default=0, help="also walk this many episodes with the export and the "
                   "reference on the same seeds and compare the distance distributions (e.g. 100)")
    p.add_argument("--target", action="append", default=[], choices=sorted(TARGETS),
                   help="also run the test vectors on this emulated microcontroller (repeatable)")
    p.add_argument("--math", choices=MATHS, default="libm", help=MATH_HELP)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_verify)

    p = sub.add_parser("mcu", help="a microcontroller project that checks the controller on an emulator")
    p.add_argument("policy")
    p.add_argument("--target", required=True, choices=sorted(TARGETS))
    p.add_argument("-o", "--output", required=True, help="project folder")
    p.add_argument("--vectors", type=int, default=32, help="test vectors to embed (capped by the target's flash)")
    p.add_argument("--run", action="store_true", help="build it and run it on the emulator now")
    p.add_argument("--math", choices=MATHS, default="libm", help=MATH_HELP)
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=_cmd_mcu)


def build_parser(help_method: str | None = None) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="fspgen", description="Train symbolic walking policies "
                                     "(FSP + Dim-X) and export them as C99 / Python controllers.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_run_commands(sub, help_method)
    _add_policy_commands(sub)
    _add_export_commands(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser(_help_method(argv))
    args = parser.parse_args(argv)

    def body() -> int:
        _check_counts(args)
        return args.func(args)

    return guarded(f"fspgen {args.command}", body)


if __name__ == "__main__":
    sys.exit(main())
