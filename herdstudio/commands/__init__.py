"""The CLI's subcommands, one module per group; each offers ``register(subparsers)``."""
