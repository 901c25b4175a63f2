"""Campaigns: many HIL sessions over a grid or a random sample of scenario keys and plant
parameters, each seeded and rerunnable alone, resumable, on a local process pool or an existing
Dask distributed cluster, collected into one results table (docs/campaigns.md)."""
