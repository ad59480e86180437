"""Controller timing benchmark; the implementation is awoisv_ros.closed_loop.bench (`awoisv-bench`)."""
from awoisv_ros.closed_loop.bench import main

if __name__ == "__main__":
    raise SystemExit(main())
