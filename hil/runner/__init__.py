"""scara-fc HIL session runner: `hil/run SCENARIO.toml --out DIR` (see docs/scenarios.md)."""
