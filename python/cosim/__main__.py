"""``python -m cosim node ROLE --run ID``: cosim's own plant, observer or
controller node, which ``cosim.run(engine="distributed")`` starts."""

import sys

from . import _cosim


def main(argv: list[str]) -> int:
    if len(argv) == 4 and argv[0] == "node" and argv[2] == "--run":
        try:
            _cosim.node(argv[1], argv[3])
        except _cosim.NodeError as e:
            print(f"{argv[1]} node: {e}", file=sys.stderr)
            return 1
        return 0
    print("usage: python -m cosim node plant|observer|controller --run ID", file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
