"""``quadpayload show SCENARIO``: the fully resolved scenario as YAML that loads back, after a
comment naming the inherited keys of another part's section that were dropped."""

from __future__ import annotations

import argparse

from quadpayload.cli.app import EXIT_OK
from quadpayload.cli.arguments import add_scenario_arguments


def add_show(commands) -> None:
    p = commands.add_parser("show", help="print the fully resolved scenario as YAML",
                            description="Print the scenario with extends and --set resolved and "
                                        "every default filled in, as YAML that loads back; a "
                                        "first comment names the inherited keys of another "
                                        "part's section, which are dropped.")
    add_scenario_arguments(p)
    p.set_defaults(func=cmd_show)


def cmd_show(args: argparse.Namespace) -> int:
    from quadpayload.config.given import CHOICE_SECTIONS
    from quadpayload.config.parts import foreign_keys, kind_key
    from quadpayload.config.registry import selection
    from quadpayload.config.scenario import (
        merged_scenario,
        parse_overrides,
        scenario_yaml,
        validate,
    )

    data, origin = merged_scenario(args.scenario, parse_overrides(args.overrides))
    scenario = validate(data, origin)
    for stage in CHOICE_SECTIONS:
        dropped = foreign_keys(data.get(stage), stage)
        if dropped:
            others = "controllers" if stage == "controller" else f"{stage} parts"
            print(f"# dropped (inherited keys of other {others}; {kind_key(stage)} is "
                  f"{selection(scenario)[stage]}): "
                  f"{', '.join(f'{stage}.{k}' for k in dropped)}")
    print(scenario_yaml(scenario), end="")
    return EXIT_OK
