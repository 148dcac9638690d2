"""Sub-commands of the `phobos-elevator` tool, one module each with `register(subparsers)`."""
