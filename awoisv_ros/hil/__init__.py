"""One-command HIL run (awoisv-hil): process manager, traffic isolation, run monitor."""
