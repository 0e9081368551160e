"""Helpers shared by the command modules."""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys

from antenna_drake.calibration import CalibrationError
from antenna_drake.config.controllers import choose_controller
from antenna_drake.config.scenario import load_scenario
from antenna_drake.config.validation import ConfigError
from antenna_drake.kinematics import ForwardKinematicsError, WorkspaceError
from antenna_drake.outputs.errors import InputFileError, OutputExistsError, OutputWriteError
from antenna_drake.outputs.formats import to_json


class UsageError(ValueError):
    """Bad command-line input; reported on stderr with exit status 2."""


def usage_error_types() -> tuple:
    """Exceptions that mean 'the user asked for something invalid' (exit 2)."""

    # OutputWriteError: --out could not be written after all (a full disk); like write_output_file's UsageError.
    return (ConfigError, WorkspaceError, ForwardKinematicsError, OutputExistsError, OutputWriteError, CalibrationError,
            InputFileError)


@dataclasses.dataclass
class CommandResult:
    """What a command returns: a JSON-ready dict and the human-readable text."""

    data: dict
    text: str
    exit_code: int = 0


def write_stdout(text: str) -> None:
    """Write ``text`` to stdout completely, or raise BrokenPipeError when its reader went away.

    A pipe's writer can be woken by its reader leaving after part of a large write; Python's buffered
    stdout then reports the part as written and drops the rest silently. Writing the bytes to the file
    descriptor in a loop sees the broken pipe (exit status 141 on the command line).
    """
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # a replaced stdout (tests, embedding): its own write
        sys.stdout.write(text)
        sys.stdout.flush()
        return
    sys.stdout.flush()
    data = memoryview(text.encode(sys.stdout.encoding or "utf-8", errors="replace"))
    while data:
        data = data[os.write(fd, data):]


def emit(args, result: CommandResult) -> int:
    if getattr(args, "json", False):
        write_stdout(to_json(result.data) + "\n")
    else:
        write_stdout(result.text.rstrip("\n") + "\n")
    return result.exit_code


def add_scenario_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--scenario",
        default=None,
        metavar="NAME_OR_PATH",
        help="shipped scenario name or YAML file (default: paper_k1, the paper's mechanism with K1)",
    )
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        dest="overrides",
        help="override one scenario field by its dotted path, typed and validated like the file "
             "(repeatable), e.g. --set legs.stiffness_n_per_m=3e7",
    )


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout and nothing else")


def nonempty_text(name: str, what: str):
    """An argparse type: text that is not empty or blank (an empty value would silently mean "none")."""

    def parse(text: str) -> str:
        if not text.strip():
            raise argparse.ArgumentTypeError(f"{name} must name {what}; got an empty string")
        return text

    return parse


def finite_float(name: str, lo: float = -math.inf, hi: float = math.inf, *, lo_open=False, hi_open=False):
    """An argparse type: a finite float in [lo, hi] (open ends where asked), naming the option."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number; got '{text}'") from None
        ok = math.isfinite(v) and (v > lo if lo_open else v >= lo) and (v < hi if hi_open else v <= hi)
        if not ok:
            lb = "(" if lo_open else "["
            rb = ")" if hi_open else "]"
            raise argparse.ArgumentTypeError(f"{name} = {text} is outside the allowed range {lb}{lo:g}, {hi:g}{rb}")
        return v

    return parse


def whole_number(name: str, lo: int, hi: int):
    """An argparse type: a whole number in [lo, hi] ("200", "2e3" and "5.0" are whole), naming the option."""

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            try:
                f = float(text)
            except ValueError:
                raise argparse.ArgumentTypeError(f"{name} must be a whole number in [{lo}, {hi}]; got '{text}'") \
                    from None
            if not (math.isfinite(f) and f.is_integer()):
                raise argparse.ArgumentTypeError(f"{name} must be a whole number in [{lo}, {hi}]; got '{text}'") \
                    from None
            v = int(f)
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{name} = {text} is outside the allowed range [{lo}, {hi}]")
        return v

    return parse


def check_scenario_overrides(overrides) -> None:
    """Refuse ``--set`` keys that cannot take effect after loading (``base_scenario``)."""
    for item in overrides or ():
        key = str(item).split("=", 1)[0].strip()
        if key == "base_scenario":
            raise UsageError(f"--set {item}: base_scenario cannot be overridden (the base is read before the "
                             f"overrides); give the scenario with --scenario instead")


def load_scenario_arg(args):
    """The scenario of ``--scenario`` with the ``--set`` overrides applied (validated, plausible)."""

    overrides = getattr(args, "overrides", ())
    check_scenario_overrides(overrides)
    return load_scenario(args.scenario, overrides)  # every field checked, the plausibility included


def controller_config_for(name: str | None, scenario):
    """The controller a loop analysis uses: the scenario's controller section when --controller is left out or
    names that controller (its settings kept, as simulate does), else ``name``'s defaults (cascade without either)."""
    return choose_controller(name, getattr(scenario, "controller", None))


def empty_platform_note(command: str, scenario) -> str | None:
    """The line a closed-loop command adds to its output when the platform is empty (the scenario has no payload),
    or None when it carries one. The closed-loop commands default to ``paper_k1``, the paper's mechanism without
    the antenna; ``paper_calibrated`` carries the fitted modal payload, ``paper_10t`` the 10 t load."""
    if float(scenario.payload.mass_kg) > 0:
        return None
    return (f"NOTE: scenario {scenario.name} carries no payload: the platform is empty. --scenario paper_calibrated "
            f"(the fitted modal payload) or paper_10t (10 t) carry one.")


def with_empty_platform_note(result: CommandResult, command: str, scenario) -> CommandResult:
    """``result`` with :func:`empty_platform_note` as the last line of its text and ``payload_kg`` /
    ``empty_platform`` in its data."""
    note = empty_platform_note(command, scenario)
    result.data.setdefault("payload_kg", float(scenario.payload.mass_kg))
    result.data["empty_platform"] = note is not None
    if note is not None:
        result.text = result.text.rstrip("\n") + "\n" + note
    return result
