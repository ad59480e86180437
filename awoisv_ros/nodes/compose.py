"""Run several nodes in one process: `python -m awoisv_ros.nodes.compose NODE... [--ros-args ...]`."""
from .runtime import compose_main as main

if __name__ == "__main__":
    raise SystemExit(main())
