"""The `robogpt` command."""
