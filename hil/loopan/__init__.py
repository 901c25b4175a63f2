"""Loop analysis of the hybrid controller's force loop (issue 14; docs/loop-analysis.md).

python -m hil.loopan SESSION_DIR...   identify T, S, L from a session's excitation, margins, Ms,
                                      the linear model beside it; loop.json and bode.png per folder
python -m hil.loopan.sweep --out DIR  the sweep over configurations and materials (make bench-loop)
python -m hil.loopan.tables DIR [--before DIR2]   the tables of docs/loop-analysis.md from sweeps
python -m hil.loopan.whatif SESSION_DIR...        the model's margins with one ingredient changed
"""
