"""`python -m mjxbal`: the commands this package has, one line each."""
import sys

COMMANDS = (
    ("mjxbal.sweep", "a robot's impulse sweep: the largest push survived, per direction and "
                     "controller"),
    ("mjxbal.experiments", "a robot's paper reproduced: its figures and numbers"),
    ("mjxbal.render", "a clip of one push from a finished sweep, controllers side by side"),
    ("mjxbal.bench", "MJX against native MuJoCo on the same model, in the same run"),
)


def main() -> int:
    print("mjxbal: balance and motor-skill controllers for five robots, in MuJoCo MJX and JAX.\n"
          "Commands (each takes --help):")
    width = max(len(c) for c, _ in COMMANDS) + len("python -m ")
    for command, what in COMMANDS:
        print(f"  {'python -m ' + command:<{width}}  {what}")
    print("Library: env = mjxbal.make(name); see the README's quickstart.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
