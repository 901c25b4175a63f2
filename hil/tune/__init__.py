"""hil.tune: an Optuna study over the force loop's gains on the campaign engine (issue 14 item 5;
docs/tuning-optuna.md). `python -m hil.tune --out DIR --trials N`."""
