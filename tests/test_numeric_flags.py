"""Every numeric flag of every command line declares its range (shown in --help) and
refuses what lies outside it (inf, nan, -1, 0, a huge value) in one line with exit code
2 before any work; a value inside the range (e.g. --devices 0, all of them) is taken."""
import math

import pytest

from mjxbal import command, robots
from mjxbal.bench import cli as bench_cli
from mjxbal.experiments import cli as experiments_cli
from mjxbal.render import cli as render_cli
from mjxbal.sweep import cli as sweep_cli

PROBES = ("inf", "nan", "-1", "0", "1000000000000")


def _clis():
    """(name, parser, main, the argv every call starts with)."""
    out = [(f"sweep {r}", sweep_cli.parser(r), sweep_cli.main, ["--robot", r])
           for r in robots.with_job("sweep_settings")]
    out += [(f"experiments {r}", experiments_cli.parser(r), experiments_cli.main, [r])
            for r in robots.with_job("study_settings")]
    out.append(("bench", bench_cli.parser(), bench_cli.main, []))
    out.append(("render", render_cli.parser(), render_cli.main, ["--direction", "0"]))
    return out


def _numeric_flags():
    for name, parser, main, base in _clis():
        for action in parser._actions:
            if isinstance(action.type, command.Number):
                yield pytest.param(parser, main, base, action, id=f"{name} {action.option_strings[0]}")


def _inside(number: command.Number, text: str) -> bool:
    value = float(text)
    b = number.bounds
    if not math.isfinite(value) or (number.kind is int and value != int(value)):
        return False
    return ((not b["positive"] or value > 0)
            and (b["minimum"] is None or value >= b["minimum"])
            and (b["maximum"] is None or value <= b["maximum"]))


def test_no_numeric_flag_escapes_the_bounds():
    for name, parser, _, _ in _clis():
        for action in parser._actions:
            assert action.type not in (int, float), f"{name} {action.option_strings}: plain {action.type}"


@pytest.mark.parametrize(("parser", "main", "base", "action"), list(_numeric_flags()))
def test_numeric_flag_refuses_what_is_out_of_range(parser, main, base, action, capsys):
    number, opt = action.type, action.option_strings[0]
    assert number.bounds["maximum"] is not None and number.bounds["maximum"] < 1e12, opt
    bounds = command.settings_mod.describe_bounds(number.bounds)
    assert bounds in (action.help or ""), f"{opt}: its range is not in --help"
    for text in PROBES:
        argv = base + [opt, text]
        if _inside(number, text):      # documented: inside the range --help states
            parser.parse_args(argv)
            continue
        assert main(argv) == 2, argv
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and opt in err[0] and "Traceback" not in err[0], (argv, err)


def test_the_numbers_a_library_caller_gives_are_checked_too():
    from mjxbal.robots.ars.settings import ArsSweepSettings
    from mjxbal.settings import problems

    inf = ArsSweepSettings(max_impulse=float("inf"))
    assert problems(inf)[0].startswith("--max-impulse must be a finite")
    assert problems(ArsSweepSettings(directions=10**9))[0].startswith("--directions must be at most")
    assert problems(ArsSweepSettings()) == []


def test_a_numeric_flag_without_a_maximum_cannot_be_declared():
    from mjxbal.settings import flag

    with pytest.raises(TypeError, match="needs a maximum"):
        flag(3, "a count", positive=True)
