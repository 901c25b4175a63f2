"""Analysis of a HIL session's telemetry, repetition by repetition (docs/analysis.md).

usage: python -m tools.analysis COMMAND SESSION [options]   (COMMAND --help for each)

  reps    per repetition of tracking: RMS of the normal-force error (raw, LP/HP at 0.25 Hz),
          mean, RMS of the tangential-velocity error, RMS of the ILC correction, the error's
          spectrum in bands and its largest peak above 0.5 Hz, the start pose
  repeat  repetitions k -> k+1 paired by position: the error's repeatable and non-repeatable
          parts below each cut-off (what a perfect learner could remove)
  lag     the closed force loop's delay from the ILC correction to the measured force
          (repetition k against k-1 at the same place): the lead the ILC needs
  learn   what the learner did between repetitions: the change of the correction against the
          previous repetition's low-passed error at the same place
  plot    normal-force error, ILC correction and joint speeds of one repetition of one or more
          sessions, one PNG

Exit status: 0, 1 when a session lacks what the command needs (e.g. a second repetition),
2 for a bad argument or a folder that is not a session (named, with what was expected).
"""
import sys

from tools.analysis import cli

if __name__ == "__main__":
    sys.exit(cli.main(sys.argv[1:]))
