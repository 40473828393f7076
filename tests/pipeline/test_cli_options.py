"""The command line a new user meets: --version, help for everything, required options
shown as such, option names and defaults those of the pipeline file."""

import argparse

import pytest

from hopperid.cli import COMMANDS, build_parser, main
from hopperid.experiment.identify_cli import log_band_and_orders
from hopperid.pipeline.settings import FrfSettings, IdentifySettings, MarginSettings, \
    UpdateSettings


def _commands():
    """Every command's full parser (``build_parser()`` alone lists names and help lines)."""
    out = {}
    for name in COMMANDS:
        parser = build_parser(name)
        sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
        out[name] = sub.choices[name]
    return out


def test_version(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["--version"])
    assert exit_.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith("hopperid ") and len(out.split()) == 2


def test_every_command_has_a_description_and_every_option_a_help():
    for name, parser in _commands().items():
        assert parser.description and len(parser.description) > 30, name
        for action in parser._actions:     # (deprecated aliases are hidden on purpose)
            assert action.help, (name, action.option_strings or action.dest)


def test_required_options_are_shown_as_required(capsys):
    for name, parser in _commands().items():
        required = [a for a in parser._actions if a.required and a.option_strings]
        for action in required:
            group = next(g for g in parser._action_groups if action in g._group_actions)
            assert group.title == "required options", (name, action.option_strings)
    with pytest.raises(SystemExit):
        main(["update", "--help"])
    text = capsys.readouterr().out
    assert "required options:\n  --setup SETUP" in text
    with pytest.raises(SystemExit):   # identify needs --setup for logs, not for .uff files
        main(["identify", "--help"])
    assert "required for test logs" in capsys.readouterr().out


def _defaults(command):
    parser = _commands()[command]
    return {a.dest: a.default for a in parser._actions if a.default is not argparse.SUPPRESS}


def test_defaults_are_the_pipelines():
    identify, update, modes = _defaults("identify"), _defaults("update"), _defaults("modes")
    args = build_parser("identify").parse_args(["identify", "a.mcap", "--setup", "s.toml"])
    band, orders = log_band_and_orders(args)   # for logs; .uff files choose their own
    assert orders is None and IdentifySettings.orders is None   # both sized to the data
    args = build_parser("identify").parse_args(["identify", "a.mcap", "--setup", "s.toml",
                                                "--max-order", "30"])
    assert log_band_and_orders(args)[1] == range(2, 31)           # the option wins
    assert identify["method"] == IdentifySettings.method
    assert band == FrfSettings.band_hz
    assert update["band"] == UpdateSettings.band_hz
    assert update["regularization"] == UpdateSettings.regularization
    assert update["operating_hz"] == MarginSettings.band_hz[0]
    assert update["required_ratio"] == modes["required_ratio"] == MarginSettings.required_ratio


def test_required_ratio_is_the_pipeline_name_and_the_old_one_still_works(capsys):
    parser = build_parser("modes")
    args = parser.parse_args(["modes", "m.toml", "--required-margin", "0.2"])
    assert args.required_ratio == 0.2
    assert "--required-margin is deprecated; use --required-ratio" in capsys.readouterr().err
    assert parser.parse_args(["modes", "m.toml", "--required-ratio", "0.3"]).required_ratio == 0.3
    for command in ("modes", "update"):
        assert "--required-margin" not in _commands()[command].format_help()
