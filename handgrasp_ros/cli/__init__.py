"""Command-line tools (``handgrasp <command>``)."""
