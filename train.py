"""Train an anti-sway controller on CraneWind-v0 with Stable-Baselines3 (PPO or SAC).

Not available yet: the environment (issue #3) and the training pipeline (issue #4) come next.
This script says so and exits non-zero rather than pretend to train.
"""

from __future__ import annotations

import sys


def main() -> int:
    print(
        "train.py: training is not implemented yet — the CraneWind-v0 environment and the SB3 "
        "training pipeline are the next milestones (see README, 'Status').",
        file=sys.stderr,
    )
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
