"""pytest plugin placeholder: collects systems/*.toml (see certify.pytest_plugin)."""
