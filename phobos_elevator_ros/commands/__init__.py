"""Sub-commands of the `phobos-elevator` tool, one module each with `register(subparsers)`."""


def add_scenario_arguments(parser, set_help: str = 'override a scenario parameter '
                                                   '(repeatable)') -> None:
    """SCENARIO_OR_FILE and --set NAME=VALUE, as every scenario-running command takes them."""
    parser.add_argument('scenario', metavar='SCENARIO_OR_FILE',
                        help='a built-in scenario name (see `phobos-elevator scenarios`) or a '
                             'ROS 2 parameters YAML file')
    parser.add_argument('--set', action='append', default=[], metavar='NAME=VALUE',
                        help=set_help)
